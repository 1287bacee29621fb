#!/usr/bin/env python3
"""Regenerates the training tables of docs/results.md from the run metrics in
docs/results/{radial,track,track-paper}/ (copied from the run folders by
collect.sh) and the held-out evaluations in docs/results/eval/*.json
(`ctoolc eval RUN... --episodes 5 --format json`).

    python3 docs/results/regen.py            # print the tables, each with the runs it uses
    python3 docs/results/regen.py --check    # exit 1 unless every row is in docs/results.md as printed

Numbers not made here (measured by a command given beside their table):
the simulator and Python speed tables (`ctoolc bench`, python/bench.py), the
`random` column of the baselines table (`ctoolc simulate SPEC --policy random
--dt 0.1 --horizon 3600 --episodes 5`; runtime/tests/policies.rs checks the
radial value), training throughput (`/usr/bin/time
ctoolc train ...`) and the shipped policies (`ctoolc eval
examples/policies/NAME`), the two-thread training table (docs/results/threads.sh),
the rollout planner's tables (`ctoolc simulate SPEC --policy rollout:...`) and the
"Against the bound" table (rows of the tables above, the planner's, and the
distilled runs' evaluations docs/results/eval/radial-distill-*.json). The greedy, lookahead and paper-track values of the
baselines table are the baseline rows of the evaluation JSON (the same
protocol: dt 0.1 s, 3600 s, seeds 0-4), checked here too. The paper's columns
are the paper's (Table IX).
"""
import csv
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def ev(name):
    """The evaluation JSON: (per-run rows, the mean-over-runs row, baselines by name, ceiling)."""
    d = json.load(open(os.path.join(HERE, "eval", name + ".json")))
    runs = [r for r in d["results"] if r["policy"].startswith("ppo") and "episodes" in r]
    mean = next((r for r in d["results"] if r["policy"].startswith("ppo, ")), None)
    base = {r["policy"]: r for r in d["results"] if not r["policy"].startswith("ppo")}
    return runs, mean, base, d["ceiling"]


def rows(path):
    with open(os.path.join(HERE, path)) as f:
        return list(csv.DictReader(f))


def pm(r):
    return f"{r['upeh_mean']:.1f} ± {r['upeh_ci95']:.1f}"


def num(x):
    """A training-time evaluation as docs/results.md writes it."""
    return f"{x:.0f}" if float(x).is_integer() else f"{x:.1f}"


def thousands(n):
    return f"{int(n):,}"


def first_at_least(evals, bound):
    for r in evals:
        if float(r["upeh"]) >= bound:
            return f"{thousands(r['step'])}, {float(r['wall_s']):.0f} s"
    return f"never (best {max(float(r['upeh']) for r in evals):.1f})"


def best(evals, skip_zero=False):
    """The best training evaluation and the transitions of its first occurrence."""
    evals = [r for r in evals if not (skip_zero and r["step"] == "0")]
    b = max(float(r["upeh"]) for r in evals)
    step = next(r["step"] for r in evals if float(r["upeh"]) == b)
    return b, step


def wall(tool, run):
    return f"{float(rows(f'{tool}/{run}.metrics.csv')[-1]['wall_s']):.0f} s"


def episodes(r):
    return " ".join(f"{e:.0f}" for e in r["episodes"])


out = []


def table(title, uses, lines):
    out.append((title, uses, lines))


# Table IX.
ft, ft_mean, base_r, ceil_r = ev("radial-ppo-ft")
bc, bc_mean, _, _ = ev("radial-bc")
tr, tr_mean, base_t, ceil_t = ev("track-ppo")
tp, tp_mean, base_tp, ceil_tp = ev("track-paper-ppo")
table(
    "Training (Table IX)",
    "eval/radial-ppo-ft.json (ppo-ft-s1..5), eval/radial-bc.json (bc-s1..5), eval/track-ppo.json, eval/track-paper-ppo.json (ppo-s1..3)",
    [
        f"| radial | **{pm(ft_mean)}** ({len(ft)} seeds) | **{pm(bc_mean)}** ({len(bc)} seeds) | {pm(base_r['greedy'])} | "
        f"{pm(base_r['lookahead'])} | – | {ceil_r:.1f} | 96 ± 5 | 58 |",
        f"| track | **{pm(tr_mean)}** ({len(tr)} seeds) | – | {pm(base_t['greedy'])} | {pm(base_t['lookahead'])} | "
        f"{pm(base_t['paper-track'])} | {ceil_t:.1f} | – | – |",
        f"| track-paper (UnitG 30 s) | **{pm(tp_mean)}** ({len(tp)} seeds) | – | {pm(base_tp['greedy'])} | "
        f"{pm(base_tp['lookahead'])} | {pm(base_tp['paper-track'])} | {ceil_tp:.1f} | 304 ± 1 | 276 |",
    ],
)

# Baselines (the rows of the evaluation JSON; the random column is simulate's).
table(
    "Baselines (greedy, lookahead, paper-track columns)",
    "the baseline rows of eval/radial-ppo-ft.json, eval/track-ppo.json, eval/track-paper-ppo.json",
    [
        f"| radial | 63.2 ± 1.4 | {pm(base_r['greedy'])} | {pm(base_r['lookahead'])} | – (no Env A rule set) | 58 | 96 ± 5 | {ceil_r:.1f} (Chamber2) |",
        f"| track | 203.6 ± 2.1 | {pm(base_t['greedy'])} | {pm(base_t['lookahead'])} | {pm(base_t['paper-track'])} | – | – | {ceil_t:.1f} (UnitA–D) |",
        f"| track-paper (UnitG 30 s) | 203.8 ± 2.4 | {pm(base_tp['greedy'])} | {pm(base_tp['lookahead'])} | {pm(base_tp['paper-track'])} | 276 | 304 ± 1 | {ceil_tp:.1f} (UnitA–D) |",
    ],
)

