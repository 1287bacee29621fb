"""ctool for Python: Gymnasium environments over the ctool runtime.

* :func:`compile` checks and compiles a ``.ctool`` spec (or a reference
  ``.json`` config, or a run folder's spec) into a :class:`Program`; a spec
  with errors raises :class:`SpecError` with the rendered diagnostics.
* :class:`Env` is one simulated tool as a ``gymnasium.Env`` (one step = one
  robot decision, ``Discrete`` actions with :meth:`Env.action_masks`).
* :class:`VecEnv` steps many of them in parallel in Rust, into preallocated
  numpy arrays (a ``gymnasium.vector.VectorEnv``).
* :func:`baseline` and :class:`Policy` act on an :class:`Env`;
  :func:`evaluate` runs the evaluation protocol of ``ctoolc simulate``.
"""

from ._core import SpecError, __version__
from ._env import Env
from ._policy import Baseline, Evaluation, Policy, baseline, baselines, evaluate
from ._program import Action, Bound, Program, RunParams, compile
from ._vec import VecEnv

__all__ = [
    "Action",
    "Baseline",
    "Bound",
    "Env",
    "Evaluation",
    "Policy",
    "Program",
    "RunParams",
    "SpecError",
    "VecEnv",
    "__version__",
    "baseline",
    "baselines",
    "compile",
    "evaluate",
]
