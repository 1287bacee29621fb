"""The examples in examples/python: they compile, and each runs a few
hundred steps when its packages (torch, sb3-contrib, ray) are installed
(skipped otherwise)."""

import os
import subprocess
import sys

import pytest

from conftest import ROOT, ctoolc_command

EXAMPLES = ROOT / "examples" / "python"


@pytest.mark.parametrize("name", ["maskable_ppo.py", "cleanrl_ppo.py", "ray_sweep.py", "ray_suite.py"])
def test_example_compiles(name):
    path = EXAMPLES / name
    compile(path.read_text(), str(path), "exec")


def _run(name, *args, env=None):
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, **(env or {})},
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout


def test_maskable_ppo_smoke():
    pytest.importorskip("sb3_contrib")
    out = _run("maskable_ppo.py", "--timesteps", "256", "--n-envs", "2", "--eval-horizon", "60")
    assert "MaskablePPO" in out and "UPEH" in out


def test_cleanrl_ppo_smoke():
    pytest.importorskip("torch")
    out = _run("cleanrl_ppo.py", "--total-steps", "512", "--num-envs", "4", "--num-steps", "64",
               "--eval-horizon", "60", "--eval-episodes", "2")
    assert "deterministic policy" in out


def test_ray_sweep_smoke():
    pytest.importorskip("ray")
    exe = ctoolc_command()
    env = {"CTOOLC": exe[0]} if len(exe) == 1 else {}
    out = _run("ray_sweep.py", "eval", "--policies", "greedy", "examples/policies/radial", "--seeds", "0", "1",
               "--dt", "1", "--horizon", "200", env={**env, "RAY_ENABLE_UV_RUN_RUNTIME_ENV": "0"})
    assert out.count("| greedy |") == 2


def test_suite_rows_match_the_committed_table():
    """The suite's row function (what each Ray task runs) gives the committed
    numbers of docs/suite.json on the one-robot tools, greedy and lookahead
    (the planner's columns take minutes)."""
    out = _run("ray_suite.py", "--local", "--tools", "single-2", "dual-2", "single-4", "--skip", "rollout")
    assert "3 rows, 0 differences" in out, out


def test_suite_generator_is_current():
    """suite/generate.py writes exactly the committed generated tools."""
    out = subprocess.run([sys.executable, str(ROOT / "suite" / "generate.py"), "--check"], capture_output=True,
                         text=True)
    assert out.returncode == 0, out.stderr
