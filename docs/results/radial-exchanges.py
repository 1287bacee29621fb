#!/usr/bin/env python3
# Usage: python3 docs/results/radial-exchanges.py LOG.jsonl...  (logs of
# `ctoolc simulate examples/radial.ctool --log`)
#
# For each exchange at a Chamber2 module of radial: what the VTM's other arm
# holds when it starts to pick the finished wafer (a Chamber1 wafer: it swaps
# at the bottleneck; an entry-airlock wafer or nothing: the next wafer for
# Chamber2 must first be fetched from Chamber1), and how long the Chamber2
# module stays empty (pick completed to place completed), by kind.
import collections
import json
import sys

for f in sys.argv[1:]:
    lines = [json.loads(l) for l in open(f)]
    arms = {1: None, 2: None}
    kind_of = {}
    count = collections.Counter()
    empty = collections.defaultdict(list)
    picked_at = {}
    for d in lines[1:]:
        if d.get("footer") or d.get("robot") != "VTM":
            continue
        target = d.get("target", "")
        if d["ev"] == "issue" and d["command"] == "pick" and target.startswith("Chamber2"):
            other = arms[3 - d["arm"]]
            kind = "Chamber1" if other and other.startswith("Chamber1") else (other or "nothing")
            kind_of[target] = kind
            count[kind] += 1
        if d["ev"] == "complete" and d["command"] == "pick":
            arms[d["arm"]] = target
            if target.startswith("Chamber2"):
                picked_at[target] = d["t"]
        if d["ev"] == "complete" and d["command"] == "place":
            arms[d["arm"]] = None
            if target in picked_at:
                empty[kind_of[target]].append(d["t"] - picked_at.pop(target))
    parts = ", ".join(
        "%d holding %s (empty %.1f s)" % (count[k], k, sum(empty[k]) / max(len(empty[k]), 1))
        for k in sorted(count)
    )
    print("%s: %s" % (f.split("/")[-1], parts))
