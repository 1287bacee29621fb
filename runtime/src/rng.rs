//! Random numbers for the process-time variation (semantics §2.7), from
//! the `rand` ecosystem.
//!
//! Two generators: [`PyRandom`], CPython's `random` module bit for bit
//! (`rand_mt`'s MT19937 seeded as CPython's `init_by_array`, with only
//! CPython's `random()` and `uniform()` arithmetic on top), for comparing
//! numbers with the reference one to one; and [`Xoshiro`], the default,
//! `rand_xoshiro`'s xoshiro256++ with independent streams for vectorised
//! environments.

use rand_core::{Rng as _, SeedableRng};
use rand_mt::Mt;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// CPython's Mersenne Twister as `random.seed(int)` seeds it, and
/// `random.random()`. Serialised as its seed and the number of 32-bit
/// outputs drawn (restoring replays them), since the twister's state is
/// not exposed.
#[derive(Clone, Debug, PartialEq)]
pub struct PyRandom {
    mt: Mt,
    seed: u32,
    draws: u64,
}

impl PyRandom {
    /// `random.seed(seed)` for a non-negative integer that fits in 32 bits
    /// (CPython feeds the absolute value's 32-bit words to `init_by_array`).
    pub fn new(seed: u32) -> Self {
        PyRandom { mt: Mt::new_with_key([seed]), seed, draws: 0 }
    }

    /// The next 32-bit output (`genrand_uint32`).
    pub fn next_u32(&mut self) -> u32 {
        self.draws += 1;
        self.mt.next_u32()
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

#[derive(Serialize, Deserialize)]
struct PyRandomState {
    seed: u32,
    draws: u64,
}

impl Serialize for PyRandom {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        PyRandomState { seed: self.seed, draws: self.draws }.serialize(s)
    }
}

impl<'de> Deserialize<'de> for PyRandom {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let st = PyRandomState::deserialize(d)?;
        let mut r = PyRandom::new(st.seed);
        for _ in 0..st.draws {
            r.next_u32();
        }
        Ok(r)
    }
}

/// xoshiro256++ seeded through SplitMix64 (`seed_from_u64`); `stream`
/// selects an independent sequence for the same seed (one per vectorised
/// environment).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Xoshiro(Xoshiro256PlusPlus);

impl Xoshiro {
    /// A generator for `(seed, stream)`.
    pub fn new(seed: u64, stream: u64) -> Self {
        let x = seed ^ stream.wrapping_mul(0xd134_2543_de82_ef95).rotate_left(17);
        Xoshiro(Xoshiro256PlusPlus::seed_from_u64(x))
    }

    /// The next 64-bit output.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in [0, 1) with 53 bits.
    #[inline]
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
    /// CPython-compatible (boxed: its state is 2.5 KB).
    Py(Box<PyRandom>),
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
    fn xoshiro_streams_are_the_documented_sequences() {
        // xoshiro256++ over SplitMix64(seed ^ rotl(stream * 0xd1342543de82ef95, 17)):
        // the sequences every seeded result in docs/results.md was drawn from.
        let cases: [(u64, u64, [u64; 3]); 4] = [
            (0, 0, [0x53175d61490b23df, 0x61da6f3dc380d507, 0x5c0fdf91ec9a7bfc]),
            (7, 1, [0x98daf7fb1f634208, 0xa3feb0d8cc13e2bc, 0x6a92c95967876dfb]),
            (1000, 0x5eed, [0x7747bf8f5b337832, 0xcd3a169d8d9c721a, 0xf54ff3eef18f8958]),
            (0xfeedface, 19, [0x719e76e9d3fa30e8, 0x2743cd61cbae2036, 0x833bc8b9ec1fd554]),
        ];
        for (seed, stream, want) in cases {
            let mut x = Xoshiro::new(seed, stream);
            assert_eq!([x.next_u64(), x.next_u64(), x.next_u64()], want, "seed {seed} stream {stream}");
        }
    }

    #[test]
    fn generators_round_trip_through_serde() {
        let mut x = Xoshiro::new(3, 4);
        x.next_u64();
        let mut y: Xoshiro = serde_json::from_str(&serde_json::to_string(&x).unwrap()).unwrap();
        assert_eq!(x.next_u64(), y.next_u64());
        let mut p = PyRandom::new(42);
        for _ in 0..1000 {
            p.random();
        }
        let mut q: PyRandom = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
        assert_eq!(p.random(), q.random());
    }

    #[test]
    fn streams_differ() {
        let a = Xoshiro::new(7, 0).next_u64();
        let b = Xoshiro::new(7, 1).next_u64();
        assert_ne!(a, b);
        assert_eq!(Xoshiro::new(7, 1).next_u64(), b);
    }
}
