#!/usr/bin/env python3
"""The scale study of docs/suite.md ("Scale"): how ctool's costs grow with the
tool. Generates two families with suite/generate.py (the track tool with f
coating floors, a dual-arm radial tool with k chambers), measures with the
release `ctoolc` on each member:

  * check without the deadlock analysis (parse, resolve, graph checks,
    ceiling, bound, lowering) and the deadlock analysis (check minus that),
    wall time of the process, best of 3;
  * simulator sub-steps/s (`ctoolc bench`, random policy, mask and
    observation every sub-step);
  * planner decisions/s (`simulate --policy rollout`, 10 simulated s);
  * training transitions/s (`ctoolc train`, 8,192 transitions, 1 thread, the
    trainer's own clock in metrics.csv);

then fits the exponent b of cost ~ size^b (least squares in log-log over the
members with size >= 4) and writes docs/results/scale.json and
docs/img/scale.svg.

    python3 docs/results/scale.py            # measure (about 10 minutes), write both
    python3 docs/results/scale.py --plot     # redraw the SVG from scale.json
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
C = os.path.join(ROOT, "target/release/ctoolc")
OUT = os.path.join(ROOT, "docs/results/scale.json")
SVG = os.path.join(ROOT, "docs/img/scale.svg")
FAMILIES = {"track": [1, 2, 4, 8, 16, 32, 44], "radial": [2, 4, 8, 16, 32, 64, 128, 256, 498]}


def timed(args, reps=1):
    best = math.inf
    out = None
    for _ in range(reps):
        t = time.perf_counter()
        p = subprocess.run(args, capture_output=True, text=True, cwd=ROOT)
        best = min(best, time.perf_counter() - t)
        out = p
    return best, out


def measure(path, tmp):
    row = {}
    t_front, p = timed([C, "check", path, "--no-deadlock", "--format", "json"], 3)
    info = json.loads(p.stdout)["summary"]
    row["modules"], row["robots"], row["actions"] = info["modules"], len(info["robots"]), info["actions"]
    t_all, p = timed([C, "check", path, "--format", "json"], 3)
    d = json.loads(p.stdout).get("deadlock") or {}
    row["proof"] = f'{d.get("method")}: ' + ("proved" if d.get("proved") else "not proved")
    row["check_front_s"] = t_front
    row["deadlock_s"] = max(0.0, t_all - t_front)
    b = json.loads(subprocess.run([C, "bench", path, "--steps", "400000", "--format", "json"], capture_output=True,
                                  text=True, cwd=ROOT).stdout)
    row["substeps_per_s"] = b["substeps_per_s"]
    row["ns_per_mask"] = b["ns_per_mask"]
    s = json.loads(subprocess.run([C, "simulate", path, "--policy", "rollout", "--episodes", "1", "--horizon", "10",
                                   "--format", "json"], capture_output=True, text=True, cwd=ROOT).stdout)
    row["planner_decisions_per_s"] = s["substeps_per_s"]
    run = os.path.join(tmp, "run-" + os.path.basename(path))
    _, p = timed([C, "train", path, "--steps", "8192", "--eval-every", "1000", "--threads", "1", "--out", run])
    if p.returncode != 0:
        row["train_transitions_per_s"] = None
        row["train_error"] = (p.stderr or p.stdout).strip().splitlines()[-1:]
    else:
        # The trainer's own clock (metrics.csv: transitions and wall time of
        # the updates), without the spec's check before the run.
        with open(os.path.join(run, "metrics.csv")) as f:
            last = list(csv.DictReader(f))[-1]
        row["train_transitions_per_s"] = float(last["step"]) / float(last["wall_s"])
    return row


def fit(xs, ys):
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys) if x >= 4 and y and y > 0]
    if len(pts) < 2:
        return None
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    my = sum(p[1] for p in pts) / n
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    sxy = sum((p[0] - mx) * (p[1] - my) for p in pts)
    return sxy / sxx if sxx > 0 else None


METRICS = [
    ("check_front_s", "check without the analysis, s", False),
    ("deadlock_s", "deadlock analysis, s", False),
    ("substeps_per_s", "simulator sub-steps/s", True),
    ("planner_decisions_per_s", "planner decisions/s", True),
    ("train_transitions_per_s", "training transitions/s", True),
]


def exponents(data):
    out = {}
    for fam, rows in data["families"].items():
        out[fam] = {}
        for key, _, _ in METRICS:
            xs = [r["modules"] for r in rows]
            ys = [r.get(key) for r in rows]
            b = fit(xs, ys)
            out[fam][key] = None if b is None else round(b, 2)
    return out


def plot(data):
    """Five log-log panels (one per metric), one line per family, by modules."""
    w, h, pad = 300, 220, 46
    colours = {"track": "#1f77b4", "radial": "#d62728"}
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w * 3}" height="{h * 2 + 30}" '
             'font-family="sans-serif" font-size="11">', '<rect width="100%" height="100%" fill="white"/>']
    for i, (key, label, _) in enumerate(METRICS):
        ox, oy = (i % 3) * w, (i // 3) * h + 24
        pts = [(r["modules"], r.get(key)) for rows in data["families"].values() for r in rows if r.get(key)]
        if not pts:
            continue
        lx = [math.log10(x) for x, _ in pts]
        ly = [math.log10(max(y, 1e-4)) for _, y in pts]
        x0, x1 = math.floor(min(lx)), math.ceil(max(lx))
        y0, y1 = math.floor(min(ly)), math.ceil(max(ly))
        x1, y1 = max(x1, x0 + 1), max(y1, y0 + 1)
        sx = lambda v: ox + pad + (math.log10(v) - x0) / (x1 - x0) * (w - pad - 12)
        sy = lambda v: oy + h - pad + 10 - (math.log10(max(v, 1e-4)) - y0) / (y1 - y0) * (h - pad - 20)
        parts.append(f'<text x="{ox + w / 2}" y="{oy + 4}" text-anchor="middle" font-weight="bold">{label}</text>')
        parts.append(f'<rect x="{ox + pad}" y="{oy + 10}" width="{w - pad - 12}" height="{h - pad - 20}" '
                     'fill="none" stroke="#888"/>')
        for e in range(x0, x1 + 1):
            x = sx(10 ** e)
            parts.append(f'<text x="{x}" y="{oy + h - pad + 24}" text-anchor="middle">1e{e}</text>')
        for e in range(y0, y1 + 1):
            y = sy(10 ** e)
            parts.append(f'<text x="{ox + pad - 4}" y="{y + 4}" text-anchor="end">1e{e}</text>')
            parts.append(f'<line x1="{ox + pad}" x2="{ox + w - 12}" y1="{y}" y2="{y}" stroke="#eee"/>')
        parts.append(f'<text x="{ox + w / 2}" y="{oy + h - pad + 38}" text-anchor="middle">modules</text>')
        for fam, rows in data["families"].items():
            line = [(r["modules"], r[key]) for r in rows if r.get(key)]
            if not line:
                continue
            d = " ".join(f"{sx(x):.1f},{sy(y):.1f}" for x, y in line)
            parts.append(f'<polyline points="{d}" fill="none" stroke="{colours[fam]}" stroke-width="1.5"/>')
            for x, y in line:
                parts.append(f'<circle cx="{sx(x):.1f}" cy="{sy(y):.1f}" r="2.5" fill="{colours[fam]}"/>')
            b = data["exponents"][fam].get(key)
            k = list(data["families"]).index(fam)
            parts.append(f'<text x="{ox + pad + 6}" y="{oy + 24 + 13 * k}" fill="{colours[fam]}">{fam}'
                         f'{"" if b is None else f" (b = {b})"}</text>')
    parts.append("</svg>")
    with open(SVG, "w") as f:
        f.write("\n".join(parts) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--plot", action="store_true", help="only redraw the SVG from scale.json")
    a = ap.parse_args()
    if a.plot:
        with open(OUT) as f:
            plot(json.load(f))
        return 0
    data = {"machine": os.uname().nodename, "cores": os.cpu_count(), "families": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for fam, sizes in FAMILIES.items():
            d = os.path.join(tmp, fam)
            subprocess.run([sys.executable, os.path.join(ROOT, "suite/generate.py"), "--family", fam, "--sizes",
                            ",".join(map(str, sizes)), "--out", d], check=True)
            rows = []
            for n in sizes:
                path = os.path.join(d, f"{fam}-{n}.ctool")
                r = measure(path, tmp)
                r["size"] = n
                rows.append(r)
                print(fam, n, json.dumps(r), flush=True)
            data["families"][fam] = rows
    data["exponents"] = exponents(data)
    with open(OUT, "w") as f:
        json.dump(data, f, indent=1)
        f.write("\n")
    plot(data)
    print(json.dumps(data["exponents"], indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
