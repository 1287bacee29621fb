"""A minimal CleanRL-style PPO on `ctool.VecEnv`, with action masks (numpy + torch, one file).

    pip install ./python torch
    python examples/python/cleanrl_ppo.py --total-steps 300000
    python examples/python/cleanrl_ppo.py --total-steps 2048 --num-envs 4 --num-steps 64 --eval-horizon 60  # smoke run

The runtime steps all environments in Rust with forced decisions skipped
(`skip_forced=True`): their rewards come discounted into the transition
before them and `infos["discount"]` is the discount over the transition's
sub-steps, which GAE uses in place of a fixed gamma. Episodes that hit the
time limit are bootstrapped from their final observation
(`infos["final_obs"]`, the vector env resets in the same step).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn as nn

import ctool

ROOT = Path(__file__).resolve().parents[2]


def layer(i: int, o: int, std: float = np.sqrt(2)) -> nn.Linear:
    lin = nn.Linear(i, o)
    nn.init.orthogonal_(lin.weight, std)
    nn.init.constant_(lin.bias, 0.0)
    return lin


class Agent(nn.Module):
    """Separate actor and critic MLPs over the whole action table; the mask selects the legal actions."""

    def __init__(self, obs_len: int, n_actions: int, hidden: int) -> None:
        super().__init__()
        self.critic = nn.Sequential(layer(obs_len, hidden), nn.Tanh(), layer(hidden, hidden), nn.Tanh(), layer(hidden, 1, 1.0))
        self.actor = nn.Sequential(
            layer(obs_len, hidden), nn.Tanh(), layer(hidden, hidden), nn.Tanh(), layer(hidden, n_actions, 0.01)
        )

    def value(self, x: torch.Tensor) -> torch.Tensor:
        return self.critic(x).squeeze(-1)

    def dist(self, x: torch.Tensor, mask: torch.Tensor) -> torch.distributions.Categorical:
        logits = self.actor(x).masked_fill(~mask, -1e9)
        return torch.distributions.Categorical(logits=logits)


def evaluate(agent: Agent, program: ctool.Program, episodes: int, dt: float, horizon: float, seed: int) -> list:
    """UPEH of the deterministic policy (arg-max over the legal actions), one episode per env."""
    v = ctool.VecEnv(program, episodes, dt=dt, horizon=horizon, seed=seed, skip_forced=True, copy=False)
    obs, _ = v.reset()
    upeh = [None] * episodes
    with torch.no_grad():
        while any(u is None for u in upeh):
            d = agent.dist(torch.as_tensor(obs), torch.as_tensor(v.action_masks()))
            obs, _, term, trunc, infos = v.step(d.probs.argmax(-1).numpy())
            for i in np.flatnonzero(term | trunc):
                if upeh[i] is None:
                    upeh[i] = infos["final_info"]["wafers_done"][i] * 3600.0 / horizon
    return upeh


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spec", default=str(ROOT / "examples" / "radial.ctool"))
    ap.add_argument("--total-steps", type=int, default=300_000, help="transitions to collect")
    ap.add_argument("--num-envs", type=int, default=16)
    ap.add_argument("--num-steps", type=int, default=256, help="transitions per env per rollout")
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--gamma", type=float, default=0.995)
    ap.add_argument("--gae-lambda", type=float, default=0.95)
    ap.add_argument("--minibatches", type=int, default=8)
    ap.add_argument("--epochs", type=int, default=4)
    ap.add_argument("--clip", type=float, default=0.2)
    ap.add_argument("--ent-coef", type=float, default=0.0)
    ap.add_argument("--vf-coef", type=float, default=0.5)
    ap.add_argument("--max-grad-norm", type=float, default=0.5)
    ap.add_argument("--hidden", type=int, default=256)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--eval-dt", type=float, default=0.1)
    ap.add_argument("--eval-horizon", type=float, default=3600.0)
    ap.add_argument("--eval-episodes", type=int, default=3)
    a = ap.parse_args()

    torch.manual_seed(a.seed)
    program = ctool.compile(a.spec)
    envs = ctool.VecEnv(program, a.num_envs, seed=a.seed, skip_forced=True, gamma=a.gamma, copy=False)
    n, ol, na = a.num_envs, program.obs_len, program.n_actions
    agent = Agent(ol, na, a.hidden)
    opt = torch.optim.Adam(agent.parameters(), lr=a.lr, eps=1e-5)

    T = a.num_steps
    obs_b = torch.zeros((T, n, ol))
    mask_b = torch.zeros((T, n, na), dtype=torch.bool)
    act_b = torch.zeros((T, n), dtype=torch.long)
    logp_b = torch.zeros((T, n))
    rew_b = torch.zeros((T, n))
    disc_b = torch.zeros((T, n))
    done_b = torch.zeros((T, n))
    val_b = torch.zeros((T, n))

    obs, _ = envs.reset()
    next_obs = torch.as_tensor(obs).clone()
    next_mask = torch.as_tensor(envs.action_masks()).clone()
    updates = max(1, a.total_steps // (T * n))
    finished = []
    start = time.perf_counter()
    for update in range(1, updates + 1):
        for g in opt.param_groups:
            g["lr"] = a.lr * (1.0 - (update - 1) / updates)
        for t in range(T):
            obs_b[t], mask_b[t] = next_obs, next_mask
            with torch.no_grad():
                d = agent.dist(next_obs, next_mask)
                action = d.sample()
                logp_b[t], val_b[t] = d.log_prob(action), agent.value(next_obs)
            act_b[t] = action
            obs, rew, term, trunc, infos = envs.step(action.numpy())
            r = torch.as_tensor(rew, dtype=torch.float32).clone()
            disc = torch.as_tensor(infos["discount"], dtype=torch.float32).clone()
            if trunc.any():  # bootstrap time limits from the episode's last observation
                idx = np.flatnonzero(trunc)
                with torch.no_grad():
                    r[idx] += disc[idx] * agent.value(torch.as_tensor(infos["final_obs"][idx]))
            ended = term | trunc
            if ended.any():
                finished.extend(infos["final_info"]["wafers_done"][ended].tolist())
            rew_b[t], disc_b[t] = r, disc
            done_b[t] = torch.as_tensor(ended, dtype=torch.float32)
            next_obs = torch.as_tensor(obs).clone()
            next_mask = torch.as_tensor(envs.action_masks()).clone()

        with torch.no_grad():  # GAE with the per-transition discount
            next_val = agent.value(next_obs)
            adv = torch.zeros((T, n))
            last = torch.zeros(n)
            for t in reversed(range(T)):
                nv = next_val if t == T - 1 else val_b[t + 1]
                live = 1.0 - done_b[t]
                delta = rew_b[t] + disc_b[t] * nv * live - val_b[t]
                last = delta + disc_b[t] * a.gae_lambda * live * last
                adv[t] = last
            ret = adv + val_b

        b_obs, b_mask = obs_b.reshape(T * n, ol), mask_b.reshape(T * n, na)
        b_act, b_logp = act_b.reshape(-1), logp_b.reshape(-1)
        b_adv, b_ret = adv.reshape(-1), ret.reshape(-1)
        size = T * n
        mb = size // a.minibatches
        for _ in range(a.epochs):
            perm = torch.randperm(size)
            for s in range(0, size, mb):
                i = perm[s : s + mb]
                d = agent.dist(b_obs[i], b_mask[i])
                ratio = (d.log_prob(b_act[i]) - b_logp[i]).exp()
                ad = b_adv[i]
                ad = (ad - ad.mean()) / (ad.std() + 1e-8)
                pg = torch.max(-ad * ratio, -ad * ratio.clamp(1 - a.clip, 1 + a.clip)).mean()
                vl = 0.5 * ((agent.value(b_obs[i]) - b_ret[i]) ** 2).mean()
                loss = pg + a.vf_coef * vl - a.ent_coef * d.entropy().mean()
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), a.max_grad_norm)
                opt.step()
        recent = finished[-n:]
        wafers = f"{np.mean(recent):.1f} wafers per episode" if recent else "no episode finished yet"
        print(f"update {update}/{updates}: {update * T * n} transitions, {wafers}, "
              f"{time.perf_counter() - start:.0f} s", flush=True)

    upeh = evaluate(agent, program, a.eval_episodes, a.eval_dt, a.eval_horizon, seed=1000)
    print(f"deterministic policy: {np.mean(upeh):.1f} UPEH over {a.eval_episodes} episodes "
          f"(dt {a.eval_dt} s, horizon {a.eval_horizon} s); bound {program.bound.within(a.eval_horizon):.1f} wafers/h")


if __name__ == "__main__":
    main()
