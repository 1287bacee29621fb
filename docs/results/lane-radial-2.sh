#!/usr/bin/env bash
# Radial, second lane: phase 2 (fine-tuning at dt 0.1 s) of the five
# from-scratch runs, then PPO warm-started by behaviour cloning, five seeds.
set -u
. "$(dirname "$0")/lib.sh"
R=examples/radial.ctool
for s in 1 2 3 4 5; do
  while ! grep -q "^done:" runs/radial/ppo-s$s.log 2>/dev/null; do sleep 5; done
  run runs/radial/ppo-ft-s$s $R --config examples/train/finetune-dt01.toml --init runs/radial/ppo-s$s --seed $s
done
for s in 1 2 3 4 5; do run runs/radial/bc-s$s $R --config docs/results/configs/bc-lookahead.toml --seed $s; done
