#!/usr/bin/env bash
# The radial training runs of docs/results.md, one after another (one core
# each; run beside lane-track.sh on a 2-core machine). Every run folder goes
# under runs/; a finished run (its log has a `done:` line) is not redone.
set -u
. "$(dirname "$0")/lib.sh"
R=examples/radial.ctool
P=examples/train/ppo.toml
# Table IX: ctool's recipe, five training seeds.
for s in 1 2 3 4 5; do run runs/radial/ppo-s$s $R --config $P --seed $s; done
# Table X: the reward terms, three seeds each (both terms = the runs above).
for s in 1 2 3; do
  run runs/radial/completion-s$s $R --config docs/results/configs/completion-only.toml --seed $s
  run runs/radial/progress-s$s $R --config docs/results/configs/progress-only.toml --seed $s
done
# Design choices, one seed each: forced decisions stored; the reference
# observation layout; the paper's Table VIII as it is (lr 5e-5 constant,
# reference layout; 800,000 of its 3,000,000 transitions).
run runs/radial/noskip-s1 $R --config $P --skip-forced false --seed 1
run runs/radial/refobs-s1 $R --config $P --obs reference --seed 1
run runs/radial/paper-s1 $R --steps 800000 --eval-every 5 --seed 1
# The reference's own deadlock patterns (the tool can deadlock: docs/analysis.md).
run runs/radial/refpatterns-s1 tests/fixtures/deadlock/radial-reference.ctool --config $P --seed 1
