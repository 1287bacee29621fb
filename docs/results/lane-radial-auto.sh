#!/usr/bin/env bash
# Radial with synthesised masks (docs/results.md, "Synthesised masks",
# 2026-12-24): the README's two commands with `--masks auto`, phase 1
# (examples/train/ppo.toml) then phase 2 on one-hour episodes
# (examples/train/finetune-hour.toml), for training seeds given in SEEDS
# (default 1-5). Run folders under runs/auto/; two of these loops ran at a
# time on the 2-core machine (SEEDS="1 3 5" and SEEDS="2 4").
set -u
. "$(dirname "$0")/lib.sh"
R=examples/radial.ctool
for s in ${SEEDS:-1 2 3 4 5}; do
  run runs/auto/p1-s$s $R --masks auto --config examples/train/ppo.toml --seed $s
  run runs/auto/hour-s$s $R --masks auto --config examples/train/finetune-hour.toml --init runs/auto/p1-s$s --seed $s
done
