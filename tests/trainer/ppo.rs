//! Trainer tests: masked sampling, log-probabilities and entropy by hand,
//! learning on a tiny tool, checkpoints (round trip, refusal, corruption,
//! exact resumption).

use ctool_trainer::checkpoint;
use ctool_trainer::config::TrainConfig;
use ctool_trainer::net::{self, ActorCritic};
use ctool_trainer::policy::evaluate_net;
use ctool_trainer::ppo::{probabilities, Trainer};
use ctool_trainer::rng::Rng;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

const TINY: &str = r#"
tool tiny {
    handling 1 s
    variation none
    loadport LP at (0, 0, 0) wafers 1000
    module PM.1 at (1000, 0, 0) process 5 s
    module PM.2 at (1000, 1000, 0) process 5 s
    robot R arms 1 speed 1000 mm/s at (500, 0, 0) {
        pick arm 1 from LP, PM.*
        place arm 1 into LP, PM.*
        move to LP, PM.*
    }
    recipe LP -> PM.* -> LP
    // The single arm must not take a new wafer while both modules are full.
    deadlock { holding R.1  full PM.*  step 1 }
    run { horizon 200 s  dt 1 s }
}
"#;

fn tiny() -> Arc<ctool_compiler::Program> {
    Arc::new(ctool_compiler::compile_source(TINY).unwrap().program)
}

fn small_cfg() -> TrainConfig {
    TrainConfig {
        n_envs: 4,
        n_steps: 64,
        batch_size: 64,
        n_epochs: 4,
        lr: 1e-3,
        hidden: vec![32, 32],
        horizon: 200.0,
        total_steps: 256 * 8,
        eval_every: 0,
        eval_dt: 1.0,
        eval_horizon: 200.0,
        ..TrainConfig::default()
    }
}

#[test]
fn masked_actions_are_never_sampled() {
    let mut rng = Rng::new(1, 0);
    let dev = candle_core::Device::Cpu;
    let n_act = 7;
    let net = ActorCritic::new(5, n_act, &[16], false, &mut rng, &dev).unwrap();
    let mask = [false, true, false, true, true, false, false];
    let p = probabilities(&net, &[0.3, -1.0, 0.5, 0.0, 2.0], &mask).unwrap();
    for (a, &m) in mask.iter().enumerate() {
        if !m {
            assert_eq!(p[a], 0.0, "masked action {a} has probability {}", p[a]);
        }
    }
    let logp: Vec<f32> = p.iter().map(|x| x.ln().max(-1e9)).collect();
    let mut out = Vec::new();
    let mut counts = [0u32; 7];
    for _ in 0..100_000 {
        net::sample(&logp, &mask, n_act, &mut rng, &mut out);
        counts[out[0]] += 1;
    }
    for (a, &m) in mask.iter().enumerate() {
        if !m {
            assert_eq!(counts[a], 0);
        }
    }
    assert_eq!(counts.iter().sum::<u32>(), 100_000);
}

#[test]
fn log_prob_and_entropy_by_hand() {
    let dev = candle_core::Device::Cpu;
    let logits = candle_core::Tensor::from_vec(vec![1.0f32, 2.0, 3.0, 0.5], (1, 4), &dev).unwrap();
    let mask = [true, false, true, true];
    let bias = net::mask_bias(&mask, 4, &dev).unwrap();
    let logp = net::masked_log_softmax(&logits, &bias).unwrap();
    let v = logp.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    // By hand over the valid logits {1, 3, 0.5}.
    let z = (1f64.exp() + 3f64.exp() + 0.5f64.exp()).ln();
    let want = [1.0 - z, f64::NEG_INFINITY, 3.0 - z, 0.5 - z];
    for i in [0, 2, 3] {
        assert!((v[i] as f64 - want[i]).abs() < 1e-5, "{v:?}");
    }
    assert!(v[1] < -1e8 && v[1].is_finite());
    let h = net::entropy(&logp).unwrap().to_vec1::<f32>().unwrap()[0] as f64;
    let hand: f64 = -[want[0], want[2], want[3]].iter().map(|l| l.exp() * l).sum::<f64>();
    assert!((h - hand).abs() < 1e-5, "{h} vs {hand}");
}

