//! Random numbers for the process-time variation (semantics §2.7).
//!
//! Two generators: [`PyRandom`], a bit-exact re-implementation of CPython's
//! `random` module (MT19937, `random()`, `uniform()`), for comparing numbers
//! with the reference one to one; and [`Xoshiro`], the default, a fast
//! seeded generator with independent streams for vectorised environments.

/// CPython's Mersenne Twister as used by `random.seed(int)` and `random.random()`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PyRandom {
    mt: Vec<u32>,
    index: usize,
}

impl PyRandom {
    /// `random.seed(seed)` for a non-negative integer that fits in 32 bits
    /// (CPython feeds the absolute value's 32-bit words to `init_by_array`).
    pub fn new(seed: u32) -> Self {
        let mut r = PyRandom { mt: vec![0; 624], index: 624 };
        r.init_by_array(&[seed]);
        r
    }

    fn init_genrand(&mut self, s: u32) {
        self.mt[0] = s;
        for i in 1..624 {
            let prev = self.mt[i - 1];
            self.mt[i] = 1_812_433_253u32.wrapping_mul(prev ^ (prev >> 30)).wrapping_add(i as u32);
        }
        self.index = 624;
    }

    fn init_by_array(&mut self, key: &[u32]) {
        self.init_genrand(19_650_218);
        let (mut i, mut j) = (1usize, 0usize);
        let n = 624usize;
        let mut k = n.max(key.len());
        while k > 0 {
            let prev = self.mt[i - 1];
            self.mt[i] = (self.mt[i] ^ (prev ^ (prev >> 30)).wrapping_mul(1_664_525))
                .wrapping_add(key[j])
                .wrapping_add(j as u32);
            i += 1;
            j += 1;
            if i >= n {
                self.mt[0] = self.mt[n - 1];
                i = 1;
            }
            if j >= key.len() {
                j = 0;
            }
            k -= 1;
        }
        k = n - 1;
        while k > 0 {
            let prev = self.mt[i - 1];
            self.mt[i] = (self.mt[i] ^ (prev ^ (prev >> 30)).wrapping_mul(1_566_083_941)).wrapping_sub(i as u32);
            i += 1;
            if i >= n {
                self.mt[0] = self.mt[n - 1];
                i = 1;
            }
            k -= 1;
        }
        self.mt[0] = 0x8000_0000;
    }

    /// The next 32-bit output (`genrand_uint32`).
    pub fn next_u32(&mut self) -> u32 {
        if self.index >= 624 {
            for i in 0..624 {
                let y = (self.mt[i] & 0x8000_0000) | (self.mt[(i + 1) % 624] & 0x7fff_ffff);
                let mut v = self.mt[(i + 397) % 624] ^ (y >> 1);
                if y & 1 != 0 {
                    v ^= 0x9908_b0df;
                }
                self.mt[i] = v;
            }
            self.index = 0;
        }
        let mut y = self.mt[self.index];
        self.index += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^= y >> 18;
        y
    }

    /// `random.random()`: 53 bits from two outputs.
    pub fn random(&mut self) -> f64 {
        let a = (self.next_u32() >> 5) as f64;
        let b = (self.next_u32() >> 6) as f64;
        (a * 67_108_864.0 + b) * (1.0 / 9_007_199_254_740_992.0)
    }

    /// What `random.choice` of a one-element list consumes: `getrandbits(1)`
    /// drawn until it is 0 (one 32-bit output per try).
    pub fn skip_choice_of_one(&mut self) {
        while self.next_u32() >> 31 != 0 {}
    }
}

/// xoshiro256++ seeded through SplitMix64; `stream` selects an independent
/// sequence for the same seed (one per vectorised environment).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Xoshiro {
    s: [u64; 4],
}

fn splitmix(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Xoshiro {
    /// A generator for `(seed, stream)`.
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut x = seed ^ stream.wrapping_mul(0xd134_2543_de82_ef95).rotate_left(17);
        let mut s = [0; 4];
        for v in &mut s {
            *v = splitmix(&mut x);
        }
        if s == [0; 4] {
            s[0] = 1;
        }
        Xoshiro { s }
    }

    /// The next 64-bit output.
    pub fn next_u64(&mut self) -> u64 {
        let r = self.s[0].wrapping_add(self.s[3]).rotate_left(23).wrapping_add(self.s[0]);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        r
    }

    /// Uniform in [0, 1) with 53 bits.
    pub fn random(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }
}

/// Which generator draws the variation factors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RngMode {
    /// xoshiro256++ seeded by the reset seed (and the env's stream).
    #[default]
    Seeded,
    /// CPython's `random`, seeded with 42 at every reset, as the reference.
    Reference,
}

/// The variation generator of one environment.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Noise {
    /// CPython-compatible.
    Py(PyRandom),
    /// Seeded xoshiro.
    Xo(Xoshiro),
}

impl Noise {
    /// `uniform(lo, hi)` as CPython computes it: `lo + (hi - lo) * random()`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let r = match self {
            Noise::Py(p) => p.random(),
            Noise::Xo(x) => x.random(),
        };
        lo + (hi - lo) * r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_cpython_seed_42() {
        // random.seed(42); [random.random() for _ in range(3)]
        let mut r = PyRandom::new(42);
        assert_eq!(r.random(), 0.6394267984578837);
        assert_eq!(r.random(), 0.025010755222666936);
        assert_eq!(r.random(), 0.27502931836911926);
    }

    #[test]
    fn streams_differ() {
        let a = Xoshiro::new(7, 0).next_u64();
        let b = Xoshiro::new(7, 1).next_u64();
        assert_ne!(a, b);
        assert_eq!(Xoshiro::new(7, 1).next_u64(), b);
    }
}
