#!/usr/bin/env bash
# PPO on suite tools (docs/results.md, "Benchmark suite"): the README's two
# training commands (examples/train/ppo.toml, then
# examples/train/finetune-hour.toml from its best policy), training seed 1,
# for the tools given in TOOLS. Run folders under runs/suite/; two of these
# loops ran at a time on the 2-core machine. The phase-2 folders were copied
# to suite/policies/NAME (without checkpoints/) for `ctoolc suite`.
set -u
. "$(dirname "$0")/lib.sh"
for t in ${TOOLS:-loadlock-dual single-8 clusters-2 dual-loadlocks reentrant-single}; do
  run runs/suite/$t-p1 suite/$t.ctool --config examples/train/ppo.toml --seed 1
  run runs/suite/$t suite/$t.ctool --config examples/train/finetune-hour.toml --init runs/suite/$t-p1 --seed 1
done
