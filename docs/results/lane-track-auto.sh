#!/usr/bin/env bash
# Track with the compositional masks of `--masks auto` (docs/analysis.md §11;
# docs/results.md, "Training on the track with compositional masks"): PPO
# from scratch, ctool's recipe with 2,000,000 transitions and an evaluation
# every 10 updates, for the training seeds in SEEDS (default 1), two at a
# time. Run folders under runs/track-auto/.
set -u
. "$(dirname "$0")/lib.sh"
T=examples/track.ctool
for s in ${SEEDS:-1}; do
  run runs/track-auto/ppo-s$s $T --masks auto --config examples/train/ppo.toml --steps 2000000 --eval-every 10 --threads 1 --seed $s &
done
wait
