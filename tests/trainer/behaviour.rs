//! What docs/training.md says the trainer does, checked as behaviour on a
//! tiny one-robot tool: behaviour cloning imitates its teacher; `discount =
//! "time"` is `substep` discounting when every sub-step lasts 1 s; skipping
//! forced decisions stores none of them and keeps the (discounted) return;
//! the `time-left` observation value is the fraction of the episode left.

use ctool_program::ActionId;
use ctool_runtime::policy::by_name;
use ctool_runtime::vec_env::{Discount, VecEnvOptions};
use ctool_runtime::{Env, EnvConfig, ObsKind, VecEnv};
use ctool_trainer::config::{self, TrainConfig};
use ctool_trainer::ppo::{probabilities, Trainer};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

const TINY: &str = r#"
tool tiny {
    handling 1 s
    variation 10 %
    loadport LP at (0, 0, 0) wafers 1000
    module PM.1 at (1000, 0, 0) process 5 s
    module PM.2 at (1000, 1000, 0) process 5 s
    robot R arms 1 speed 1000 mm/s at (500, 0, 0) {
        pick arm 1 from LP, PM.*
        place arm 1 into LP, PM.*
        move to LP, PM.*
    }
    recipe LP -> PM.* -> LP
    deadlock { holding R.1  full PM.*  step 1 }
    run { horizon 200 s  dt 1 s }
}
"#;

fn tiny() -> Arc<ctool_program::Program> {
    Arc::new(ctool_compiler::compile_source(TINY).unwrap().program)
}

fn cfg() -> TrainConfig {
    TrainConfig {
        n_envs: 2,
        n_steps: 64,
        batch_size: 64,
        n_epochs: 2,
        lr: 1e-3,
        hidden: vec![32, 32],
        horizon: 200.0,
        total_steps: 10_000,
        eval_every: 0,
        ..TrainConfig::default()
    }
}

/// The documented claim: cloning `greedy` for 8 epochs on 3,000 decisions
/// of the tiny tool imitates it on at least 95 % of its decisions, on the
/// training decisions and on decisions of other episodes (another seed).
#[test]
fn behaviour_cloning_imitates_its_teacher() {
    let p = tiny();
    let mut t = Trainer::new(p.clone(), cfg()).unwrap();
    let acc = t.pretrain("greedy", 3000, 8, 1e-3).unwrap();
    assert!(acc >= 0.95, "training imitation accuracy {acc}");
    let other = Trainer::new(p.clone(), TrainConfig { seed: 99, ..cfg() }).unwrap();
    let d = other.demonstrations("greedy", 1000).unwrap();
    let (l, na) = (p.observation.len as usize, p.actions.len());
    let mut hits = 0;
    for k in 0..d.actions.len() {
        let pr = probabilities(&t.net, &d.obs[k * l..(k + 1) * l], &d.masks[k * na..(k + 1) * na]).unwrap();
        let best = (0..na).max_by(|&a, &b| pr[a].total_cmp(&pr[b])).unwrap();
        hits += usize::from(best == d.actions[k] as usize);
    }
    let held_out = hits as f64 / d.actions.len() as f64;
    assert!(held_out >= 0.95, "imitation accuracy on other episodes {held_out}");
    // An untrained network does not: the threshold means something.
    let fresh = Trainer::new(p.clone(), cfg()).unwrap();
    let mut hits = 0;
    for k in 0..d.actions.len() {
        let pr = probabilities(&fresh.net, &d.obs[k * l..(k + 1) * l], &d.masks[k * na..(k + 1) * na]).unwrap();
        let best = (0..na).max_by(|&a, &b| pr[a].total_cmp(&pr[b])).unwrap();
        hits += usize::from(best == d.actions[k] as usize);
    }
    assert!((hits as f64 / d.actions.len() as f64) < 0.9, "an untrained network already imitates greedy");
}

