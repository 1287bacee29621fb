//! The policy: actor and critic MLPs (tanh), orthogonal initialisation, and
//! the masked categorical distribution over the whole action table.

use crate::rng::Rng;
use candle_core::{DType, Device, Result, Tensor, Var, D};

/// The logit given to masked actions: large and negative, but finite, so
/// that no NaN can appear (exp underflows to exactly 0).
pub const MASKED_LOGIT: f32 = -1.0e9;

/// A fully connected network: tanh after every layer but the last.
#[derive(Clone)]
pub struct Mlp {
    /// `(weight [in, out], bias [out])` per layer.
    pub layers: Vec<(Var, Var)>,
}

/// An orthogonal matrix `rows x cols` scaled by `gain` (Saxe et al.), from a
/// Gaussian matrix by Gram–Schmidt, as PyTorch's `orthogonal_` does.
pub fn orthogonal(rows: usize, cols: usize, gain: f64, rng: &mut Rng) -> Vec<f32> {
    // Orthonormalise the vectors along the longer side's complement: work
    // on a (small x large) matrix with orthonormal rows, then transpose if needed.
    let (n, m) = if rows <= cols { (rows, cols) } else { (cols, rows) };
    let mut a: Vec<Vec<f64>> = (0..n).map(|_| (0..m).map(|_| rng.normal()).collect()).collect();
    // Gram-Schmidt, row by row against the rows before it.
    for i in 0..n {
        let (done, rest) = a.split_at_mut(i);
        let row = &mut rest[0];
        for prev in done.iter() {
            let dot: f64 = row.iter().zip(prev).map(|(x, y)| x * y).sum();
            for (x, y) in row.iter_mut().zip(prev) {
                *x -= dot * y;
            }
        }
        let norm = row.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-12);
        for x in row.iter_mut() {
            *x /= norm;
        }
    }
    let mut out = vec![0.0f32; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            let v = if rows <= cols { a[r][c] } else { a[c][r] };
            out[r * cols + c] = (v * gain) as f32;
        }
    }
    out
}

impl Mlp {
    /// Layers `sizes[0] -> sizes[1] -> ...`; hidden layers get gain
    /// `hidden_gain`, the last `out_gain`; biases start at 0.
    pub fn new(sizes: &[usize], hidden_gain: f64, out_gain: f64, rng: &mut Rng, dev: &Device) -> Result<Mlp> {
        let mut layers = Vec::new();
        for i in 0..sizes.len() - 1 {
            let gain = if i + 2 == sizes.len() { out_gain } else { hidden_gain };
            // Stored as [in, out] so that x.matmul(w) needs no transpose.
            let w = orthogonal(sizes[i], sizes[i + 1], gain, rng);
            let w = Tensor::from_vec(w, (sizes[i], sizes[i + 1]), dev)?;
            let b = Tensor::zeros(sizes[i + 1], DType::F32, dev)?;
            layers.push((Var::from_tensor(&w)?, Var::from_tensor(&b)?));
        }
        Ok(Mlp { layers })
    }

    /// Forward pass on `[batch, in]`.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let mut h = x.clone();
        let n = self.layers.len();
        for (i, (w, b)) in self.layers.iter().enumerate() {
            h = h.matmul(w.as_tensor())?.broadcast_add(b.as_tensor())?;
            if i + 1 < n {
                h = crate::fastmath::tanh_tensor(&h)?;
            }
        }
        Ok(h)
    }

    /// Forward pass of all layers but the last (a shared trunk).
    pub fn trunk(&self, x: &Tensor) -> Result<Tensor> {
        let mut h = x.clone();
        for (w, b) in &self.layers {
            h = crate::fastmath::tanh_tensor(&h.matmul(w.as_tensor())?.broadcast_add(b.as_tensor())?)?;
        }
        Ok(h)
    }
}

/// Actor and critic: separate networks by default (as the reference trains),
/// or one shared trunk with two heads.
#[derive(Clone)]
pub struct ActorCritic {
    /// Actor (logits over every action), or the policy head when shared.
    pub actor: Mlp,
    /// Critic (one value), or the value head when shared.
    pub critic: Mlp,
    /// The shared trunk, when shared.
    pub trunk: Option<Mlp>,
}

/// Output of a forward pass.
pub struct Forward {
    /// Masked log-probabilities `[batch, actions]`.
    pub logp: Tensor,
    /// State values `[batch]`.
    pub value: Tensor,
}

