//! Every `ctoolc` subcommand, end to end through the built binary: the
//! JSON reports parsed and their schema checked (required keys and their
//! types), `replay` of the recorded reference traces and of a `check
//! --trace` counterexample, `bench` figures, `simulate --log` then `gantt`
//! on that log, `simulate` under every baseline, `train` -> `eval` ->
//! `plot` -> `report` on a tiny run, `compile`, `import`, `fmt` and `lsp`.
//! Horizons are tiny so that the whole file runs in seconds, but for
//! `simulate_and_eval_print_the_goldens`: the radial rows of the throughput
//! goldens, printed by `simulate` and `eval` under the paper protocol.

use serde_json::Value;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

fn ctoolc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ctoolc"))
        .args(args)
        .current_dir(ROOT)
        .env_remove("NO_COLOR")
        .env_remove("CLICOLOR_FORCE")
        .output()
        .expect("ctoolc runs")
}

/// Runs `args`, which must exit with `want`; returns stdout.
fn run(args: &[&str], want: i32) -> String {
    let o = ctoolc(args);
    let out = String::from_utf8(o.stdout).expect("stdout is UTF-8");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(want), "ctoolc {}\nstdout: {out}\nstderr: {err}", args.join(" "));
    out
}

fn json(args: &[&str]) -> Value {
    let out = run(args, 0);
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("ctoolc {}: not JSON ({e}): {out}", args.join(" ")))
}

/// A JSON type, for schema checks.
#[derive(Clone, Copy, Debug)]
enum T {
    Str,
    Num,
    /// A whole number >= 0.
    Count,
    Bool,
    Arr,
    Obj,
    /// A number or null.
    OptNum,
}

fn is(v: &Value, t: T) -> bool {
    match t {
        T::Str => v.is_string(),
        T::Num => v.is_number(),
        T::Count => v.is_u64(),
        T::Bool => v.is_boolean(),
        T::Arr => v.is_array(),
        T::Obj => v.is_object(),
        T::OptNum => v.is_number() || v.is_null(),
    }
}

/// Every key of `schema` is present in the object `v` with its type.
fn schema(what: &str, v: &Value, schema: &[(&str, T)]) {
    assert!(v.is_object(), "{what}: not an object: {v}");
    for &(k, t) in schema {
        let x = v.get(k).unwrap_or_else(|| panic!("{what}: no key `{k}` in {v}"));
        assert!(is(x, t), "{what}: `{k}` is not {t:?}: {x}");
    }
}

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("e2e-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const EPISODE: &[(&str, T)] = &[
    ("seed", T::Count),
    ("wafers", T::Count),
    ("upeh", T::Num),
    ("time", T::Num),
    ("substeps", T::Count),
    ("moving_dist", T::Count),
    ("reward_sum", T::Num),
    ("module_busy", T::Arr),
    ("robot_busy", T::Arr),
    ("invalid_actions", T::Count),
    ("deadlocked_at", T::OptNum),
    ("supply_exhausted_at", T::OptNum),
];

/// The report of `simulate --format json`, checked; returns it.
fn simulate_json(spec: &str, policy: &str, extra: &[&str]) -> Value {
    let mut args = vec!["simulate", spec, "--policy", policy, "--format", "json"];
    args.extend(extra);
    let v = json(&args);
    let what = format!("simulate {spec} --policy {policy}");
    schema(
        &what,
        &v,
        &[
            ("tool", T::Str),
            ("program_hash", T::Str),
            ("policy", T::Str),
            ("dt", T::Num),
            ("horizon", T::Num),
            ("rng", T::Str),
            ("upeh_mean", T::Num),
            ("upeh_ci95", T::OptNum),
            ("ceiling", T::Num),
            ("moving_dist_mean", T::Num),
            ("groups", T::Arr),
            ("robots", T::Arr),
            ("episodes", T::Arr),
            ("wall_s", T::Num),
            ("substeps_per_s", T::Num),
        ],
    );
    assert_eq!(v["policy"], policy);
    for g in v["groups"].as_array().unwrap().iter().chain(v["robots"].as_array().unwrap()) {
        let pair = g.as_array().unwrap_or_else(|| panic!("{what}: {g}"));
        assert!(pair.len() == 2 && pair[0].is_string() && pair[1].is_number(), "{what}: {g}");
    }
    for e in v["episodes"].as_array().unwrap() {
        schema(&what, e, EPISODE);
        assert_eq!(e["invalid_actions"], 0, "{what}");
    }
    v
}

