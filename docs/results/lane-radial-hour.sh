#!/usr/bin/env bash
# The radial runs of docs/results.md's "Why radial policies are bimodal"
# (2026-12-22): phase 1 (examples/train/ppo.toml) for training seeds 1-5,
# then on the same phase-1 policy either the old phase 2
# (examples/train/finetune-dt01.toml: 1000-s episodes, best of 5 evaluation
# episodes) or phase 2 on one-hour episodes (examples/train/finetune-hour.toml: best
# of 10). Run folders under runs/r13/; a run whose log says `done:` is not
# redone. Two of these scripts' loops ran at a time on the 2-core machine.
set -u
. "$(dirname "$0")/lib.sh"
R=examples/radial.ctool
for s in ${SEEDS:-1 2 3 4 5}; do
  run runs/r13/p1-s$s $R --config examples/train/ppo.toml --seed $s
  run runs/r13/old-s$s $R --config examples/train/finetune-dt01.toml --init runs/r13/p1-s$s --seed $s
  run runs/r13/hour-s$s $R --config examples/train/finetune-hour.toml --init runs/r13/p1-s$s --seed $s
done
# The longer discount horizon, on the seed whose phase 2 stayed bimodal.
run runs/r13/g999-s5 $R --config docs/results/configs/finetune-hour-g999.toml --init runs/r13/p1-s5 --seed 5
# An entropy bonus, on the same seed.
run runs/r13/ent-s5 $R --config docs/results/configs/finetune-hour-ent.toml --init runs/r13/p1-s5 --seed 5
# GAE λ per simulated second (gae_lambda_unit = "discount"), every seed.
for s in ${SEEDS:-1 2 3 4 5}; do
  run runs/r13/lambda-s$s $R --config docs/results/configs/finetune-hour-lambda.toml --init runs/r13/p1-s$s --seed $s
done
# Phase 2 on one-hour episodes three times as long, on the seeds that locked.
for s in 5 2; do
  run runs/r13/long-s$s $R --config docs/results/configs/finetune-hour-long.toml --init runs/r13/p1-s$s --seed $s
done
