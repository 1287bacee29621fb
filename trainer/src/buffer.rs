//! The rollout buffer: one transition per robot decision (the paper's Eq. 2),
//! each with its own discount (γ per sub-step covered, or per simulated
//! second), and generalised advantage estimation with time-limit bootstrapping.

use crate::grad::Minibatch;

/// Transitions of one rollout, env-major within each time index:
/// transition `t * n_envs + i` is env `i`'s `t`-th decision.
#[derive(Clone, Debug, Default)]
pub struct Buffer {
    /// Observations.
    pub obs: Vec<f32>,
    /// Masks used when the action was sampled (reused for the update).
    pub masks: Vec<bool>,
    /// Actions.
    pub actions: Vec<u32>,
    /// Log-probabilities at sampling time.
    pub logp: Vec<f32>,
    /// Values at sampling time.
    pub values: Vec<f32>,
    /// Rewards (of the decision and of the forced sub-steps after it, discounted).
    pub rewards: Vec<f32>,
    /// Discount to the next decision.
    pub discounts: Vec<f32>,
    /// The episode ended by itself after this transition.
    pub terminated: Vec<bool>,
    /// The episode hit its time limit after this transition.
    pub truncated: Vec<bool>,
    /// Value of the final observation where truncated (filled after the rollout).
    pub final_values: Vec<f32>,
}

impl Buffer {
    /// Empties the buffer, keeping its allocations.
    pub fn clear(&mut self) {
        self.obs.clear();
        self.masks.clear();
        self.actions.clear();
        self.logp.clear();
        self.values.clear();
        self.rewards.clear();
        self.discounts.clear();
        self.terminated.clear();
        self.truncated.clear();
        self.final_values.clear();
    }
    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.actions.len()
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }
}

/// The rows of one minibatch, gathered from the rollout buffer into
/// reused vectors.
pub struct MinibatchRows {
    /// Observations, row-major.
    pub obs: Vec<f32>,
    /// Masks, row-major.
    pub masks: Vec<bool>,
    /// Actions.
    pub actions: Vec<u32>,
    /// Log-probabilities at sampling time (empty for cloning).
    pub old_logp: Vec<f32>,
    /// Advantages (empty for cloning).
    pub adv: Vec<f32>,
    /// Returns.
    pub returns: Vec<f32>,
}

impl MinibatchRows {
    /// Room for `b` rows of `l` observations and `na` actions.
    pub fn with_capacity(b: usize, l: usize, na: usize) -> Self {
        MinibatchRows {
            obs: Vec::with_capacity(b * l),
            masks: Vec::with_capacity(b * na),
            actions: Vec::with_capacity(b),
            old_logp: Vec::with_capacity(b),
            adv: Vec::with_capacity(b),
            returns: Vec::with_capacity(b),
        }
    }

    /// Copies `rows` of `src` (row-major, `l` observations and `na` mask
    /// entries per row); the per-row fields that `src` leaves empty stay empty.
    pub fn gather(&mut self, src: &Minibatch<'_>, rows: &[u32], l: usize, na: usize) {
        self.obs.clear();
        self.masks.clear();
        self.actions.clear();
        self.old_logp.clear();
        self.adv.clear();
        self.returns.clear();
        let pick = |v: &[f32], k: usize, out: &mut Vec<f32>| {
            if !v.is_empty() {
                out.push(v[k]);
            }
        };
        for &k in rows {
            let k = k as usize;
            self.obs.extend_from_slice(&src.obs[k * l..(k + 1) * l]);
            self.masks.extend_from_slice(&src.masks[k * na..(k + 1) * na]);
            self.actions.push(src.actions[k]);
            pick(src.old_logp, k, &mut self.old_logp);
            pick(src.adv, k, &mut self.adv);
            pick(src.returns, k, &mut self.returns);
        }
    }

    /// The gathered rows as a minibatch.
    pub fn view(&self) -> Minibatch<'_> {
        Minibatch {
            obs: &self.obs,
            masks: &self.masks,
            actions: &self.actions,
            old_logp: &self.old_logp,
            adv: &self.adv,
            returns: &self.returns,
        }
    }
}

/// Normalises advantages to mean 0 and (sample) standard deviation 1.
pub fn normalise(a: &mut [f32]) {
    let n = a.len() as f32;
    let mean = a.iter().sum::<f32>() / n;
    let var = a.iter().map(|x| (x - mean) * (x - mean)).sum::<f32>() / (n - 1.0);
    let sd = var.sqrt() + 1e-8;
    for x in a.iter_mut() {
        *x = (*x - mean) / sd;
    }
}

/// How GAE's λ applies between two decisions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lambda {
    /// λ per decision.
    PerDecision(f32),
    /// λ per unit of the discount: a transition whose discount is γ^k
    /// (k sub-steps, or k simulated seconds) carries λ^k = discount^e with
    /// `e` = ln λ / ln γ, so that λ's reach in time does not shrink when
    /// decisions come closer together (dt 0.1 s).
    PerDiscountUnit {
        /// ln λ / ln γ.
        exponent: f32,
    },
}

