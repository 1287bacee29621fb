//! Adam (Kingma & Ba) with global-norm gradient clipping. The moments live
//! in plain `Vec<f32>` and the update runs as one fused loop per parameter
//! (candle would allocate a tensor per elementwise operation); checkpoints
//! store and restore the moments.

use candle_core::backprop::GradStore;
use candle_core::{Result, Tensor, Var};
use rayon::prelude::*;

/// Adam's state for a list of parameters.
pub struct Adam {
    /// Parameters, in a fixed order.
    pub vars: Vec<(String, Var)>,
    /// First moments, one flat vector per parameter.
    pub m: Vec<Vec<f32>>,
    /// Second moments.
    pub v: Vec<Vec<f32>>,
    /// Steps taken.
    pub t: u64,
    /// Learning rate.
    pub lr: f64,
    /// β1.
    pub beta1: f64,
    /// β2.
    pub beta2: f64,
    /// ε.
    pub eps: f64,
}

impl Adam {
    /// Fresh moments (zeros).
    pub fn new(vars: Vec<(String, Var)>, lr: f64, eps: f64) -> Result<Self> {
        let m: Vec<Vec<f32>> = vars.iter().map(|(_, v)| vec![0.0; v.as_tensor().elem_count()]).collect();
        let v2 = m.clone();
        Ok(Adam { vars, m, v: v2, t: 0, lr, beta1: 0.9, beta2: 0.999, eps })
    }

    /// The moments of parameter `i` as tensors (for checkpoints).
    pub fn moments(&self, i: usize) -> Result<(Tensor, Tensor)> {
        let shape = self.vars[i].1.as_tensor().shape().clone();
        let dev = self.vars[i].1.as_tensor().device().clone();
        Ok((Tensor::from_slice(&self.m[i], shape.clone(), &dev)?, Tensor::from_slice(&self.v[i], shape, &dev)?))
    }

    /// Sets the moments of parameter `i` from tensors.
    pub fn set_moments(&mut self, i: usize, m: &Tensor, v: &Tensor) -> Result<()> {
        self.m[i] = m.flatten_all()?.to_vec1::<f32>()?;
        self.v[i] = v.flatten_all()?.to_vec1::<f32>()?;
        Ok(())
    }

    /// One step on `grads`, after scaling them so their global L2 norm is at
    /// most `max_norm` (when given). Returns the norm before clipping.
    pub fn step(&mut self, grads: &GradStore, max_norm: Option<f64>) -> Result<f64> {
        let mut gs: Vec<Option<Vec<f32>>> = Vec::with_capacity(self.vars.len());
        for (_, v) in &self.vars {
            match grads.get(v.as_tensor()) {
                Some(g) => gs.push(Some(g.flatten_all()?.to_vec1::<f32>()?)),
                None => gs.push(None),
            }
        }
        self.step_flat(gs, max_norm)
    }

    /// [`Adam::step`] on flat gradients in the order of `vars` (`None`:
    /// the parameter has no gradient and is left alone).
    pub fn step_flat(&mut self, gs: Vec<Option<Vec<f32>>>, max_norm: Option<f64>) -> Result<f64> {
        if gs.len() != self.vars.len() {
            candle_core::bail!("{} gradients for {} parameters", gs.len(), self.vars.len())
        }
        // Per-parameter sums added in order: the same bits on any thread count.
        let par = rayon::current_num_threads() > 1;
        let sum_sq =
            |g: &Option<Vec<f32>>| g.as_ref().map_or(0.0, |g| g.iter().map(|&x| (x as f64) * (x as f64)).sum::<f64>());
        let sums: Vec<f64> = if par { gs.par_iter().map(sum_sq).collect() } else { gs.iter().map(sum_sq).collect() };
        let sq: f64 = gs.iter().zip(&sums).filter(|(g, _)| g.is_some()).map(|(_, s)| s).sum();
        let norm = sq.sqrt();
        let scale = match max_norm {
            Some(mx) if norm > mx => (mx / (norm + 1e-6)) as f32,
            _ => 1.0,
        };
        self.t += 1;
        let bc1 = (1.0 - self.beta1.powi(self.t as i32)) as f32;
        let bc2 = (1.0 - self.beta2.powi(self.t as i32)) as f32;
        let (b1, b2, eps, lr) = (self.beta1 as f32, self.beta2 as f32, self.eps as f32, self.lr as f32);
        // Bias corrections folded into the step size and ε (the same update
        // up to rounding, one division fewer per element).
        let step = lr * bc2.sqrt() / bc1;
        let eps_hat = eps * bc2.sqrt();
        // Each parameter on its own (elementwise): in parallel when the
        // caller runs in a pool of several threads.
        type Item<'a> = (((&'a (String, Var), &'a mut Vec<f32>), &'a mut Vec<f32>), Option<Vec<f32>>);
        let one = |(((var, m), v), g): Item<'_>| -> Result<()> {
            let Some(g) = g else { return Ok(()) };
            let var = &var.1;
            let mut w = var.as_tensor().flatten_all()?.to_vec1::<f32>()?;
            for (((w, m), v), &g) in w.iter_mut().zip(m.iter_mut()).zip(v.iter_mut()).zip(&g) {
                let gk = g * scale;
                *m = b1 * *m + (1.0 - b1) * gk;
                *v = b2 * *v + (1.0 - b2) * gk * gk;
                *w -= step * *m / (v.sqrt() + eps_hat);
            }
            let t = Tensor::from_vec(w, var.as_tensor().shape().clone(), var.as_tensor().device())?;
            var.set(&t)
        };
        if par {
            self.vars
                .par_iter()
                .zip(self.m.par_iter_mut())
                .zip(self.v.par_iter_mut())
                .zip(gs.into_par_iter())
                .try_for_each(one)?;
        } else {
            self.vars.iter().zip(self.m.iter_mut()).zip(self.v.iter_mut()).zip(gs).try_for_each(one)?;
        }
        Ok(norm)
    }
}
