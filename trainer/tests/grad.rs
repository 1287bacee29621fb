//! The hand-written gradients (`ctool_trainer::grad`) against candle's
//! autograd of the same losses, written with ordinary tensor operations.

use candle_core::{DType, Device, Tensor};
use ctool_trainer::grad::{clone_grads, ppo_grads, Minibatch};
use ctool_trainer::net::{self, ActorCritic};
use ctool_trainer::rng::Rng;
use ctool_trainer::shard::{self, Threads};

struct Data {
    obs: Vec<f32>,
    masks: Vec<bool>,
    actions: Vec<u32>,
    old: Vec<f32>,
    adv: Vec<f32>,
    ret: Vec<f32>,
}

impl Data {
    fn minibatch(&self) -> Minibatch<'_> {
        Minibatch {
            obs: &self.obs,
            masks: &self.masks,
            actions: &self.actions,
            old_logp: &self.old,
            adv: &self.adv,
            returns: &self.ret,
        }
    }
}

fn data(net: &ActorCritic, b: usize, l: usize, na: usize, rng: &mut Rng) -> Data {
    let obs: Vec<f32> = (0..b * l).map(|k| if k % 3 == 0 { 0.0 } else { rng.normal() as f32 }).collect();
    let mut masks = vec![false; b * na];
    let mut actions = Vec::new();
    for i in 0..b {
        // Between 1 and na legal actions per row.
        let legal = 1 + (rng.uniform() * na as f64) as usize % na;
        for k in 0..legal {
            masks[i * na + (k * 7 + i) % na] = true;
        }
        let valid: Vec<usize> = (0..na).filter(|&k| masks[i * na + k]).collect();
        actions.push(valid[(rng.uniform() * valid.len() as f64) as usize % valid.len()] as u32);
    }
    // Old log-probabilities near the current ones, some far enough to clip.
    let (logp, _) = net.infer(&Tensor::from_slice(&obs, (b, l), &Device::Cpu).unwrap(), &masks).unwrap();
    let old: Vec<f32> = (0..b).map(|i| logp[i * na + actions[i] as usize] + (rng.normal() * 0.3) as f32).collect();
    let adv: Vec<f32> = (0..b).map(|_| rng.normal() as f32).collect();
    let ret: Vec<f32> = (0..b).map(|_| rng.normal() as f32).collect();
    Data { obs, masks, actions, old, adv, ret }
}

/// The PPO loss through candle's autograd: the trainer's loss before the
/// gradients were written out.
fn autograd_ppo(net: &ActorCritic, d: &Data, clip: f64, ent: f64, vf: f64) -> (Vec<Vec<f32>>, [f64; 3]) {
    let dev = Device::Cpu;
    let b = d.actions.len();
    let l = d.obs.len() / b;
    let na = d.masks.len() / b;
    let obs = Tensor::from_slice(&d.obs, (b, l), &dev).unwrap();
    let bias = net::mask_bias(&d.masks, na, &dev).unwrap();
    let act = Tensor::from_slice(&d.actions, b, &dev).unwrap();
    let old = Tensor::from_slice(&d.old, b, &dev).unwrap();
    let a = Tensor::from_slice(&d.adv, b, &dev).unwrap();
    let r = Tensor::from_slice(&d.ret, b, &dev).unwrap();
    let f = net.forward(&obs, &bias).unwrap();
    let logp_a = f.logp.gather(&act.unsqueeze(1).unwrap(), 1).unwrap().squeeze(1).unwrap();
    let ratio = (&logp_a - &old).unwrap().exp().unwrap();
    let s1 = (&ratio * &a).unwrap();
    let s2 = (ratio.clamp(1.0 - clip, 1.0 + clip).unwrap() * &a).unwrap();
    let pl = s1.minimum(&s2).unwrap().mean_all().unwrap().neg().unwrap();
    let vl = (&f.value - &r).unwrap().sqr().unwrap().mean_all().unwrap();
    let en = net::entropy(&f.logp).unwrap().mean_all().unwrap();
    let loss = ((&pl + (&vl * vf).unwrap()).unwrap() - (&en * ent).unwrap()).unwrap();
    let grads = loss.backward().unwrap();
    let out = net
        .named_vars()
        .iter()
        .map(|(_, v)| grads.get(v.as_tensor()).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap())
        .collect();
    let s = |t: &Tensor| t.to_dtype(DType::F64).unwrap().to_scalar::<f64>().unwrap();
    (out, [s(&pl), s(&vl), s(&en)])
}

