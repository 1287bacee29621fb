"""ctool.VecEnv: the same episodes as ctool.Env, automatic reset with the
final observation, forced-decision skipping, preallocated outputs, bad input."""

import numpy as np
import pytest

import ctool
from conftest import RADIAL, TRACK

# Without variation every generator stream gives the same episode, so env i
# of a VecEnv (stream i) can be compared with a single Env (stream 0).
RADIAL_FIXED = RADIAL.read_text().replace("variation 10 %", "variation 0 %")


def _random_actions(rng, masks):
    scores = rng.random(masks.shape) * masks
    return scores.argmax(axis=1)


def test_vec_env_steps_the_same_episodes_as_env_with_final_obs():
    n = 4
    v = ctool.VecEnv(RADIAL_FIXED, n, dt=1.0, horizon=40.0, seed=5)
    obs, infos = v.reset()
    singles = [ctool.Env(RADIAL_FIXED, dt=1.0, horizon=40.0) for _ in range(n)]
    for i, e in enumerate(singles):
        o, info = e.reset(seed=v.episode_seed(i, 0))
        np.testing.assert_array_equal(obs[i], o)
        np.testing.assert_array_equal(v.action_masks()[i], e.action_masks())
        assert infos["robot"][i] == info["robot"]
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(400):
        actions = _random_actions(rng, v.action_masks())
        obs, rew, term, trunc, infos = v.step(actions)
        for i, e in enumerate(singles):
            o, r, te, tr, info = e.step(int(actions[i]))
            assert rew[i] == r and term[i] == te and trunc[i] == tr
            if te or tr:
                ends += 1
                assert infos["_final_obs"][i]
                np.testing.assert_array_equal(infos["final_obs"][i], o)
                assert infos["final_info"]["wafers_done"][i] == info["wafers_done"]
                o, info = e.reset(seed=v.episode_seed(i, v.episodes[i]))
            np.testing.assert_array_equal(obs[i], o)
            np.testing.assert_array_equal(v.action_masks()[i], e.action_masks())
            assert infos["robot"][i] == info["robot"] and infos["time"][i] == info["time"]
            assert infos["wafers_done"][i] == info["wafers_done"]
    assert ends == 5 * n  # 80 sub-steps per 40-s episode
    assert list(v.episodes) == [5] * n


def test_final_obs_is_the_last_observation_and_obs_the_next_episode_first():
    v = ctool.VecEnv(RADIAL, 3, dt=1.0, horizon=3.0, seed=1, obs="time-left")
    obs, _ = v.reset()
    first = obs.copy()
    k = 0
    while True:
        obs, rew, term, trunc, infos = v.step(np.full(3, 0 if k % 2 == 0 else 8))
        k += 1
        if trunc.any():
            break
        assert "final_obs" not in infos
    assert k == 3 * 2  # three 1-s rounds of two robots
    assert trunc.all() and not term.any()
    # The time-left value of the final observation is 0, of the new episode's first 1.
    assert (infos["final_obs"][:, -1] == 0.0).all()
    assert (obs[:, -1] == 1.0).all()
    np.testing.assert_array_equal(obs, first)  # no variation drawn before the first place


def test_reset_seeds():
    v = ctool.VecEnv(TRACK, 3, dt=1.0, horizon=50.0, copy=True)
    o1, _ = v.reset(seed=9)
    s1 = [v.episode_seed(i, 0) for i in range(3)]
    v.reset()
    s2 = [v.episode_seed(i, 0) for i in range(3)]
    assert s1 != s2
    o3, _ = v.reset(seed=9)
    np.testing.assert_array_equal(o1, o3)
    assert [v.episode_seed(i, 0) for i in range(3)] == s1
    w = ctool.VecEnv(TRACK, 3, dt=1.0, horizon=50.0, seed=9, copy=True)
    np.testing.assert_array_equal(w.reset()[0], o1)


