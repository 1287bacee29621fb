#!/usr/bin/env bash
# The track training runs of docs/results.md, one after another (one core).
set -u
. "$(dirname "$0")/lib.sh"
P=examples/train/ppo.toml
for s in 1 2 3; do
  run runs/track/ppo-s$s examples/track.ctool --config $P --steps 1000000 --eval-every 10 --seed $s
  run runs/track-paper/ppo-s$s examples/track-paper.ctool --config $P --steps 1000000 --eval-every 10 --seed $s
done
