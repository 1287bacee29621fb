//! The two numeric helpers every crate measures and rounds with.

/// The straight-line distance between two positions (mm): travel times,
/// the policies' nearest-first rules and the bounds all measure with it.
pub fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    let (dx, dy, dz) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    (dx * dx + dy * dy + dz * dz).sqrt()
}

/// Python's `round(x, digits)` for the values the reference rounds: the
/// correctly rounded decimal (ties to even on the exact binary value).
pub fn py_round(x: f64, digits: usize) -> f64 {
    format!("{x:.digits$}").parse().expect("a formatted float parses")
}

#[cfg(test)]
mod tests {
    use super::distance;

    #[test]
    fn distance_in_three_dimensions() {
        assert_eq!(distance([0.0, 0.0, 0.0], [300.0, 400.0, 1200.0]), 1300.0);
        assert_eq!(distance([300.0, 400.0, 1200.0], [0.0, 0.0, 0.0]), 1300.0);
        assert_eq!(distance([1.0, 2.0, 3.0], [1.0, 2.0, 3.0]), 0.0);
        assert_eq!(distance([-3.0, 0.0, 500.0], [0.0, -4.0, 500.0]), 5.0);
        assert_eq!(distance([0.0, 0.0, 1000.0], [0.0, 0.0, 2500.0]), 1500.0);
        assert_eq!(distance([0.0, 7.0, -20.0], [0.0, 3.0, -23.0]), 5.0);
    }
}
