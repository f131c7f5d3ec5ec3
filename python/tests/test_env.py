"""The Gymnasium environment: the checker passes, the vector form autoresets and repeats
exactly under a seed."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import twmr  # noqa: F401  (registers the environment)
from twmr.env import SlipTrackingVectorEnv

SHORT = {"duration": 0.3}


def test_the_environment_passes_gymnasiums_checker():
    env = gym.make("twmr/SlipTracking-v0", set=SHORT)
    check_env(env.unwrapped, skip_render_check=True)


def test_a_zero_action_stands_still_and_loses_reward():
    env = gym.make("twmr/SlipTracking-v0", set={"duration": 1.0})
    obs, info = env.reset(seed=3)
    assert 0.05 <= info["mu"] <= 1.0
    rewards = []
    done = False
    while not done:
        obs, r, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
        rewards.append(r)
        done = terminated or truncated
    assert truncated and not terminated
    assert info["t"] == pytest.approx(1.0)
    assert rewards[-1] < rewards[0] < 0.0  # the reference runs away


def run_vector(seed, steps, num_envs=3):
    env = SlipTrackingVectorEnv(num_envs, set=SHORT)
    obs, info = env.reset(seed=seed)
    trace = [obs.copy()]
    mus = [info["mu"].copy()]
    ends = []
    rng = np.random.default_rng(0)
    for _ in range(steps):
        action = rng.uniform(-1, 1, size=(num_envs, 2)).astype(np.float32)
        obs, rewards, terminated, truncated, info = env.step(action)
        trace.append((obs.copy(), rewards.copy(), terminated.copy(), truncated.copy()))
        mus.append(info["mu"].copy())
        ends.append(terminated | truncated)
    return trace, mus, ends


def test_the_vector_environment_autoresets_on_the_next_step():
    trace, mus, ends = run_vector(seed=7, steps=40)
    # 0.3 s at 0.02 s per step: every episode ends at step 15 (truncated) unless it failed.
    ended_at = [i for i, e in enumerate(ends) if e.any()]
    assert ended_at, "no episode ended"
    i = ended_at[0]
    k = int(np.flatnonzero(ends[i])[0])
    obs, rewards, terminated, truncated = trace[i + 2]  # the step after the end
    assert rewards[k] == 0.0 and not terminated[k] and not truncated[k]
    assert mus[i + 2][k] != mus[i + 1][k]  # a new friction drawn
    before = trace[i + 1][0][k]
    assert np.hypot(before[0], before[1]) > 1e-2  # random actions left the path
    assert np.hypot(obs[k][0], obs[k][1]) < 1e-4  # on the path again (the settle's few µm)


def test_the_vector_environment_repeats_exactly_under_a_seed():
    a, mus_a, _ = run_vector(seed=11, steps=35)
    b, mus_b, _ = run_vector(seed=11, steps=35)
    c, mus_c, _ = run_vector(seed=12, steps=35)
    for x, y in zip(a[1:], b[1:]):
        for u, v in zip(x, y):
            assert np.array_equal(u, v)
    assert all(np.array_equal(u, v) for u, v in zip(mus_a, mus_b))
    assert not np.array_equal(mus_a[0], mus_c[0])