#[test]
fn ppo_learns_to_beat_random_on_a_tiny_tool() {
    let p = tiny();
    let cfg = TrainConfig { total_steps: 256 * 12, ..small_cfg() };
    let protocol =
        ctool_runtime::Protocol { dt: 1.0, horizon: 200.0, episodes: 3, first_seed: 0, rng: Default::default() };
    let before = evaluate_net(&Trainer::new(p.clone(), cfg.clone()).unwrap().net, &p, &cfg, &protocol).unwrap();
    let mut random = 0.0;
    {
        let mut env =
            ctool_runtime::Env::new(p.clone(), ctool_trainer::config::env_config(&cfg, &p, 1.0, 200.0)).unwrap();
        for s in 0..3 {
            let mut pol = ctool_runtime::policy::RandomPolicy::new(s);
            random += ctool_runtime::eval::run_episode(&mut env, &mut pol, s, |_| {}).wafers as f64 / 3.0;
        }
    }
    let mut t = Trainer::new(p.clone(), cfg.clone()).unwrap();
    let stop = AtomicBool::new(false);
    while t.steps < cfg.total_steps {
        t.update(&stop).unwrap().unwrap();
    }
    let after = evaluate_net(&t.net, &p, &cfg, &protocol).unwrap();
    assert!(
        after.wafers_mean() > random + 2.0,
        "trained {} vs random {random} (untrained {})",
        after.wafers_mean(),
        before.wafers_mean()
    );
}

fn weights(t: &Trainer) -> Vec<Vec<f32>> {
    t.net.named_vars().iter().map(|(_, v)| v.as_tensor().flatten_all().unwrap().to_vec1::<f32>().unwrap()).collect()
}