impl Lambda {
    /// λ per decision, or per unit of the discount `gamma` (0 < γ < 1).
    pub fn new(lambda: f64, gamma: f64, per_unit: bool) -> Lambda {
        if per_unit {
            Lambda::PerDiscountUnit { exponent: (lambda.ln() / gamma.ln()) as f32 }
        } else {
            Lambda::PerDecision(lambda as f32)
        }
    }
    /// λ for a transition with discount `d`.
    #[inline]
    fn of(self, d: f32) -> f32 {
        match self {
            Lambda::PerDecision(l) => l,
            Lambda::PerDiscountUnit { exponent } => d.powf(exponent),
        }
    }
}

/// GAE(λ) over `n_steps` transitions of `n_envs` envs; `last_values[i]` is
/// V of env `i`'s observation after the rollout. A truncated transition is
/// bootstrapped with the value of its final observation; a terminated one
/// is not. Returns `(advantages, returns)`.
pub fn gae(b: &Buffer, n_envs: usize, last_values: &[f32], lambda: Lambda) -> (Vec<f32>, Vec<f32>) {
    let n = b.len();
    let n_steps = n / n_envs;
    let mut adv = vec![0.0f32; n];
    for (i, &last) in last_values.iter().enumerate().take(n_envs) {
        let mut next_adv = 0.0f32;
        let mut next_value = last;
        for t in (0..n_steps).rev() {
            let k = t * n_envs + i;
            let d = b.discounts[k];
            let (bootstrap, cont) = if b.terminated[k] {
                (0.0, 0.0)
            } else if b.truncated[k] {
                (b.final_values[k], 0.0)
            } else {
                (next_value, 1.0)
            };
            let delta = b.rewards[k] + d * bootstrap - b.values[k];
            next_adv = delta + d * lambda.of(d) * cont * next_adv;
            adv[k] = next_adv;
            next_value = b.values[k];
        }
    }
    let ret = adv.iter().zip(&b.values).map(|(a, v)| a + v).collect();
    (adv, ret)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-worked example: one env, three transitions, a truncation at
    /// the second (bootstrapped with its final value), γ = 0.9, λ = 0.5.
    #[test]
    fn gae_by_hand() {
        let b = Buffer {
            rewards: vec![1.0, 2.0, 3.0],
            values: vec![0.5, 1.0, 1.5],
            discounts: vec![0.9, 0.9, 0.9],
            terminated: vec![false, false, false],
            truncated: vec![false, true, false],
            final_values: vec![0.0, 4.0, 0.0],
            actions: vec![0, 0, 0],
            ..Default::default()
        };
        let (adv, ret) = gae(&b, 1, &[2.0], Lambda::PerDecision(0.5));
        // t = 2: delta = 3 + 0.9 * 2 - 1.5 = 3.3; adv = 3.3
        // t = 1 (truncated): delta = 2 + 0.9 * 4 - 1 = 4.6; adv = 4.6 (no carry)
        // t = 0: delta = 1 + 0.9 * 1.0 - 0.5 = 1.4; adv = 1.4 + 0.9 * 0.5 * 4.6 = 3.47
        let want = [3.47f32, 4.6, 3.3];
        for (a, w) in adv.iter().zip(want) {
            assert!((a - w).abs() < 1e-5, "{adv:?}");
        }
        assert!((ret[0] - 3.97).abs() < 1e-5);
        // A termination stops the bootstrap entirely.
        let mut b2 = b.clone();
        b2.truncated[1] = false;
        b2.terminated[1] = true;
        let (adv2, _) = gae(&b2, 1, &[2.0], Lambda::PerDecision(0.5));
        assert!((adv2[1] - 1.0).abs() < 1e-6); // 2 - 1
    }

    /// λ per unit of the discount: with every transition one unit long it
    /// is λ per decision; a transition two units long carries λ².
    #[test]
    fn lambda_per_discount_unit() {
        let (g, l) = (0.9f64, 0.5f64);
        let b = Buffer {
            rewards: vec![1.0, 2.0, 3.0],
            values: vec![0.5, 1.0, 1.5],
            discounts: vec![0.9, 0.9, 0.9],
            terminated: vec![false; 3],
            truncated: vec![false; 3],
            final_values: vec![0.0; 3],
            actions: vec![0, 0, 0],
            ..Default::default()
        };
        let per_unit = Lambda::new(l, g, true);
        let (a, _) = gae(&b, 1, &[2.0], per_unit);
        let (want, _) = gae(&b, 1, &[2.0], Lambda::PerDecision(0.5));
        for (x, w) in a.iter().zip(&want) {
            assert!((x - w).abs() < 1e-5, "{a:?} vs {want:?}");
        }
        // The first transition covers two units: discount 0.81, λ 0.25.
        let mut b2 = b.clone();
        b2.discounts[0] = 0.81;
        let (a2, _) = gae(&b2, 1, &[2.0], per_unit);
        let delta0 = 1.0 + 0.81 * 1.0 - 0.5;
        let want0 = delta0 + 0.81 * 0.25 * a2[1];
        assert!((a2[0] - want0).abs() < 1e-5, "{a2:?}");
        // λ = 1 is 1 whatever the discount; λ = 0 is 0 for any discount < 1.
        assert_eq!(Lambda::new(1.0, g, true).of(0.81), 1.0);
        assert_eq!(Lambda::new(0.0, g, true).of(0.81), 0.0);
    }
}
