"""ctool.Env: the Gymnasium checker, masks and observations against the
reference traces, random masked steps, seeding, episode ends, bad input."""

import json
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ctool
from conftest import RADIAL, REFERENCE, ROOT, TRACK


@pytest.mark.parametrize("spec", [RADIAL, TRACK])
@pytest.mark.parametrize("obs", ["time-left", "reference"])
def test_check_env(spec, obs):
    with warnings.catch_warnings():
        # The observation is unbounded (positions and times are not clipped).
        warnings.filterwarnings("ignore", message=".*Box observation space m.*infinity.*")
        warnings.filterwarnings("ignore", message=".*not having a spec.*")
        check_env(ctool.Env(spec, obs=obs))


def _mask_bits(hex_mask, n):
    b = bytes.fromhex(hex_mask)
    return np.array([(b[k // 8] >> (k % 8)) & 1 == 1 for k in range(n)])


@pytest.mark.parametrize(
    "trace,config",
    [
        ("radial_ref_dt1.jsonl", "radial.json"),
        ("radial_ref_dt0.1.jsonl", "radial.json"),
        ("track_ref_dt1.jsonl", "track.json"),
        ("track_ref_dt0.1.jsonl", "track.json"),
    ],
)
def test_masks_and_observations_equal_the_reference_trace(trace, config):
    lines = (REFERENCE / "traces" / trace).read_text().splitlines()
    head = json.loads(lines[0])
    records = [json.loads(x) for x in lines[1:-1]]
    env = ctool.Env(REFERENCE / config, dt=head["dt"], horizon=head["horizon_s"], obs="reference", rng="reference")
    assert env.program.n_actions == head["n_actions"]
    obs, info = env.reset(seed=0)
    np.testing.assert_array_equal(obs, np.array(head["obs_reset"], dtype=np.float32))
    for rec in records:
        assert info["robot"] == rec["robot"]
        assert info["time"] == rec["t"]
        np.testing.assert_array_equal(env.action_masks(), _mask_bits(rec["mask"], head["n_actions"]), err_msg=f"step {rec['i']}")
        obs, r, term, trunc, info = env.step(rec["a"])
        assert not info["invalid_action"]
        assert info["wafers_done"] == rec["done"]
        assert (term or trunc) == rec["term"]
        if "obs" in rec:
            np.testing.assert_array_equal(obs, np.array(rec["obs"], dtype=np.float32), err_msg=f"step {rec['i']}")
    assert term or trunc


def _random_episode(env, rng, steps):
    obs, info = env.reset(seed=int(rng.integers(1 << 32)))
    out = []
    for _ in range(steps):
        mask = env.action_masks()
        assert mask.dtype == np.bool_ and mask.shape == (env.action_space.n,)
        assert mask.any()
        lo, hi = env.program.robot_actions[info["robot"]]
        assert not mask[:lo].any() and not mask[hi:].any()
        a = int(rng.choice(np.flatnonzero(mask)))
        obs, r, term, trunc, info = env.step(a)
        assert not info["invalid_action"]
        assert obs.dtype == np.float32 and np.isfinite(obs).all() and np.isfinite(r)
        out.append((a, r, obs))
        if term or trunc:
            obs, info = env.reset()
    return out


@pytest.mark.parametrize("spec", [RADIAL, TRACK])
def test_ten_thousand_random_masked_steps(spec):
    env = ctool.Env(spec, horizon=300.0)
    _random_episode(env, np.random.default_rng(1), 10_000)


def test_same_seed_same_trajectory():
    def run():
        env = ctool.Env(TRACK, dt=0.5, horizon=200.0)
        return _random_episode(env, np.random.default_rng(7), 3000)

    a, b = run(), run()
    assert [x[:2] for x in a] == [x[:2] for x in b]
    assert all(np.array_equal(x[2], y[2]) for x, y in zip(a, b))


def test_seeding_follows_gymnasium():
    env = ctool.Env(RADIAL)
    o1, _ = env.reset(seed=3)
    assert env.episode_seed == 3
    o2, _ = env.reset()  # drawn from the generator reseeded with 3
    s2 = env.episode_seed
    env.reset(seed=3)
    env.reset()
    assert env.episode_seed == s2
    np.testing.assert_array_equal(o1, env.reset(seed=3)[0])
    # The constructor's seed seeds the first reset given none.
    e1, e2 = ctool.Env(RADIAL, seed=11), ctool.Env(RADIAL)
    e1.reset()
    e2.reset(seed=11)
    assert e1.episode_seed == e2.episode_seed == 11


def test_variation_depends_on_the_seed():
    def waf(seed):
        env = ctool.Env(RADIAL, dt=1.0, horizon=2000.0)
        env.reset(seed=seed)
        g = ctool.baseline("greedy")
        while True:
            _, _, term, trunc, info = env.step(g.act(env))
            if term or trunc:
                return info["time"], info["wafers_done"], env._core.moving_dist

    assert waf(1) == waf(1)
    assert waf(1) != waf(2)


def test_time_limit_is_truncated_not_terminated():
    env = ctool.Env(RADIAL, dt=1.0, horizon=5.0)
    env.reset(seed=0)
    n = 0
    while True:
        _, _, term, trunc, info = env.step(env.noop())
        n += 1
        if term or trunc:
            break
    assert trunc and not term
    assert info["time"] >= 5.0
    assert n == 5 * 2  # five 1-s rounds of two robots
    with pytest.raises(RuntimeError):
        env.step(0)


def test_masked_actions_are_ignored_and_reported():
    env = ctool.Env(RADIAL)
    env.reset(seed=0)
    masked = int(np.flatnonzero(~env.action_masks())[0])
    _, _, _, _, info = env.step(masked)
    assert info["invalid_action"]


def test_bad_input_raises():
    env = ctool.Env(RADIAL)
    with pytest.raises(RuntimeError):
        env.step(0)  # before reset
    env.reset(seed=0)
    for a in [-1, 35, 10**30, np.int64(35)]:
        with pytest.raises(ValueError, match="out of range 0..34"):
            env.step(a)
    for a in [1.5, np.float64(2.0), None]:
        with pytest.raises(TypeError, match="integer action index"):
            env.step(a)
    for s in [2**64, -1]:
        with pytest.raises(ValueError, match=r"seed must be in 0..2\*\*64-1"):
            env.reset(seed=s)
    env.step(np.int32(0))  # numpy integers are actions
    with pytest.raises((TypeError, ValueError)):
        env.step("pick")
    with pytest.raises(ValueError):
        env.reset(seed=-1)
    for kw in [dict(dt=-1.0), dict(horizon=0.0), dict(dt=float("nan")), dict(obs="pixels"), dict(rng="mt"),
               dict(reward={"speed": 1.0}), dict(gamma=0.0), dict(render_mode="human")]:
        with pytest.raises(ValueError):
            ctool.Env(RADIAL, **kw)


def test_defaults_come_from_the_run_block_and_reward_overrides():
    env = ctool.Env(RADIAL)
    assert (env.dt, env.horizon) == (1.0, 1000.0)
    env = ctool.Env(RADIAL, reward={"progress": 0.0})
    assert env.reward_weights["progress"] == 0.0 and env.reward_weights["completion"] == 1.0


def test_skip_forced_never_offers_a_forced_decision():
    env = ctool.Env(TRACK, skip_forced=True, gamma=0.99)
    obs, info = env.reset(seed=0)
    rng = np.random.default_rng(0)
    skipped = 0
    for _ in range(2000):
        assert not env.forced()
        a = int(rng.choice(np.flatnonzero(env.action_masks())))
        _, _, term, trunc, info = env.step(a)
        skipped += info["substeps"] - 1
        if term or trunc:
            env.reset()
    assert skipped > 0


def test_policies_act_on_wrapped_envs():
    import gymnasium as gym

    env = gym.wrappers.TimeLimit(ctool.Env(RADIAL), max_episode_steps=50)
    env.reset(seed=0)
    g = ctool.baseline("lookahead")
    for _ in range(40):
        a = g.act(env)
        assert env.unwrapped.action_masks()[a]
        env.step(a)
    with pytest.raises(TypeError):
        g.act(object())
    with pytest.raises(ValueError):
        ctool.baseline("smart")


def test_wafer_types_are_counted_per_type():
    env = ctool.Env(ROOT / "examples" / "types.ctool", horizon=600.0)
    assert env.program.wafer_types == ["Logic", "Memory"]
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    done = False
    while not done:
        valid = np.flatnonzero(env.action_masks())
        _, _, terminated, truncated, _ = env.step(int(rng.choice(valid)))
        done = terminated or truncated
    per_type = env.wafers_done_by_type
    assert len(per_type) == 2 and sum(per_type) == env.wafers_done > 0
    assert ctool.Env(RADIAL).wafers_done_by_type == []