impl ActorCritic {
    /// A new network for `obs` inputs and `actions` outputs.
    pub fn new(
        obs: usize,
        actions: usize,
        hidden: &[usize],
        shared: bool,
        rng: &mut Rng,
        dev: &Device,
    ) -> Result<Self> {
        let s2 = std::f64::consts::SQRT_2;
        if shared {
            let mut sizes = vec![obs];
            sizes.extend_from_slice(hidden);
            let trunk = Mlp::new(&sizes, s2, s2, rng, dev)?;
            let h = *hidden.last().unwrap_or(&obs);
            let actor = Mlp::new(&[h, actions], s2, 0.01, rng, dev)?;
            let critic = Mlp::new(&[h, 1], s2, 1.0, rng, dev)?;
            Ok(ActorCritic { actor, critic, trunk: Some(trunk) })
        } else {
            let mut a = vec![obs];
            a.extend_from_slice(hidden);
            let mut c = a.clone();
            a.push(actions);
            c.push(1);
            let actor = Mlp::new(&a, s2, 0.01, rng, dev)?;
            let critic = Mlp::new(&c, s2, 1.0, rng, dev)?;
            Ok(ActorCritic { actor, critic, trunk: None })
        }
    }

    /// Every parameter with a stable name (for checkpoints and the optimiser).
    pub fn named_vars(&self) -> Vec<(String, Var)> {
        let mut out = Vec::new();
        let mut add = |prefix: &str, m: &Mlp| {
            for (i, (w, b)) in m.layers.iter().enumerate() {
                out.push((format!("{prefix}.{i}.weight"), w.clone()));
                out.push((format!("{prefix}.{i}.bias"), b.clone()));
            }
        };
        if let Some(t) = &self.trunk {
            add("trunk", t);
        }
        add("actor", &self.actor);
        add("critic", &self.critic);
        out
    }

    /// Raw logits `[batch, actions]`.
    pub fn logits(&self, obs: &Tensor) -> Result<Tensor> {
        match &self.trunk {
            Some(t) => self.actor.forward(&t.trunk(obs)?),
            None => self.actor.forward(obs),
        }
    }

    /// Values `[batch]`.
    pub fn value(&self, obs: &Tensor) -> Result<Tensor> {
        let v = match &self.trunk {
            Some(t) => self.critic.forward(&t.trunk(obs)?)?,
            None => self.critic.forward(obs)?,
        };
        v.squeeze(D::Minus1)
    }

    /// Masked log-probabilities and values; `mask_bias` is 0 for valid and
    /// [`MASKED_LOGIT`] for masked actions.
    pub fn forward(&self, obs: &Tensor, mask_bias: &Tensor) -> Result<Forward> {
        let (logits, value) = match &self.trunk {
            Some(t) => {
                let h = t.trunk(obs)?;
                (self.actor.forward(&h)?, self.critic.forward(&h)?.squeeze(D::Minus1)?)
            }
            None => (self.actor.forward(obs)?, self.critic.forward(obs)?.squeeze(D::Minus1)?),
        };
        let logp = masked_log_softmax(&logits, mask_bias)?;
        Ok(Forward { logp, value })
    }
}

impl ActorCritic {
    /// Masked log-probabilities (`[batch * actions]`, −∞ where masked) and
    /// values of a batch of observations, without autograd: what rollouts
    /// use, computed exactly as the update recomputes them.
    pub fn infer(&self, obs: &Tensor, masks: &[bool]) -> Result<(Vec<f32>, Vec<f32>)> {
        let cache = self.forward_cached(obs)?;
        let mut logp = cache.logits()?;
        let values = cache.values()?;
        let b = values.len();
        let na = logp.len() / b.max(1);
        let mut p = vec![0.0f32; na];
        let mut row = vec![0.0f32; na];
        for (z, m) in logp.chunks_exact_mut(na).zip(masks.chunks_exact(na)) {
            crate::fastmath::masked_log_softmax_row(z, m, &mut row, &mut p);
            z.copy_from_slice(&row);
        }
        Ok((logp, values))
    }
}

/// Log-softmax of `logits + mask_bias` over the last dimension.
pub fn masked_log_softmax(logits: &Tensor, mask_bias: &Tensor) -> Result<Tensor> {
    candle_nn::ops::log_softmax(&logits.broadcast_add(mask_bias)?, D::Minus1)
}

/// Entropy of each row of masked log-probabilities: masked entries have
/// probability exactly 0 and contribute nothing.
pub fn entropy(logp: &Tensor) -> Result<Tensor> {
    let p = logp.exp()?;
    // p * logp is 0 * (-1e9) = -0 for masked entries: finite.
    (p * logp)?.sum(D::Minus1)?.neg()
}

