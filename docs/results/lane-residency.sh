#!/usr/bin/env bash
# PPO on the residency example (docs/results.md, "Residency limits"): the
# README's two training commands on examples/residency.ctool, training seed
# 1, run folders under runs/residency/.
set -u
. "$(dirname "$0")/lib.sh"
R=examples/residency.ctool
for s in ${SEEDS:-1}; do
  run runs/residency/p1-s$s $R --config examples/train/ppo.toml --seed $s
  run runs/residency/hour-s$s $R --config examples/train/finetune-hour.toml --init runs/residency/p1-s$s --seed $s
done
# The shipped recipe's warm start: cloning lookahead, then PPO, then phase 2.
for s in ${SEEDS:-1}; do
  run runs/residency/bc-s$s $R --config docs/results/configs/bc-lookahead.toml --seed $s
  run runs/residency/bc-hour-s$s $R --config examples/train/finetune-hour.toml --init runs/residency/bc-s$s --seed $s
done
