"""``ctool.VecEnv``: N environments stepped in lockstep by the runtime."""

from __future__ import annotations

from typing import Any, Dict, Mapping, Optional, Tuple

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _core
from ._env import check_action, check_seed
from ._program import Program, SpecLike, compile

_SEED_LIMIT = 2**63


class VecEnv(VectorEnv):
    """``num_envs`` environments of one spec, stepped in parallel by the
    runtime's ``VecEnv`` with the GIL released.

    Every output is written into numpy arrays allocated once: observations
    (float32, ``(num_envs, obs_len)``), rewards (float64), ``terminated``,
    ``truncated`` and the masks (bool, ``(num_envs, n_actions)``). ``step``
    and ``reset`` return these arrays themselves (and ``infos`` holds the
    others), which the next call overwrites: copy what you keep, or pass
    ``copy=True`` to get copies (the default of Gymnasium's own vector
    environments).

    An episode that ends is reset within the same step (Gymnasium's
    ``AutoresetMode.SAME_STEP``): the returned observation is the new
    episode's first, ``infos["final_obs"][i]`` the ended episode's last
    (rows valid where ``infos["_final_obs"]``; a dense float32 array rather
    than Gymnasium's object array), ``infos["final_info"]`` has its
    ``wafers_done`` and ``episode_return``.

    A masked action is ignored, as in :class:`ctool.Env`, and reported per
    env in ``infos["invalid_action"]`` (bool, ``(num_envs,)``). Actions must
    be integer indices in range: a float, a string or an out-of-range value
    raises (nothing is truncated or wrapped).

    Env ``i``'s episode ``k`` after ``reset(seed=s)`` is seeded
    ``episode_seed(s, i, k)`` (the runtime's ``vec_env::episode_seed``, as the
    trainer's rollouts). ``reset()`` without a seed draws a base seed from the
    vector environment's generator.

    Args:
        spec, dt, horizon, obs, rng, reward: as :class:`ctool.Env`.
        num_envs: number of environments.
        seed: base seed of the first :meth:`reset` that is given none.
        skip_forced: after every step (and reset), step through decisions
            whose only legal action is the no-op
            (``VecEnvOptions::skip_forced``); their rewards are added to the
            step before them, discounted (``infos["discount"]`` is the factor
            over the step's sub-steps, ``infos["substeps"]`` their number).
        gamma: the discount, per sub-step (``discount="substep"``) or per
            simulated second (``discount="time"``).
        copy: return copies of the output arrays instead of the arrays.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(
        self,
        spec: SpecLike,
        num_envs: int,
        dt: Optional[float] = None,
        horizon: Optional[float] = None,
        obs: str = "time-left",
        seed: Optional[int] = None,
        rng: str = "seeded",
        reward: Optional[Mapping[str, float]] = None,
        skip_forced: bool = False,
        gamma: float = 1.0,
        discount: str = "substep",
        copy: bool = False,
    ) -> None:
        self.program: Program = compile(spec)
        if seed is not None:
            seed = check_seed(seed)
        self._core = _core.VecEnvCore(
            self.program._core,
            num_envs,
            seed=0 if seed is None else seed,
            dt=dt,
            horizon=horizon,
            obs=obs,
            rng=rng,
            reward=dict(reward) if reward is not None else None,
            skip_forced=skip_forced,
            gamma=gamma,
            discount=discount,
        )
        c = self._core
        self.num_envs = c.num_envs
        self.single_action_space = spaces.Discrete(c.n_actions)
        self.single_observation_space = spaces.Box(-np.inf, np.inf, shape=(c.obs_len,), dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._copy = copy
        self._init_seed = seed
        self._started = False
        # The runtime's output arrays, fetched once.
        self._obs = c.obs
        self._masks = c.masks
        self._rewards = c.rewards
        self._terminated = c.terminated
        self._truncated = c.truncated
        self._final_obs = c.final_obs
        self._robots = c.robots
        self._time = c.time
        self._wafers = c.wafers
        self._final_wafers = c.final_wafers
        self._final_returns = c.final_returns
        self._substeps = c.substeps
        self._discounts = c.discounts
        self._ended = np.zeros(self.num_envs, dtype=bool)

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
    ) -> Tuple[np.ndarray, Dict[str, Any]]:
        """Restarts every environment. Returns ``(observations, infos)``."""
        if seed is None and self._init_seed is not None:
            seed, self._init_seed = self._init_seed, None
        if isinstance(seed, (list, tuple, np.ndarray)):
            raise TypeError(
                "VecEnv.reset takes one base seed, not one per env: env i's episode k is seeded "
                f"episode_seed(seed, i, k) (VecEnv.episode_seed), so reset(seed={seed[0] if len(seed) else 0}) "
                "seeds every env, each differently"
            )
        if seed is not None:
            seed = check_seed(seed)
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(0, _SEED_LIMIT))
        self._core.reset(seed)
        self._started = True
        self._ended[:] = False
        return self._out(self._obs), self._infos(False)

    def step(
        self, actions: Any
    ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Dict[str, Any]]:
        """Takes one decision in every environment (``actions``: one action
        index per env). Returns ``(observations, rewards, terminated,
        truncated, infos)``."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions)
        if a.ndim > 1 or a.size != self.num_envs:
            raise ValueError(f"expected {self.num_envs} actions (one per env), got shape {a.shape}")
        a = a.reshape(-1)
        n = self.single_action_space.n
        if a.dtype.kind == "f":
            raise TypeError(f"actions must be integer action indices in 0..{n - 1}, not floats: {a.tolist()}")
        if a.dtype.kind not in "iu":
            # Strings, or Python ints beyond int64: checked one by one, so
            # that the error names the first bad action.
            for i, x in enumerate(a.tolist()):
                check_action(x, n, what=f"action of env {i}")
        bad = np.flatnonzero((a < 0) | (a >= n))
        if bad.size:
            i = int(bad[0])
            check_action(int(a[i]), n, what=f"action of env {i}")
        a = a.astype(np.int64)
        # Masked actions are dropped as in Env (the no-op is taken), and
        # reported per env: infos["invalid_action"].
        m = self._masks
        invalid = ~m[np.arange(self.num_envs), a] if m.shape == (self.num_envs, n) else None
        self._core.step(a)  # refuses arrays that were resized
        self._invalid = invalid
        np.logical_or(self._terminated, self._truncated, out=self._ended)
        out = self._out
        return (
            out(self._obs),
            out(self._rewards),
            out(self._terminated),
            out(self._truncated),
            self._infos(True),
        )

    def action_masks(self) -> np.ndarray:
        """The valid actions of every env's current decision, bool ``(num_envs, n_actions)``."""
        return self._out(self._masks)

    def _out(self, a: np.ndarray) -> np.ndarray:
        return a.copy() if self._copy else a

    def _infos(self, stepped: bool) -> Dict[str, Any]:
        out = self._out
        infos: Dict[str, Any] = {
            "robot": out(self._robots),
            "time": out(self._time),
            "wafers_done": out(self._wafers),
            "action_mask": out(self._masks),
        }
        if stepped:
            infos["substeps"] = out(self._substeps)
            infos["discount"] = out(self._discounts)
            infos["invalid_action"] = self._invalid
        if stepped and self._ended.any():
            ended = self._ended.copy()
            infos["final_obs"] = out(self._final_obs)
            infos["_final_obs"] = ended
            infos["final_info"] = {
                "wafers_done": out(self._final_wafers),
                "_wafers_done": ended,
                "episode_return": out(self._final_returns),
                "_episode_return": ended,
            }
            infos["_final_info"] = ended
        return infos

    @property
    def masks(self) -> np.ndarray:
        """The runtime's mask array itself (overwritten by every step)."""
        return self._masks

    def episode_seed(self, i: int, k: int) -> int:
        """The seed of episode ``k`` of env ``i`` since the last reset."""
        return self._core.episode_seed(i, k)

    @property
    def episodes(self) -> np.ndarray:
        """Episodes finished per env since the last reset."""
        return np.asarray(self._core.episodes, dtype=np.int64)

    def __repr__(self) -> str:
        return f"<ctool.VecEnv {self.program.tool!r} num_envs={self.num_envs}>"
