#!/usr/bin/env bash
# The rest of the radial runs, split in two lanes: `lane-radial-rest.sh a`
# and `lane-radial-rest.sh b` (what lane-radial.sh lists after the ablation's
# first seed; the ablation keeps two seeds per reward variant).
set -u
. "$(dirname "$0")/lib.sh"
R=examples/radial.ctool
P=examples/train/ppo.toml
case "$1" in
a)
  run runs/radial/completion-s2 $R --config docs/results/configs/completion-only.toml --seed 2
  run runs/radial/progress-s2 $R --config docs/results/configs/progress-only.toml --seed 2
  run runs/radial/paper-s1 $R --steps 800000 --eval-every 5 --seed 1
  ;;
b)
  run runs/radial/noskip-s1 $R --config $P --skip-forced false --seed 1
  run runs/radial/refobs-s1 $R --config $P --obs reference --seed 1
  ;;
esac
