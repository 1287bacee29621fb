#!/usr/bin/env python3
"""The baselines per mask set (docs/results.md, "Synthesised masks"): every
baseline on every tool under each mask set it has, with the paper's protocol
(dt 0.1 s, 3600 s, seeds 0-4), by `ctoolc simulate --format json`.

    python3 docs/results/masks.py            # print the table (about 6 minutes: the planner rows)
    python3 docs/results/masks.py --check    # exit 1 unless every row is in docs/results.md as printed
    python3 docs/results/masks.py --fast     # without the planner

Mask sets: `spec` (the spec's own patterns; for track the reference's), the
swap-aware patterns of examples/track-swap.ctool, and `--masks auto` (the
synthesised supervisor, where the tool's state space allows it; the patterns
of the compositional synthesis for the track and track-paper).
"""
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
CTOOLC = os.path.join(ROOT, "target", "release", "ctoolc")
PLANNER = "rollout:h=900,n=4,w=0,ev=on"

# (row label, spec, --masks, policies beyond the baselines)
ROWS = [
    ("radial, the spec's patterns", "examples/radial.ctool", "spec", [PLANNER]),
    ("radial, `--masks auto`", "examples/radial.ctool", "auto", [PLANNER]),
    ("track, the reference's patterns", "examples/track.ctool", "spec", []),
    ("track, swap-aware patterns (`examples/track-swap.ctool`)", "examples/track-swap.ctool", "spec", []),
    ("track, `--masks auto` (the compositional synthesis's patterns)", "examples/track.ctool", "auto", []),
    ("track-paper, the reference's patterns", "examples/track-paper.ctool", "spec", []),
    ("track-paper, `--masks auto` (the compositional synthesis's patterns)", "examples/track-paper.ctool", "auto", []),
    ("shared load lock (`examples/shared-loadlock.ctool`, `deadlock auto`)", "examples/shared-loadlock.ctool", "spec", []),
    ("two clusters and a bridge (`tests/fixtures/pass/twin-cluster.ctool`, `deadlock auto`)",
     "tests/fixtures/pass/twin-cluster.ctool", "spec", []),
]
BASELINES = ["random", "greedy", "lookahead", "paper-track"]


def simulate(spec, masks, policy):
    cmd = [CTOOLC, "simulate", spec, "--masks", masks, "--policy", policy,
           "--dt", "0.1", "--horizon", "3600", "--episodes", "5", "--format", "json"]
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        return None
    return json.loads(out.stdout)


def cell(r):
    return "–" if r is None else f"{r['upeh_mean']:.1f} ± {r['upeh_ci95']:.1f}"


def table(fast):
    lines = [
        "| tool, masks | random | greedy | lookahead | paper-track | planner | bound / mean bound |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, spec, masks, extra in ROWS:
        got = {p: simulate(spec, masks, p) for p in BASELINES}
        planner = None
        if extra and not fast:
            planner = simulate(spec, masks, extra[0])
        any_r = next(r for r in got.values() if r is not None)
        bound = f"{any_r['bound']:.1f} / {any_r['mean_bound']:.1f}"
        cells = [cell(got[p]) for p in BASELINES] + [cell(planner) if extra else "–"]
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {bound} |")
    return lines


def main():
    fast = "--fast" in sys.argv
    lines = table(fast)
    print("\n".join(lines))
    if "--check" in sys.argv:
        doc = open(os.path.join(ROOT, "docs", "results.md")).read()
        # With --fast the rows with a planner column are not comparable.
        planned = {label for label, _, _, extra in ROWS if extra}
        comparable = [l for l in lines[2:] if not (fast and any(l.startswith(f"| {p} |") for p in planned))]
        missing = [l for l in comparable if l not in doc]
        if missing:
            print("not in docs/results.md:", *missing, sep="\n  ")
            sys.exit(1)


if __name__ == "__main__":
    main()
