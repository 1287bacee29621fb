"""sb3-contrib's MaskablePPO on a ctool spec (paper Env A by default).

    pip install ./python sb3-contrib      # sb3-contrib brings stable-baselines3 and torch
    python examples/python/maskable_ppo.py --timesteps 200000
    python examples/python/maskable_ppo.py --timesteps 256 --n-envs 2 --eval-horizon 60   # smoke run

MaskablePPO asks every environment for `action_masks()`; `ctool.Env` has it
(through SB3's VecEnv wrappers it is found with `env_method`). For an env
without the method, wrap it: `ActionMasker(env, lambda e: e.unwrapped.action_masks())`.

Training uses the spec's `run` block (the reference's 1000-s episodes at
dt 1 s) with forced decisions skipped; the trained model is then evaluated
deterministically under --eval-dt/--eval-horizon beside ctool's `greedy`
baseline on the same seeds (through `ctool.evaluate`).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from sb3_contrib import MaskablePPO
from stable_baselines3.common.env_util import make_vec_env

import ctool

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spec", default=str(ROOT / "examples" / "radial.ctool"))
    ap.add_argument("--timesteps", type=int, default=200_000, help="decisions to train on")
    ap.add_argument("--n-envs", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--gamma", type=float, default=0.995)
    ap.add_argument("--eval-dt", type=float, default=0.1)
    ap.add_argument("--eval-horizon", type=float, default=3600.0)
    ap.add_argument("--eval-episodes", type=int, default=1)
    ap.add_argument("--save", default=None, help="write the model here (.zip)")
    a = ap.parse_args()

    program = ctool.compile(a.spec)  # compiled once, shared by every env
    venv = make_vec_env(
        lambda: ctool.Env(program, skip_forced=True, gamma=a.gamma),
        n_envs=a.n_envs,
        seed=a.seed,
    )
    model = MaskablePPO(
        "MlpPolicy",
        venv,
        gamma=a.gamma,
        n_steps=max(64, min(2048, a.timesteps // a.n_envs)),
        batch_size=64,
        seed=a.seed,
        verbose=1,
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=a.timesteps)
    # SB3 trains whole rollouts (n_steps x n_envs decisions each), so it may
    # train on more decisions than asked: say how many it did.
    print(
        f"trained on {model.num_timesteps} decisions ({a.timesteps} asked, whole rollouts of "
        f"{model.n_steps} x {a.n_envs}) in {time.perf_counter() - t0:.1f} s"
    )
    if a.save:
        model.save(a.save)

    env = ctool.Env(program, dt=a.eval_dt, horizon=a.eval_horizon, skip_forced=True)
    upeh = []
    for k in range(a.eval_episodes):
        obs, info = env.reset(seed=k)
        while True:
            action, _ = model.predict(obs, action_masks=env.action_masks(), deterministic=True)
            obs, _, term, trunc, info = env.step(action)
            if term or trunc:
                break
        upeh.append(info["wafers_done"] * 3600.0 / a.eval_horizon)
    greedy = ctool.evaluate(program, "greedy", episodes=a.eval_episodes, dt=a.eval_dt, horizon=a.eval_horizon)
    print(f"MaskablePPO {np.mean(upeh):.1f} UPEH, greedy {greedy.upeh_mean:.1f} UPEH, "
          f"bound {program.bound.within(a.eval_horizon):.1f} wafers/h (seeds 0..{a.eval_episodes - 1}, "
          f"dt {a.eval_dt} s, horizon {a.eval_horizon} s)")
    if max(upeh) == 0.0:
        print(
            f"note: no wafer finished: {model.num_timesteps} decisions are far too few to learn this tool "
            "(a radial policy needs about 200,000: --timesteps 200000)"
        )


if __name__ == "__main__":
    main()