/// DAgger (`pretrain_rounds`): the later rounds run the network and label
/// the states *it* visits with the teacher's choices, so the labels are the
/// teacher's and the states the learner's (they differ from the teacher's
/// own episodes); one round is plain cloning, bit for bit; the rollout
/// planner can be the teacher; the rounds are reproducible.
#[test]
fn dagger_labels_the_learners_states_with_the_teachers_choices() {
    let p = tiny();
    let fresh = Trainer::new(p.clone(), cfg()).unwrap();
    // With a fresh network as the learner, the visited states are its own.
    let own = fresh.demonstrations("greedy", 500).unwrap();
    let learner = fresh.labelled("greedy", true, 500, 1).unwrap();
    assert_ne!(own.obs, learner.obs, "the learner's episodes visit other states");
    // Every label is the teacher's choice in that state: replaying greedy
    // on the stored state's observation is not possible, but its labels are
    // valid actions of the stored masks.
    let na = p.actions.len();
    for (k, &a) in learner.actions.iter().enumerate() {
        assert!(learner.masks[k * na + a as usize], "label {k} is masked");
    }
    // One round is `pretrain`.
    let mut a = Trainer::new(p.clone(), cfg()).unwrap();
    let mut b = Trainer::new(p.clone(), cfg()).unwrap();
    assert_eq!(a.pretrain("greedy", 1500, 4, 1e-3).unwrap(), b.pretrain_rounds("greedy", 1500, 4, 1e-3, 1).unwrap());
    let w = |t: &Trainer| -> Vec<Vec<f32>> {
        t.net.named_vars().iter().map(|(_, v)| v.as_tensor().flatten_all().unwrap().to_vec1::<f32>().unwrap()).collect()
    };
    assert_eq!(w(&a), w(&b));
    // Three rounds: reproducible, and they imitate on the learner's own states.
    let mut c = Trainer::new(p.clone(), cfg()).unwrap();
    let acc = c.pretrain_rounds("greedy", 1500, 4, 1e-3, 3).unwrap();
    let mut d = Trainer::new(p.clone(), cfg()).unwrap();
    assert_eq!(acc, d.pretrain_rounds("greedy", 1500, 4, 1e-3, 3).unwrap());
    assert_eq!(w(&c), w(&d));
    assert!(acc >= 0.9, "imitation accuracy after DAgger {acc}");
    // The planner as teacher (a short continuation to keep the test fast).
    let mut e = Trainer::new(p.clone(), cfg()).unwrap();
    let acc = e.pretrain_rounds("rollout:base=greedy,h=10,n=1,ev=on", 400, 2, 1e-3, 2).unwrap();
    assert!(acc > 0.5, "{acc}");
    // Unknown teachers and out-of-range rounds are refused.
    assert!(e.pretrain("ppo", 10, 1, 1e-3).unwrap_err().to_string().contains("rollout planner"));
    assert!(Trainer::new(p.clone(), TrainConfig { pretrain_rounds: 0, ..cfg() }).is_err());
    assert!(Trainer::new(p, TrainConfig { pretrain_rounds: 101, ..cfg() }).is_err());
}

/// On a one-robot tool at dt = 1 s every sub-step advances the clock by
/// exactly 1 s, so γ per second is γ per sub-step: the same transitions,
/// discounts and trained weights, bit for bit (forced decisions skipped or
/// not). At dt = 0.5 s they differ.
#[test]
fn time_discount_is_substep_discount_at_one_second() {
    let p = tiny();
    for skip in [true, false] {
        let base = TrainConfig { skip_forced: skip, gamma: 0.9, ..cfg() };
        let mut a =
            Trainer::new(p.clone(), TrainConfig { discount: config::Discount::Substep, ..base.clone() }).unwrap();
        let mut b = Trainer::new(p.clone(), TrainConfig { discount: config::Discount::Time, ..base.clone() }).unwrap();
        let stop = AtomicBool::new(false);
        for _ in 0..2 {
            let sa = a.update(&stop).unwrap().unwrap();
            let sb = b.update(&stop).unwrap().unwrap();
            assert_eq!(a.buffer().discounts, b.buffer().discounts);
            assert_eq!(a.buffer().rewards, b.buffer().rewards);
            assert_eq!(sa.policy_loss, sb.policy_loss);
            assert_eq!(sa.value_loss, sb.value_loss);
        }
        if skip {
            // Skipping makes some discounts γ^k, k > 1.
            assert!(a.buffer().discounts.iter().any(|&d| d < 0.9 * 0.9 + 1e-6));
        } else {
            assert!(a.buffer().discounts.iter().all(|&d| d == 0.9f32));
        }
        for ((_, x), (_, y)) in a.net.named_vars().iter().zip(b.net.named_vars().iter()) {
            let (x, y) = (x.as_tensor().flatten_all().unwrap(), y.as_tensor().flatten_all().unwrap());
            assert_eq!(x.to_vec1::<f32>().unwrap(), y.to_vec1::<f32>().unwrap());
        }
    }
    // At dt = 0.5 s, per second is γ^0.5 per sub-step.
    let base = TrainConfig { skip_forced: false, gamma: 0.9, dt: 0.5, ..cfg() };
    let mut b = Trainer::new(p.clone(), TrainConfig { discount: config::Discount::Time, ..base }).unwrap();
    b.update(&AtomicBool::new(false)).unwrap().unwrap();
    assert!(b.buffer().discounts.iter().all(|&d| d == 0.9f64.sqrt() as f32), "{:?}", &b.buffer().discounts[..8]);
}