#[test]
fn checkpoint_round_trip_and_exact_resume() {
    let p = tiny();
    let cfg = TrainConfig { total_steps: 256 * 4, ..small_cfg() };
    let stop = AtomicBool::new(false);
    // Uninterrupted: 4 updates.
    let mut a = Trainer::new(p.clone(), cfg.clone()).unwrap();
    for _ in 0..4 {
        a.update(&stop).unwrap().unwrap();
    }
    // Interrupted after 2, saved, resumed, 2 more.
    let dir = std::env::temp_dir().join(format!("ctool-ckpt-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut b = Trainer::new(p.clone(), cfg.clone()).unwrap();
    for _ in 0..2 {
        b.update(&stop).unwrap().unwrap();
    }
    checkpoint::save_trainer(&dir, &b, b.state()).unwrap();
    drop(b);
    let (mut c, stem, warnings) = checkpoint::resume(&dir, p.clone()).unwrap();
    assert_eq!(stem, "ckpt-0000002");
    assert!(warnings.is_empty());
    for _ in 0..2 {
        c.update(&stop).unwrap().unwrap();
    }
    assert_eq!(weights(&a), weights(&c), "resumed run differs from the uninterrupted one");
    assert_eq!(a.steps, c.steps);

    // A checkpoint of another program is refused with a clear error.
    let other = Arc::new(ctool_compiler::compile_source(&TINY.replace("process 5 s", "process 6 s")).unwrap().program);
    let e = checkpoint::resume(&dir, other).err().expect("refused").to_string();
    assert!(e.contains("was trained on program"), "{e}");

    // A truncated weights file is detected; resume falls back to an older good one.
    checkpoint::save_trainer(&dir, &c, c.state()).unwrap();
    let newest = dir.join("ckpt-0000004.safetensors");
    let bytes = std::fs::read(&newest).unwrap();
    std::fs::write(&newest, &bytes[..bytes.len() / 2]).unwrap();
    let (d, stem, warnings) = checkpoint::resume(&dir, p.clone()).unwrap();
    assert_eq!(stem, "ckpt-0000002");
    assert!(warnings.iter().any(|w| w.contains("truncated or corrupted")), "{warnings:?}");
    assert_eq!(d.updates, 2);
    // A corrupted sidecar too.
    std::fs::write(dir.join("ckpt-0000002.json"), "{ not json").unwrap();
    let e = checkpoint::resume(&dir, p).err().expect("nothing usable").to_string();
    assert!(e.contains("no usable checkpoint"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The shards are part of the run's arithmetic, the threads are not: the
/// same configuration trains to the same bits on one thread and on two
/// (and three), shard counts of 1, 2 and 3 alike; two shards train to
/// nearly the weights of one (the same sums in another order).
#[test]
fn training_gives_the_same_bits_at_any_thread_count() {
    let p = tiny();
    let stop = AtomicBool::new(false);
    let run = |shards: usize, threads: usize| {
        let cfg = TrainConfig { total_steps: 256 * 2, n_envs: 5, shards, ..small_cfg() };
        let mut t = Trainer::new(p.clone(), cfg).unwrap();
        t.set_threads(threads).unwrap();
        assert_eq!(t.threads(), threads);
        let mut stats = Vec::new();
        for _ in 0..2 {
            let mut s = t.update(&stop).unwrap().unwrap();
            s.steps_per_s = 0.0;
            s.wall_s = 0.0;
            stats.push(s);
        }
        (weights(&t), stats)
    };
    for shards in [1, 2, 3] {
        let one = run(shards, 1);
        assert_eq!(one, run(shards, 2), "{shards} shards: 1 thread vs 2");
        assert_eq!(one, run(shards, 3), "{shards} shards: 1 thread vs 3");
    }
    let (a, b) = (run(1, 1).0, run(2, 2).0);
    let diff = a.iter().flatten().zip(b.iter().flatten()).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
    assert!(diff < 1e-3, "two shards moved the weights by {diff}");
    // Out of range.
    let e = Trainer::new(p.clone(), TrainConfig { shards: 0, ..small_cfg() }).err().unwrap();
    assert!(e.to_string().contains("shards"), "{e}");
    let e = Trainer::new(p, TrainConfig { shards: 65, ..small_cfg() }).err().unwrap();
    assert!(e.to_string().contains("at most 64"), "{e}");
}

#[test]
fn fast_inference_matches_candle() {
    let mut rng = Rng::new(3, 0);
    let dev = candle_core::Device::Cpu;
    for shared in [false, true] {
        let net = ActorCritic::new(9, 6, &[16, 8], shared, &mut rng, &dev).unwrap();
        let obs: Vec<f32> = (0..9).map(|i| (i as f32 * 0.37).sin()).collect();
        let x = candle_core::Tensor::from_slice(&obs, (1, 9), &dev).unwrap();
        let want = net.logits(&x).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let fast = net::FastActor::new(&net).unwrap();
        let (mut s, mut got) = (Vec::new(), Vec::new());
        fast.logits(&obs, &mut s, &mut got);
        for (a, b) in want.iter().zip(&got) {
            assert!((a - b).abs() < 1e-5, "{want:?} vs {got:?}");
        }
        // A block of the logits is exactly that part of the whole.
        let mut block = Vec::new();
        fast.logits_range(&obs, 2..5, &mut s, &mut block);
        assert_eq!(block, got[2..5].to_vec());
    }
}

#[test]
fn init_starts_from_another_runs_policy() {
    use ctool_trainer::run;
    let p = tiny();
    let dir = std::env::temp_dir().join(format!("ctool-init-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let stop = AtomicBool::new(false);
    let cfg = TrainConfig { total_steps: 256 * 2, eval_every: 1, ..small_cfg() };
    let a = run::train(
        run::RunSpec { program: &p, text: TINY, source: "tiny.ctool" },
        &dir.join("a"),
        cfg.clone(),
        false,
        1,
        &stop,
        |_| {},
    )
    .unwrap();
    let best = ctool_trainer::LoadedPolicy::load(&dir.join("a"), &p).unwrap();
    drop(a);
    // No update: the new run holds exactly the other run's best weights.
    let b_cfg = TrainConfig { total_steps: 0, init: dir.join("a").display().to_string(), seed: 9, ..cfg.clone() };
    let b = run::train(
        run::RunSpec { program: &p, text: TINY, source: "tiny.ctool" },
        &dir.join("b"),
        b_cfg.clone(),
        false,
        1,
        &stop,
        |_| {},
    )
    .unwrap();
    let want: Vec<Vec<f32>> = best
        .net
        .named_vars()
        .iter()
        .map(|(_, v)| v.as_tensor().flatten_all().unwrap().to_vec1::<f32>().unwrap())
        .collect();
    assert_eq!(weights(&b), want);
    // Another observation layout or network shape is refused.
    let c_cfg = TrainConfig { obs: "time-left".into(), ..b_cfg.clone() };
    let e = run::train(
        run::RunSpec { program: &p, text: TINY, source: "tiny.ctool" },
        &dir.join("c"),
        c_cfg,
        false,
        1,
        &stop,
        |_| {},
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("was trained with obs"), "{e}");
    let d_cfg = TrainConfig { hidden: vec![16], ..b_cfg };
    assert!(run::train(
        run::RunSpec { program: &p, text: TINY, source: "tiny.ctool" },
        &dir.join("d"),
        d_cfg,
        false,
        1,
        &stop,
        |_| {}
    )
    .is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every truncated transition of a rollout, and only those, gets the final
/// observation of its own env (envs end their episodes at different rounds).
#[test]
fn truncated_transitions_bootstrap_from_their_own_final_observation() {
    let p = tiny();
    let cfg = TrainConfig { horizon: 37.0, n_envs: 3, total_steps: 64 * 3 * 3, obs: "time-left".into(), ..small_cfg() };
    let mut t = Trainer::new(p.clone(), cfg.clone()).unwrap();
    let stop = AtomicBool::new(false);
    let l = p.observation.len as usize;
    let mut seen = 0;
    while t.steps < cfg.total_steps {
        t.update(&stop).unwrap().unwrap();
        let b = t.buffer();
        let rows: Vec<usize> = t.final_observations().iter().map(|(k, _)| *k).collect();
        let flagged: Vec<usize> = (0..b.len()).filter(|&k| b.truncated[k]).collect();
        assert_eq!(rows, flagged);
        for (k, obs) in t.final_observations() {
            // time-left is 0 at the end; the next row of the same env starts
            // a new episode (time left 1).
            assert_eq!(obs.len(), l);
            if k + cfg.n_envs < b.len() {
                assert_eq!(b.obs[(k + cfg.n_envs) * l + l - 1], 1.0, "row {k}");
            }
        }
        seen += rows.len();
    }
    assert!(seen >= 3, "too few truncated episodes to test ({seen})");
}

/// A policy file whose weights hold NaN is refused at load, even when its
/// sidecar's hash was recomputed to match (a diverged run, a hand edit).
#[test]
fn nan_weights_are_refused_at_load() {
    use sha2::Digest;
    let p = tiny();
    let dir = std::env::temp_dir().join(format!("ctool-nan-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let stop = AtomicBool::new(false);
    let cfg = TrainConfig { total_steps: 256, eval_every: 1, ..small_cfg() };
    ctool_trainer::run::train(
        ctool_trainer::run::RunSpec { program: &p, text: TINY, source: "tiny.ctool" },
        &dir,
        cfg,
        false,
        1,
        &stop,
        |_| {},
    )
    .unwrap();
    assert!(ctool_trainer::LoadedPolicy::load(&dir, &p).is_ok());
    let weights = dir.join("best.safetensors");
    let dev = candle_core::Device::Cpu;
    let mut tensors = candle_core::safetensors::load(&weights, &dev).unwrap();
    let (name, t) = tensors.iter().next().map(|(k, v)| (k.clone(), v.clone())).unwrap();
    let mut v = t.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    v[0] = f32::NAN;
    tensors.insert(name, candle_core::Tensor::from_vec(v, t.dims(), &dev).unwrap());
    candle_core::safetensors::save(&tensors, &weights).unwrap();
    let sha: String =
        sha2::Sha256::digest(std::fs::read(&weights).unwrap()).iter().map(|b| format!("{b:02x}")).collect();
    let side = dir.join("best.json");
    let mut j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&side).unwrap()).unwrap();
    j["weights_sha256"] = serde_json::Value::String(sha);
    std::fs::write(&side, serde_json::to_string(&j).unwrap()).unwrap();
    let err = ctool_trainer::LoadedPolicy::load(&dir, &p).err().expect("NaN weights are refused").to_string();
    assert!(err.contains("non-finite"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
