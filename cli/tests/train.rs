//! `ctoolc train` end to end: an interrupted run (SIGTERM sent by the test)
//! resumes to the same final weights as an uninterrupted one; `eval` works on
//! the run; a run refuses a spec it was not trained on.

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
    let mut child = ctoolc().args(["train"]).arg(&spec).arg("--out").arg(&b).arg("--config").arg(&cfg).spawn().unwrap();
    // Wait for the first periodic checkpoint, then interrupt.
    let t0 = std::time::Instant::now();
    while !b.join("checkpoints").join("ckpt-0000020.json").exists() {
        assert!(t0.elapsed().as_secs() < 120, "no checkpoint appeared");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = Command::new("kill").arg("-TERM").arg(child.id().to_string()).status().unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    let interrupted = status.code() == Some(130);
    // (If the run was already finishing, it may have completed normally.)
    assert!(interrupted || status.success(), "{status:?}");
    if interrupted {
        let st = ctoolc().args(["train"]).arg(&spec).arg("--out").arg(&b).arg("--resume").output().unwrap();
        assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
        assert!(String::from_utf8_lossy(&st.stderr).contains("resuming from"));
    }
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