/// The mask bias for a batch: `[batch, actions]`, 0 where valid.
pub fn mask_bias(masks: &[bool], actions: usize, dev: &Device) -> Result<Tensor> {
    let v: Vec<f32> = masks.iter().map(|&m| if m { 0.0 } else { MASKED_LOGIT }).collect();
    Tensor::from_vec(v, (masks.len() / actions, actions), dev)
}

/// Samples one action per row from masked log-probabilities; masked actions
/// are never drawn (they are skipped, whatever their rounding).
pub fn sample(logp_rows: &[f32], masks: &[bool], actions: usize, rng: &mut Rng, out: &mut Vec<usize>) {
    out.clear();
    for (row, mask) in logp_rows.chunks(actions).zip(masks.chunks(actions)) {
        let total: f64 = row.iter().zip(mask).filter(|(_, &m)| m).map(|(&l, _)| (l as f64).exp()).sum();
        let mut u = rng.uniform() * total;
        let mut pick = None;
        for (a, (&l, &m)) in row.iter().zip(mask).enumerate() {
            if !m {
                continue;
            }
            pick = Some(a);
            u -= (l as f64).exp();
            if u < 0.0 {
                break;
            }
        }
        out.push(pick.expect("at least one valid action"));
    }
}

/// The most probable valid action of each row.
pub fn argmax(logp_rows: &[f32], masks: &[bool], actions: usize, out: &mut Vec<usize>) {
    out.clear();
    for (row, mask) in logp_rows.chunks(actions).zip(masks.chunks(actions)) {
        let mut best = (f32::NEG_INFINITY, usize::MAX);
        for (a, (&l, &m)) in row.iter().zip(mask).enumerate() {
            if m && (l > best.0 || best.1 == usize::MAX) {
                best = (l, a);
            }
        }
        out.push(best.1);
    }
}

/// A copy of the actor's weights for fast single-observation inference in
/// plain Rust (evaluation runs one decision at a time, where candle's
/// per-operation overhead dominates).
#[derive(Clone, Debug)]
pub struct FastActor {
    /// `(weights [in * out] row-major, bias [out], in, out)`, trunk layers first.
    layers: Vec<(Vec<f32>, Vec<f32>, usize, usize)>,
    /// Number of layers followed by tanh.
    hidden: usize,
}

impl FastActor {
    /// Extracts the actor (with the shared trunk, if any).
    pub fn new(net: &ActorCritic) -> Result<Self> {
        let mut layers = Vec::new();
        let mut push = |m: &Mlp| -> Result<()> {
            for (w, b) in &m.layers {
                let (i, o) = w.as_tensor().dims2()?;
                layers.push((w.as_tensor().flatten_all()?.to_vec1::<f32>()?, b.as_tensor().to_vec1::<f32>()?, i, o));
            }
            Ok(())
        };
        if let Some(t) = &net.trunk {
            push(t)?;
        }
        push(&net.actor)?;
        let hidden = layers.len() - 1;
        Ok(FastActor { layers, hidden })
    }

    /// Logits of one observation into `out` (`scratch` is reused).
    pub fn logits(&self, obs: &[f32], scratch: &mut Vec<f32>, out: &mut Vec<f32>) {
        let n_out = self.layers.last().map_or(0, |l| l.3);
        self.logits_range(obs, 0..n_out, scratch, out);
    }

    /// The logits of the actions `range` only (the current robot's block:
    /// the others are masked anyway), into `out[0..range.len()]`. The output
    /// layer is the largest on the track tool (302 actions); reading only the
    /// block's columns of it makes one decision several times cheaper. Each
    /// logit is summed in the same order as in [`FastActor::logits`], so the
    /// values are identical.
    pub fn logits_range(&self, obs: &[f32], range: std::ops::Range<usize>, scratch: &mut Vec<f32>, out: &mut Vec<f32>) {
        out.clear();
        out.extend_from_slice(obs);
        let last = self.layers.len() - 1;
        for (k, (w, b, i, o)) in self.layers.iter().enumerate() {
            let (lo, hi) = if k == last { (range.start, range.end) } else { (0, *o) };
            scratch.clear();
            scratch.extend_from_slice(&b[lo..hi]);
            for (row, &x) in w.chunks_exact(*o).zip(out.iter()).take(*i) {
                if x != 0.0 {
                    for (s, &wv) in scratch.iter_mut().zip(&row[lo..hi]) {
                        *s += x * wv;
                    }
                }
            }
            if k < self.hidden {
                for s in scratch.iter_mut() {
                    *s = crate::fastmath::tanh(*s);
                }
            }
            std::mem::swap(scratch, out);
        }
    }
}