fn autograd_clone(net: &ActorCritic, d: &Data, vf: f64) -> Vec<Vec<f32>> {
    let dev = Device::Cpu;
    let b = d.actions.len();
    let (l, na) = (d.obs.len() / b, d.masks.len() / b);
    let obs = Tensor::from_slice(&d.obs, (b, l), &dev).unwrap();
    let bias = net::mask_bias(&d.masks, na, &dev).unwrap();
    let act = Tensor::from_slice(&d.actions, b, &dev).unwrap();
    let r = Tensor::from_slice(&d.ret, b, &dev).unwrap();
    let f = net.forward(&obs, &bias).unwrap();
    let nll =
        f.logp.gather(&act.unsqueeze(1).unwrap(), 1).unwrap().squeeze(1).unwrap().mean_all().unwrap().neg().unwrap();
    let vl = (&f.value - &r).unwrap().sqr().unwrap().mean_all().unwrap();
    let grads = (&nll + (&vl * vf).unwrap()).unwrap().backward().unwrap();
    net.named_vars()
        .iter()
        .map(|(_, v)| grads.get(v.as_tensor()).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap())
        .collect()
}

fn assert_close(name: &str, a: &[Vec<f32>], b: &[Vec<f32>]) {
    assert_eq!(a.len(), b.len());
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x.len(), y.len(), "{name}: parameter {k}");
        let scale = y.iter().fold(0.0f32, |m, v| m.max(v.abs())).max(1e-6);
        for (i, (u, v)) in x.iter().zip(y).enumerate() {
            assert!((u - v).abs() <= 2e-4 * scale + 1e-7, "{name}: parameter {k}[{i}]: {u} vs {v} (scale {scale})");
        }
    }
}

fn nets() -> Vec<(&'static str, ActorCritic)> {
    let mut rng = Rng::new(11, 3);
    let dev = Device::Cpu;
    vec![
        ("separate", ActorCritic::new(9, 6, &[16, 12], false, &mut rng, &dev).unwrap()),
        ("shared", ActorCritic::new(9, 6, &[16, 12], true, &mut rng, &dev).unwrap()),
        ("one hidden layer", ActorCritic::new(9, 6, &[8], false, &mut rng, &dev).unwrap()),
    ]
}

/// Moves the policy head away from its near-uniform start so that the
/// distribution, the ratios and the clipping are not trivial.
fn perturb(net: &ActorCritic, rng: &mut Rng) {
    for (_, v) in net.named_vars() {
        let t = v.as_tensor();
        let noise: Vec<f32> = (0..t.elem_count()).map(|_| (rng.normal() * 0.5) as f32).collect();
        let noise = Tensor::from_vec(noise, t.shape().clone(), t.device()).unwrap();
        v.set(&(t + noise).unwrap()).unwrap();
    }
}

#[test]
fn ppo_gradients_match_autograd() {
    let mut rng = Rng::new(5, 1);
    for (name, net) in nets() {
        perturb(&net, &mut rng);
        for (clip, ent, vf) in [(0.2, 0.0, 0.5), (0.1, 0.01, 1.0), (0.3, 0.5, 0.25)] {
            let d = data(&net, 32, 9, 6, &mut rng);
            let mb = d.minibatch();
            let (g, st) = ppo_grads(&net, &mb, clip as f32, ent as f32, vf as f32).unwrap();
            let (want, [pl, vl, en]) = autograd_ppo(&net, &d, clip, ent, vf);
            assert_close(&format!("{name}, clip {clip}, entropy {ent}"), &g, &want);
            assert!((st.policy_loss - pl).abs() < 1e-5, "{} vs {pl}", st.policy_loss);
            assert!((st.value_loss - vl).abs() < 1e-4 * (1.0 + vl), "{} vs {vl}", st.value_loss);
            assert!((st.entropy - en).abs() < 1e-5, "{} vs {en}", st.entropy);
            assert!(st.clip_frac > 0.0 && st.clip_frac < 1.0, "the test should clip some rows: {}", st.clip_frac);
        }
    }
}

