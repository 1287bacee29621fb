#!/usr/bin/env bash
# Track with the swap-aware patterns (examples/track-swap.ctool; docs/results.md,
# "Synthesised masks"): PPO from scratch (ctool's recipe, 1,000,000
# transitions, an evaluation every 10 updates) and PPO warm-started by
# cloning `lookahead`, for the training seeds in SEEDS (default 1). Run
# folders under runs/track-swap/; the two kinds ran side by side
# (KIND=scratch and KIND=bc).
set -u
. "$(dirname "$0")/lib.sh"
T=examples/track-swap.ctool
for s in ${SEEDS:-1}; do
  case ${KIND:-scratch} in
    scratch) run runs/track-swap/ppo-s$s $T --config examples/train/ppo.toml --steps 1000000 --eval-every 10 --seed $s ;;
    bc) run runs/track-swap/bc-s$s $T --config docs/results/configs/bc-lookahead.toml --eval-every 10 --seed $s ;;
  esac
done
