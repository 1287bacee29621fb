//! The one catalogue of the policies that have a name: the baselines and the
//! rollout planner. Every command and the Python package choose a policy
//! through it ([`resolve`], [`check_name`], [`baselines`]); a new policy is
//! one [`Entry`] here and its own file (docs/architecture.md, "How to add a
//! policy"). Run folders (trained policies) are resolved by the trainer.

use super::cyclic::{Cyclic, CyclicOptions};
use super::planner::{Rollout, RolloutOptions};
use super::{Greedy, Lookahead, PaperTrack, Policy, RandomPolicy};
use ctool_program::Program;

/// What an entry is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A baseline: cheap, evaluated by default (`simulate`'s list, `report`,
    /// the tests' every-baseline checks).
    Baseline,
    /// A planner: costs far more, run only when named.
    Planner,
}

/// One named policy.
#[derive(Clone, Copy)]
pub struct Entry {
    /// Its name: `NAME`, or `NAME:OPTIONS` for an entry that takes options.
    pub name: &'static str,
    /// One line for people.
    pub description: &'static str,
    /// Baseline or planner.
    pub kind: Kind,
    /// `ctoolc eval` shows it beside a trained policy.
    pub compare: bool,
    /// Checks the options of a full name (`rollout:h=60`) before any
    /// program is at hand; `seed` is the one the policy will get.
    pub options: fn(&str, u64) -> Result<(), String>,
    /// Whether it can schedule a program; `Err` says why not.
    pub fits: fn(&Program) -> Result<(), String>,
    /// The policy for a program (the full name, options checked).
    pub make: fn(&str, &Program, u64) -> Box<dyn Policy>,
}

fn no_options(name: &str, _seed: u64) -> Result<(), String> {
    if name.contains(':') {
        return Err("takes no options".into());
    }
    Ok(())
}

fn fits_any(_: &Program) -> Result<(), String> {
    Ok(())
}

fn rollout_options(name: &str, seed: u64) -> Result<(), String> {
    RolloutOptions::parse(name, seed).map(|_| ()).map_err(|e| e.to_string())
}

fn make_rollout(name: &str, p: &Program, seed: u64) -> Box<dyn Policy> {
    let o = RolloutOptions::parse(name, seed).expect("options checked by the catalogue");
    Box::new(Rollout::new(p, o))
}

fn cyclic_options(name: &str, seed: u64) -> Result<(), String> {
    CyclicOptions::parse(name, seed).map(|_| ())
}

fn make_cyclic(name: &str, p: &Program, seed: u64) -> Box<dyn Policy> {
    let o = CyclicOptions::parse(name, seed).expect("options checked by the catalogue");
    Box::new(Cyclic::new(p, o))
}

/// Every named policy, in the order lists show them.
pub const CATALOGUE: &[Entry] = &[
    Entry {
        name: "random",
        description: "uniform over the valid actions, seeded",
        kind: Kind::Baseline,
        compare: false,
        options: no_options,
        fits: fits_any,
        make: |_, _, seed| Box::new(RandomPolicy::new(seed)),
    },
    Entry {
        name: "greedy",
        description: "place first, then the most downstream deliverable pick, nearest on ties; no moves",
        kind: Kind::Baseline,
        compare: true,
        options: no_options,
        fits: fits_any,
        make: |_, p, _| Box::new(Greedy::new(p)),
    },
    Entry {
        name: "lookahead",
        description: "greedy plus pre-positioning at the module that finishes first",
        kind: Kind::Baseline,
        compare: true,
        options: no_options,
        fits: fits_any,
        make: |_, p, _| Box::new(Lookahead::new(p)),
    },
    Entry {
        name: "paper-track",
        description: "the reference's Env B rule set (three or more robots in track roles)",
        kind: Kind::Baseline,
        compare: true,
        options: no_options,
        fits: PaperTrack::fits,
        make: |_, p, _| Box::new(PaperTrack::new(p)),
    },
    Entry {
        name: "rollout",
        description: "rollout planner over a base policy: \
                      rollout:base=greedy|lookahead,h=SECONDS,n=SAMPLES,w=WEIGHT,seed=SEED,moves=on|off",
        kind: Kind::Planner,
        compare: false,
        options: rollout_options,
        fits: fits_any,
        make: make_rollout,
    },
    Entry {
        name: "cyclic",
        description: "the best cyclic order of each single-arm robot's transfers, chosen by simulation: \
                      cyclic:h=SECONDS,seed=SEED",
        kind: Kind::Planner,
        compare: false,
        options: cyclic_options,
        fits: super::cyclic::fits,
        make: make_cyclic,
    },
];

/// Why a name gives no policy for a program.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PolicyError {
    /// No entry has this name.
    #[error("unknown policy `{name}`; policies: {known}")]
    Unknown {
        /// The name asked for.
        name: String,
        /// Every name of the catalogue, comma-separated.
        known: String,
    },
    /// The entry refuses the options of the name.
    #[error("`{name}`: {why}")]
    Options {
        /// The full name.
        name: String,
        /// What is wrong with them.
        why: String,
    },
    /// The policy cannot schedule the program.
    #[error("`{name}` does not fit `{tool}`: {why}")]
    DoesNotFit {
        /// The full name.
        name: String,
        /// The program's tool.
        tool: String,
        /// Why not.
        why: String,
    },
}

/// The entry of `name` in `catalogue`: `NAME` or `NAME:OPTIONS`.
pub fn entry_in<'a>(catalogue: &'a [Entry], name: &str) -> Option<&'a Entry> {
    let base = name.split(':').next().unwrap_or_default();
    catalogue.iter().find(|e| e.name == base)
}

/// The entry of `name` with its options checked, in `catalogue`.
pub fn check_name_in<'a>(catalogue: &'a [Entry], name: &str, seed: u64) -> Result<&'a Entry, PolicyError> {
    let e = entry_in(catalogue, name).ok_or_else(|| PolicyError::Unknown {
        name: name.to_string(),
        known: catalogue.iter().map(|e| e.name).collect::<Vec<_>>().join(", "),
    })?;
    (e.options)(name, seed).map_err(|why| PolicyError::Options { name: name.to_string(), why })?;
    Ok(e)
}

/// The policy `name` for `program`, from `catalogue`: known, its options
/// valid, and fit for the program.
pub fn resolve_in(
    catalogue: &[Entry],
    name: &str,
    program: &Program,
    seed: u64,
) -> Result<Box<dyn Policy>, PolicyError> {
    let e = check_name_in(catalogue, name, seed)?;
    (e.fits)(program).map_err(|why| PolicyError::DoesNotFit {
        name: name.to_string(),
        tool: program.tool.clone(),
        why,
    })?;
    Ok((e.make)(name, program, seed))
}

/// [`check_name_in`] on the [`CATALOGUE`]: the entry of `name`, before any
/// program is at hand.
pub fn check_name(name: &str, seed: u64) -> Result<&'static Entry, PolicyError> {
    check_name_in(CATALOGUE, name, seed)
}

/// [`resolve_in`] on the [`CATALOGUE`]: the one way to get a named policy.
pub fn resolve(name: &str, program: &Program, seed: u64) -> Result<Box<dyn Policy>, PolicyError> {
    resolve_in(CATALOGUE, name, program, seed)
}

/// The baselines of the [`CATALOGUE`], in order.
pub fn baselines() -> impl Iterator<Item = &'static Entry> {
    CATALOGUE.iter().filter(|e| e.kind == Kind::Baseline)
}
