#!/usr/bin/env python3
# Usage: python3 docs/results/radial-chamber2.py LOG.jsonl...  (logs of
# `ctoolc simulate examples/radial.ctool --log`)
#
# How full a schedule keeps radial's bottleneck: for each Chamber2 module,
# the share of the time from its first place (start of the handling) to the
# end of the episode during which it is occupied by a process (cut at the
# horizon) or by the place and pick handlings of its wafers, and the mean of
# the episode's Chamber2 draws.
import collections
import json
import sys

for f in sys.argv[1:]:
    lines = [json.loads(l) for l in open(f)]
    head = lines[0]
    horizon, h = head["horizon"], head["handling"]
    runs = collections.defaultdict(list)
    for d in lines[1:]:
        m = str(d.get("module", ""))
        if d.get("ev") == "process" and m.startswith("Chamber2") and d.get("wafer") is not None:
            runs[m].append((d["t"], d["duration"]))
    done = sum(1 for d in lines if d.get("ev") == "done")
    parts, draws = [], []
    for m, v in sorted(runs.items()):
        start = v[0][0] - h
        occupied = sum(min(x, horizon - t) for t, x in v) + 2 * h * len(v)
        parts.append("%s from %.0f s: %.1f %%" % (m, start, 100 * occupied / (horizon - start)))
        draws += [x for _, x in v]
    print("%s (%s): %d wafers; Chamber2 mean draw %.2f s; occupied %s"
          % (f.split("/")[-1], head["policy"], done, sum(draws) / len(draws), ", ".join(parts)))
