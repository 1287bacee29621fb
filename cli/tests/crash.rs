//! The crash path of `ctoolc train`: a run SIGKILLed again and again — inside
//! checkpoint writes, inside evaluations, while old checkpoints are pruned,
//! between the two metrics files, while a resume rewrites them, before its
//! first checkpoint — and resumed each time with `--resume` ends with the same
//! folder as an uninterrupted run: the same files (no temporary file or
//! orphan left), the same final weights and checkpoints, the same `best`, and
//! the same metrics row for row (wall-clock columns aside). The kills land at
//! pause points of the trainer (`trainer/src/hook.rs`, `CTOOL_TEST_PAUSE`),
//! their passage counts drawn from a seeded generator; each kill is checked to
//! have happened (the run was paused there, then died of SIGKILL).

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const SPEC: &str = r#"
tool tiny {
    handling 1 s
    variation 10 %
    loadport LP at (0, 0, 0)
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

/// 30 updates of 64 transitions; evaluations at updates 4, 8, ..., 28 and
/// 30; checkpoints at 5, 10, ..., 30, two kept (so older ones are pruned).
const CONFIG: &str = "n_envs = 2\nn_steps = 32\nbatch_size = 32\nn_epochs = 2\nlr = 0.001\nhidden = [16]\n\
total_steps = 1920\neval_every = 4\neval_dt = 1.0\neval_horizon = 200.0\ncheckpoint_every = 5\nkeep_checkpoints = 2\n";

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("crash-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn train(spec: &Path, cfg: &Path, out: &Path, resume: bool) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ctoolc"));
    c.arg("train").arg(spec).arg("--out").arg(out).arg("--config").arg(cfg);
    if resume {
        c.arg("--resume");
    }
    c
}

/// Runs `cmd` with a pause at `point`'s `n`-th passage, SIGKILLs it there and
/// checks that it died of the kill; returns its stderr.
fn kill_at(mut cmd: Command, point: &str, n: u64) -> String {
    let mut child = cmd.env("CTOOL_TEST_PAUSE", format!("{point}:{n}")).stderr(Stdio::piped()).spawn().unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut seen = String::new();
    let marker = format!("ctool-test: paused at {point} {n}");
    loop {
        let mut line = String::new();
        if err.read_line(&mut line).unwrap() == 0 {
            panic!("the run ended without reaching {point} {n}: {seen}\n{:?}", child.wait());
        }
        seen.push_str(&line);
        if line.trim_end() == marker {
            break;
        }
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(9), "not killed at {point} {n}: {status:?}\n{seen}");
    err.read_to_string(&mut seen).unwrap();
    seen
}

/// Every file under `root`, by relative path, with its contents made
/// comparable: the wall-clock values (`steps_per_s`, `wall_s`) blanked.
fn contents(root: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
                continue;
            }
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            let bytes = std::fs::read(&p).unwrap();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let text = || String::from_utf8(bytes.clone()).unwrap();
            let blank_cols = |cols: &[usize]| -> Vec<u8> {
                let mut s = String::new();
                for (i, line) in text().lines().enumerate() {
                    let mut c: Vec<&str> = line.split(',').collect();
                    if i > 0 {
                        for &k in cols {
                            c[k] = "-";
                        }
                    }
                    s.push_str(&c.join(","));
                    s.push('\n');
                }
                s.into_bytes()
            };
            let v = match name.as_str() {
                // step,...,steps_per_s,wall_s,update
                "metrics.csv" => blank_cols(&[9, 10]),
                "eval.csv" => blank_cols(&[3]),
                "metrics.jsonl" => {
                    let mut s = String::new();
                    for line in text().lines() {
                        let mut j: serde_json::Value = serde_json::from_str(line).unwrap();
                        j["steps_per_s"] = serde_json::Value::Null;
                        j["wall_s"] = serde_json::Value::Null;
                        s.push_str(&j.to_string());
                        s.push('\n');
                    }
                    s.into_bytes()
                }
                n if n.starts_with("ckpt-") && n.ends_with(".json") => {
                    let mut j: serde_json::Value = serde_json::from_str(&text()).unwrap();
                    j["state"]["wall_s"] = serde_json::Value::Null;
                    j.to_string().into_bytes()
                }
                _ => bytes,
            };
            out.insert(rel, v);
        }
    }
    let mut out = BTreeMap::new();
    walk(root, root, &mut out);
    out
}

/// A small seeded generator (the draws of the kill points).
struct Lcg(u64);
impl Lcg {
    fn upto(&mut self, n: u64) -> u64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        1 + (self.0 >> 33) % n
    }
}

#[test]
fn a_run_killed_anywhere_resumes_to_the_uninterrupted_run() {
    let t0 = std::time::Instant::now();
    let d = dir("kill");
    let (spec, cfg) = (d.join("tiny.ctool"), d.join("train.toml"));
    std::fs::write(&spec, SPEC).unwrap();
    std::fs::write(&cfg, CONFIG).unwrap();

    let a = d.join("a");
    let st = train(&spec, &cfg, &a, false).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let want = contents(&a);
    assert!(want.contains_key("best.safetensors") && want.contains_key("checkpoints/ckpt-0000030.safetensors"));

    // Each session is killed at a point it is sure to reach (the runs are
    // deterministic); where the count has slack it is drawn. The comments
    // say where the run stands.
    let mut g = Lcg(16);
    let b = d.join("b");
    let plan: Vec<(&str, u64)> = vec![
        ("best-weights", 1),     // update 4, no checkpoint yet: the resume starts over
        ("best-sidecar", 1),     // the same, a step later
        ("ckpt-weights", 1),     // update 5, the first checkpoint in its temporary file: over again
        ("ckpt-sidecar", 2),     // update 10, weights renamed, sidecar not: resume from 5
        ("resume", 1),           // while the resume rewrites the metrics: again from 5
        ("eval-row", g.upto(2)), // update 8 or 12, the row written, best not saved
        ("prune", 1),            // update 15, checkpoint 5 half removed
        ("metrics", g.upto(4)),  // between the two metrics rows of updates 16 to 19
        ("eval", g.upto(2)),     // an evaluation done (16 or 20), its row not written
        ("update", g.upto(8)),   // before one of the updates 16 to 23
        ("ckpt-sidecar", 1),     // checkpoint 20 or 25
    ];
    for (k, &(point, n)) in plan.iter().enumerate() {
        let err = kill_at(train(&spec, &cfg, &b, k > 0), point, n);
        let notes: Vec<&str> = err.lines().filter(|l| l.starts_with("note:")).collect();
        eprintln!("killed at {point} {n}: {notes:?}");
        if k > 0 {
            assert!(err.contains("resuming from") || err.contains("starting the run from the beginning"), "{err}");
        }
        assert!(!b.join("checkpoints/ckpt-0000030.json").exists(), "the run ended before the kill at {point} {n}");
    }
    let st = train(&spec, &cfg, &b, true).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let got = contents(&b);
    assert_eq!(want.keys().collect::<Vec<_>>(), got.keys().collect::<Vec<_>>());
    for (k, v) in &want {
        assert!(
            v == &got[k],
            "{k} differs:\n{}\n---\n{}",
            String::from_utf8_lossy(v),
            String::from_utf8_lossy(&got[k])
        );
    }
    eprintln!("crash test: {:.1} s", t0.elapsed().as_secs_f64());
    let _ = std::fs::remove_dir_all(&d);
}
