"""Compiled programs: ``ctool.compile`` and ``ctool.Program``."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, NamedTuple, Optional, Tuple, Union

from . import _core

#: What ``ctool.compile`` and the environments accept as a spec: a path (a
#: ``.ctool`` file, a reference ``.json`` config or a run folder), ``.ctool``
#: text, or a compiled :class:`Program`.
SpecLike = Union["Program", str, "os.PathLike[str]"]


class Action(NamedTuple):
    """One entry of the action table."""

    #: The robot that takes it.
    robot: str
    #: ``no_op``, ``pick``, ``place`` or ``move``.
    command: str
    #: The arm (1-based); 0 for ``no_op`` and ``move``.
    arm: int
    #: The target module; ``None`` for ``no_op``.
    target: Optional[str]


@dataclass(frozen=True)
class Bound:
    """An upper bound on the tool's throughput that no scheduler can beat.

    The compiler's robot-aware bound (``ctoolc check`` prints it; derivation
    in docs/analysis.md): a linear program over the wafer rates every module
    group and every robot can sustain, with the shortest process times the
    variation allows, and over a horizon the ramp from the spec's start state.
    ``float(bound)`` is the steady rate; :meth:`within` the rate over an
    episode of a given length (what ``simulate``'s "% of bound" uses).
    """

    #: Steady state, wafers per hour.
    wafers_per_hour: float
    #: The saturated resources (module groups as written, robots).
    bottleneck: Tuple[str, ...]
    #: Which bound this is (``"lp"``; ``"mean"`` for :attr:`Program.mean_bound`;
    #: ``"ceiling"`` when the compiler could not compute the LP bound and the
    #: module-group ceiling stands in).
    kind: str = "lp"
    #: The earliest time a first wafer can be back in the load port, s.
    first_done_s: float = 0.0
    #: The whole bound (its lines and limiting resources), as the compiler stores it.
    details: Dict[str, Any] = field(default_factory=dict, compare=False, repr=False)
    _within: Optional[Callable[[float], Optional[float]]] = field(default=None, compare=False, repr=False)

    def within(self, horizon: float = 3600.0) -> float:
        """The most wafers per hour any schedule finishes in ``horizon`` seconds."""
        if self._within is None:
            return self.wafers_per_hour
        v = self._within(float(horizon))
        return self.wafers_per_hour if v is None else v

    def __float__(self) -> float:
        return self.wafers_per_hour


@dataclass(frozen=True)
class RunParams:
    """The spec's ``run`` block: the default time step and episode length."""

    #: Time step, s (0 = event-driven).
    dt: float
    #: Episode length, s.
    horizon: float


class Program:
    """A compiled tool: the action table, the observation layout, the run
    parameters and the throughput bound. Made by :func:`compile`; shared by
    every environment built from it."""

    def __init__(self, core: _core.ProgramCore) -> None:
        self._core = core

    @property
    def tool(self) -> str:
        """The tool's name."""
        return self._core.tool

    @property
    def hash(self) -> str:
        """The program's content hash (SHA-256, hex), as run folders record it."""
        return self._core.hash

    @property
    def name(self) -> str:
        """The file the spec came from (``<string>`` for text)."""
        return self._core.name

    @property
    def source(self) -> str:
        """The ``.ctool`` text (the imported text for a reference ``.json``)."""
        return self._core.source

    @property
    def warnings(self) -> str:
        """Rendered warnings and advice of the compiler (empty when none)."""
        return self._core.warnings

    @property
    def warning_codes(self) -> List[str]:
        """Codes of the warnings."""
        return self._core.warning_codes

    @property
    def n_actions(self) -> int:
        """Number of actions (the size of the ``Discrete`` action space)."""
        return self._core.n_actions

    @property
    def obs_len(self) -> int:
        """Length of the observation vector."""
        return self._core.obs_len

    @property
    def robots(self) -> List[str]:
        """Robot names in decision order (``info["robot"]`` indexes this list)."""
        return self._core.robots

    @property
    def modules(self) -> List[str]:
        """Module names in declaration order."""
        return self._core.modules

    @property
    def wafer_types(self) -> List[str]:
        """Wafer types (named recipes) in declaration order; empty for a
        tool with one unnamed recipe."""
        return self._core.wafer_types

    @property
    def robot_actions(self) -> List[Tuple[int, int]]:
        """Per robot, the range ``[start, end)`` of its actions."""
        return self._core.robot_actions

    @property
    def actions(self) -> List[str]:
        """Every action as text, e.g. ``"VTM pick arm 1 Chamber1.1"``, indexed by action id."""
        return self._core.action_strings

    @property
    def action_table(self) -> List[Action]:
        """Every action as ``(robot, command, arm, target)``, indexed by action id."""
        return [Action(*a) for a in self._core.actions]

    @property
    def observation_names(self) -> List[str]:
        """The name of every observation value, e.g. ``unit[Chamber1.1].waypoint``."""
        return self._core.observation_names

    @property
    def run(self) -> RunParams:
        """The ``run`` block (the program's defaults where it sets nothing):
        the environments' default ``dt`` and ``horizon``."""
        dt, horizon = self._core.run
        return RunParams(dt=dt, horizon=horizon)

    @property
    def reward(self) -> Dict[str, float]:
        """The spec's reward weights."""
        return dict(self._core.reward)

    @property
    def variation(self) -> float:
        """Process-time variation v (factors from U[1 - v, 1 + v])."""
        return self._core.variation

    @property
    def wafers(self) -> int:
        """Wafers in the load port at reset."""
        return self._core.wafers

    @property
    def bound(self) -> Bound:
        """The robot-aware throughput bound and what limits it (the
        module-group ceiling when the compiler has no LP bound)."""
        raw = self._core.bound_json
        if raw is None:
            wph, bottleneck, details = self._core.ceiling
            return Bound(wafers_per_hour=wph, bottleneck=tuple(bottleneck), kind="ceiling", details=json.loads(details))
        b = json.loads(raw)
        return Bound(
            wafers_per_hour=b["steady_wafers_per_hour"],
            bottleneck=tuple(r["name"] for r in b["limiting"]),
            first_done_s=b["first_done_s"],
            details=b,
            _within=self._core.bound_within,
        )

    @property
    def mean_bound(self) -> Optional[Bound]:
        """With process-time variation: the bound on the *mean* count over
        the draws of any scheduler that does not know the draws to come
        (docs/analysis.md §9, "The mean bound"; compare it with a mean over episodes).
        ``None`` without variation, where it equals :attr:`bound`."""
        raw = self._core.bound_json
        if raw is None:
            return None
        m = json.loads(raw).get("mean")
        if m is None:
            return None
        return Bound(
            wafers_per_hour=m["steady_wafers_per_hour"],
            bottleneck=tuple(r["name"] for r in m["limiting"]),
            kind="mean",
            first_done_s=m["first_done_s"],
            details=m,
            _within=self._core.mean_bound_within,
        )

    @property
    def ceiling(self) -> Bound:
        """The compiler's module-group ceiling (nominal process times, no
        robot coordination): ``ctoolc check``'s "throughput ceiling"."""
        wph, bottleneck, details = self._core.ceiling
        return Bound(wafers_per_hour=wph, bottleneck=tuple(bottleneck), kind="ceiling", details=json.loads(details))

    def to_json(self) -> str:
        """The program as JSON, as ``ctoolc compile`` writes it."""
        return self._core.to_json()

    def __reduce__(self) -> Tuple[Any, Tuple[str]]:
        # Pickled as its .ctool text (compiled again on loading), so that
        # environment factories that capture a program can be sent to
        # subprocesses (SB3's SubprocVecEnv, Gymnasium's AsyncVectorEnv, Ray).
        return (compile, (self.source,))

    def __repr__(self) -> str:
        return f"<ctool.Program {self.tool!r} from {self.name!r}: {self.n_actions} actions, obs {self.obs_len}>"


def compile(spec: SpecLike, masks: str = "spec") -> Program:
    """Checks and compiles a spec as the ``ctoolc`` commands do.

    ``spec`` is a path (``str`` or ``os.PathLike``) to a ``.ctool`` file, a
    reference simulator ``.json`` config (imported first) or a run folder
    (its ``spec.ctool``), or ``.ctool`` text (a ``str`` holding a newline or
    a ``{``), or an already compiled :class:`Program` (returned as is).

    ``masks="auto"`` compiles synthesised masks (the maximally permissive
    proved-safe supervisor, docs/analysis.md section 11) in place of the
    spec's deadlock patterns, as ``--masks auto`` does; ``"spec"`` (the
    default) the masks the spec declares. A compiled :class:`Program` is
    returned as it is whatever ``masks`` says.

    Raises :class:`ctool.SpecError` when the spec has errors: its message and
    ``diagnostics`` attribute hold the rendered miette diagnostics (as
    ``ctoolc check`` prints them, without colour), ``codes`` their codes.
    Raises ``FileNotFoundError`` (or another ``OSError``) for a file that
    cannot be read. Warnings do not raise: see :attr:`Program.warnings`.
    """
    if isinstance(spec, Program):
        return spec
    if not isinstance(spec, (str, os.PathLike)):
        raise TypeError(f"a spec is a path, .ctool text or a ctool.Program, not {type(spec).__name__}")
    return Program(_core.compile(spec, masks))
