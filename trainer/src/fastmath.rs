//! A fast tanh for the networks' hidden layers, as a candle custom op with
//! its own backward pass (1 - y²). libm's `tanhf` costs about 17 ns per
//! element here and dominated the forward pass; this branch-free version
//! vectorises and stays within 2e-7 of the exact value.

use candle_core::{bail, CpuStorage, CustomOp1, CustomOp2, Layout, Result, Shape, Tensor};

/// e^x for x in [-87, 88], by range reduction to 2^n · e^r with
/// |r| <= ln 2 / 2 and a degree-7 Taylor polynomial for e^r.
#[inline(always)]
fn exp_approx(x: f32) -> f32 {
    let x = x.clamp(-87.0, 88.0);
    // Round to nearest by the 1.5 * 2^23 trick: `f32::round` calls libm's
    // `roundf`, which keeps the loop from vectorising.
    const MAGIC: f32 = 12_582_912.0;
    let n = (x * std::f32::consts::LOG2_E + MAGIC) - MAGIC;
    // ln 2 split in two parts so that n * ln2_hi is exact.
    let r = (x - n * 0.693_145_75) - n * 1.428_606_8e-6;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0)))))));
    let scale = f32::from_bits(((n as i32 + 127) as u32) << 23);
    p * scale
}

/// tanh(x) = sign(x) · (1 - 2 / (e^{2|x|} + 1)); small |x| use the odd
/// series x - x³/3 + 2x⁵/15 - 17x⁷/315, where the subtraction would lose
/// relative precision.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    let a = x.abs();
    let e = exp_approx(2.0 * a);
    let big = 1.0 - 2.0 / (e + 1.0);
    let x2 = x * x;
    let small = a * (1.0 + x2 * (-1.0 / 3.0 + x2 * (2.0 / 15.0 + x2 * (-17.0 / 315.0))));
    let y = if a < 0.125 { small } else { big };
    y.copysign(x)
}

struct FastTanh;

impl CustomOp1 for FastTanh {
    fn name(&self) -> &'static str {
        "fast-tanh"
    }

    fn cpu_fwd(&self, storage: &CpuStorage, layout: &Layout) -> Result<(CpuStorage, Shape)> {
        let CpuStorage::F32(v) = storage else { bail!("fast-tanh is only implemented for f32") };
        let out: Vec<f32> = match layout.contiguous_offsets() {
            Some((a, b)) => v[a..b].iter().map(|&x| tanh(x)).collect(),
            None => bail!("fast-tanh needs a contiguous tensor"),
        };
        Ok((CpuStorage::F32(out), layout.shape().clone()))
    }

    fn bwd(&self, _arg: &Tensor, res: &Tensor, grad_res: &Tensor) -> Result<Option<Tensor>> {
        // One fused pass instead of sqr, affine and mul (three buffers).
        Ok(Some(res.contiguous()?.apply_op2_no_bwd(&grad_res.contiguous()?, &TanhGrad)?))
    }
}

/// `grad * (1 - y²)` for `y = tanh(x)`, in one pass.
struct TanhGrad;

impl CustomOp2 for TanhGrad {
    fn name(&self) -> &'static str {
        "fast-tanh-grad"
    }

    fn cpu_fwd(&self, y: &CpuStorage, ly: &Layout, g: &CpuStorage, lg: &Layout) -> Result<(CpuStorage, Shape)> {
        let (CpuStorage::F32(y), CpuStorage::F32(g)) = (y, g) else {
            bail!("fast-tanh-grad is only implemented for f32")
        };
        let (Some((ya, yb)), Some((ga, gb))) = (ly.contiguous_offsets(), lg.contiguous_offsets()) else {
            bail!("fast-tanh-grad needs contiguous tensors")
        };
        if ly.shape() != lg.shape() {
            bail!("fast-tanh-grad: shapes {:?} and {:?} differ", ly.shape(), lg.shape())
        }
        let out: Vec<f32> = y[ya..yb].iter().zip(&g[ga..gb]).map(|(&y, &g)| g * (1.0 - y * y)).collect();
        Ok((CpuStorage::F32(out), ly.shape().clone()))
    }
}

