//! The PPO and behaviour-cloning gradients, written out by hand.
//!
//! candle's autograd works, but on these small networks most of its time
//! went into bookkeeping: a zero tensor and an addition for every gradient
//! it accumulates, the gradient of the observations (never used), a slow
//! strided reduction for every bias, and one buffer per elementwise
//! operation. Here the matrix products still run in candle (its `gemm`
//! kernels), the bias, tanh and their gradients are fused single-pass
//! candle custom ops, and the loss head (masked log-softmax, clipped
//! surrogate, entropy, value loss) is one loop per row. The tests check
//! every gradient against candle's autograd of the same loss
//! (`trainer/tests/grad.rs`).

use crate::fastmath::{masked_log_softmax_row, row_entropy};
use crate::net::{ActorCritic, Mlp};

/// Gradients of an MLP's layers (weight, bias) and of its input, when asked.
pub type LayerGrads = (Vec<(Tensor, Tensor)>, Option<Tensor>);
use candle_core::{bail, CpuStorage, CustomOp1, CustomOp2, Layout, Result, Shape, Tensor};

/// `tanh(x + b)` for `x [batch, n]` and `b [n]`, in one pass.
struct BiasTanh;
/// `x + b` for `x [batch, n]` and `b [n]`.
struct AddBias;
/// Column sums of `[batch, n]`: `[n]`.
struct ColSum;

fn f32_slices<'a>(
    name: &str,
    a: &'a CpuStorage,
    la: &Layout,
    b: &'a CpuStorage,
    lb: &Layout,
) -> Result<(&'a [f32], &'a [f32])> {
    let (CpuStorage::F32(a), CpuStorage::F32(b)) = (a, b) else { bail!("{name} is only implemented for f32") };
    let (Some((a0, a1)), Some((b0, b1))) = (la.contiguous_offsets(), lb.contiguous_offsets()) else {
        bail!("{name} needs contiguous tensors")
    };
    Ok((&a[a0..a1], &b[b0..b1]))
}

fn bias_map(
    name: &str,
    x: &CpuStorage,
    lx: &Layout,
    b: &CpuStorage,
    lb: &Layout,
    f: impl Fn(f32) -> f32,
) -> Result<(CpuStorage, Shape)> {
    let (x, b) = f32_slices(name, x, lx, b, lb)?;
    let n = b.len();
    if lx.dims().len() != 2 || lx.dims()[1] != n {
        bail!("{name}: shapes {:?} and {:?} do not match", lx.shape(), lb.shape())
    }
    let mut out = Vec::with_capacity(x.len());
    for row in x.chunks_exact(n) {
        out.extend(row.iter().zip(b).map(|(&x, &b)| f(x + b)));
    }
    Ok((CpuStorage::F32(out), lx.shape().clone()))
}

impl CustomOp2 for BiasTanh {
    fn name(&self) -> &'static str {
        "bias-tanh"
    }
    fn cpu_fwd(&self, x: &CpuStorage, lx: &Layout, b: &CpuStorage, lb: &Layout) -> Result<(CpuStorage, Shape)> {
        bias_map("bias-tanh", x, lx, b, lb, crate::fastmath::tanh)
    }
}

impl CustomOp2 for AddBias {
    fn name(&self) -> &'static str {
        "add-bias"
    }
    fn cpu_fwd(&self, x: &CpuStorage, lx: &Layout, b: &CpuStorage, lb: &Layout) -> Result<(CpuStorage, Shape)> {
        bias_map("add-bias", x, lx, b, lb, |v| v)
    }
}

impl CustomOp1 for ColSum {
    fn name(&self) -> &'static str {
        "col-sum"
    }
    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> Result<(CpuStorage, Shape)> {
        let CpuStorage::F32(v) = s else { bail!("col-sum is only implemented for f32") };
        let Some((a, b)) = l.contiguous_offsets() else { bail!("col-sum needs a contiguous tensor") };
        let &[_, n] = l.dims() else { bail!("col-sum needs a matrix, got {:?}", l.shape()) };
        let mut acc = vec![0.0f32; n];
        for row in v[a..b].chunks_exact(n) {
            for (s, &x) in acc.iter_mut().zip(row) {
                *s += x;
            }
        }
        Ok((CpuStorage::F32(acc), Shape::from(n)))
    }
}

/// The inputs of every layer of one forward pass, kept for the backward pass.
pub struct Cache {
    /// `inputs[l]` is the input of layer `l` (for `l > 0`, the tanh output of layer `l - 1`).
    pub inputs: Vec<Tensor>,
    /// The output of the last layer (after tanh when `tanh_last`).
    pub out: Tensor,
}

