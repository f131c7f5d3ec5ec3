"""Speed from Python: the per-step cost of ``twmr.Sim.step``, a Python controller loop, and
the vector environment at several sizes.

    python python/examples/bench.py [--steps 20000] [--envs 1,16,64,256] [--repeat 3]

- ``Sim.step(Builtin)``: physics steps/s of the built-in controller stepped one step per
  Python call (on scenes/circle_on_path.toml, the scene of ``twmr bench``), against
  ``Sim.step(Builtin, n=steps)``, the same steps in one call: the difference is the overhead
  of a call from Python.
- Python law: the paper's position law computed in Python at every physics step, handing
  (v, omega) to the built-in velocity loop (the loop MuJoCo's and PyBullet's Python peers run).
- Vector env: env-steps/s of ``SlipTrackingVectorEnv(K)`` with a linear policy in numpy,
  and the physics robot-steps/s they make (20 per env-step).
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

import numpy as np

import twmr
from twmr.env import SlipTrackingVectorEnv

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes" / "circle_on_path.toml"


def best(repeat, f):
    return max(f() for _ in range(repeat))


def per_call(steps):
    sim = twmr.Sim(SCENE)
    start = time.perf_counter()
    for _ in range(steps):
        sim.step()
    return steps / (time.perf_counter() - start)


def one_call(steps):
    sim = twmr.Sim(SCENE)
    start = time.perf_counter()
    sim.step(n=steps)
    return steps / (time.perf_counter() - start)


def python_law(steps):
    spec = importlib.util.spec_from_file_location("paper_law", ROOT / "python" / "examples" / "paper_law.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    sim = twmr.Sim(SCENE)
    law = module.Backstepping(sim.scene["controller"])
    obs = sim.observation
    start = time.perf_counter()
    for _ in range(steps):
        obs = sim.step(law(obs))
    return steps / (time.perf_counter() - start)


def vector(num_envs, robot_steps):
    env = SlipTrackingVectorEnv(num_envs, set={"duration": 60.0})
    f, _ = env.reset(seed=0)
    w = np.zeros((2, f.shape[1]), dtype=np.float32)
    w[0, 5] = 0.5  # v = v_ref, roughly: a policy with some work to do
    env_steps = max(1, robot_steps // (num_envs * env.steps_per_action))
    start = time.perf_counter()
    for _ in range(env_steps):
        f, *_ = env.step(np.clip(f @ w.T, -1, 1))
    elapsed = time.perf_counter() - start
    return env_steps * num_envs / elapsed, env.steps_per_action


def main(argv):
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--envs", default="1,16,64,256")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv[1:])
    a = best(args.repeat, lambda: per_call(args.steps))
    b = best(args.repeat, lambda: one_call(args.steps))
    c = best(args.repeat, lambda: python_law(args.steps))
    print(f"Sim.step(Builtin), one step per call: {a / 1e3:7.1f} k steps/s")
    print(f"Sim.step(Builtin, n={args.steps}):      {b / 1e3:7.1f} k steps/s")
    print(f"  overhead of a call from Python: {1e6 * (1 / a - 1 / b):.1f} us per step")
    print(f"Python paper law on Sim, every step:  {c / 1e3:7.1f} k steps/s")
    for k in (int(x) for x in args.envs.split(",")):
        rate, per = max(vector(k, 20 * args.steps) for _ in range(args.repeat))
        print(
            f"SlipTrackingVectorEnv({k:3d}): {rate / 1e3:7.2f} k env-steps/s "
            f"= {rate * per / 1e3:6.1f} k robot-steps/s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
