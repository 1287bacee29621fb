"""Baselines, trained policies and the evaluation protocol."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any, Dict, Iterator, List, Optional, Tuple, Union

from . import _core
from ._env import Env
from ._program import Program, SpecLike, compile


def _env_core(env: Any) -> _core.EnvCore:
    e = getattr(env, "unwrapped", env)
    core = getattr(e, "_core", None)
    if not isinstance(core, _core.EnvCore):
        raise TypeError(f"expected a ctool.Env (or a wrapper of one), not {type(env).__name__}")
    return core


class Baseline:
    """A baseline scheduler of the runtime: ``random``, ``greedy``,
    ``lookahead`` or ``paper-track`` (see :func:`baselines`), or the rollout
    planner (``rollout:base=lookahead,h=120,n=1``: its options as
    ``ctoolc simulate --policy`` takes them). An unknown name raises
    ``ValueError`` with every name; a policy that cannot schedule a tool
    (``paper-track`` on a radial one) raises when it meets it.

    :meth:`act` picks a legal action for a :class:`ctool.Env`'s current
    decision; the policy is reset at each new episode of the env, as the
    evaluation protocol does. ``seed`` seeds ``random``.
    """

    def __init__(self, name: str, seed: int = 0) -> None:
        self._core = _core.BaselineCore(name, seed)

    @property
    def name(self) -> str:
        """The baseline's name."""
        return self._core.name

    @property
    def seed(self) -> int:
        """Its seed (used by ``random`` only)."""
        return self._core.seed

    def act(self, env: Any) -> int:
        """The action for ``env``'s current decision (``env``: a ``ctool.Env``
        or a Gymnasium wrapper of one)."""
        return self._core.act(_env_core(env))

    __call__ = act

    def __repr__(self) -> str:
        return f"<ctool.Baseline {self.name!r}>"


class Policy:
    """A trained policy: the best weights of a run folder (``ctoolc train
    --out runs/NAME``) or of a shipped policy folder
    (``examples/policies/radial``), acting deterministically (arg-max over
    the legal actions).

    It acts on environments of the program it was trained on
    (:attr:`program`, its folder's ``spec.ctool``) that observe in its layout
    (:attr:`obs`): :meth:`make_env` builds one.
    """

    def __init__(self, path: Union[str, "os.PathLike[str]"]) -> None:
        self._core = _core.TrainedCore(os.fspath(path))
        self.program: Program = Program(self._core.program)

    @property
    def path(self) -> str:
        """The folder."""
        return self._core.path

    @property
    def stem(self) -> str:
        """Which weights were loaded: ``best`` or a checkpoint's name."""
        return self._core.stem

    @property
    def obs(self) -> str:
        """The observation layout it was trained with."""
        return self._core.obs

    @property
    def reward(self) -> Dict[str, float]:
        """The reward weights it was trained with."""
        return dict(self._core.reward)

    @property
    def eval_protocol(self) -> Tuple[float, float]:
        """The run's own evaluation protocol: ``(dt, horizon)``."""
        return self._core.eval_protocol

    @property
    def config(self) -> Dict[str, Any]:
        """The run's training configuration."""
        return json.loads(self._core.config_json)

    def make_env(self, dt: Optional[float] = None, horizon: Optional[float] = None, **kwargs: Any) -> Env:
        """A :class:`ctool.Env` of the policy's program that observes as it was
        trained; ``dt`` and ``horizon`` default to the run's evaluation
        protocol, other arguments go to ``ctool.Env``."""
        d, h = self.eval_protocol
        kwargs.setdefault("obs", self.obs)
        kwargs.setdefault("reward", self.reward)
        return Env(self.program, dt=d if dt is None else dt, horizon=h if horizon is None else horizon, **kwargs)

    def act(self, env: Any) -> int:
        """The deterministic action for ``env``'s current decision."""
        return self._core.act(_env_core(env))

    __call__ = act

    def __repr__(self) -> str:
        return f"<ctool.Policy {self.path!r} ({self.stem}) for {self.program.tool!r}>"


PolicyLike = Union[str, "os.PathLike[str]", Baseline, Policy]


