"""A sweep as Ray tasks: `ctoolc train` over seeds and configs, or evaluations over policies and seeds.

    pip install ./python ray
    cargo build --release -p ctoolc

    # Train radial with two configs and three seeds (6 tasks), then evaluate each run:
    python examples/python/ray_sweep.py train --seeds 1 2 3 \
        --configs examples/train/ppo.toml examples/train/finetune-dt01.toml --steps 300000

    # Evaluate baselines and shipped policies over episode seeds (fast):
    python examples/python/ray_sweep.py eval --policies greedy lookahead examples/policies/radial --seeds 0 1 2

    # The same on a Ray cluster (`ray start --head` on one machine, `ray start --address HEAD:6379`
    # on the others; the repository, the ctool package and target/release/ctoolc on every node):
    python examples/python/ray_sweep.py --address auto eval ...

`ray.init()` starts a local Ray by default; `--address` connects to a cluster
(`auto`, `HOST:6379` or `ray://HOST:10001`). Each task reports one row; the
script prints the table (markdown) and writes it as CSV with `--csv`.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any, Dict, List

import ray

ROOT = Path(__file__).resolve().parents[2]


def ctoolc() -> str:
    exe = Path(os.environ.get("CTOOLC", ROOT / "target" / "release" / "ctoolc"))
    if not exe.exists():
        sys.exit(f"{exe} not found: run `cargo build --release -p ctoolc` (or set CTOOLC)")
    return str(exe)


@ray.remote(num_cpus=1)
def train_task(exe: str, spec: str, config: str, seed: int, steps: int, out: str, episodes: int) -> Dict[str, Any]:
    """`ctoolc train` one run, then `ctoolc eval` it under its own evaluation protocol."""
    cmd = [exe, "train", spec, "--out", out, "--seed", str(seed)]
    if config:
        cmd += ["--config", config]
    if steps:
        cmd += ["--steps", str(steps)]
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    row: Dict[str, Any] = {"config": Path(config).stem if config else "paper", "seed": seed, "run": out}
    if done.returncode != 0:
        row["error"] = done.stderr.strip().splitlines()[-1] if done.stderr.strip() else f"exit {done.returncode}"
        return row
    ev = subprocess.run([exe, "eval", out, "--episodes", str(episodes), "--format", "json"],
                        cwd=ROOT, capture_output=True, text=True, check=True)
    doc = json.loads(ev.stdout)
    ppo = doc["results"][0]
    row.update(upeh=round(ppo["upeh_mean"], 2), ci95=ppo["upeh_ci95"], ceiling=round(doc["ceiling"], 2))
    return row


@ray.remote(num_cpus=1)
def eval_task(spec: str, policy: str, seed: int, episodes: int, dt: float, horizon: float) -> Dict[str, Any]:
    """`ctool.evaluate` of one policy from one first seed."""
    import ctool

    e = ctool.evaluate(spec or None, policy, episodes=episodes, dt=dt, horizon=horizon, seed=seed)
    return {"policy": policy, "seed": seed, "episodes": episodes, "upeh": round(e.upeh_mean, 2),
            "wafers": " ".join(map(str, e.wafers)), "dt": dt, "horizon": horizon}


def table(rows: List[Dict[str, Any]]) -> str:
    keys = list(dict.fromkeys(k for r in rows for k in r))
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(str(r.get(k, "")) for k in keys) + " |" for r in rows]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--address", default=None, help="Ray cluster address (default: a local Ray)")
    ap.add_argument("--csv", default=None, help="write the results table here")
    sub = ap.add_subparsers(dest="what", required=True)
    t = sub.add_parser("train", help="ctoolc train over seeds x configs, each run evaluated")
    t.add_argument("--spec", default="examples/radial.ctool")
    t.add_argument("--configs", nargs="*", default=[""], help="training configs (TOML); none = the paper's settings")
    t.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    t.add_argument("--steps", type=int, default=0, help="total steps per run (0: the config's)")
    t.add_argument("--out", default="runs/sweep", help="run folders go under this folder")
    t.add_argument("--episodes", type=int, default=5, help="evaluation episodes per run")
    e = sub.add_parser("eval", help="ctool.evaluate over policies x seeds")
    e.add_argument("--spec", default="examples/radial.ctool", help="the spec ('' for run folders' own)")
    e.add_argument("--policies", nargs="+", default=["greedy", "lookahead"])
    e.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    e.add_argument("--episodes", type=int, default=1, help="episodes per task (seeds SEED, SEED + 1, ...)")
    e.add_argument("--dt", type=float, default=0.1)
    e.add_argument("--horizon", type=float, default=3600.0)
    a = ap.parse_args()

    ray.init(address=a.address)
    if a.what == "train":
        exe = ctoolc()
        futures = [
            train_task.remote(exe, a.spec, c, s, a.steps,
                              f"{a.out}/{Path(c).stem if c else 'paper'}-s{s}", a.episodes)
            for c in a.configs for s in a.seeds
        ]
    else:
        spec = str(ROOT / a.spec) if a.spec else ""
        futures = [
            eval_task.remote(spec, str(ROOT / p) if os.path.isdir(ROOT / p) else p, s, a.episodes, a.dt, a.horizon)
            for p in a.policies for s in a.seeds
        ]
    rows = ray.get(futures)
    print(table(rows))
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(dict.fromkeys(k for r in rows for k in r)))
            w.writeheader()
            w.writerows(rows)
    ray.shutdown()


if __name__ == "__main__":
    main()