/// Runs `greedy` for one episode on a one-env VecEnv; returns per stored
/// decision (mask was forced, reward, discount) and the episode's return.
fn episode(p: &Arc<ctool_program::Program>, skip: bool, gamma: f64) -> (Vec<(bool, f64, f64)>, f64) {
    let mut c = EnvConfig::from_program(p);
    c.horizon = 200.0;
    let opts = VecEnvOptions { skip_forced: skip, discount: Discount::Substep(gamma) };
    let mut v = VecEnv::new(p.clone(), c, 1, 5, opts).unwrap();
    let mut pol = by_name("greedy", p, 0).unwrap();
    pol.reset(0);
    let mut out = Vec::new();
    loop {
        let e = &v.envs()[0];
        let forced = e.forced();
        assert_eq!(v.masks, e.mask());
        let a = pol.act(e);
        v.step(&[a]);
        out.push((forced, v.rewards[0], v.discounts[0]));
        if v.terminated[0] || v.truncated[0] {
            return (out, v.final_returns[0]);
        }
    }
}

fn discounted(rows: &[(bool, f64, f64)]) -> f64 {
    rows.iter().rev().fold(0.0, |g, &(_, r, d)| r + d * g)
}

#[test]
fn skipping_forced_decisions_stores_none_and_keeps_the_return() {
    let p = tiny();
    let (all, ret_all) = episode(&p, false, 0.99);
    let (kept, ret_kept) = episode(&p, true, 0.99);
    let forced = all.iter().filter(|r| r.0).count();
    assert!(forced > 50, "the tiny tool has forced decisions ({forced})");
    // No stored decision is forced, and exactly the unforced ones are stored.
    assert!(kept.iter().all(|r| !r.0));
    assert_eq!(kept.len(), all.len() - forced);
    // The undiscounted return is the same, and so is the discounted return
    // from the start (the skipped rewards discounted into the previous
    // transition, its discount γ^(sub-steps covered)).
    assert_eq!(ret_all, ret_kept);
    let (ga, gk) = (discounted(&all), discounted(&kept));
    assert!((ga - gk).abs() <= 1e-9 * ga.abs().max(1.0), "{ga} vs {gk}");
    assert!(kept.iter().any(|r| r.2 < 0.99 * 0.99 + 1e-12), "some transitions cover several sub-steps");
}

#[test]
fn time_left_observation_is_the_fraction_of_the_episode_left() {
    let p = tiny();
    let t = p.observation.time_offset as usize;
    for (dt, horizon) in [(1.0, 200.0), (0.1, 30.0), (0.5, 37.0)] {
        let mk = |obs| {
            let mut c = EnvConfig::from_program(&p);
            (c.dt, c.horizon, c.obs) = (dt, horizon, obs);
            Env::new(p.clone(), c).unwrap()
        };
        let (mut left, mut reference) = (mk(ObsKind::TimeLeft), mk(ObsKind::Reference));
        left.reset(3);
        reference.reset(3);
        assert_eq!(left.obs()[t], 1.0);
        let mut pol = by_name("greedy", &p, 0).unwrap();
        pol.reset(0);
        let mut last = 1.0;
        while !left.ended() {
            let a: ActionId = pol.act(&left);
            let r = left.step(a);
            reference.step(a);
            let want = ((horizon - left.time()) / horizon).clamp(0.0, 1.0);
            assert!((left.obs()[t] - want).abs() <= 0.5e-4 + 1e-12, "t {}: {} vs {want}", left.time(), left.obs()[t]);
            assert!(left.obs()[t] <= last);
            last = left.obs()[t];
            // Only the time value differs from the reference layout.
            let (x, y) = (left.obs(), reference.obs());
            assert!((0..x.len()).all(|k| k == t || x[k] == y[k]));
            assert!((y[t] - (reference.time() / 10.0 * 100.0).round() / 100.0).abs() < 1e-9);
            if r.terminated || r.truncated {
                break;
            }
        }
        assert_eq!(last, 0.0, "the episode ends with no time left (dt {dt})");
    }
}
