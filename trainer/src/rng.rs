//! The trainer's seeded generator (initialisation, sampling, minibatch
//! shuffles); its state goes into checkpoints so that resumed runs match.

use ctool_runtime::rng::Xoshiro;
use serde::{Deserialize, Serialize};

/// A seeded generator with a serialisable state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rng {
    x: Xoshiro,
}

impl Rng {
    /// Stream `stream` of `seed`.
    pub fn new(seed: u64, stream: u64) -> Self {
        Rng { x: Xoshiro::new(seed, stream) }
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.x.random()
    }
    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
    /// Uniform integer in `0..n`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.x.next_u64() % n as u64) as usize
    }
    /// Fisher–Yates shuffle.
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i + 1);
            v.swap(i, j);
        }
    }
}
