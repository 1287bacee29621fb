#!/usr/bin/env bash
# Radial with synthesised masks, PPO warm-started by cloning `lookahead`
# (docs/results/configs/bc-lookahead.toml, then phase 2 on one-hour episodes),
# for the training seeds in SEEDS (default 1 2): candidates for the shipped
# radial policy (docs/results.md, "Synthesised masks").
set -u
. "$(dirname "$0")/lib.sh"
R=examples/radial.ctool
for s in ${SEEDS:-1 2}; do
  run runs/auto/bc-s$s $R --masks auto --config docs/results/configs/bc-lookahead.toml --seed $s
  run runs/auto/bc-hour-s$s $R --masks auto --config examples/train/finetune-hour.toml --init runs/auto/bc-s$s --seed $s
done
