//! A pick or place completes: the wafer changes hands, processes start,
//! cleanings begin, finished and scrapped wafers are counted.

use super::{Env, Event, ModuleKind, Running, Slot};
use ctool_program::{Command, RobotId};

impl Env {
    /// A pick or place completes: the wafer changes hands.
    pub(super) fn complete(&mut self, r: usize, run: Running) {
        if run.command != Command::Move {
            self.handovers = self.handovers.wrapping_add(1);
        }
        let t = run.target.index();
        let mut wafer = 0;
        match run.command {
            Command::Pick => {
                let slot = if t == self.lp {
                    let id = if run.wafer != 0 { run.wafer } else { self.p.wafers - self.s.before + 1 };
                    self.s.before -= 1;
                    Slot { wafer: id, step: self.p.first_step(self.p.wafer_type(id)), scrapped: false }
                } else {
                    let slot = std::mem::take(&mut self.s.modules[t].slot);
                    self.s.modules[t].violated = false;
                    if self.info[t].kind == ModuleKind::Airlock {
                        let d = self.info[t].process * self.draw_factor(t);
                        self.s.modules[t].remaining = d;
                        if self.record {
                            self.events.push(Event::ProcessStart { module: run.target, wafer: 0, duration: d });
                        }
                    }
                    // Cleaning after every N-th wafer, after a pump-back.
                    if let Some(c) = self.info[t].clean {
                        let ms = &mut self.s.modules[t];
                        ms.since_clean += 1;
                        if ms.since_clean >= c.every {
                            ms.since_clean = 0;
                            ms.remaining += c.time;
                            if self.record {
                                self.events.push(Event::Clean { module: run.target, duration: c.time });
                            }
                        }
                    }
                    slot
                };
                wafer = slot.wafer;
                self.s.robots[r].arms[(run.arm - 1) as usize] = slot;
            }
            Command::Place => {
                let slot = std::mem::take(&mut self.s.robots[r].arms[(run.arm - 1) as usize]);
                wafer = slot.wafer;
                if t == self.lp && slot.scrapped {
                    self.s.scrapped += 1;
                    if self.record {
                        self.events.push(Event::ScrappedOut { wafer });
                    }
                } else if t == self.lp {
                    self.s.after += 1;
                    if let Some(n) = self.s.done_by_type.get_mut(self.p.step_type(slot.step)) {
                        *n += 1;
                    }
                    if self.record {
                        self.events.push(Event::WaferDone { wafer });
                    }
                } else {
                    self.s.modules[t].slot = Slot { step: slot.step + 1, ..slot };
                    let d = self.info[t].process * self.draw_factor(t);
                    self.s.modules[t].remaining = d;
                    if self.record {
                        self.events.push(Event::ProcessStart { module: run.target, wafer, duration: d });
                    }
                }
            }
            _ => {}
        }
        if run.command != Command::Move {
            self.s.robots[r].last_pick_place = Some(run.command);
            if self.s.modules[t].reserved_by == Some(RobotId::from_index(r)) {
                self.s.modules[t].reserved_by = None;
            }
        }
        if self.record {
            self.events.push(Event::Completed {
                robot: RobotId::from_index(r),
                command: run.command,
                arm: run.arm,
                target: run.target,
                wafer,
            });
        }
    }
}
