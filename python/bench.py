"""Sub-steps per second from Python: ctool.Env.step and ctool.VecEnv.step
with random masked actions drawn in numpy (docs/results.md, "Python").

    python python/bench.py                 # radial and track, 5 s per measurement
    python python/bench.py --seconds 10 --num-envs 64 --copy

One sub-step is one robot decision. Each measurement runs the paper's
evaluation episodes (dt 0.1 s, one hour, `time-left` observations) for about
--seconds of wall time after a short warm-up, resetting ended episodes, and
counts the sub-steps the runtime simulated (sub-steps/s: of the whole loop,
the action draw included, and for VecEnv also of the time inside `step`).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import Tuple

import numpy as np

import ctool

ROOT = Path(__file__).resolve().parents[1]


def bench_env(spec: Path, seconds: float) -> float:
    """`Env.step` in a Python loop: the mask, a uniform draw among the legal actions, the step."""
    env = ctool.Env(spec, dt=0.1, horizon=3600.0)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    u = rng.random(1 << 16)
    n, i = 0, 0
    start = time.perf_counter()
    deadline = start + seconds
    while True:
        for _ in range(1000):
            valid = np.flatnonzero(env.action_masks())
            a = valid[int(u[i & 0xFFFF] * len(valid))]
            i += 1
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        n += 1000
        if time.perf_counter() >= deadline:
            break
    return n / (time.perf_counter() - start)


def bench_vec(spec: Path, num_envs: int, seconds: float, copy: bool) -> Tuple[float, float]:
    """`VecEnv.step`: actions drawn as the arg-max of uniform noise over each env's mask.
    Returns sub-steps/s of the whole loop and of the time spent in `step` alone."""
    v = ctool.VecEnv(spec, num_envs, dt=0.1, horizon=3600.0, seed=0, copy=copy)
    v.reset()
    rng = np.random.default_rng(0)
    shape = (num_envs, v.single_action_space.n)
    noise = np.empty(shape, dtype=np.float32)
    n, in_step = 0, 0.0
    for _ in range(100):  # warm-up
        v.step((rng.random(shape, dtype=np.float32) * v.action_masks()).argmax(axis=1))
    start = time.perf_counter()
    deadline = start + seconds
    while True:
        for _ in range(100):
            rng.random(shape, dtype=np.float32, out=noise)
            noise *= v.action_masks()
            actions = noise.argmax(axis=1)
            t = time.perf_counter()
            _, _, _, _, infos = v.step(actions)
            in_step += time.perf_counter() - t
            n += int(infos["substeps"].sum())
        if time.perf_counter() >= deadline:
            break
    return n / (time.perf_counter() - start), n / in_step


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=5.0, help="wall time per measurement")
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--copy", action="store_true", help="VecEnv(copy=True): return copies of the outputs")
    ap.add_argument("specs", nargs="*", default=["radial", "track"], help="example names or spec paths")
    a = ap.parse_args()
    print(f"# ctool {ctool.__version__}, {os.cpu_count()} CPUs, {a.seconds} s per measurement, dt 0.1 s, horizon 3600 s")
    if ctool._core.DEBUG_BUILD:
        print(
            "# warning: the extension is a test build (python/test.sh: debug assertions, dependencies at opt-level 1);"
            " for speed install it with `pip install ./python` or `cd python && maturin develop --release`"
        )
    vec = f"VecEnv, {a.num_envs} envs" + (", copy" if a.copy else "")
    print(f"| spec | Env.step loop | {vec}: loop | {vec}: in step |")
    print("|---|---:|---:|---:|")
    for s in a.specs:
        spec = Path(s) if s.endswith((".ctool", ".json")) else ROOT / "examples" / f"{s}.ctool"
        e = bench_env(spec, a.seconds)
        v, v_step = bench_vec(spec, a.num_envs, a.seconds, a.copy)
        print(f"| {spec.stem} | {e:,.0f} | {v:,.0f} | {v_step:,.0f} |", flush=True)


if __name__ == "__main__":
    main()
