#!/usr/bin/env bash
# The track training runs of docs/results.md, one after another (one core).
set -u
C=./target/release/ctoolc
run() {
  local out=$1; shift
  grep -q "^done:" "$out.log" 2>/dev/null && return
  rm -rf "$out"; mkdir -p "$(dirname "$out")"
  "$C" train "$@" --out "$out" > "$out.log" 2>&1
}
P=examples/train/ppo.toml
for s in 1 2 3; do
  run runs/track/ppo-s$s examples/track.ctool --config $P --steps 1000000 --eval-every 10 --seed $s
  run runs/track-paper/ppo-s$s examples/track-paper.ctool --config $P --steps 1000000 --eval-every 10 --seed $s
done