#[test]
fn simulate_every_baseline_as_json() {
    for spec in ["examples/radial.ctool", "examples/track.ctool", "examples/track-paper.ctool"] {
        for policy in ["random", "greedy", "lookahead", "paper-track"] {
            if policy == "paper-track" && spec.ends_with("radial.ctool") {
                // Written for the track tools: a usage error that says why.
                let o = ctoolc(&["simulate", spec, "--policy", policy]);
                assert_eq!(o.status.code(), Some(2));
                assert!(String::from_utf8_lossy(&o.stderr).contains("does not fit"));
                continue;
            }
            let v = simulate_json(spec, policy, &["--dt", "1", "--horizon", "300", "--episodes", "2", "--seed", "3"]);
            assert_eq!((v["dt"].as_f64(), v["horizon"].as_f64()), (Some(1.0), Some(300.0)));
            let seeds: Vec<u64> =
                v["episodes"].as_array().unwrap().iter().map(|e| e["seed"].as_u64().unwrap()).collect();
            assert_eq!(seeds, [3, 4]);
            if policy != "random" {
                assert!(v["upeh_mean"].as_f64().unwrap() > 0.0, "{spec} {policy}: {v}");
            }
        }
    }
    // The event-driven mode and the reference generator, from the command line.
    let v = simulate_json("examples/radial.ctool", "greedy", &["--dt", "0", "--horizon", "300", "--episodes", "1"]);
    assert!(v["upeh_ci95"].is_null(), "one episode has no interval");
    let v =
        simulate_json("examples/track.ctool", "paper-track", &["--rng", "reference", "--dt", "1", "--episodes", "1"]);
    assert_eq!(v["rng"], "reference");
    // The reference's golden value (docs/semantics.md): 82 wafers at dt 1 s over 1000 s.
    assert_eq!(v["episodes"][0]["wafers"], 82);
    assert_eq!(v["episodes"][0]["moving_dist"], 803_831);
    // Text output names the protocol, the UPEH and the wafers per episode.
    let out =
        run(&["simulate", "examples/radial.ctool", "--policy", "lookahead", "--horizon", "200", "--episodes", "2"], 0);
    assert!(out.contains("UPEH") && out.contains("wafers per episode") && out.contains("ceiling"), "{out}");
    run(&["simulate", "examples/radial.ctool", "--policy", "no-such-policy"], 2);
}