def test_skip_forced():
    v = ctool.VecEnv(TRACK, 8, skip_forced=True, gamma=0.99, seed=0)
    v.reset()
    rng = np.random.default_rng(3)
    noops = [lo for lo, _ in v.program.robot_actions]
    total = 0
    for _ in range(300):
        masks = v.action_masks()
        for i in range(8):
            valid = np.flatnonzero(masks[i])
            assert not (len(valid) == 1 and valid[0] in noops)
        _, _, _, _, infos = v.step(_random_actions(rng, masks))
        assert (infos["substeps"] >= 1).all()
        assert ((infos["discount"] > 0) & (infos["discount"] <= 1)).all()
        total += infos["substeps"].sum()
    assert total > 300 * 8


def test_copy_false_returns_the_preallocated_arrays():
    v = ctool.VecEnv(RADIAL, 2, seed=0)  # copy=False by default
    obs, _ = v.reset()
    obs2, rew, term, trunc, _ = v.step(np.zeros(2, dtype=np.int64))
    assert obs2 is obs and obs.dtype == np.float32 and obs.shape == (2, 97)
    assert rew.dtype == np.float64 and term.dtype == np.bool_ and trunc.dtype == np.bool_
    assert v.action_masks() is v.masks
    w = ctool.VecEnv(RADIAL, 2, seed=0, copy=True)
    a, _ = w.reset()
    b, *_ = w.step([0, 8])
    assert a is not b


def test_bad_input_raises():
    v = ctool.VecEnv(RADIAL, 2, seed=0)
    with pytest.raises(RuntimeError):
        v.step([0, 0])  # before reset
    v.reset()
    for bad in [[0], [0, 0, 0], [[0, 0], [0, 0]], [0, 35], [-1, 0]]:
        with pytest.raises(ValueError):
            v.step(bad)
    with pytest.raises((ValueError, TypeError)):
        v.step(["a", "b"])
    v.step([0, 0])  # still usable
    for n in [0, 10**9, -2]:
        with pytest.raises((ValueError, OverflowError)):
            ctool.VecEnv(RADIAL, n)
    with pytest.raises(ValueError):
        ctool.VecEnv(RADIAL, 2, discount="hyperbolic")
    with pytest.raises(ValueError):
        ctool.VecEnv(RADIAL, 2, dt=-0.5)
    with pytest.raises(ValueError):
        v.reset(seed=-3)
    v.masks.resize((1,), refcheck=False)
    with pytest.raises(RuntimeError):
        v.step([0, 0])


def test_masked_actions_are_reported_per_env():
    v = ctool.VecEnv(RADIAL, 3, seed=0)
    v.reset()
    m = v.action_masks()
    valid = [int(np.flatnonzero(m[i])[0]) for i in range(3)]
    masked = int(np.flatnonzero(~m[1])[0])
    _, _, _, _, infos = v.step([valid[0], masked, valid[2]])
    assert infos["invalid_action"].tolist() == [False, True, False]
    _, _, _, _, infos = v.step([int(np.flatnonzero(v.action_masks()[i])[0]) for i in range(3)])
    assert not infos["invalid_action"].any()


def test_actions_and_seeds_are_checked_not_converted():
    v = ctool.VecEnv(RADIAL, 2, seed=0)
    v.reset()
    with pytest.raises(TypeError, match=r"integer action indices in 0..34, not floats: \[0.0, 1.5\]"):
        v.step([0, 1.5])
    with pytest.raises(ValueError, match="action of env 0 10000000000000000000000 is out of range 0..34"):
        v.step([10**22, 0])
    with pytest.raises(ValueError, match="action of env 1 35 is out of range"):
        v.step(np.array([0, 35], dtype=np.uint64))
    with pytest.raises(TypeError, match="one base seed, not one per env"):
        v.reset(seed=[0, 1])
    for s in [2**64, -3]:
        with pytest.raises(ValueError, match=r"seed must be in 0..2\*\*64-1"):
            v.reset(seed=s)
    with pytest.raises(ValueError, match=r"seed must be in 0..2\*\*64-1"):
        ctool.VecEnv(RADIAL, 2, seed=2**64)
    v.reset(seed=2**64 - 1)  # the largest seed works
    v.step(np.array([0, 0], dtype=np.int32))
