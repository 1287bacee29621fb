//! Both cores in training: the network's work split into a fixed number
//! of shards (`shards` in the configuration), which a thread pool runs in
//! parallel.
//!
//! The rollout's inference runs the rows of each shard of environments
//! as one batch; the update's gradient is the sum of the shards'
//! gradients, each shard's rows weighted by 1 / the minibatch's rows
//! ([`crate::grad::ppo_grads_part`]), added in shard order. The shards are
//! part of the configuration, not of the machine: a run gives the same
//! bits with one thread or several (`shards = 2` with `--threads 1` runs
//! the two shards one after the other). candle's own kernels stay on one
//! thread (its thread hand-off costs more than it saves on these small
//! matrices); the parallelism is the shards'.

use crate::grad::{self, LossStats, Minibatch};
use crate::net::ActorCritic;
use candle_core::{Device, Result, Tensor};
use rayon::prelude::*;
use std::ops::Range;

/// `n` rows in `shards` contiguous parts of nearly equal size (the first
/// ones one row longer); no empty part.
pub fn ranges(n: usize, shards: usize) -> Vec<Range<usize>> {
    let k = shards.clamp(1, n.max(1));
    let (q, r) = (n / k, n % k);
    let mut out = Vec::with_capacity(k);
    let mut start = 0;
    for i in 0..k {
        let len = q + usize::from(i < r);
        out.push(start..start + len);
        start += len;
    }
    out
}

/// A pool of threads for the shards (`None`: one thread, the caller's).
#[derive(Clone, Default)]
pub struct Threads {
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
}

impl std::fmt::Debug for Threads {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Threads({})", self.count())
    }
}

impl Threads {
    /// `n` threads (1 or 0: none besides the caller's).
    pub fn new(n: usize) -> std::result::Result<Threads, rayon::ThreadPoolBuildError> {
        if n <= 1 {
            return Ok(Threads { pool: None });
        }
        let pool =
            rayon::ThreadPoolBuilder::new().num_threads(n).thread_name(|i| format!("ctool-train-{i}")).build()?;
        Ok(Threads { pool: Some(std::sync::Arc::new(pool)) })
    }

    /// The number of threads.
    pub fn count(&self) -> usize {
        self.pool.as_ref().map_or(1, |p| p.current_num_threads())
    }

    /// Runs `f` in the pool (so that rayon's parallel iterators inside it,
    /// the environments' steps among them, use its threads).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match &self.pool {
            Some(p) => p.install(f),
            None => f(),
        }
    }

    /// `f` of every part, in order, in parallel when there is a pool.
    pub fn map<T: Send>(&self, parts: &[Range<usize>], f: impl Fn(Range<usize>) -> T + Sync + Send) -> Vec<T> {
        match &self.pool {
            Some(p) if parts.len() > 1 => p.install(|| parts.par_iter().map(|r| f(r.clone())).collect()),
            _ => parts.iter().map(|r| f(r.clone())).collect(),
        }
    }
}

/// Log-probabilities and values of `obs` (`l` per row) under `masks`
/// (`na` per row), each shard of rows one batch; concatenated in row order.
pub fn infer(
    net: &ActorCritic,
    threads: &Threads,
    shards: usize,
    obs: &[f32],
    masks: &[bool],
    l: usize,
    na: usize,
) -> Result<(Vec<f32>, Vec<f32>)> {
    let n = masks.len() / na.max(1);
    let parts = ranges(n, shards);
    let dev = Device::Cpu;
    let out = threads.map(&parts, |r| {
        let x = Tensor::from_slice(&obs[r.start * l..r.end * l], (r.len(), l), &dev)?;
        net.infer(&x, &masks[r.start * na..r.end * na])
    });
    if out.len() == 1 {
        return out.into_iter().next().expect("one part");
    }
    let (mut logp, mut values) = (Vec::with_capacity(n * na), Vec::with_capacity(n));
    for part in out {
        let (lp, v) = part?;
        logp.extend_from_slice(&lp);
        values.extend_from_slice(&v);
    }
    Ok((logp, values))
}

/// [`grad::ppo_grads`] of a minibatch as the sum of its shards' gradients
/// (the same for any thread count).
pub fn ppo_grads(
    net: &ActorCritic,
    threads: &Threads,
    shards: usize,
    mb: &Minibatch<'_>,
    coef: (f32, f32, f32),
    l: usize,
    na: usize,
) -> Result<(Vec<Vec<f32>>, LossStats)> {
    let (clip, ent_coef, vf_coef) = coef;
    let b = mb.actions.len();
    let parts = ranges(b, shards);
    if parts.len() == 1 {
        return grad::ppo_grads(net, mb, clip, ent_coef, vf_coef);
    }
    let out = threads.map(&parts, |r| grad::ppo_grads_part(net, &mb.rows(r, l, na), clip, ent_coef, vf_coef, b));
    let mut it = out.into_iter();
    let (mut grads, mut sums) = it.next().expect("two parts or more")?;
    for part in it {
        let (g, s) = part?;
        for (acc, x) in grads.iter_mut().zip(&g) {
            for (a, v) in acc.iter_mut().zip(x) {
                *a += v;
            }
        }
        sums.add(&s);
    }
    Ok((grads, sums.mean(b)))
}

#[cfg(test)]
mod tests {
    use super::ranges;

    #[test]
    fn ranges_cover_the_rows_in_order() {
        assert_eq!(ranges(20, 2), vec![0..10, 10..20]);
        assert_eq!(ranges(5, 2), vec![0..3, 3..5]);
        assert_eq!(ranges(7, 3), vec![0..3, 3..5, 5..7]);
        assert_eq!(ranges(1, 4), vec![0..1]);
        assert_eq!(ranges(0, 2), vec![0..0]);
        assert_eq!(ranges(9, 0), vec![0..9]);
    }
}
