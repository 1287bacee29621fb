//! Flags shared by several commands: output format, generator, and the
//! episode protocol (`--dt --horizon --episodes --seed --rng`) whose
//! defaults come from the spec's `run` block (or a run's own evaluation
//! protocol), with the paper's protocol as the fallback.

use crate::error::CliError;
use clap::ValueEnum;
use ctool_runtime::{Protocol, RngMode};
use std::fmt::Write as _;

/// Output format.
#[derive(Clone, Copy, Debug, Default, ValueEnum, PartialEq, Eq)]
pub enum Format {
    /// For people.
    #[default]
    Text,
    /// For scripts.
    Json,
}

/// Variation generator.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum RngArg {
    /// xoshiro256++ seeded by the episode seed (default).
    Seeded,
    /// CPython's random seeded with 42 at every reset, as the reference.
    Reference,
}

impl From<RngArg> for RngMode {
    fn from(r: RngArg) -> RngMode {
        match r {
            RngArg::Seeded => RngMode::Seeded,
            RngArg::Reference => RngMode::Reference,
        }
    }
}

/// Which masks the spec's program uses (`--masks`).
#[derive(Clone, Copy, Debug, Default, ValueEnum, PartialEq, Eq)]
pub enum MasksArg {
    /// The masks the spec declares: its deadlock patterns, or the
    /// synthesised ones where it says `deadlock auto`.
    #[default]
    Spec,
    /// Synthesised masks (the maximally permissive proved-safe supervisor,
    /// docs/analysis.md section 11) in place of the spec's patterns, as if
    /// the spec said `deadlock auto` and had no patterns.
    Auto,
}

impl From<MasksArg> for ctool_compiler::Masks {
    fn from(m: MasksArg) -> Self {
        match m {
            MasksArg::Spec => ctool_compiler::Masks::Spec,
            MasksArg::Auto => ctool_compiler::Masks::Auto,
        }
    }
}

/// The episodes to run: one protocol for `simulate`, `eval`, `report` and
/// (time step only) `bench`.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct EpisodeArgs {
    /// Time step, s (0 = event-driven) [default: the spec's `run` block, or 0.1]
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Episode length, s [default: the spec's `run` block, or 3600]
    #[arg(long, allow_negative_numbers = true)]
    pub horizon: Option<f64>,
    /// Number of episodes, seeds --seed, --seed + 1, ... [default: 5]
    #[arg(long, alias = "seeds")]
    pub episodes: Option<u64>,
    /// First seed [default: 0]
    #[arg(long)]
    pub seed: Option<u64>,
    /// Variation generator [default: seeded]
    #[arg(long, value_enum)]
    pub rng: Option<RngArg>,
    /// Run even when an episode would take more than 100 million sub-steps.
    #[arg(long)]
    pub force: bool,
}

/// Sub-steps of one episode above which a run needs `--force`: about a
/// minute or more of simulation (a tiny `--dt` by mistake runs for hours).
pub const MAX_SUBSTEPS_WITHOUT_FORCE: u64 = 100_000_000;

/// Where the default time step and horizon come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Defaults {
    /// The spec's `run` block (each value when it was written there).
    Spec {
        /// The block's time step, when written.
        dt: Option<f64>,
        /// The block's horizon, when written.
        horizon: Option<f64>,
    },
    /// A trained run's own evaluation protocol (the one that selected its
    /// policy): `eval_dt`, `eval_horizon` of its configuration.
    Run {
        /// Its time step.
        dt: f64,
        /// Its horizon.
        horizon: f64,
    },
}

/// A resolved protocol and a sentence saying where each value came from.
#[derive(Clone, Debug)]
pub struct Resolved {
    /// The protocol.
    pub protocol: Protocol,
    /// E.g. `dt 0.1 s, horizon 3600 s (paper protocol), 5 episodes (seeds 0..4), seeded generator`.
    pub header: String,
}

fn source_name(d: &Defaults) -> &'static str {
    match d {
        Defaults::Spec { .. } => "the spec's run block",
        Defaults::Run { .. } => "the run's evaluation protocol",
    }
}

