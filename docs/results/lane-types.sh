#!/usr/bin/env bash
# PPO on the two-type example (docs/results.md, "Wafer types"): from
# scratch with the README's two training commands, and the shipped recipe's
# warm start (cloning lookahead, then PPO, then phase 2); training seed 1,
# run folders under runs/types/.
set -u
. "$(dirname "$0")/lib.sh"
R=examples/types.ctool
for s in ${SEEDS:-1}; do
  run runs/types/bc-s$s $R --config docs/results/configs/bc-lookahead.toml --seed $s
  run runs/types/bc-hour-s$s $R --config examples/train/finetune-hour.toml --init runs/types/bc-s$s --seed $s
  run runs/types/p1-s$s $R --config examples/train/ppo.toml --seed $s
  run runs/types/hour-s$s $R --config examples/train/finetune-hour.toml --init runs/types/p1-s$s --seed $s
done
