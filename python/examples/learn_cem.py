"""A linear policy for ``twmr/SlipTracking-v0`` learned with the cross-entropy method, numpy
only, on the vector environment (one Rapier world stepping every candidate's episode at once),
then set against the paper's law at mu = 0.1, 0.2 and 0.7.

    python python/examples/learn_cem.py [--generations 30] [--population 32] [--plot FILE] [--json FILE]

The policy is a = clip(W f + b, -1, 1), f the environment's 13 features (errors in the robot
frame, velocities, per-wheel slip and load): 28 numbers. Each generation draws ``population``
candidates from a diagonal Gaussian, runs one episode of each (each on its own friction, drawn
by the environment), keeps the best fifth, and refits the Gaussian to them.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

import twmr
from twmr.data import slip_tracking_scene
from twmr.env import OBSERVATION_NAMES, SlipTrackingVectorEnv, scaled_action, features

FEATURES = len(OBSERVATION_NAMES)
PARAMETERS = 2 * FEATURES + 2


def act(theta: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The policy's normalised actions for features ``f`` of shape (K, 13); ``theta`` of
    shape (K, 28), one candidate per row."""
    w = theta[:, : 2 * FEATURES].reshape(-1, 2, FEATURES)
    b = theta[:, 2 * FEATURES :]
    return np.clip(np.einsum("kij,kj->ki", w, f) + b, -1.0, 1.0)


def episode_returns(env: SlipTrackingVectorEnv, theta: np.ndarray, seed: int) -> np.ndarray:
    """The return of one episode of each candidate (row of ``theta``), all stepped at once."""
    f, _ = env.reset(seed=seed)
    returns = np.zeros(env.num_envs)
    running = np.ones(env.num_envs, dtype=bool)
    while running.any():
        f, rewards, terminated, truncated, _ = env.step(act(theta, f).astype(np.float32))
        returns += np.where(running, rewards, 0.0)
        running &= ~(terminated | truncated)
    return returns


def train(generations=30, population=32, duration=10.0, seed=0, log=print):
    """CEM; returns the final mean parameters and the learning curve (per generation: the
    mean return of the population and of its elite)."""
    rng = np.random.default_rng(seed)
    env = SlipTrackingVectorEnv(population, set={"duration": duration})
    mean = np.zeros(PARAMETERS)
    std = np.full(PARAMETERS, 0.5)
    elite = max(2, population // 5)
    curve = []
    for g in range(generations):
        theta = mean + std * rng.standard_normal((population, PARAMETERS))
        returns = episode_returns(env, theta, seed=seed * 10_000 + g)
        best = theta[np.argsort(returns)[-elite:]]
        mean, std = best.mean(axis=0), best.std(axis=0) + 0.02
        curve.append((float(returns.mean()), float(np.sort(returns)[-elite:].mean())))
        log(f"generation {g + 1:3d}: mean return {curve[-1][0]:9.2f}, elite {curve[-1][1]:9.2f}")
    return mean, curve


def zero_return(duration=10.0, episodes=8, seed=0) -> float:
    """The mean return of the zero action (the robot stands still), on the same frictions."""
    env = SlipTrackingVectorEnv(episodes, set={"duration": duration})
    return float(episode_returns(env, np.zeros((episodes, PARAMETERS)), seed=seed).mean())


def policy_law(theta: np.ndarray):
    """The learned policy as a ``law=`` of ``twmr.run``: features of the observation in, a
    (v, omega) command out."""
    theta = theta.reshape(1, -1)

    def law(obs, dt):
        a = act(theta, features(obs).reshape(1, -1))[0]
        v, omega = scaled_action(a, "velocity")
        return twmr.Velocity(float(v), float(omega))

    return law


def compare(theta: np.ndarray, mus=(0.1, 0.2, 0.7)):
    """RMSE (m) and slip time (s) of the learned policy and of the paper's law (the built-in
    controller) on the environment's scene at each mu; the policy acts at the environment's
    rate (50 Hz), the paper's law at every physics step as the paper runs it."""
    rows = []
    for mu in mus:
        learned = twmr.run(
            slip_tracking_scene(),
            set={"ground.mu": mu, "controller.rate": 50.0},
            law=policy_law(theta),
        ).summary["metrics"]
        paper = twmr.run(slip_tracking_scene(), set={"ground.mu": mu}).summary["metrics"]
        rows.append(
            {
                "mu": mu,
                "learned_rmse": learned["rmse_position"],
                "paper_rmse": paper["rmse_position"],
                "learned_slip_time": sum(learned["slip_time"].values()),
                "paper_slip_time": sum(paper["slip_time"].values()),
            }
        )
    return rows


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=30)
    parser.add_argument("--population", type=int, default=32)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--plot", help="write the learning curve to this PNG (matplotlib)")
    parser.add_argument("--json", help="write the curve, the policy and the comparison to this file")
    parser.add_argument("--load", help="skip the training: the policy and curve of this --json file")
    args = parser.parse_args(argv[1:])
    if args.load:
        with open(args.load) as f:
            saved = json.load(f)
        theta, curve, zero, elapsed = (
            np.array(saved["theta"]), saved["curve"], saved["zero_return"], saved["seconds"]
        )
    else:
        start = time.perf_counter()
        theta, curve = train(args.generations, args.population, seed=args.seed)
        elapsed = time.perf_counter() - start
        zero = zero_return(seed=args.seed)
    print(f"{len(curve)} generations of {args.population} in {elapsed:.1f} s; zero action {zero:.2f}")
    saved = {"curve": curve, "zero_return": zero, "theta": list(map(float, theta)),
             "seconds": elapsed, "generations": len(curve), "population": args.population,
             "seed": args.seed}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(saved, f, indent=1)
    rows = compare(theta)
    print("mu    learned RMSE  paper RMSE  learned slip  paper slip")
    for r in rows:
        print(
            f"{r['mu']:<5} {r['learned_rmse']:10.4f} m {r['paper_rmse']:9.4f} m "
            f"{r['learned_slip_time']:10.2f} s {r['paper_slip_time']:9.2f} s"
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump({**saved, "compare": rows}, f, indent=1)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=120)
        g = np.arange(1, len(curve) + 1)
        ax.plot(g, [c[0] for c in curve], label="population mean")
        ax.plot(g, [c[1] for c in curve], label="elite mean")
        ax.axhline(zero, color="grey", linestyle="--", label="zero action")
        ax.set_xlabel("generation")
        ax.set_ylabel("episode return")
        ax.set_title("CEM, linear policy, twmr/SlipTracking-v0 (mu drawn in [0.05, 1])")
        ax.legend(loc="lower right")
        fig.tight_layout()
        fig.savefig(args.plot)
        print(f"wrote {args.plot}")
    return 0 if math.isfinite(curve[-1][0]) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
