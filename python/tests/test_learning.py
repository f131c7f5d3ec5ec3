"""The learning example improves on the zero action within a short budget."""

from __future__ import annotations

import numpy as np

from twmr.env import SlipTrackingVectorEnv

from test_stepping import load_example


def test_cem_beats_the_zero_action_within_a_short_budget(root):
    cem = load_example(root, "learn_cem")
    theta, curve = cem.train(generations=4, population=8, duration=2.0, seed=1, log=lambda _: None)
    env = SlipTrackingVectorEnv(8, set={"duration": 2.0})
    learned = cem.episode_returns(env, np.tile(theta, (8, 1)), seed=99)
    zero = cem.episode_returns(env, np.zeros((8, cem.PARAMETERS)), seed=99)
    assert learned.mean() > zero.mean() + 0.1 * abs(zero.mean()), (learned, zero)
    assert curve[-1][1] > curve[0][1]  # the elite improved