#[test]
fn cloning_gradients_match_autograd() {
    let mut rng = Rng::new(6, 1);
    for (name, net) in nets() {
        perturb(&net, &mut rng);
        let d = data(&net, 24, 9, 6, &mut rng);
        let (g, hits) = clone_grads(&net, &d.obs, &d.masks, &d.actions, &d.ret, 0.5).unwrap();
        assert_close(name, &g, &autograd_clone(&net, &d, 0.5));
        assert!(hits <= 24);
    }
}

#[test]
fn rollout_log_probabilities_equal_the_update_s() {
    // At the first minibatch of an update the ratio is exactly 1: the
    // rollout and the update compute log-probabilities the same way.
    let mut rng = Rng::new(7, 1);
    let (_, net) = nets().remove(0);
    perturb(&net, &mut rng);
    let d = data(&net, 16, 9, 6, &mut rng);
    let (logp, _) = net.infer(&Tensor::from_slice(&d.obs, (16, 9), &Device::Cpu).unwrap(), &d.masks).unwrap();
    let old: Vec<f32> = (0..16).map(|i| logp[i * 6 + d.actions[i] as usize]).collect();
    let mb =
        Minibatch { obs: &d.obs, masks: &d.masks, actions: &d.actions, old_logp: &old, adv: &d.adv, returns: &d.ret };
    let (_, st) = ppo_grads(&net, &mb, 0.2, 0.0, 0.5).unwrap();
    assert_eq!(st.approx_kl, 0.0);
    assert_eq!(st.clip_frac, 0.0);
    // Masked actions have probability 0 in the rollout's distribution.
    for (l, &m) in logp.iter().zip(&d.masks) {
        assert_eq!(m, l.exp() > 0.0 || *l > -80.0, "{l} {m}");
    }
}

/// The sharded gradient (the sum of the shards' gradients) is the
/// minibatch's gradient: bit for bit with one shard, within rounding with
/// several, and the same bits on one thread or two; likewise the sharded
/// inference.
#[test]
fn sharded_gradients_and_inference() {
    let mut rng = Rng::new(8, 1);
    let (one, two) = (Threads::new(1).unwrap(), Threads::new(2).unwrap());
    for (name, net) in nets() {
        perturb(&net, &mut rng);
        let d = data(&net, 31, 9, 6, &mut rng);
        let mb = d.minibatch();
        let coef = (0.2, 0.01, 0.5);
        let (g1, s1) = ppo_grads(&net, &mb, coef.0, coef.1, coef.2).unwrap();
        assert_eq!((g1.clone(), s1), shard::ppo_grads(&net, &two, 1, &mb, coef, 9, 6).unwrap(), "{name}");
        let (want, _) = autograd_ppo(&net, &d, 0.2, 0.01, 0.5);
        for shards in [2, 3, 31, 40] {
            let (g, st) = shard::ppo_grads(&net, &one, shards, &mb, coef, 9, 6).unwrap();
            assert_eq!((g.clone(), st), shard::ppo_grads(&net, &two, shards, &mb, coef, 9, 6).unwrap());
            assert_close(&format!("{name}, {shards} shards"), &g, &want);
            assert!((st.policy_loss - s1.policy_loss).abs() < 1e-5 && (st.entropy - s1.entropy).abs() < 1e-5);
            assert_eq!(st.clip_frac, s1.clip_frac);
        }
        let (logp, v) = net.infer(&Tensor::from_slice(&d.obs, (31, 9), &Device::Cpu).unwrap(), &d.masks).unwrap();
        assert_eq!((logp.clone(), v.clone()), shard::infer(&net, &two, 1, &d.obs, &d.masks, 9, 6).unwrap());
        for shards in [2, 5] {
            let a = shard::infer(&net, &one, shards, &d.obs, &d.masks, 9, 6).unwrap();
            assert_eq!(a, shard::infer(&net, &two, shards, &d.obs, &d.masks, 9, 6).unwrap());
            for (x, y) in a.0.iter().chain(&a.1).zip(logp.iter().chain(&v)) {
                assert!(x == y || (x - y).abs() <= 1e-5 * (1.0 + y.abs()), "{x} vs {y}");
            }
        }
    }
}
