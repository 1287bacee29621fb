//! The initial fill of an episode: `start full` and the reference's random
//! initial states.

use super::{Env, Noise, Slot};
use ctool_program::ModuleId;

impl Env {
    /// The initial fill of `start full` (semantics §3.4): modules grouped by
    /// their first step, steps in descending order, each gets the next
    /// load-port wafer as a finished wafer of that step.
    pub(super) fn fill(&mut self) {
        if let Noise::Py(py) = &mut self.noise {
            // The reference picks its initial-state sample with
            // `random.choice` from a one-element list.
            py.skip_choice_of_one();
        }
        let k_max = self.p.recipe.len() as u32;
        for k in (1..=k_max).rev() {
            for m in 0..self.info.len() {
                if m == self.lp || self.p.modules[m].steps.first() != Some(&k) || self.s.before == 0 {
                    continue;
                }
                let wafer = self.p.wafers - self.s.before + 1;
                self.s.before -= 1;
                self.s.modules[m].slot = Slot { wafer, step: k, scrapped: false };
                let _ = self.draw_factor(m); // drawn, then the fill forces the time to 0
                self.s.modules[m].remaining = 0.0;
            }
        }
    }

    /// Random initial states (semantics §11.3, seeded generator only): two
    /// distinct modules of every even step (the last step excluded) get a
    /// finished wafer, steps in descending order.
    pub(super) fn random_fill(&mut self) {
        let k_max = self.p.recipe.len();
        let lp = self.p.loadport;
        let mut k = if k_max.is_multiple_of(2) { k_max - 2 } else { k_max - 1 };
        while k >= 2 {
            let group: Vec<ModuleId> = self.p.recipe[k - 1].iter().copied().filter(|&m| m != lp).collect();
            let n = group.len() as u64;
            let first = (self.noise_u64() % n) as usize;
            let mut second = (self.noise_u64() % (n - 1)) as usize;
            if second >= first {
                second += 1;
            }
            let mut chosen = [group[first].index(), group[second].index()];
            chosen.sort_unstable();
            for m in chosen {
                if self.s.before == 0 {
                    break;
                }
                let wafer = self.p.wafers - self.s.before + 1;
                self.s.before -= 1;
                self.s.modules[m].slot = Slot { wafer, step: k as u32, scrapped: false };
            }
            k -= 2;
        }
    }
}