impl Mlp {
    /// Forward pass keeping every layer's input; tanh after every layer but
    /// the last, and after the last too when `tanh_last` (a shared trunk).
    pub fn forward_cached(&self, x: &Tensor, tanh_last: bool) -> Result<Cache> {
        let n = self.layers.len();
        let mut inputs = Vec::with_capacity(n);
        let mut h = x.detach();
        for (i, (w, b)) in self.layers.iter().enumerate() {
            let z = h.matmul(&w.as_tensor().detach())?;
            let b = b.as_tensor().detach();
            inputs.push(h);
            h = if i + 1 < n || tanh_last {
                z.apply_op2_no_bwd(&b, &BiasTanh)?
            } else {
                z.apply_op2_no_bwd(&b, &AddBias)?
            };
        }
        Ok(Cache { inputs, out: h })
    }

    /// Backward pass from the gradient of the output: `(dW, db)` per layer,
    /// and the gradient of the input when `input_grad`.
    pub fn backward(&self, cache: &Cache, g_out: Tensor, tanh_last: bool, input_grad: bool) -> Result<LayerGrads> {
        let n = self.layers.len();
        let mut g = if tanh_last { crate::fastmath::tanh_grad(&cache.out, &g_out)? } else { g_out };
        let mut grads = Vec::with_capacity(n);
        let mut g_in = None;
        for l in (0..n).rev() {
            let x = &cache.inputs[l];
            let dw = x.t()?.matmul(&g)?;
            let db = g.apply_op1_no_bwd(&ColSum)?;
            if l > 0 || input_grad {
                let gh = g.matmul(&self.layers[l].0.as_tensor().detach().t()?)?;
                if l > 0 {
                    g = crate::fastmath::tanh_grad(x, &gh)?;
                } else {
                    g_in = Some(gh);
                }
            }
            grads.push((dw, db));
        }
        grads.reverse();
        Ok((grads, g_in))
    }
}

/// Forward results of the whole network on a minibatch, with the caches.
pub struct NetCache {
    trunk: Option<Cache>,
    actor: Cache,
    critic: Cache,
}

impl NetCache {
    /// Raw logits `[batch, actions]`, row-major.
    pub fn logits(&self) -> Result<Vec<f32>> {
        self.actor.out.flatten_all()?.to_vec1::<f32>()
    }
    /// Values `[batch]`.
    pub fn values(&self) -> Result<Vec<f32>> {
        self.critic.out.flatten_all()?.to_vec1::<f32>()
    }
}

impl ActorCritic {
    /// Forward pass of actor and critic, keeping what the backward pass needs.
    pub fn forward_cached(&self, obs: &Tensor) -> Result<NetCache> {
        match &self.trunk {
            Some(t) => {
                let tc = t.forward_cached(obs, true)?;
                let actor = self.actor.forward_cached(&tc.out, false)?;
                let critic = self.critic.forward_cached(&tc.out, false)?;
                Ok(NetCache { trunk: Some(tc), actor, critic })
            }
            None => Ok(NetCache {
                trunk: None,
                actor: self.actor.forward_cached(obs, false)?,
                critic: self.critic.forward_cached(obs, false)?,
            }),
        }
    }

    /// Gradients of every parameter, in [`ActorCritic::named_vars`] order,
    /// from the gradients of the logits (`[batch, actions]`) and of the
    /// values (`[batch]`).
    pub fn backward(&self, cache: &NetCache, d_logits: Vec<f32>, d_values: Vec<f32>) -> Result<Vec<Vec<f32>>> {
        let dev = cache.actor.out.device();
        let (b, na) = cache.actor.out.dims2()?;
        let gl = Tensor::from_vec(d_logits, (b, na), dev)?;
        let gv = Tensor::from_vec(d_values, (b, 1), dev)?;
        let shared = self.trunk.as_ref().zip(cache.trunk.as_ref());
        let (ga, gia) = self.actor.backward(&cache.actor, gl, false, shared.is_some())?;
        let (gc, gic) = self.critic.backward(&cache.critic, gv, false, shared.is_some())?;
        let mut out = Vec::new();
        let mut push = |gs: Vec<(Tensor, Tensor)>| -> Result<()> {
            for (w, b) in gs {
                out.push(w.flatten_all()?.to_vec1::<f32>()?);
                out.push(b.to_vec1::<f32>()?);
            }
            Ok(())
        };
        if let (Some((t, tc)), Some(a), Some(c)) = (shared, gia, gic) {
            let (gt, _) = t.backward(tc, (a + c)?, true, false)?;
            push(gt)?;
        }
        push(ga)?;
        push(gc)?;
        Ok(out)
    }
}

