//! `ctoolc train` end to end: an interrupted run (SIGTERM sent by the test
//! while the run is paused before an update) resumes to the same final weights as an uninterrupted one; `eval` works on
//! the run; a run refuses a spec it was not trained on.

use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};
use std::process::Command;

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

const CONFIG: &str = "n_envs = 2\nn_steps = 32\nbatch_size = 32\nn_epochs = 2\nlr = 0.001\nhidden = [16]\n\
total_steps = 6400\neval_every = 25\neval_dt = 1.0\neval_horizon = 200.0\ncheckpoint_every = 20\n";

fn ctoolc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ctoolc"))
}

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("train-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn final_weights(run: &Path) -> String {
    let ck = run.join("checkpoints");
    let mut names: Vec<String> = std::fs::read_dir(&ck)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with("ckpt-") && n.ends_with(".json"))
        .collect();
    names.sort();
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ck.join(names.last().unwrap())).unwrap()).unwrap();
    assert_eq!(side["state"]["steps"], 6400);
    side["weights_sha256"].as_str().unwrap().to_string()
}

/// A `train` of `spec` into `out` that pauses before its 25th update
/// (`trainer/src/hook.rs`), after the checkpoint of update 20, and waits
/// there until it is stopped: the child, its stderr and what it printed.
fn paused_train(
    spec: &Path,
    out: &Path,
    cfg: &Path,
) -> (std::process::Child, std::io::BufReader<std::process::ChildStderr>, String) {
    let mut child = ctoolc()
        .args(["train"])
        .arg(spec)
        .arg("--out")
        .arg(out)
        .arg("--config")
        .arg(cfg)
        .env("CTOOL_TEST_PAUSE", "update:25")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut seen = String::new();
    while !seen.contains("ctool-test: paused at update 25") {
        let mut line = String::new();
        assert!(err.read_line(&mut line).unwrap() > 0, "the run ended before the pause: {seen}");
        seen.push_str(&line);
    }
    (child, err, seen)
}

