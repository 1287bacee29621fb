//! Synthesised masks: the maximally permissive supervisor of a tool's
//! abstract model as a table (docs/bytecode.md, "Supervisor table";
//! docs/analysis.md §11).
//!
//! The table is keyed by the *abstract state*: one byte per module (0 =
//! empty, `k` = a wafer at recipe step `k`; the load port's byte is 0, or
//! with wafer types the position of the next wafer in the supply cycle),
//! two per robot for its arms, and one per robot for the pair rule's
//! last command (1 = pick, 2 = place; always 0 without the pair rule). The
//! runtime reads the state as it will be once every pick and place in
//! flight has completed (the *committed* state), so a decision sees the
//! effect of every decision before it.
//!
//! Modules the tool cannot tell apart form symmetry classes; a key is
//! *canonical* when the contents of each class are sorted in descending
//! order over the class's modules (ascending module index). An action on a
//! module of a class is read as the same action on the first module of the
//! class that holds the same content in the canonical key. The table lists,
//! for every canonical state in which the supervisor forbids something, the
//! (canonical) actions it forbids; every other action is allowed.
//! [`Supervisor::forbids`] is the one lookup, used by the runtime's mask VM
//! and by the compiler's deadlock model alike.

use crate::ids::ModuleId;
use serde::{Deserialize, Serialize};

/// The longest key a supervisor table may have (bytes); the compiler
/// refuses to synthesise one for a larger tool.
pub const MAX_KEY: usize = 255;

/// The supervisor table (see the module docs). In JSON the states are rows
/// of text, `"<key in hex>: <forbidden action IDs>"`, one per state.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(into = "SupervisorJson", try_from = "SupervisorJson")]
pub struct Supervisor {
    /// Bytes per key: modules + 3 per robot.
    pub key_len: u32,
    /// Symmetry classes (each ascending, more than one module).
    pub classes: Vec<Vec<ModuleId>>,
    /// Per action: `None` when its target is in no class, else the class
    /// and the action with the same robot, command and arm on each of its
    /// modules (in class order).
    pub twins: Vec<Option<Twins>>,
    /// The canonical keys of the states with forbidden actions, sorted,
    /// `key_len` bytes each, concatenated.
    pub keys: Vec<u8>,
    /// State `i` forbids `forbidden[offsets[i]..offsets[i + 1]]`.
    pub offsets: Vec<u32>,
    /// Forbidden action IDs, ascending within each state.
    pub forbidden: Vec<u32>,
    /// What the synthesis found (for reports).
    pub stats: SupervisorStats,
}

/// The images of an action on the modules of its target's class.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Twins {
    /// Index into [`Supervisor::classes`].
    pub class: u32,
    /// The action on each module of the class, in class order.
    pub actions: Vec<u32>,
}

/// What the synthesis found, in canonical states and (state, action) pairs.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SupervisorStats {
    /// States reachable when only the physical rules (and the spec's own
    /// patterns, if kept) hold.
    pub explored_states: u64,
    /// Of those, the states from which the tool can be emptied (W).
    pub live_states: u64,
    /// States of W reachable under the supervisor.
    pub reachable_states: u64,
    /// (state, action) pairs of reachable states that the supervisor forbids.
    pub forbidden_pairs: u64,
    /// Of those, the pairs only the spec's own patterns forbid (the action
    /// leads into W): the over-restriction the patterns add.
    pub pattern_pairs: u64,
}

impl Supervisor {
    /// Number of states in the table.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True when the table forbids nothing.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The key of state `i`.
    pub fn key(&self, i: usize) -> &[u8] {
        let n = self.key_len as usize;
        &self.keys[i * n..(i + 1) * n]
    }