/// `g * (1 - y²)`: the gradient through `y = tanh(x)`, one pass, not differentiable.
pub fn tanh_grad(y: &Tensor, g: &Tensor) -> Result<Tensor> {
    y.contiguous()?.apply_op2_no_bwd(&g.contiguous()?, &TanhGrad)
}

/// Fast tanh of a tensor (f32, CPU), differentiable.
pub fn tanh_tensor(x: &Tensor) -> Result<Tensor> {
    x.apply_op1(FastTanh)
}

/// Masked log-softmax of one row of logits into `logp` and `p`: masked
/// entries get probability exactly 0 (and `logp` −∞, never read).
pub fn masked_log_softmax_row(z: &[f32], mask: &[bool], logp: &mut [f32], p: &mut [f32]) {
    let mut mx = f32::NEG_INFINITY;
    for (&v, &m) in z.iter().zip(mask) {
        if m && v > mx {
            mx = v;
        }
    }
    let mut sum = 0.0f32;
    for ((&v, &m), pk) in z.iter().zip(mask).zip(p.iter_mut()) {
        *pk = if m { (v - mx).exp() } else { 0.0 };
        sum += *pk;
    }
    let ls = sum.ln();
    for (((&v, &m), lk), pk) in z.iter().zip(mask).zip(logp.iter_mut()).zip(p.iter_mut()) {
        if m {
            *lk = v - mx - ls;
            *pk = lk.exp();
        } else {
            *lk = f32::NEG_INFINITY;
        }
    }
}

/// Entropy of one row from its masked log-softmax.
pub fn row_entropy(logp: &[f32], p: &[f32], mask: &[bool]) -> f32 {
    let mut h = 0.0f32;
    for ((&l, &pk), &m) in logp.iter().zip(p).zip(mask) {
        if m {
            h -= pk * l;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    #[test]
    fn close_to_exact() {
        let mut worst = 0.0f64;
        let mut x = -12.0f32;
        while x < 12.0 {
            let err = (super::tanh(x) as f64 - (x as f64).tanh()).abs();
            worst = worst.max(err);
            x += 0.0007;
        }
        assert!(worst < 2e-7, "max error {worst}");
        assert_eq!(super::tanh(0.0), 0.0);
        assert_eq!(super::tanh(100.0), 1.0);
        assert_eq!(super::tanh(-100.0), -1.0);
    }

    #[test]
    fn gradient_matches_candle_tanh() {
        use candle_core::{Device, Tensor, Var};
        let dev = Device::Cpu;
        let xs: Vec<f32> = (0..64).map(|i| (i as f32 - 32.0) * 0.11).collect();
        let w: Vec<f32> = (0..64).map(|i| ((i * 7) % 13) as f32 * 0.3 - 1.5).collect();
        let w = Tensor::from_vec(w, (8, 8), &dev).unwrap();
        let grad_of = |fast: bool| {
            let x = Var::from_tensor(&Tensor::from_vec(xs.clone(), (8, 8), &dev).unwrap()).unwrap();
            let y = if fast { super::tanh_tensor(x.as_tensor()).unwrap() } else { x.as_tensor().tanh().unwrap() };
            // A non-uniform upstream gradient through a matmul.
            let loss = y.matmul(&w).unwrap().sqr().unwrap().sum_all().unwrap();
            let g = loss.backward().unwrap();
            g.get(x.as_tensor()).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap()
        };
        for (a, b) in grad_of(true).iter().zip(grad_of(false)) {
            assert!((a - b).abs() < 1e-5 * (1.0 + b.abs()), "{a} vs {b}");
        }
    }
}