impl EpisodeArgs {
    /// The protocol: flags first, then `defaults`, then the paper's protocol.
    pub fn resolve(&self, defaults: Defaults) -> Result<Resolved, CliError> {
        let paper = Protocol::PAPER;
        let (d_dt, d_h) = match defaults {
            Defaults::Spec { dt, horizon } => (dt, horizon),
            Defaults::Run { dt, horizon } => (Some(dt), Some(horizon)),
        };
        let pick = |flag: Option<f64>, default: Option<f64>, paper: f64| match (flag, default) {
            (Some(v), _) => (v, "--flag"),
            (None, Some(v)) => (v, source_name(&defaults)),
            (None, None) => (paper, "paper protocol"),
        };
        let (dt, dt_src) = pick(self.dt, d_dt, paper.dt);
        let (horizon, h_src) = pick(self.horizon, d_h, paper.horizon);
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(CliError::Usage(format!("--dt must be a time step >= 0 s (0 = event-driven), not {dt}")));
        }
        if !(horizon.is_finite() && horizon > 0.0) {
            return Err(CliError::Usage(format!("--horizon must be an episode length > 0 s, not {horizon}")));
        }
        let episodes = self.episodes.unwrap_or(paper.episodes);
        if episodes == 0 {
            return Err(CliError::Usage("--episodes must be at least 1".into()));
        }
        let first_seed = self.seed.unwrap_or(paper.first_seed);
        let rng = self.rng.map_or(paper.rng, RngMode::from);
        let protocol = Protocol { dt, horizon, episodes, first_seed, rng };
        let mut header = String::new();
        let from = |s: &str| if s == "--flag" { String::new() } else { format!(" ({s})") };
        if dt_src == h_src {
            let _ = write!(header, "dt {dt} s, horizon {horizon} s{}", from(dt_src));
        } else {
            let _ = write!(header, "dt {dt} s{}, horizon {horizon} s{}", from(dt_src), from(h_src));
        }
        let last = first_seed.saturating_add(episodes - 1);
        let _ = write!(
            header,
            ", {episodes} episode{} (seed{} {first_seed}{}), {} generator",
            if episodes == 1 { "" } else { "s" },
            if episodes == 1 { "" } else { "s" },
            if episodes == 1 { String::new() } else { format!("..{last}") },
            match rng {
                RngMode::Seeded => "seeded",
                RngMode::Reference => "reference",
            }
        );
        Ok(Resolved { protocol, header })
    }

    /// Refuses a protocol whose episodes would take more than
    /// [`MAX_SUBSTEPS_WITHOUT_FORCE`] sub-steps each, unless `--force`.
    pub fn check_cost(&self, protocol: &Protocol, program: &ctool_compiler::Program) -> Result<(), CliError> {
        // Saturating: a dt of 1e-300 must not overflow the estimate.
        let rounds = (protocol.horizon / protocol.dt.max(f64::MIN_POSITIVE)).ceil();
        let per_episode = rounds * program.robots.len() as f64;
        if protocol.dt > 0.0 && per_episode > MAX_SUBSTEPS_WITHOUT_FORCE as f64 && !self.force {
            return Err(CliError::Usage(format!(
                "an episode of {} s at dt {} s is {:.3e} sub-steps ({} robots); that is more than {:e}: \
                 use a larger --dt, a shorter --horizon, or --force to run it anyway",
                protocol.horizon,
                protocol.dt,
                per_episode,
                program.robots.len(),
                MAX_SUBSTEPS_WITHOUT_FORCE as f64
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_then_spec_then_paper() {
        let a = EpisodeArgs::default();
        let r = a.resolve(Defaults::Spec { dt: None, horizon: None }).unwrap();
        assert_eq!(r.protocol, Protocol::PAPER);
        assert_eq!(r.header, "dt 0.1 s, horizon 3600 s (paper protocol), 5 episodes (seeds 0..4), seeded generator");
        let r = a.resolve(Defaults::Spec { dt: Some(1.0), horizon: Some(1000.0) }).unwrap();
        assert_eq!((r.protocol.dt, r.protocol.horizon), (1.0, 1000.0));
        assert!(r.header.starts_with("dt 1 s, horizon 1000 s (the spec's run block)"), "{}", r.header);
        let b = EpisodeArgs { dt: Some(0.5), episodes: Some(1), ..Default::default() };
        let r = b.resolve(Defaults::Run { dt: 0.1, horizon: 3600.0 }).unwrap();
        assert_eq!((r.protocol.dt, r.protocol.horizon, r.protocol.episodes), (0.5, 3600.0, 1));
        assert_eq!(
            r.header,
            "dt 0.5 s, horizon 3600 s (the run's evaluation protocol), 1 episode (seed 0), seeded generator"
        );
    }

    #[test]
    fn bad_values_are_usage_errors() {
        for a in [
            EpisodeArgs { dt: Some(-1.0), ..Default::default() },
            EpisodeArgs { horizon: Some(0.0), ..Default::default() },
            EpisodeArgs { episodes: Some(0), ..Default::default() },
            EpisodeArgs { dt: Some(f64::NAN), ..Default::default() },
        ] {
            assert!(matches!(a.resolve(Defaults::Spec { dt: None, horizon: None }), Err(CliError::Usage(_))));
        }
    }
}
