#!/usr/bin/env bash
# Copies the metrics of every finished run under runs/{radial,track,track-paper}
# into docs/results/<tool>/<run>.{metrics,eval}.csv (the checkpoints stay out).
set -eu
for tool in radial track track-paper; do
  for d in runs/$tool/*/; do
    [ -f "$d/eval.csv" ] || continue
    name=$(basename "$d")
    grep -q "^done:" "runs/$tool/$name.log" 2>/dev/null || continue
    mkdir -p "docs/results/$tool"
    cp "$d/metrics.csv" "docs/results/$tool/$name.metrics.csv"
    cp "$d/eval.csv" "docs/results/$tool/$name.eval.csv"
    cp "$d/config.toml" "docs/results/$tool/$name.config.toml"
  done
done
