//! `ctoolc`: the ctool command line. Parses the arguments, runs one command
//! ([`ctoolc::cmd`]) and prints its error, if any, in one place.

use clap::{Parser, Subcommand, ValueEnum};
use ctoolc::cmd::{self, Ctx};
use ctoolc::render::Style;
use std::io::IsTerminal;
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

#[derive(Subcommand)]
enum Cmd {
    Check(cmd::check::Args),
    Compile(cmd::compile::Args),
    Import(cmd::import::Args),
    Simulate(cmd::simulate::Args),
    Replay(cmd::replay::Args),
    Bench(cmd::bench::Args),
    Train(cmd::train::Args),
    Eval(cmd::eval::Args),
    Suite(cmd::suite::Args),
    Gantt(cmd::gantt::Args),
    Plot(cmd::plot::Args),
    Report(cmd::report::Args),
    Fmt(cmd::fmt::Args),
    Lsp(cmd::lsp::Args),
}

/// Process settings for training: candle's kernels on one thread (candle
/// reads `RAYON_NUM_THREADS`; the user's own setting wins), since `--threads`
/// runs the trainer's shards on a pool of its own; and glibc's
/// allocator kept from returning every large tensor buffer to the kernel
/// (by default each buffer above 128 KiB is an mmap/munmap pair: a quarter
/// of the training's CPU time went to system calls).
fn tune_for_training() {
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        std::env::set_var("RAYON_NUM_THREADS", "1");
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
    let ctx = Ctx { style: Style { color, width: 100 } };
    let result = match cli.command {
        Cmd::Check(a) => cmd::check::run(a, &ctx),
        Cmd::Compile(a) => cmd::compile::run(a, &ctx),
        Cmd::Import(a) => cmd::import::run(a, &ctx),
        Cmd::Simulate(a) => cmd::simulate::run(a, &ctx),
        Cmd::Replay(a) => cmd::replay::run(a, &ctx),
        Cmd::Bench(a) => cmd::bench::run(a, &ctx),
        Cmd::Train(a) => {
            tune_for_training();
            cmd::train::run(a, &ctx)
        }
        Cmd::Eval(a) => cmd::eval::run(a, &ctx),
        Cmd::Suite(a) => cmd::suite::run(a, &ctx),
        Cmd::Gantt(a) => cmd::gantt::run(a, &ctx),
        Cmd::Plot(a) => cmd::plot::run(a, &ctx),
        Cmd::Report(a) => cmd::report::run(a, &ctx),
        Cmd::Fmt(a) => cmd::fmt::run(a, &ctx),
        Cmd::Lsp(a) => cmd::lsp::run(a, &ctx),
    };
    result.unwrap_or_else(|e| {
        e.print();
        e.exit_code()
    })
}