#[test]
fn simulate_log_then_gantt() {
    let d = scratch("gantt");
    let log = d.join("run.jsonl");
    simulate_json("examples/radial.ctool", "greedy", &["--horizon", "300", "--episodes", "1", "--log", s(&log)]);
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<Value> = text.lines().map(|l| serde_json::from_str(l).expect("a JSON line")).collect();
    assert!(lines.len() > 10, "{text}");
    for ext in ["svg", "html"] {
        let chart = d.join(format!("chart.{ext}"));
        run(&["gantt", s(&log), "-o", s(&chart), "--from", "10", "--to", "200"], 0);
        let c = std::fs::read_to_string(&chart).unwrap();
        assert!(c.contains("<svg"), "{ext}: {}", &c[..c.len().min(200)]);
    }
    // Without -o the SVG goes to stdout.
    assert!(run(&["gantt", s(&log)], 0).contains("<svg"));
    run(&["gantt", s(&d.join("missing.jsonl"))], 2);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn replay_reference_traces_and_a_counterexample() {
    for (spec, trace) in [
        ("tests/data/reference/radial.json", "radial_ref_dt1.jsonl"),
        ("tests/data/reference/radial.json", "radial_none_dt1.jsonl"),
        ("tests/data/reference/track.json", "track_ref_dt0.1.jsonl"),
    ] {
        let out = run(&["replay", spec, &format!("tests/data/reference/traces/{trace}")], 0);
        assert!(out.starts_with("identical ("), "{trace}: {out}");
    }
    // A trace with one recorded value changed is not identical: exit 1 and
    // the first difference.
    let d = scratch("replay");
    let text =
        std::fs::read_to_string(Path::new(ROOT).join("tests/data/reference/traces/radial_ref_dt1.jsonl")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let k = lines.iter().position(|l| l.contains("\"done\":")).expect("a record with a done count") + 20;
    let mut rec: Value = serde_json::from_str(&lines[k]).unwrap();
    let done = rec["done"].as_u64().expect("a done count");
    rec["done"] = Value::from(done + 1);
    lines[k] = rec.to_string();
    let bad = d.join("bad.jsonl");
    std::fs::write(&bad, lines.join("\n") + "\n").unwrap();
    let out = run(&["replay", "tests/data/reference/radial.json", s(&bad)], 1);
    assert!(!out.starts_with("identical"), "{out}");
    // The counterexample `check --trace` writes replays to the deadlock.
    let trace = d.join("dead.json");
    let fixture = "tests/fixtures/deadlock/radial-reference.ctool";
    run(&["--color", "never", "check", "--trace", s(&trace), fixture], 1);
    let out = run(&["replay", fixture, s(&trace)], 0);
    assert!(!out.is_empty());
    // ... but not on another program.
    run(&["replay", "examples/radial.ctool", s(&trace)], 1);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bench_prints_its_figures() {
    let v = json(&["bench", "examples/radial.ctool", "--steps", "20000", "--dt", "0.1", "--format", "json"]);
    schema(
        "bench",
        &v,
        &[
            ("tool", T::Str),
            ("dt", T::Num),
            ("substeps", T::Count),
            ("wall_s", T::Num),
            ("substeps_per_s", T::Num),
            ("ns_per_mask", T::Num),
            ("ns_per_robot_mask", T::Num),
        ],
    );
    assert_eq!(v["substeps"], 20_000);
    assert!(v["substeps_per_s"].as_f64().unwrap() > 0.0 && v["ns_per_mask"].as_f64().unwrap() > 0.0, "{v}");
    let out = run(&["bench", "examples/track.ctool", "--steps", "20000", "--dt", "0"], 0);
    assert!(out.contains("sub-steps/s") && out.contains("ns per action program"), "{out}");
    run(&["bench", "examples/radial.ctool", "--dt", "-1"], 2);
}

#[test]
fn check_compile_import_and_fmt() {
    let v = json(&["check", "--format", "json", "examples/radial.ctool"]);
    schema(
        "check",
        &v,
        &[
            ("file", T::Str),
            ("ok", T::Bool),
            ("summary", T::Obj),
            ("ceiling", T::Obj),
            ("program_hash", T::Str),
            ("diagnostics", T::Arr),
            ("error_count", T::Count),
            ("warning_count", T::Count),
            ("omitted", T::Count),
            ("deadlock", T::Obj),
            ("masks", T::Obj),
        ],
    );
    schema("check ceiling", &v["ceiling"], &[("wafers_per_hour", T::Num), ("bottleneck", T::Arr)]);
    schema("check summary", &v["summary"], &[("actions", T::Count), ("robots", T::Arr)]);
    schema("check deadlock", &v["deadlock"], &[("proved", T::Bool), ("method", T::Str)]);
    schema(
        "check masks",
        &v["masks"],
        &[
            ("reachable_states", T::Count),
            ("forbidden", T::Count),
            ("forbidden_safe", T::Count),
            ("allowed_unsafe", T::Count),
            ("maximal", T::Bool),
            ("unrestricted_states", T::Count),
            ("supervisor_states", T::Count),
        ],
    );
    let d = scratch("compile");
    let out = d.join("radial.program.json");
    run(&["compile", "examples/radial.ctool", "-o", s(&out)], 0);
    let prog: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    schema(
        "program",
        &prog,
        &[("format_version", T::Count), ("hash", T::Str), ("tool", T::Str), ("modules", T::Arr), ("actions", T::Arr)],
    );
    assert_eq!(prog["hash"], v["program_hash"]);
    for emit in ["actions", "bytecode", "program"] {
        assert!(!run(&["compile", "examples/radial.ctool", "--emit", emit], 0).is_empty());
    }
    let spec = d.join("track.ctool");
    run(&["import", "tests/data/reference/track.json", "-o", s(&spec)], 0);
    run(&["check", "--no-deadlock", s(&spec)], 0);
    run(&["fmt", "--check", "examples/radial.ctool"], 0);
    let _ = std::fs::remove_dir_all(&d);
}

const TINY: &str = "tool tiny {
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
";

const CONFIG: &str = "n_envs = 2\nn_steps = 32\nbatch_size = 32\nn_epochs = 1\nlr = 0.001\nhidden = [8]\n\
total_steps = 640\neval_every = 5\neval_dt = 1.0\neval_horizon = 100.0\ncheckpoint_every = 5\n";

#[test]
fn train_eval_plot_report() {
    let d = scratch("train");
    let spec = d.join("tiny.ctool");
    let cfg = d.join("train.toml");
    std::fs::write(&spec, TINY).unwrap();
    std::fs::write(&cfg, CONFIG).unwrap();
    let run_dir = d.join("run");
    run(&["train", s(&spec), "--config", s(&cfg), "--out", s(&run_dir)], 0);
    for f in ["spec.ctool", "config.toml", "metrics.csv", "run.json"] {
        assert!(run_dir.join(f).exists(), "train wrote no {f}");
    }
    let v = json(&["eval", s(&run_dir), "--episodes", "2", "--format", "json"]);
    schema(
        "eval",
        &v,
        &[
            ("tool", T::Str),
            ("dt", T::Num),
            ("horizon", T::Num),
            ("episodes", T::Count),
            ("first_seed", T::Count),
            ("ceiling", T::Num),
            ("results", T::Arr),
            ("ppo_wall_s", T::Num),
        ],
    );
    assert_eq!((v["dt"].as_f64(), v["horizon"].as_f64()), (Some(1.0), Some(100.0)), "the run's own protocol");
    let names: Vec<&str> = v["results"].as_array().unwrap().iter().map(|r| r["policy"].as_str().unwrap()).collect();
    assert!(names[0].starts_with("ppo") && names.contains(&"greedy") && names.contains(&"lookahead"), "{names:?}");
    for r in v["results"].as_array().unwrap() {
        schema(
            "eval result",
            r,
            &[("policy", T::Str), ("upeh_mean", T::Num), ("upeh_ci95", T::OptNum), ("episodes", T::Arr)],
        );
        assert_eq!(r["episodes"].as_array().unwrap().len(), 2);
    }
    // The trained policy under `simulate` too.
    simulate_json(s(&spec), s(&run_dir), &["--episodes", "1"]);
    let curve = d.join("curve.svg");
    run(&["plot", s(&run_dir), "-o", s(&curve)], 0);
    assert!(std::fs::read_to_string(&curve).unwrap().contains("<svg"));
    let page = d.join("report.html");
    run(&["report", s(&run_dir), "-o", s(&page), "--episodes", "1", "--horizon", "50"], 0);
    assert!(std::fs::read_to_string(&page).unwrap().contains("<html"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn eval_a_shipped_policy_as_json() {
    let v = json(&["eval", "examples/policies/radial", "--episodes", "1", "--horizon", "120", "--format", "json"]);
    assert_eq!(v["tool"], "radial");
    assert_eq!(v["results"][0]["policy"], "ppo (best)");
    assert!(v["results"][0]["upeh_ci95"].is_null());
}

fn frame(msg: &Value) -> Vec<u8> {
    let body = msg.to_string();
    format!("Content-Length: {}\r\n\r\n{body}", body.len()).into_bytes()
}

#[test]
fn lsp_initializes_and_shuts_down() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ctoolc"))
        .arg("lsp")
        .current_dir(ROOT)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("ctoolc lsp starts");
    let mut stdin = child.stdin.take().unwrap();
    let init = serde_json::json!({"jsonrpc": "2.0", "id": 1, "method": "initialize",
        "params": {"processId": null, "rootUri": null, "capabilities": {}}});
    stdin.write_all(&frame(&init)).unwrap();
    stdin.write_all(&frame(&serde_json::json!({"jsonrpc": "2.0", "method": "initialized", "params": {}}))).unwrap();
    stdin.write_all(&frame(&serde_json::json!({"jsonrpc": "2.0", "id": 2, "method": "shutdown"}))).unwrap();
    stdin.write_all(&frame(&serde_json::json!({"jsonrpc": "2.0", "method": "exit"}))).unwrap();
    drop(stdin);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "stderr: {}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("\"capabilities\"") && out.contains("\"id\":2"), "{out}");
}

/// The wafers per seed of row (`spec`, `policy`) of the throughput goldens
/// (tests/snapshots/goldens/throughput.snap).
fn golden(spec: &str, policy: &str) -> Vec<u64> {
    let snap = std::fs::read_to_string(Path::new(ROOT).join("tests/snapshots/goldens/throughput.snap")).unwrap();
    let line = snap
        .lines()
        .find(|l| l.split_whitespace().take(2).eq([spec, policy]))
        .unwrap_or_else(|| panic!("no golden row {spec} {policy}"));
    line.split_whitespace().skip(2).filter_map(|w| w.parse().ok()).take(5).collect()
}

/// The goldens' provenance: the command line prints the same wafers per
/// seed under the paper's protocol as the snapshot holds (the radial rows).
#[test]
fn simulate_and_eval_print_the_goldens() {
    let paper = ["--dt", "0.1", "--horizon", "3600", "--episodes", "5"];
    for policy in ["greedy", "lookahead"] {
        let v = simulate_json("examples/radial.ctool", policy, &paper);
        let wafers: Vec<u64> =
            v["episodes"].as_array().unwrap().iter().map(|e| e["wafers"].as_u64().unwrap()).collect();
        assert_eq!(wafers, golden("radial.ctool", policy), "simulate --policy {policy}");
    }
    let v = json(&["eval", "examples/policies/radial", "--format", "json"]);
    assert_eq!((v["dt"].as_f64(), v["horizon"].as_f64(), v["episodes"].as_u64()), (Some(0.1), Some(3600.0), Some(5)));
    for (name, row) in [("ppo (best)", ("policies/radial", "ppo")), ("greedy", ("radial.ctool", "greedy"))] {
        let r = v["results"].as_array().unwrap().iter().find(|r| r["policy"] == name).expect(name);
        let upeh: Vec<u64> = r["episodes"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as u64).collect();
        assert_eq!(upeh, golden(row.0, row.1), "eval: {name}");
    }
}

/// `suite` writes its table, `--check` accepts it as written and reports
/// every number changed (exit 1), and refuses a file that is not a table.
#[test]
fn suite_writes_and_checks_its_table() {
    let dir = scratch("suite");
    let (md, js) = (dir.join("suite.md"), dir.join("suite.json"));
    let tools = ["suite/single-2.ctool", "suite/dual-2.ctool"];
    let mut args = tools.to_vec();
    args.extend(["--policies", "greedy", "--markdown", s(&md), "--json", s(&js)]);
    let mut cmd = vec!["suite"];
    cmd.extend(args);
    run(&cmd, 0);
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(text.contains("| `single-2` |") && text.contains("| `dual-2` |"), "{text}");
    let table: Value = serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
    let row = &table["rows"][0];
    schema(
        "suite row",
        row,
        &[
            ("tool", T::Str),
            ("modules", T::Count),
            ("masks", T::Str),
            ("proof", T::Str),
            ("ceiling", T::Num),
            ("bound", T::Num),
            ("mean_bound", T::OptNum),
            ("results", T::Arr),
            ("wall", T::Obj),
        ],
    );
    assert_eq!(row["results"][0]["policy"], "greedy");
    let check = ["suite", tools[0], tools[1], "--policies", "greedy", "--check", s(&js)];
    assert!(run(&check, 0).contains("every number as committed"));
    // A changed wafer count and a changed bound are both found.
    let mut t = table.clone();
    t["rows"][0]["results"][0]["wafers"][0] = Value::from(1);
    t["rows"][1]["bound"] = Value::from(1.5);
    std::fs::write(&js, serde_json::to_string(&t).unwrap()).unwrap();
    let out = run(&check, 1);
    assert!(
        out.contains("single-2: greedy wafers committed [1,") && out.contains("dual-2: bound committed 1.5"),
        "{out}"
    );
    assert!(out.contains("2 differences"), "{out}");
    std::fs::write(&js, "[]").unwrap();
    let o = ctoolc(&check);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("is not a suite table"));
}

/// `eval` of a policy on a tool with residency limits reports the
/// violations and scrapped wafers per episode, in JSON and in text.
#[test]
fn eval_reports_residency_violations() {
    let args = ["eval", "examples/policies/residency", "--episodes", "1", "--horizon", "600"];
    let mut with_json = args.to_vec();
    with_json.extend(["--format", "json"]);
    let doc = json(&with_json);
    for row in doc["results"].as_array().unwrap() {
        assert!(row["residency_violations_mean"].is_number() && row["scrapped_mean"].is_number(), "{row}");
    }
    assert!(run(&args, 0).contains("residency violations"));
}

/// With wafer types, `simulate` and `eval` report each type's wafers and
/// UPEH beside the total, in JSON and in text.
#[test]
fn simulate_and_eval_report_each_wafer_type() {
    let sim = ["simulate", "examples/types.ctool", "--policy", "greedy", "--episodes", "1", "--horizon", "600"];
    let mut with_json = sim.to_vec();
    with_json.extend(["--format", "json"]);
    let doc = json(&with_json);
    let types = doc["types"].as_array().expect("a types array");
    let names: Vec<&str> = types.iter().map(|t| t["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["Logic", "Memory"]);
    let per: Vec<u64> =
        doc["episodes"][0]["wafers_by_type"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect();
    assert_eq!(per.iter().sum::<u64>(), doc["episodes"][0]["wafers"].as_u64().unwrap());
    assert_eq!(types[0]["wafers_mean"].as_f64().unwrap(), per[0] as f64);
    assert!(run(&sim, 0).contains("per type    Logic"));
    let eval = ["eval", "examples/policies/types", "--episodes", "1", "--horizon", "600", "--format", "json"];
    for row in json(&eval)["results"].as_array().unwrap() {
        assert_eq!(row["types"].as_array().map(Vec::len), Some(2), "{row}");
    }
    // A tool without types has no such fields.
    let radial =
        json(&["simulate", "examples/radial.ctool", "--episodes", "1", "--horizon", "100", "--format", "json"]);
    assert!(radial.get("types").is_none() && radial["episodes"][0].get("wafers_by_type").is_none());
}
