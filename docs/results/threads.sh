#!/bin/sh
# Training throughput on one thread and on two (issue 13, "both cores in
# training"): the same run (the recipe's network, shards = 2, no
# evaluation) trained with --threads 1 and --threads 2, interleaved, each
# twice; the transitions per second of rollouts and updates (metrics.csv's
# wall_s: the spec's compilation and the checkpoints excluded), and the
# check that both thread counts give the same weights.
# Usage: sh docs/results/threads.sh [OUT] (default /tmp/ctool-threads)
set -eu
B=target/release/ctoolc
OUT=${1:-/tmp/ctool-threads}
cargo build --release -p ctoolc >/dev/null
mkdir -p "$OUT"
for tool in radial track; do
  steps=61440; [ $tool = track ] && steps=30720
  printf 'total_steps = %s\neval_every = 0\nshards = 2\n' $steps > "$OUT/$tool.toml"
  for rep in 1 2; do
    for t in 1 2; do
      d="$OUT/$tool-t$t-$rep"; rm -rf "$d"
      $B train examples/$tool.ctool --config "$OUT/$tool.toml" --out "$d" --threads $t >/dev/null 2>&1
      tail -1 "$d/metrics.csv" | awk -F, -v tool=$tool -v t=$t -v rep=$rep \
        '{ printf "%s threads %s run %s: %d transitions in %.2f s, %.0f transitions/s\n", tool, t, rep, $1, $11, $1 / $11 }'
    done
    cmp -s "$OUT/$tool-t1-$rep/best.safetensors" "$OUT/$tool-t2-$rep/best.safetensors" \
      && echo "$tool run $rep: the same weights at 1 and 2 threads" \
      || { echo "$tool run $rep: the weights differ between 1 and 2 threads"; exit 1; }
  done
done
