//! `ctoolc`: check, compile and format `.ctool` specs.

use clap::{Parser, Subcommand, ValueEnum};
use ctoolc::render::Style;
use ctoolc::{check, exit};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "ctoolc", version, about = "Scheduling toolchain for semiconductor cluster tools")]
struct Cli {
    /// When to colour diagnostics.
    #[arg(long, value_enum, default_value_t = Color::Auto, global = true)]
    color: Color,
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Clone, Copy, ValueEnum)]
enum Color {
    Auto,
    Always,
    Never,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum Format {
    Text,
    Json,
}

#[derive(Clone, Copy, ValueEnum)]
enum RngArg {
    Seeded,
    Reference,
}

#[derive(Clone, Copy, ValueEnum)]
enum BandArg {
    MinMax,
    Sd,
}

#[derive(Clone, Copy, ValueEnum)]
enum Emit {
    Actions,
    Bytecode,
    Program,
}

#[derive(Subcommand)]
enum Cmd {
    /// Check specs: syntax, names, units, graph checks, deadlock analysis; print a summary and the throughput ceiling.
    ///
    /// Exit status: 0 when every file is valid, 1 when one is invalid,
    /// 2 on usage errors (missing or unreadable file).
    Check {
        /// The `.ctool` files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Output format: text for people, json for scripts (one object per
        /// file; an array when several files are given).
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
        /// Skip the deadlock analysis (docs/analysis.md).
        #[arg(long)]
        no_deadlock: bool,
        /// Propose deadlock patterns that make the tool deadlock-free.
        #[arg(long, conflicts_with = "no_deadlock")]
        suggest: bool,
        /// Write the counterexample of the analysis as a replayable action
        /// list (JSON, docs/analysis.md section 6); one spec only.
        #[arg(long, value_name = "FILE", conflicts_with = "no_deadlock")]
        trace: Option<PathBuf>,
    },
    /// Compile a spec into a program (the runtime's and trainer's input).
    ///
    /// Without --emit, writes the program as JSON to -o FILE (or stdout).
    /// --emit actions|bytecode|program prints a readable dump instead.
    Compile {
        /// The `.ctool` file.
        file: PathBuf,
        /// What to print: the action table, the mask bytecode disassembly,
        /// or the program as JSON.
        #[arg(long, value_enum)]
        emit: Option<Emit>,
        /// Write the output to this file instead of stdout.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Convert a reference simulator JSON config into a `.ctool` spec.
    ///
    /// Names, order, numbers and settings are preserved; the result is
    /// checked before it is written.
    Import {
        /// The reference JSON file (e.g. radial_type/simulator.json).
        file: PathBuf,
        /// Write the spec to this file instead of stdout.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Simulate a tool under a baseline scheduler and report its UPEH.
    ///
    /// The defaults are the paper's evaluation protocol: dt 0.1 s, one hour,
    /// deterministic policy. UPEH = wafers returned to the load port in the
    /// horizon, scaled to one hour; mean and 95% CI over the seeds.
    Simulate {
        /// The spec (`.ctool`, or a reference `.json` imported on the fly).
        spec: PathBuf,
        /// Scheduler: random, greedy, lookahead, paper-track, or a run folder
        /// with a trained policy (e.g. examples/policies/radial).
        #[arg(long, default_value = "greedy")]
        policy: String,
        /// Time step, s (0 = event-driven).
        #[arg(long, default_value_t = 0.1)]
        dt: f64,
        /// Episode length, s.
        #[arg(long, default_value_t = 3600.0)]
        horizon: f64,
        /// Number of episodes (seeds seed, seed + 1, ...).
        #[arg(long, default_value_t = 1)]
        seeds: u64,
        /// First seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Variation generator: seeded (default) or reference (CPython's
        /// random seeded with 42 at every reset, as the reference).
        #[arg(long, value_enum, default_value_t = RngArg::Seeded)]
        rng: RngArg,
        /// Write the event log of the first episode (JSON lines, docs/logs.md).
        #[arg(long)]
        log: Option<PathBuf>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Replay a reference trace and compare every sub-step.
    ///
    /// Prints `identical` (exit 0) or the first sub-step where the mask,
    /// done count, distance, observation or reward differ (exit 1).
    Replay {
        /// The spec (`.ctool`, or the reference `.json`).
        spec: PathBuf,
        /// The trace (ctool-reference-trace/1 JSON lines).
        trace: PathBuf,
    },
    /// Measure simulator speed: sub-steps/s with the random policy (one
    /// thread, observation and mask every sub-step) and ns per mask.
    Bench {
        /// The spec.
        spec: PathBuf,
        /// Sub-steps to time.
        #[arg(long, default_value_t = 2_000_000)]
        steps: u64,
        /// Time step, s.
        #[arg(long, default_value_t = 0.1)]
        dt: f64,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Train a policy with autoregressive maskable PPO.
    ///
    /// Writes the run folder: spec, config, metrics (CSV, JSON lines),
    /// checkpoints, and the best policy by periodic evaluation. Ctrl-C
    /// writes a final checkpoint; --resume continues exactly.
    Train {
        /// The spec to train on.
        spec: PathBuf,
        /// The run folder.
        #[arg(long)]
        out: PathBuf,
        /// A TOML file with configuration keys (see docs/training.md).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Continue the run in --out from its last good checkpoint.
        #[arg(long)]
        resume: bool,
        /// Configuration overrides.
        #[command(flatten)]
        ov: ctoolc::train::Overrides,
        /// Threads for the tensor kernels. One is fastest for these small
        /// networks (candle's per-call thread hand-off costs more than it
        /// saves) and lets two runs share a 2-core machine.
        #[arg(long, default_value_t = 1)]
        threads: usize,
    },
    /// Evaluate a trained policy (a run folder or a shipped policy folder)
    /// beside the baselines and the ceiling.
    Eval {
        /// Run folders (e.g. runs/radial or examples/policies/radial); with
        /// several runs of one program (training seeds), also their mean and
        /// 95% CI over the runs.
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Time step, s.
        #[arg(long, default_value_t = 0.1)]
        dt: f64,
        /// Episode length, s.
        #[arg(long, default_value_t = 3600.0)]
        horizon: f64,
        /// Episodes (seeds 0, 1, ...).
        #[arg(long, default_value_t = 5)]
        episodes: u64,
        /// Write the event log of the first episode.
        #[arg(long)]
        log: Option<PathBuf>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Draw the Gantt chart of an event log (`simulate --log`) as SVG or HTML.
    ///
    /// One row per module (grouped by recipe step) and per robot arm; bars
    /// for processing, finished-and-waiting (blocking), travel, pick/place.
    /// Under the chart: UPEH, utilisation and blocking time of the whole run.
    Gantt {
        /// The event log (ctool-log/1 JSON lines).
        log: PathBuf,
        /// Output: `.svg` or `.html` (self-contained); stdout (SVG) without.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Window start, s.
        #[arg(long, default_value_t = 0.0)]
        from: f64,
        /// Window end, s (default: --from + 600 s).
        #[arg(long)]
        to: Option<f64>,
        /// Width in pixels.
        #[arg(long, default_value_t = 1400.0)]
        width: f64,
    },
    /// Plot training curves of runs (runs/NAME/metrics.csv, eval.csv).
    ///
    /// Several run folders are seeds of one experiment: their mean is drawn
    /// with the spread as a band. A folder of run folders is one experiment;
    /// several such folders are compared.
    Plot {
        /// Run folders.
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Output: `.svg` or `.html`; stdout (SVG) without.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Spread over seeds: min-max or sd (mean ± one standard deviation).
        #[arg(long, value_enum, default_value_t = BandArg::MinMax)]
        band: BandArg,
        /// Rolling mean over this many updates.
        #[arg(long, default_value_t = 1)]
        smooth: usize,
    },
    /// Write a self-contained HTML report of a run folder: spec, ceiling,
    /// evaluation against the baselines, training curves, Gantt charts.
    Report {
        /// The run folder (holds spec.ctool; metrics.csv, eval.csv optional).
        run: PathBuf,
        /// Output HTML file; stdout without.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Episodes per policy.
        #[arg(long, default_value_t = 5)]
        seeds: u64,
        /// Time step, s.
        #[arg(long, default_value_t = 0.1)]
        dt: f64,
        /// Episode length, s.
        #[arg(long, default_value_t = 3600.0)]
        horizon: f64,
        /// Variation generator.
        #[arg(long, value_enum, default_value_t = RngArg::Seeded)]
        rng: RngArg,
        /// Gantt window start, s.
        #[arg(long, default_value_t = 0.0)]
        from: f64,
        /// Gantt window end, s (default: --from + 600 s).
        #[arg(long)]
        to: Option<f64>,
    },
    /// Format specs in the canonical style (comments are kept).
    ///
    /// Prints the formatted text, or rewrites the files with --write, or
    /// only reports files that are not formatted with --check (exit 1).
    Fmt {
        /// The `.ctool` files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Rewrite the files in place.
        #[arg(long, conflicts_with = "check")]
        write: bool,
        /// Only list the files that are not formatted (exit 1 if any).
        #[arg(long)]
        check: bool,
    },
}

/// Process settings for training: the kernel thread count (candle and rayon
/// read `RAYON_NUM_THREADS`; the user's own setting wins) and glibc's
/// allocator kept from returning every large tensor buffer to the kernel
/// (by default each buffer above 128 KiB is an mmap/munmap pair: a quarter
/// of the training's CPU time went to system calls).
fn tune_for_training(threads: usize) {
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        std::env::set_var("RAYON_NUM_THREADS", threads.max(1).to_string());
    }
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes allocator thresholds; it is called before
    // any other thread exists.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 1 << 30);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let color = match cli.color {
        Color::Always => true,
        Color::Never => false,
        Color::Auto => std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none(),
    };
    let width = if std::io::stderr().is_terminal() { 100 } else { 100 };
    let style = Style { color, width };
    let code = match cli.command {
        Cmd::Check { files, format, no_deadlock, suggest, trace } => {
            let args = ctoolc::deadlock::Args { skip: no_deadlock, suggest };
            cmd_check(&files, format, style, &args, trace.as_ref())
        }
        Cmd::Fmt { files, write, check } => cmd_fmt(&files, write, check, style),
        Cmd::Compile { file, emit, output } => cmd_compile(&file, emit, output.as_ref(), style),
        Cmd::Import { file, output } => cmd_import(&file, output.as_ref(), style),
        Cmd::Simulate { spec, policy, dt, horizon, seeds, seed, rng, log, format } => {
            match ctoolc::sim::load(&spec, style) {
                Err(code) => code,
                Ok(c) => {
                    let rng = match rng {
                        RngArg::Seeded => ctool_runtime::RngMode::Seeded,
                        RngArg::Reference => ctool_runtime::RngMode::Reference,
                    };
                    let o = ctoolc::sim::SimOptions {
                        policy,
                        dt,
                        horizon,
                        seeds,
                        seed,
                        rng,
                        log,
                        json: format == Format::Json,
                    };
                    ctoolc::sim::simulate(&c, &spec.display().to_string(), &o)
                }
            }
        }
        Cmd::Replay { spec, trace } => match ctoolc::sim::load(&spec, style) {
            Err(code) => code,
            Ok(c) => ctoolc::sim::replay_cmd(&c, &trace),
        },
        Cmd::Train { spec, out, config, resume, ov, threads } => {
            tune_for_training(threads);
            ctoolc::train::train(&spec, &out, config.as_deref(), &ov, resume, style)
        }
        Cmd::Eval { runs, dt, horizon, episodes, log, format } => {
            ctoolc::train::eval(&runs, dt, horizon, episodes, log.as_deref(), format == Format::Json, style)
        }
        Cmd::Gantt { log, output, from, to, width } => {
            let o = ctoolc::chart::RenderOptions { from, to, width, ..Default::default() };
            ctoolc::gantt::gantt_cmd(&log, output.as_deref(), &o)
        }
        Cmd::Plot { runs, output, band, smooth } => {
            let band = match band {
                BandArg::MinMax => ctoolc::plot::Band::MinMax,
                BandArg::Sd => ctoolc::plot::Band::Sd,
            };
            let o = ctoolc::plot::PlotOptions { band, smooth, ..Default::default() };
            ctoolc::plot::plot_cmd(&runs, output.as_deref(), &o)
        }
        Cmd::Report { run, output, seeds, dt, horizon, rng, from, to } => {
            let rng = match rng {
                RngArg::Seeded => ctool_runtime::RngMode::Seeded,
                RngArg::Reference => ctool_runtime::RngMode::Reference,
            };
            let o = ctoolc::report::ReportOptions { seeds, dt, horizon, rng, from, to, ..Default::default() };
            ctoolc::report::report_cmd(&run, output.as_deref(), &o, style)
        }
        Cmd::Bench { spec, steps, dt, format } => match ctoolc::sim::load(&spec, style) {
            Err(code) => code,
            Ok(c) => ctoolc::sim::bench(&c, steps, dt, format == Format::Json),
        },
    };
    ExitCode::from(code as u8)
}

fn read(path: &PathBuf) -> Result<String, i32> {
    std::fs::read_to_string(path).map_err(|e| {
        eprintln!("error: cannot read `{}`: {e}", path.display());
        exit::USAGE
    })
}

fn cmd_check(
    files: &[PathBuf],
    format: Format,
    style: Style,
    args: &ctoolc::deadlock::Args,
    trace: Option<&PathBuf>,
) -> i32 {
    if trace.is_some() && files.len() != 1 {
        eprintln!("error: --trace takes exactly one spec");
        return exit::USAGE;
    }
    let mut code = exit::OK;
    let mut reports = Vec::new();
    for path in files {
        let src = match read(path) {
            Ok(s) => s,
            Err(c) => return c,
        };
        let name = path.display().to_string();
        let mut out = check::check_source(&src);
        let dl = ctoolc::deadlock::run(&mut out, &src, args);
        if !out.ok() || dl.as_ref().is_some_and(|d| d.failed()) {
            code = exit::INVALID;
        }
        match format {
            Format::Json => {
                let mut v = serde_json::to_value(check::json_report(&name, &src, &out)).expect("serialisable");
                ctoolc::deadlock::add_json(&mut v, dl.as_ref());
                reports.push(v);
            }
            Format::Text => {
                if !out.diagnostics.is_empty() {
                    eprint!("{}", check::diagnostics_text(&out, &name, &src, style));
                }
                match (&out.tool, &out.compiled) {
                    (Some(t), Some(c)) => {
                        print!("{}", check::summary_text(&check::summary(t, &src), &name));
                        print!("{}", check::ceiling_text(&c.ceiling));
                        if let Some(r) = &dl {
                            print!("{}", ctoolc::deadlock::summary_text(t, r));
                            if let Some(s) = &r.suggestion {
                                print!("{}", ctoolc::deadlock::suggestion_text(s));
                            }
                            if r.failed() {
                                let n = out.diagnostics.error_count();
                                eprintln!("{name}: {n} error{}", if n == 1 { "" } else { "s" });
                            }
                        }
                    }
                    _ => {
                        let n = out.diagnostics.error_count();
                        eprintln!("{name}: {n} error{}", if n == 1 { "" } else { "s" });
                    }
                }
            }
        }
        if let Some(t) = trace {
            match dl.as_ref().and_then(|r| r.trace.as_ref()) {
                Some(tr) => {
                    if let Err(e) = std::fs::write(t, tr.to_json()) {
                        eprintln!("error: cannot write `{}`: {e}", t.display());
                        return exit::USAGE;
                    }
                }
                None => eprintln!("{name}: no counterexample; `{}` not written", t.display()),
            }
        }
    }
    if format == Format::Json {
        let text = if reports.len() == 1 {
            serde_json::to_string_pretty(&reports[0])
        } else {
            serde_json::to_string_pretty(&reports)
        };
        println!("{}", text.expect("serialisable"));
    }
    code
}

fn cmd_fmt(files: &[PathBuf], write: bool, check_only: bool, style: Style) -> i32 {
    let mut code = exit::OK;
    for path in files {
        let src = match read(path) {
            Ok(s) => s,
            Err(c) => return c,
        };
        let name = path.display().to_string();
        let file = match ctool_grammar::parse(&src) {
            Ok(f) => f,
            Err(d) => {
                eprint!("{}", ctoolc::render::render_all(&d, &name, &src, style));
                code = exit::INVALID;
                continue;
            }
        };
        let formatted = ctool_grammar::format(&file, &src);
        if check_only {
            if formatted != src {
                println!("{name}: not formatted");
                code = exit::INVALID;
            }
        } else if write {
            if formatted != src {
                if let Err(e) = std::fs::write(path, &formatted) {
                    eprintln!("error: cannot write `{name}`: {e}");
                    return exit::USAGE;
                }
            }
        } else {
            print!("{formatted}");
        }
    }
    code
}

fn cmd_compile(path: &PathBuf, emit: Option<Emit>, output: Option<&PathBuf>, style: Style) -> i32 {
    let src = match read(path) {
        Ok(s) => s,
        Err(c) => return c,
    };
    let name = path.display().to_string();
    let out = check::check_source(&src);
    if !out.diagnostics.is_empty() {
        eprint!("{}", check::diagnostics_text(&out, &name, &src, style));
    }
    let Some(c) = out.compiled else {
        let n = out.diagnostics.error_count();
        eprintln!("{name}: {n} error{}", if n == 1 { "" } else { "s" });
        return exit::INVALID;
    };
    let text = match emit {
        Some(Emit::Actions) => ctoolc::dump::actions(&c.program, &name),
        Some(Emit::Bytecode) => ctoolc::dump::bytecode(&c.program, &name),
        Some(Emit::Program) | None => c.program.to_json() + "\n",
    };
    match output {
        Some(o) => {
            if let Err(e) = std::fs::write(o, text) {
                eprintln!("error: cannot write `{}`: {e}", o.display());
                return exit::USAGE;
            }
        }
        None => print!("{text}"),
    }
    exit::OK
}

fn cmd_import(path: &PathBuf, output: Option<&PathBuf>, style: Style) -> i32 {
    let src = match read(path) {
        Ok(s) => s,
        Err(c) => return c,
    };
    let name = path.display().to_string();
    match ctool_compiler::import::import_json_file(&src, &name) {
        Ok(imported) => {
            if !imported.warnings.is_empty() {
                eprint!("{}", ctoolc::render::render_all(&imported.warnings, &name, &src, style));
            }
            match output {
                Some(o) => {
                    if let Err(e) = std::fs::write(o, &imported.text) {
                        eprintln!("error: cannot write `{}`: {e}", o.display());
                        return exit::USAGE;
                    }
                }
                None => print!("{}", imported.text),
            }
            exit::OK
        }
        Err(d) => {
            eprint!("{}", ctoolc::render::render_all(&d, &name, &src, style));
            let n = d.error_count();
            eprintln!("{name}: {n} error{}", if n == 1 { "" } else { "s" });
            exit::INVALID
        }
    }
}
