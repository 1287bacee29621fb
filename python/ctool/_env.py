"""``ctool.Env``: one simulated cluster tool as a Gymnasium environment."""

from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Tuple

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _core
from ._program import Program, SpecLike, compile

#: Seeds drawn for episodes after the first are below this (the runtime takes u64).
_SEED_LIMIT = 2**63
# Seeds are the runtime's u64.
SEED_MAX = 2**64 - 1


def check_seed(seed: Any, what: str = "seed") -> int:
    """``seed`` as the runtime's u64 seed, or a ValueError (TypeError for a
    non-integer) that names it and the range."""
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{what} must be an integer in 0..2**64-1, not {seed!r}")
    seed = int(seed)
    if not 0 <= seed <= SEED_MAX:
        raise ValueError(f"{what} must be in 0..2**64-1, not {seed}")
    return seed


def check_action(action: Any, n_actions: int, what: str = "action") -> int:
    """``action`` as an action index, or a ValueError (TypeError for a
    non-integer such as ``1.5`` or ``"pick"``) that names the valid range:
    an action is never truncated or wrapped."""
    if isinstance(action, np.ndarray) and action.size == 1:
        action = action.reshape(())[()]  # what a policy's predict() returns
    if isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer)):
        raise TypeError(f"{what} must be an integer action index in 0..{n_actions - 1}, not {action!r}")
    action = int(action)
    if not 0 <= action < n_actions:
        raise ValueError(f"{what} {action} is out of range 0..{n_actions - 1}")
    return action


class Env(gym.Env):
    """One simulated cluster tool over the Rust runtime.

    One :meth:`step` is one robot decision (a sub-step): robots decide in
    declaration order and simulated time advances by ``dt`` after the last
    robot's decision (docs/semantics.md). The action space is
    ``Discrete(program.n_actions)`` over the whole action table; only the
    current robot's legal actions are valid (:meth:`action_masks`, the
    sb3-contrib ``MaskablePPO`` convention). A masked action is ignored, as
    the reference simulator does, and reported as ``info["invalid_action"]``.

    Args:
        spec: a path, ``.ctool`` text or a :class:`ctool.Program`.
        dt: time step in s (0 = event-driven); default: the spec's ``run`` block.
        horizon: episode length in s; default: the spec's ``run`` block.
        obs: observation layout: ``"time-left"`` (the time value is the time
            left as a fraction of the episode) or ``"reference"`` (the
            reference's vector bit for bit).
        seed: seed of the first :meth:`reset` that is given none.
        rng: ``"seeded"`` (xoshiro256++ seeded by the episode seed) or
            ``"reference"`` (CPython's ``random`` seeded with 42 at every
            reset, as the reference).
        reward: reward weights to override, e.g. ``{"progress": 0.02}``
            (keys: completion, progress, idle_move, prediction_move,
            parallel_processing, pending_time); default: the spec's.
        skip_forced: step through decisions whose only legal action is the
            no-op; their rewards are added to the step before them,
            discounted by ``gamma`` per sub-step.
        gamma: discount of the skipped sub-steps' rewards.
        render_mode: ``None`` or ``"ansi"``.

    Episodes end with ``terminated`` when the tool has run empty and with
    ``truncated`` at the time limit, as the runtime reports them. The episode
    seeded ``s`` (``reset(seed=s)``) is episode ``s`` of ``ctoolc simulate``
    / ``ctool.evaluate`` for the same ``dt``, ``horizon`` and ``rng``.
    ``info`` holds ``robot`` (the robot to act next, an index into
    ``program.robots``), ``time`` (s), ``wafers_done``; after a step also
    ``invalid_action`` and ``substeps``.
    """

    metadata = {"render_modes": ["ansi"]}

    def __init__(
        self,
        spec: SpecLike,
        dt: Optional[float] = None,
        horizon: Optional[float] = None,
        obs: str = "time-left",
        seed: Optional[int] = None,
        rng: str = "seeded",
        reward: Optional[Mapping[str, float]] = None,
        skip_forced: bool = False,
        gamma: float = 1.0,
        render_mode: Optional[str] = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'ansi', not {render_mode!r}")
        self.program: Program = compile(spec)
        self._core = _core.EnvCore(
            self.program._core,
            dt=dt,
            horizon=horizon,
            obs=obs,
            rng=rng,
            reward=dict(reward) if reward is not None else None,
            skip_forced=skip_forced,
            gamma=gamma,
        )
        self.render_mode = render_mode
        self.action_space = spaces.Discrete(self._core.n_actions)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self._core.obs_len,), dtype=np.float32)
        self._init_seed = seed

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
    ) -> Tuple[np.ndarray, Dict[str, Any]]:
        """Starts an episode. With ``seed`` the episode is seeded ``seed`` and
        the environment's generator reseeded; without it the episode seed is
        drawn from that generator (seeded by the constructor's ``seed``, if
        any, at the first reset). Returns ``(observation, info)``."""
        if seed is None and self._init_seed is not None:
            seed, self._init_seed = self._init_seed, None
        if seed is not None:
            seed = check_seed(seed)
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(0, _SEED_LIMIT))
        obs = self._core.reset(seed)
        return obs, self._info()

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, Dict[str, Any]]:
        """Takes the current robot's decision ``action`` (an action index).
        Returns ``(observation, reward, terminated, truncated, info)``."""
        action = check_action(action, self._core.n_actions)
        obs, reward, terminated, truncated, invalid, substeps = self._core.step(action)
        info = self._info()
        info["invalid_action"] = invalid
        info["substeps"] = substeps
        return obs, reward, terminated, truncated, info

    def action_masks(self) -> np.ndarray:
        """The valid actions of the current decision, a bool array of
        ``n_actions`` (what sb3-contrib's ``MaskablePPO`` asks for)."""
        return self._core.action_masks()

    def _info(self) -> Dict[str, Any]:
        c = self._core
        return {"robot": c.robot, "time": c.time, "wafers_done": c.wafers_done}

    def render(self) -> Optional[str]:
        """With ``render_mode="ansi"``: one line with the time, the robot to act and the wafers done."""
        if self.render_mode != "ansi":
            return None
        c = self._core
        return f"t={c.time:.2f} s robot={self.program.robots[c.robot]} wafers_done={c.wafers_done}"

    # Read-only views of the runtime's state.

    @property
    def robot(self) -> int:
        """The robot to act (index into ``program.robots``)."""
        return self._core.robot

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return self._core.time

    @property
    def wafers_done(self) -> int:
        """Wafers returned to the load port in this episode."""
        return self._core.wafers_done

    @property
    def wafers_done_by_type(self) -> List[int]:
        """With wafer types: the wafers returned per type, in the order of
        ``program.wafer_types`` (they sum to ``wafers_done``); empty without."""
        return self._core.wafers_done_by_type

    @property
    def episode_seed(self) -> int:
        """The seed of the running episode."""
        return self._core.seed

    @property
    def dt(self) -> float:
        """Time step, s."""
        return self._core.dt

    @property
    def horizon(self) -> float:
        """Episode length, s."""
        return self._core.horizon

    @property
    def obs(self) -> str:
        """Observation layout."""
        return self._core.obs

    @property
    def reward_weights(self) -> Dict[str, float]:
        """The reward weights in use."""
        return dict(self._core.reward)

    def forced(self) -> bool:
        """True when the current robot's only legal action is its no-op."""
        return self._core.forced()

    def noop(self) -> int:
        """The current robot's no-op."""
        return self._core.noop()

    def __repr__(self) -> str:
        return f"<ctool.Env {self.program.tool!r} dt={self.dt} horizon={self.horizon} obs={self.obs!r}>"
