#!/usr/bin/env python3
# Usage: python3 docs/results/blocking.py LOG.jsonl...  (ctoolc simulate --log)
#
# Where a schedule loses time: for each recipe step, the seconds its modules
# spent finished and waiting for a robot (process end to the pick's
# completion) and empty (pick completed to the next place's completion),
# summed over the step's modules, over the whole episode.
import collections
import json
import sys

for f in sys.argv[1:]:
    lines = [json.loads(l) for l in open(f)]
    head = lines[0]
    step_of = {m["name"]: m["steps"][0] for m in head["modules"] if m["kind"] != "loadport"}
    end_of = {}
    emptied = {}
    blocked = collections.Counter()
    empty = collections.Counter()
    for d in lines[1:]:
        if d.get("footer"):
            horizon = d["time"]
            continue
        m = d.get("module") or d.get("target")
        if m not in step_of:
            continue
        if d["ev"] == "process" and d.get("wafer") is not None:
            end_of[m] = d["t"] + d["duration"]
        if d["ev"] == "complete" and d["command"] == "pick":
            if m in end_of:
                blocked[step_of[m]] += max(0.0, d["t"] - end_of.pop(m))
            emptied[m] = d["t"]
        if d["ev"] == "complete" and d["command"] == "place" and m in emptied:
            empty[step_of[m]] += d["t"] - emptied.pop(m)
    steps = sorted(set(step_of.values()))
    print("%s (%s): wafers %d" % (f.split("/")[-1], head["policy"], sum(1 for d in lines if d.get("ev") == "done")))
    for s in steps:
        print("  step %2d: blocked %7.0f s, empty %7.0f s" % (s, blocked[s], empty[s]))