/// Gradient of one row's logits (into `out`) for a loss whose derivative
/// with respect to the chosen action's log-probability is `g_logp_a`, plus
/// `ent_scale` times the gradient of minus the row's entropy `h` (for an
/// entropy bonus `ent_coef · mean H`, `ent_scale` = `ent_coef / batch`).
/// `logp`, `p` are the row's masked log-softmax.
#[allow(clippy::too_many_arguments)]
pub fn row_logit_grad(
    logp: &[f32],
    p: &[f32],
    mask: &[bool],
    action: usize,
    g_logp_a: f32,
    ent_scale: f32,
    h: f32,
    out: &mut [f32],
) {
    for (k, (o, ((&l, &pk), &m))) in out.iter_mut().zip(logp.iter().zip(p).zip(mask)).enumerate() {
        // d logp_a / d z_k = [k = a] - p_k; d (-H) / d z_k = p_k (logp_k + H).
        *o = if m {
            let onehot = if k == action { 1.0 } else { 0.0 };
            g_logp_a * (onehot - pk) + ent_scale * pk * (l + h)
        } else {
            0.0
        };
    }
}

/// The forward pass of a minibatch and the buffers its loss head fills.
struct Head {
    cache: NetCache,
    logits: Vec<f32>,
    values: Vec<f32>,
    na: usize,
    inv_b: f32,
    logp: Vec<f32>,
    p: Vec<f32>,
    d_logits: Vec<f32>,
    d_values: Vec<f32>,
}

impl Head {
    /// The forward pass of `b` rows; each row's loss is weighted `inv_b`
    /// (1 / the rows of the whole minibatch, of which these may be a shard).
    fn new(net: &ActorCritic, obs: &[f32], b: usize, inv_b: f32) -> Result<Head> {
        let x = Tensor::from_slice(obs, (b, obs.len() / b.max(1)), &candle_core::Device::Cpu)?;
        let cache = net.forward_cached(&x)?;
        let logits = cache.logits()?;
        let values = cache.values()?;
        let na = logits.len() / b.max(1);
        Ok(Head {
            cache,
            logits,
            values,
            na,
            inv_b,
            logp: vec![0.0; na],
            p: vec![0.0; na],
            d_logits: vec![0.0; b * na],
            d_values: vec![0.0; b],
        })
    }
}

/// One PPO minibatch, row-major.
pub struct Minibatch<'a> {
    /// Observations `[batch, obs]`.
    pub obs: &'a [f32],
    /// Masks `[batch, actions]`.
    pub masks: &'a [bool],
    /// Actions taken.
    pub actions: &'a [u32],
    /// Log-probabilities at collection time.
    pub old_logp: &'a [f32],
    /// Advantages (normalised already, if wanted).
    pub adv: &'a [f32],
    /// Value targets.
    pub returns: &'a [f32],
}

impl<'a> Minibatch<'a> {
    /// Rows `r` of the minibatch (`l` observations and `na` mask entries
    /// per row).
    pub fn rows(&self, r: std::ops::Range<usize>, l: usize, na: usize) -> Minibatch<'a> {
        Minibatch {
            obs: &self.obs[r.start * l..r.end * l],
            masks: &self.masks[r.start * na..r.end * na],
            actions: &self.actions[r.clone()],
            old_logp: &self.old_logp[r.clone()],
            adv: &self.adv[r.clone()],
            returns: &self.returns[r],
        }
    }
}

/// Loss terms of one minibatch (means over its rows; sums in
/// [`ppo_grads_part`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LossStats {
    /// Clipped-surrogate loss.
    pub policy_loss: f64,
    /// Mean squared value error.
    pub value_loss: f64,
    /// Mean entropy of the masked policy.
    pub entropy: f64,
    /// Approximate KL (old || new): mean of (r - 1) - log r.
    pub approx_kl: f64,
    /// Fraction of ratios outside the clip range.
    pub clip_frac: f64,
}

impl LossStats {
    /// Adds the sums of another shard.
    pub fn add(&mut self, o: &LossStats) {
        self.policy_loss += o.policy_loss;
        self.value_loss += o.value_loss;
        self.entropy += o.entropy;
        self.approx_kl += o.approx_kl;
        self.clip_frac += o.clip_frac;
    }

    /// Sums over `n` rows as means.
    pub fn mean(self, n: usize) -> LossStats {
        let n = n as f64;
        LossStats {
            policy_loss: self.policy_loss / n,
            value_loss: self.value_loss / n,
            entropy: self.entropy / n,
            approx_kl: self.approx_kl / n,
            clip_frac: self.clip_frac / n,
        }
    }
}

