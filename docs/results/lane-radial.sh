#!/usr/bin/env bash
# The radial runs of docs/results.md, one after another (one core).
set -u
C=./target/release/ctoolc
run() { local out=$1; shift; grep -q "^done:" "$out.log" 2>/dev/null && return; rm -rf "$out"; "$C" train "$@" --out "$out" > "$out.log" 2>&1; }
mkdir -p runs/main runs/abl runs/cmp
for s in 2 3 4 5; do run runs/main/radial-s$s examples/radial.ctool --config examples/train/ppo.toml --seed $s; done
for s in 1 2 3; do
  run runs/abl/completion-s$s examples/radial.ctool --config docs/results/configs/completion-only.toml --seed $s
  run runs/abl/progress-s$s examples/radial.ctool --config docs/results/configs/progress-only.toml --seed $s
done
for s in 1 2; do
  run runs/cmp/noskip-s$s examples/radial.ctool --config examples/train/ppo.toml --skip-forced false --seed $s
  run runs/cmp/refobs-s$s examples/radial.ctool --config examples/train/ppo.toml --obs reference --seed $s
done