# Radial from scratch, both phases.
p1, p1_mean, _, _ = ev("radial-ppo")
lines = []
for s in range(1, 6):
    ev2 = rows(f"radial/ppo-ft-s{s}.eval.csv")
    lines.append(
        f"| {s} | {wall('radial', f'ppo-s{s}')} | {p1[s - 1]['upeh_mean']:.1f} | {first_at_least(ev2, 96)} | "
        f"{wall('radial', f'ppo-ft-s{s}')} | {ft[s - 1]['upeh_mean']:.1f} | {episodes(ft[s - 1])} |"
    )
lines.append(f"| mean | | {pm(p1_mean)} | | | **{pm(ft_mean)}** | |")
table(
    "Radial, from scratch (ppo-sN, ppo-ft-sN)",
    "radial/ppo-s1..5.metrics.csv, radial/ppo-ft-s1..5.{eval,metrics}.csv, eval/radial-ppo.json, eval/radial-ppo-ft.json",
    lines,
)

# Radial, cloning then PPO.
lines = []
for s in range(1, 6):
    e = rows(f"radial/bc-s{s}.eval.csv")
    assert e[0]["step"] == "0", "the first evaluation of a cloning run is the cloned policy"
    b, step = best(e, skip_zero=True)
    lines.append(
        f"| {s} | {float(e[0]['upeh']):.1f} | {b:.1f} ({thousands(step)}) | {wall('radial', f'bc-s{s}')} | "
        f"{bc[s - 1]['upeh_mean']:.1f} | {episodes(bc[s - 1])} |"
    )
lines.append(f"| mean | | | | **{pm(bc_mean)}** | |")
table("Radial, cloning + PPO (bc-sN)", "radial/bc-s1..5.{eval,metrics}.csv, eval/radial-bc.json", lines)

# Track and track-paper.
lines = []
for tool, runs, mean in [("track", tr, tr_mean), ("track-paper", tp, tp_mean)]:
    for s in range(1, 4):
        e = rows(f"{tool}/ppo-s{s}.eval.csv")
        b, step = best(e)
        lines.append(
            f"| {tool} | {s} | {first_at_least(e, 304)} | {num(b)} ({thousands(step)}) | {wall(tool, f'ppo-s{s}')} | "
            f"{runs[s - 1]['upeh_mean']:.1f} | {episodes(runs[s - 1])} |"
        )
    lines.append(f"| {tool} | mean | | | | **{pm(mean)}** | |")
table(
    "Track and track-paper (ppo-sN)",
    "track/ppo-s1..3.*, track-paper/ppo-s1..3.*, eval/track-ppo.json, eval/track-paper-ppo.json",
    lines,
)

# Reward ablation.
lines = []
for label, name in [
    ("completion only (1 per finished wafer)", "radial-completion"),
    ("progress only (0.01 × Δ potential)", "radial-progress"),
    ("both (the program's reward; `ppo-sN`)", "radial-ppo"),
]:
    runs, mean, _, _ = ev(name)
    per = ", ".join(f"{r['upeh_mean']:.1f}" for r in runs)
    lines.append(f"| {label} | {len(runs)} | {pm(mean)} | {per} |")
table(
    "Reward ablation (Table X)",
    "eval/radial-completion.json (completion-s1, s2), eval/radial-progress.json (progress-s1, s2), eval/radial-ppo.json",
    lines,
)

# Design choices.
lines = []
for label, change, run, name, k in [
    ("ctool's recipe (`ppo-s1`)", "–", "ppo-s1", "radial-ppo", 0),
    ("forced decisions stored (`noskip-s1`)", "`--skip-forced false`", "noskip-s1", "radial-noskip", 0),
    ("reference observation layout (`refobs-s1`)", "`--obs reference`", "refobs-s1", "radial-refobs", 0),
    (
        "the paper's Table VIII as is (`paper-s1`)",
        "no `--config` (lr 5e-5 constant, reference layout), 800,000 transitions",
        "paper-s1",
        "radial-paper",
        0,
    ),
]:
    runs, _, _, _ = ev(name)
    b, _ = best(rows(f"radial/{run}.eval.csv"))
    lines.append(f"| {label} | {change} | {num(b)} | {runs[k]['upeh_mean']:.1f} |")
table(
    "Design choices (radial, phase 1, seed 1)",
    "radial/{ppo,noskip,refobs,paper}-s1.eval.csv, eval/radial-{ppo,noskip,refobs,paper}.json",
    lines,
)

if "--check" in sys.argv:
    doc = open(os.path.join(HERE, "..", "results.md")).read().splitlines()
    missing = [(t, l) for t, _, ls in out for l in ls if l not in doc]
    for t, l in missing:
        print(f"not in docs/results.md ({t}):\n  {l}")
    print(f"{sum(len(ls) for _, _, ls in out) - len(missing)} rows match, {len(missing)} do not")
    sys.exit(1 if missing else 0)
for title, uses, lines in out:
    print(f"## {title}\n\nruns: {uses}\n")
    print("\n".join(lines) + "\n")