/// Gradients (in [`ActorCritic::named_vars`] order) of
/// `policy_loss + vf_coef · value_loss - ent_coef · entropy`, and the loss terms.
pub fn ppo_grads(
    net: &ActorCritic,
    mb: &Minibatch<'_>,
    clip: f32,
    ent_coef: f32,
    vf_coef: f32,
) -> Result<(Vec<Vec<f32>>, LossStats)> {
    let b = mb.actions.len();
    let (grads, sums) = ppo_grads_part(net, mb, clip, ent_coef, vf_coef, b)?;
    Ok((grads, sums.mean(b)))
}

/// The gradients of [`ppo_grads`] for a shard of a minibatch of `total`
/// rows: each of `mb`'s rows weighted `1 / total`, so that the shards'
/// gradients add up to the minibatch's; the loss terms are sums over the
/// shard's rows ([`LossStats::mean`] turns their total into means).
pub fn ppo_grads_part(
    net: &ActorCritic,
    mb: &Minibatch<'_>,
    clip: f32,
    ent_coef: f32,
    vf_coef: f32,
    total: usize,
) -> Result<(Vec<Vec<f32>>, LossStats)> {
    let b = mb.actions.len();
    let Head { cache, logits, values, na, inv_b, mut logp, mut p, mut d_logits, mut d_values } =
        Head::new(net, mb.obs, b, 1.0 / total as f32)?;
    let mut st = LossStats::default();
    for i in 0..b {
        let (z, m) = (&logits[i * na..(i + 1) * na], &mb.masks[i * na..(i + 1) * na]);
        masked_log_softmax_row(z, m, &mut logp, &mut p);
        let a = mb.actions[i] as usize;
        let h = row_entropy(&logp, &p, m);
        let log_ratio = logp[a] - mb.old_logp[i];
        let r = log_ratio.exp();
        let adv = mb.adv[i];
        let s1 = r * adv;
        let s2 = r.clamp(1.0 - clip, 1.0 + clip) * adv;
        // min(s1, s2): where the unclipped term is the smaller (or equal),
        // d/dr = A; where the clipped one is, r is outside the range and the
        // derivative is 0.
        let g_r = if s1 <= s2 { adv } else { 0.0 };
        let g_logp_a = -inv_b * g_r * r;
        row_logit_grad(&logp, &p, m, a, g_logp_a, ent_coef * inv_b, h, &mut d_logits[i * na..(i + 1) * na]);
        let dv = values[i] - mb.returns[i];
        d_values[i] = vf_coef * 2.0 * dv * inv_b;
        st.policy_loss -= s1.min(s2) as f64;
        st.value_loss += (dv * dv) as f64;
        st.entropy += h as f64;
        st.approx_kl += ((r - 1.0) - log_ratio) as f64;
        st.clip_frac += if (r - 1.0).abs() > clip { 1.0 } else { 0.0 };
    }
    let grads = net.backward(&cache, d_logits, d_values)?;
    Ok((grads, st))
}

/// Gradients of the behaviour-cloning loss `-mean logp(teacher action) +
/// vf_coef · mean (v - return)²`, and the number of rows whose arg-max over
/// the legal actions is the teacher's action.
pub fn clone_grads(
    net: &ActorCritic,
    obs: &[f32],
    masks: &[bool],
    actions: &[u32],
    returns: &[f32],
    vf_coef: f32,
) -> Result<(Vec<Vec<f32>>, usize)> {
    let b = actions.len();
    let Head { cache, logits, values, na, inv_b, mut logp, mut p, mut d_logits, mut d_values } =
        Head::new(net, obs, b, 1.0 / b as f32)?;
    let mut hits = 0;
    for i in 0..b {
        let (z, m) = (&logits[i * na..(i + 1) * na], &masks[i * na..(i + 1) * na]);
        masked_log_softmax_row(z, m, &mut logp, &mut p);
        let a = actions[i] as usize;
        row_logit_grad(&logp, &p, m, a, -inv_b, 0.0, 0.0, &mut d_logits[i * na..(i + 1) * na]);
        d_values[i] = vf_coef * 2.0 * (values[i] - returns[i]) * inv_b;
        let best = (0..na).filter(|&k| m[k]).fold(None, |acc: Option<usize>, k| match acc {
            Some(j) if z[j] >= z[k] => Some(j),
            _ => Some(k),
        });
        hits += usize::from(best == Some(a));
    }
    let grads = net.backward(&cache, d_logits, d_values)?;
    Ok((grads, hits))
}
