#!/usr/bin/env bash
# PPO on the cleaning example (docs/results.md, "Cleaning"): from
# scratch with the README's two training commands, and the shipped recipe's
# warm start (cloning lookahead, then PPO, then phase 2); training seed 1,
# run folders under runs/cleaning/.
set -u
. "$(dirname "$0")/lib.sh"
R=examples/cleaning.ctool
for s in ${SEEDS:-1}; do
  run runs/cleaning/bc-s$s $R --config docs/results/configs/bc-lookahead.toml --seed $s
  run runs/cleaning/bc-hour-s$s $R --config examples/train/finetune-hour.toml --init runs/cleaning/bc-s$s --seed $s
  run runs/cleaning/p1-s$s $R --config examples/train/ppo.toml --seed $s
  run runs/cleaning/hour-s$s $R --config examples/train/finetune-hour.toml --init runs/cleaning/p1-s$s --seed $s
done