    /// The actions forbidden in state `i`.
    pub fn forbidden_in(&self, i: usize) -> &[u32] {
        &self.forbidden[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Checks that the table fits a program of `modules` modules, `robots`
    /// robots and `actions` actions (so that no lookup can index out of it).
    pub fn validate(&self, modules: usize, robots: usize, actions: usize) -> Result<(), String> {
        if self.key_len as usize != modules + 3 * robots {
            return Err(format!("its keys have {} bytes, not {}", self.key_len, modules + 3 * robots));
        }
        if self.classes.iter().flatten().any(|m| m.index() >= modules) {
            return Err("a symmetry class names a module the program does not have".into());
        }
        if self.forbidden.iter().any(|&a| a as usize >= actions) || self.twins.len() > actions {
            return Err("it names an action the program does not have".into());
        }
        for t in self.twins.iter().flatten() {
            let ok = self.classes.get(t.class as usize).is_some_and(|c| c.len() == t.actions.len());
            if !ok || t.actions.iter().any(|&a| a as usize >= actions) {
                return Err("an action's twins do not match its class".into());
            }
        }
        Ok(())
    }

    /// Sorts the contents of every class of `key` (descending).
    pub fn canonicalise(&self, key: &mut [u8]) {
        for c in &self.classes {
            // Insertion sort: classes are short and the key is on the stack.
            for i in 1..c.len() {
                let mut j = i;
                while j > 0 && key[c[j - 1].index()] < key[c[j].index()] {
                    key.swap(c[j - 1].index(), c[j].index());
                    j -= 1;
                }
            }
        }
    }

    /// True when the supervisor forbids action `a` in the (not necessarily
    /// canonical) abstract state `raw` (`key_len` bytes). Allocation-free.
    pub fn forbids(&self, raw: &[u8], a: usize) -> bool {
        let n = self.key_len as usize;
        debug_assert_eq!(raw.len(), n);
        if self.offsets.len() < 2 || raw.len() != n || n > MAX_KEY {
            return false;
        }
        let mut buf = [0u8; MAX_KEY];
        let key = &mut buf[..n];
        key.copy_from_slice(raw);
        self.canonicalise(key);
        let image = self.image(raw, key, a);
        let (mut lo, mut hi) = (0, self.len());
        while lo < hi {
            let mid = (lo + hi) / 2;
            match self.key(mid).cmp(key) {
                std::cmp::Ordering::Less => lo = mid + 1,
                std::cmp::Ordering::Greater => hi = mid,
                std::cmp::Ordering::Equal => return self.forbidden_in(mid).binary_search(&image).is_ok(),
            }
        }
        false
    }

    /// The action that `a` is in canonical state `key` (from `raw`): the
    /// same action on the first module of the class with the content that
    /// `a`'s target has in `raw`.
    fn image(&self, raw: &[u8], key: &[u8], a: usize) -> u32 {
        let Some(Some(t)) = self.twins.get(a) else { return a as u32 };
        let class = &self.classes[t.class as usize];
        let Some(pos) = t.actions.iter().position(|&x| x as usize == a) else { return a as u32 };
        let content = raw[class[pos].index()];
        match class.iter().position(|m| key[m.index()] == content) {
            Some(i) => t.actions[i],
            None => a as u32,
        }
    }
}

/// The JSON form of a [`Supervisor`]: the states as text rows.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct SupervisorJson {
    key_len: u32,
    classes: Vec<Vec<ModuleId>>,
    twins: Vec<Option<Twins>>,
    stats: SupervisorStats,
    rows: Vec<String>,
}

impl From<Supervisor> for SupervisorJson {
    fn from(t: Supervisor) -> Self {
        let rows = (0..t.len())
            .map(|i| {
                let key: String = t.key(i).iter().map(|b| format!("{b:02x}")).collect();
                let acts: Vec<String> = t.forbidden_in(i).iter().map(u32::to_string).collect();
                format!("{key}: {}", acts.join(" "))
            })
            .collect();
        SupervisorJson { key_len: t.key_len, classes: t.classes, twins: t.twins, stats: t.stats, rows }
    }
}

impl TryFrom<SupervisorJson> for Supervisor {
    type Error = String;
    fn try_from(j: SupervisorJson) -> Result<Self, String> {
        let n = j.key_len as usize;
        if n > MAX_KEY {
            return Err(format!("supervisor key of {n} bytes, over {MAX_KEY}"));
        }
        let mut t = Supervisor {
            key_len: j.key_len,
            classes: j.classes,
            twins: j.twins,
            stats: j.stats,
            keys: Vec::with_capacity(n * j.rows.len()),
            offsets: vec![0],
            forbidden: Vec::new(),
        };
        for (i, row) in j.rows.iter().enumerate() {
            let bad = || format!("supervisor row {i} is not `<{n}-byte key in hex>: <action IDs>`");
            let (key, acts) = row.split_once(':').ok_or_else(bad)?;
            if key.len() != 2 * n {
                return Err(bad());
            }
            for k in 0..n {
                t.keys.push(u8::from_str_radix(&key[2 * k..2 * k + 2], 16).map_err(|_| bad())?);
            }
            let start = t.forbidden.len();
            for a in acts.split_whitespace() {
                t.forbidden.push(a.parse().map_err(|_| bad())?);
            }
            if !t.forbidden[start..].windows(2).all(|w| w[0] < w[1]) {
                return Err(format!("supervisor row {i}: the action IDs must ascend"));
            }
            if i > 0 && t.key(i - 1) >= t.key(i) {
                return Err(format!("supervisor row {i}: the keys must ascend"));
            }
            t.offsets.push(t.forbidden.len() as u32);
        }
        Ok(t)
    }
}
