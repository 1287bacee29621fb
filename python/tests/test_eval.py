"""ctool.evaluate against `ctoolc simulate` / `ctoolc eval` (the built
binary: $CTOOLC, target/{release,debug}/ctoolc, or `cargo run --release -p ctoolc`),
and policies acting on ctool.Env."""

import numpy as np
import pytest

import ctool
from conftest import RADIAL, ROOT, TRACK, ctoolc_json

POLICY = ROOT / "examples" / "policies" / "radial"


SINGLE8 = ROOT / "suite" / "single-8.ctool"


@pytest.mark.parametrize(
    "spec,policy",
    [(RADIAL, "greedy"), (TRACK, "greedy"), (TRACK, "paper-track"), (RADIAL, "random"), (SINGLE8, "cyclic")],
)
def test_evaluate_equals_ctoolc_simulate(spec, policy):
    e = ctool.evaluate(spec, policy, episodes=3, dt=0.1, horizon=3600, seed=0)
    cli = ctoolc_json("simulate", str(spec), "--policy", policy, "--dt", "0.1", "--horizon", "3600", "--episodes", "3", "--seed", "0")
    assert e.upeh == [x["upeh"] for x in cli["episodes"]]
    assert e.wafers == [x["wafers"] for x in cli["episodes"]]
    assert [x["moving_dist"] for x in e.episodes] == [x["moving_dist"] for x in cli["episodes"]]
    assert [x["reward_sum"] for x in e.episodes] == [x["reward_sum"] for x in cli["episodes"]]
    assert e.upeh_mean == cli["upeh_mean"] and e.upeh_ci95 == cli["upeh_ci95"]


def test_evaluate_a_trained_policy_equals_ctoolc_eval():
    e = ctool.evaluate(None, str(POLICY), episodes=2)
    cli = ctoolc_json("eval", str(POLICY), "--episodes", "2")
    row = cli["results"][0]
    assert row["policy"].startswith("ppo")
    assert e.upeh == row["episodes"]
    assert e.upeh_mean == row["upeh_mean"]
    assert ctool.evaluate(RADIAL, ctool.Policy(POLICY), episodes=2).upeh == e.upeh


def test_acting_on_env_equals_evaluate():
    for policy in [ctool.baseline("lookahead"), ctool.Policy(POLICY)]:
        ev = ctool.evaluate(RADIAL, policy, episodes=2, dt=0.5, horizon=600, seed=4)
        env = policy.make_env(dt=0.5, horizon=600) if isinstance(policy, ctool.Policy) else ctool.Env(RADIAL, dt=0.5, horizon=600)
        for k, seed in enumerate([4, 5]):
            env.reset(seed=seed)
            reward = 0.0
            while True:
                _, r, term, trunc, info = env.step(policy.act(env))
                reward += r
                if term or trunc:
                    break
            assert info["wafers_done"] == ev.wafers[k]
            assert reward == ev.episodes[k]["reward_sum"]


def test_policy_checks_program_and_layout():
    pol = ctool.Policy(POLICY)
    assert pol.obs == "time-left" and pol.stem == "best"
    assert pol.eval_protocol == (0.1, 3600.0)
    assert pol.program.hash == ctool.compile(RADIAL).hash
    env = ctool.Env(RADIAL, obs="reference")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="layout"):
        pol.act(env)
    other = ctool.Env(TRACK)
    other.reset(seed=0)
    with pytest.raises(ValueError, match="another program"):
        pol.act(other)
    with pytest.raises(ValueError, match="another program"):
        ctool.evaluate(TRACK, pol, episodes=1)
    with pytest.raises(FileNotFoundError):
        ctool.Policy(ROOT / "examples")
    with pytest.raises(RuntimeError):
        pol.act(ctool.Env(RADIAL))  # not reset


def test_evaluate_bad_input():
    for n in [0, 10**9]:
        with pytest.raises(ValueError):
            ctool.evaluate(RADIAL, "greedy", episodes=n)
    with pytest.raises(ValueError):
        ctool.evaluate(RADIAL, "greedy", dt=-1)
    with pytest.raises(ValueError):
        ctool.evaluate(RADIAL, "nobody")
    with pytest.raises(ValueError):
        ctool.evaluate(None, "greedy")
    with pytest.raises(TypeError):
        ctool.evaluate(RADIAL, 3)
    assert set(ctool.baselines()) == {"random", "greedy", "lookahead", "paper-track"}


def test_evaluation_fields():
    e = ctool.evaluate(RADIAL, "greedy", episodes=1, dt=1.0, horizon=500)
    assert e.upeh_ci95 is None and e.seeds == [0] and e.rng == "seeded"
    assert e.dt == 1.0 and e.horizon == 500.0
    assert np.isclose(e.upeh[0], e.wafers[0] * 3600 / 500)
    assert list(e) == e.upeh and len(e) == 1 and e[0] == e.upeh[0]


def test_the_planner_and_unknown_names():
    # Every policy the command line has, the planner too, with its results.
    name = "rollout:h=60,n=1,ev=on"
    e = ctool.evaluate(RADIAL, name, episodes=2, dt=1.0, horizon=300.0, seed=3)
    cli = ctoolc_json("simulate", str(RADIAL), "--policy", name, "--dt", "1", "--horizon", "300", "--episodes", "2", "--seed", "3")
    assert e.wafers == [x["wafers"] for x in cli["episodes"]]
    assert ctool.baseline(name).name == name
    # An unknown name is an error that lists the names, never a fallback.
    with pytest.raises(ValueError, match="unknown policy `nope`; policies: random, greedy, lookahead, paper-track, rollout"):
        ctool.baseline("nope")
    with pytest.raises(ValueError, match="unknown policy"):
        ctool.evaluate(RADIAL, "nope", episodes=1, horizon=60.0)
    with pytest.raises(ValueError, match="rollout:h=-5"):
        ctool.baseline("rollout:h=-5")
    # A policy that cannot schedule the tool says why.
    with pytest.raises(ValueError, match="`paper-track` does not fit `radial`"):
        ctool.evaluate(RADIAL, "paper-track", episodes=1, horizon=60.0)
    env = ctool.Env(RADIAL)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="does not fit"):
        ctool.baseline("paper-track").act(env)