#[test]
fn interrupted_run_resumes_to_the_same_weights() {
    let d = dir("resume");
    let spec = d.join("tiny.ctool");
    let cfg = d.join("train.toml");
    std::fs::write(&spec, SPEC).unwrap();
    std::fs::write(&cfg, CONFIG).unwrap();

    let a = d.join("a");
    let st = ctoolc().args(["train"]).arg(&spec).arg("--out").arg(&a).arg("--config").arg(&cfg).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));

    let b = d.join("b");
    // The run pauses before its 25th update (`trainer/src/hook.rs`), after
    // the checkpoint of update 20; SIGTERM ends the pause, and the run stops.
    let (mut child, mut err, mut seen) = paused_train(&spec, &b, &cfg);
    let kill = Command::new("kill").arg("-TERM").arg(child.id().to_string()).status().unwrap();
    assert!(kill.success());
    err.read_to_string(&mut seen).unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{status:?}: {seen}");
    // The rollout of update 25 was discarded; the checkpoint holds 24.
    assert!(b.join("checkpoints").join("ckpt-0000024.json").exists(), "{seen}");
    assert_eq!(std::fs::read_to_string(b.join("metrics.csv")).unwrap().lines().count(), 1 + 24);
    let st = ctoolc().args(["train"]).arg(&spec).arg("--out").arg(&b).arg("--resume").output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    assert!(String::from_utf8_lossy(&st.stderr).contains("resuming from ckpt-0000024"));
    assert_eq!(final_weights(&a), final_weights(&b));
    // The metrics of the resumed run have one row per update, no duplicates.
    let rows = std::fs::read_to_string(b.join("metrics.csv")).unwrap();
    assert_eq!(rows.lines().count(), 1 + 100, "{rows}");

    // eval works on the run folder.
    let st =
        ctoolc().args(["eval"]).arg(&a).args(["--dt", "1", "--horizon", "200", "--episodes", "2"]).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let out = String::from_utf8_lossy(&st.stdout);
    assert!(out.contains("ppo") && out.contains("greedy") && out.contains("ceiling"), "{out}");

    // Several runs of one program: each, then the mean over the runs.
    let st = ctoolc()
        .args(["eval"])
        .arg(&a)
        .arg(&b)
        .args(["--dt", "1", "--horizon", "200", "--episodes", "2"])
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let out = String::from_utf8_lossy(&st.stdout);
    assert!(out.contains("ppo, 2 runs") && out.contains("CI over the runs"), "{out}");

    // simulate takes the run folder as a policy.
    let st = ctoolc()
        .args(["simulate"])
        .arg(&spec)
        .arg("--policy")
        .arg(&a)
        .args(["--dt", "1", "--horizon", "200"])
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    assert!(String::from_utf8_lossy(&st.stdout).contains("UPEH"));

    // A run folder whose spec changed is refused.
    std::fs::write(a.join("spec.ctool"), SPEC.replace("process 5 s", "process 7 s")).unwrap();
    let st = ctoolc().args(["eval"]).arg(&a).output().unwrap();
    assert!(!st.status.success());
    assert!(String::from_utf8_lossy(&st.stderr).contains("was trained on program"));
    // ... and so is a mix of runs of different programs.
    let st = ctoolc().args(["eval"]).arg(&b).arg(&a).output().unwrap();
    assert!(!st.status.success());
    assert!(String::from_utf8_lossy(&st.stderr).contains("trained on another program"), "{st:?}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn shipped_policies_load_and_run_on_their_tools() {
    // The README's first command; a changed example spec (program hash)
    // would make the shipped policy refuse to load.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    for name in ["radial", "track", "track-paper"] {
        let dir = root.join("examples/policies").join(name);
        let st = ctoolc().arg("eval").arg(&dir).args(["--episodes", "1", "--horizon", "300"]).output().unwrap();
        assert!(st.status.success(), "{name}: {}", String::from_utf8_lossy(&st.stderr));
        let out = String::from_utf8_lossy(&st.stdout);
        assert!(out.contains("ppo (best)") && out.contains("greedy") && out.contains("ceiling"), "{out}");
    }
}