def baseline(name: str, seed: int = 0) -> Baseline:
    """The baseline ``name`` (``random``, ``greedy``, ``lookahead``, ``paper-track``) or the
    rollout planner (``rollout:...``): see :class:`Baseline`."""
    return Baseline(name, seed)


def baselines() -> Dict[str, str]:
    """Every baseline's name and a one-line description."""
    return dict(_core.baselines())


def _as_policy(policy: PolicyLike) -> Union[Baseline, Policy]:
    if isinstance(policy, (Baseline, Policy)):
        return policy
    if isinstance(policy, os.PathLike) or (isinstance(policy, str) and os.path.isdir(policy)):
        return Policy(policy)
    if isinstance(policy, str):
        return Baseline(policy)
    raise TypeError(f"policy must be a baseline name, a run folder, a Baseline or a Policy, not {type(policy).__name__}")


@dataclass(frozen=True)
class Evaluation:
    """The result of :func:`evaluate`: UPEH (wafers completed in the horizon,
    scaled to one hour) per episode, in seed order, and the protocol. As a
    sequence it is the UPEH per episode."""

    #: The policy's name (``ppo`` for a trained policy).
    policy: str
    #: UPEH per episode.
    upeh: List[float]
    #: Mean UPEH.
    upeh_mean: float
    #: Half-width of the 95% confidence interval of the mean (``None`` for one episode).
    upeh_ci95: Optional[float]
    #: Wafers per episode.
    wafers: List[int]
    #: Seeds of the episodes.
    seeds: List[int]
    #: Time step, s.
    dt: float
    #: Episode length, s.
    horizon: float
    #: Generator.
    rng: str
    #: Mean robot travel per episode, mm.
    moving_dist_mean: float
    #: Sub-steps simulated in all episodes.
    substeps: int
    #: Every episode's totals (reward sum, utilisation, masked actions, ...).
    episodes: List[Dict[str, Any]] = field(repr=False)

    # As a sequence it is the UPEH per episode: ``list(ctool.evaluate(...))``.
    def __iter__(self) -> Iterator[float]:
        return iter(self.upeh)

    def __len__(self) -> int:
        return len(self.upeh)

    def __getitem__(self, k: int) -> float:
        return self.upeh[k]


def evaluate(
    spec: Optional[SpecLike],
    policy: PolicyLike,
    episodes: int = 5,
    dt: float = 0.1,
    horizon: float = 3600.0,
    seed: int = 0,
    rng: str = "seeded",
) -> Evaluation:
    """Evaluates ``policy`` on ``spec`` with the runtime's one evaluation
    protocol (``ctool_runtime::eval::evaluate``, what ``ctoolc simulate`` and
    ``ctoolc eval`` run): ``episodes`` episodes seeded ``seed``, ``seed + 1``,
    ... of ``horizon`` s at time step ``dt``, in parallel with the GIL
    released. The defaults are the paper's protocol.

    ``policy`` is a baseline name, a run folder, a :class:`Baseline` or a
    :class:`Policy`; ``spec`` may be ``None`` for a trained policy (its own
    program). A trained policy observes in its own layout and reward weights.
    ``random`` is seeded with ``seed``, as ``ctoolc simulate`` does.
    """
    p = _as_policy(policy)
    if spec is None:
        if not isinstance(p, Policy):
            raise ValueError("spec is needed for a baseline")
        program = p.program
    else:
        program = compile(spec)
    if episodes < 1:
        raise ValueError("episodes must be at least 1")
    if seed < 0:
        raise ValueError(f"seed must be >= 0, not {seed}")
    e = json.loads(_core.evaluate(program._core, p._core, episodes, float(dt), float(horizon), seed, rng))
    eps = e["episodes"]
    proto = e["protocol"]
    return Evaluation(
        policy=e["policy"],
        upeh=[x["upeh"] for x in eps],
        upeh_mean=e["upeh_mean"],
        upeh_ci95=e["upeh_ci95"],
        wafers=[x["wafers"] for x in eps],
        seeds=[x["seed"] for x in eps],
        dt=proto["dt"],
        horizon=proto["horizon"],
        rng=str(proto["rng"]).lower(),
        moving_dist_mean=e["moving_dist_mean"],
        substeps=e["substeps"],
        episodes=eps,
    )