/// Each flag of `train` that overrides the configuration sets its key over
/// the file's value (`config.toml` of the run says what was used), and the
/// list below is every such flag of `train --help`.
#[test]
fn each_override_flag_sets_its_config_key() {
    // (flag, its value, the key, the file's value, the value it writes)
    let cases = [
        ("--seed", "7", "seed", "3", "7"),
        ("--steps", "64", "total_steps", "32", "64"),
        ("--envs", "2", "n_envs", "1", "2"),
        ("--lr", "0.002", "lr", "0.001", "0.002"),
        ("--obs", "time-left", "obs", "\"reference\"", "\"time-left\""),
        ("--eval-every", "0", "eval_every", "1", "0"),
        ("--skip-forced", "false", "skip_forced", "true", "false"),
        ("--discount", "time", "discount", "\"substep\"", "\"time\""),
        ("--ent-coef", "0.01", "ent_coef", "0.0", "0.01"),
        ("--pretrain", "none", "pretrain", "\"greedy\"", "\"\""),
        ("--dt", "0.5", "dt", "1.0", "0.5"),
    ];
    let d = dir("flags");
    let spec = d.join("tiny.ctool");
    std::fs::write(&spec, SPEC).unwrap();
    let mut file = String::from(
        "n_steps = 32\nbatch_size = 32\nn_epochs = 1\nhidden = [8]\neval_dt = 1.0\neval_horizon = 50.0\n\
         pretrain_decisions = 50\npretrain_epochs = 1\nhorizon = 100.0\n",
    );
    for (_, _, key, value, _) in cases {
        file.push_str(&format!("{key} = {value}\n"));
    }
    let cfg = d.join("train.toml");
    std::fs::write(&cfg, &file).unwrap();
    let written = |run: &Path, key: &str| -> String {
        let text = std::fs::read_to_string(run.join("config.toml")).unwrap();
        let line = text.lines().find(|l| l.split(" = ").next() == Some(key)).unwrap_or_else(|| panic!("{key}: {text}"));
        line.split_once(" = ").unwrap().1.to_string()
    };
    let train = |out: &Path, extra: &[&str]| {
        let st = ctoolc().arg("train").arg(&spec).arg("--out").arg(out).arg("--config").arg(&cfg).args(extra).output();
        let st = st.unwrap();
        assert!(st.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&st.stderr));
        String::from_utf8_lossy(&st.stderr).into_owned()
    };
    let a = d.join("a");
    train(&a, &[]);
    for (_, _, key, value, _) in cases {
        assert_eq!(written(&a, key), value, "{key} from the file");
    }
    let b = d.join("b");
    let flags: Vec<&str> = cases.iter().flat_map(|c| [c.0, c.1]).collect();
    train(&b, &flags);
    for (flag, _, key, _, value) in cases {
        assert_eq!(written(&b, key), value, "{key} from {flag}");
    }
    // --init: the policy of `a` is the starting point.
    let c = d.join("c");
    let err = train(&c, &["--init", a.to_str().unwrap()]);
    assert_eq!(written(&c, "init"), format!("{:?}", a.to_str().unwrap()));
    assert!(err.contains("starting from the policy of"), "{err}");

    // Every override flag of `train --help` is in the list above.
    let help = ctoolc().args(["train", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    let mut listed: Vec<&str> = help
        .split_whitespace()
        .filter(|w| w.starts_with("--"))
        .map(|w| w.trim_end_matches([',', '.', ';']))
        .filter(|w| {
            !["--out", "--config", "--resume", "--threads", "--help", "--init", "--color", "--masks"].contains(w)
        })
        .collect();
    listed.sort();
    listed.dedup();
    let mut tested: Vec<&str> = cases.iter().map(|c| c.0).collect();
    tested.sort();
    assert_eq!(listed, tested, "{help}");
    let _ = std::fs::remove_dir_all(&d);
}

/// A run folder has one writer: while a `train` holds it (here paused before
/// an update), a second `train` on the same `--out`, fresh or `--resume`,
/// is refused at once and changes nothing; the holder SIGKILLed, the lock
/// is gone with it and `--resume` continues the run.
#[test]
fn a_second_train_on_a_held_run_folder_is_refused() {
    let d = dir("lock");
    let spec = d.join("tiny.ctool");
    let cfg = d.join("train.toml");
    std::fs::write(&spec, SPEC).unwrap();
    std::fs::write(&cfg, CONFIG).unwrap();
    let run = d.join("run");
    let (mut holder, _err, _seen) = paused_train(&spec, &run, &cfg);
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    for resume in [false, true] {
        let mut c = ctoolc();
        c.args(["train"]).arg(&spec).arg("--out").arg(&run).arg("--config").arg(&cfg);
        if resume {
            c.arg("--resume");
        }
        let o = c.output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "resume {resume}: {stderr}");
        assert!(stderr.contains("is in use by another `ctoolc train`"), "resume {resume}: {stderr}");
        assert_eq!(std::fs::read_to_string(run.join("metrics.csv")).unwrap(), metrics, "the refused run wrote");
    }
    holder.kill().unwrap(); // SIGKILL: no cleanup runs
    holder.wait().unwrap();
    let o = ctoolc().args(["train"]).arg(&spec).arg("--out").arg(&run).arg("--resume").output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("resuming from ckpt-0000020"), "{stderr}");
    assert_eq!(final_weights(&run).len(), 64);
    // Nothing to resume in a folder that does not exist; nothing is created.
    let none = d.join("none");
    let o = ctoolc().args(["train"]).arg(&spec).arg("--out").arg(&none).arg("--resume").output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("there is no run to resume"));
    assert!(!none.exists());
}
