"""The paper's backstepping position law (Kanayama's, eq. 21 and 27 of Dinh et al.) written in
Python and run two ways beside the built-in controller:

- stepping ``twmr.Sim`` from a Python loop, handing (v, omega) to the built-in velocity loop;
- as ``law=`` of ``twmr.run``, run by the simulator's own loop with all its outputs.

    python python/examples/paper_law.py [SCENE] [KEY=VALUE ...]
"""

from __future__ import annotations

import math
import sys

import twmr


class Backstepping:
    """Kanayama's law with gains k1, k2, k3 (the scene's ``controller.k1``, ``k2``, ``k3``)."""

    def __init__(self, gains):
        self.k1, self.k2, self.k3 = gains["k1"], gains["k2"], gains["k3"]

    def __call__(self, obs, dt=None):
        # Eq. (21): the position error in the robot frame (e_x, e_y, e_theta of the
        # observation are the same, computed by the simulator).
        s, c = math.sin(obs.theta), math.cos(obs.theta)
        dx, dy = obs.x_ref - obs.x, obs.y_ref - obs.y
        x_e, y_e = c * dx + s * dy, -s * dx + c * dy
        theta_e = obs.e_theta
        # Eq. (27).
        v = obs.v_ref * math.cos(theta_e) + self.k1 * x_e
        omega = obs.omega_ref + obs.v_ref * (self.k2 * y_e + self.k3 * math.sin(theta_e))
        return twmr.Velocity(v, omega)


def stepped(scene, overrides):
    """RMSE of the law stepped from Python, acting at every control update."""
    sim = twmr.Sim(scene, set=overrides)
    law = Backstepping(sim.scene["controller"])
    every = sim.steps_per_control
    obs = sim.observation
    while not sim.done:
        obs = sim.step(law(obs), n=every)
    return sim.summary()["metrics"]["rmse_position"]


def main(argv):
    scene = argv[1] if len(argv) > 1 else "scenes/circle.toml"
    overrides = argv[2:]
    builtin = twmr.run(scene, set=overrides).summary["metrics"]["rmse_position"]
    gains = twmr.Sim(scene, set=overrides).scene["controller"]
    as_law = twmr.run(scene, set=overrides, law=Backstepping(gains))
    looped = stepped(scene, overrides)
    rmse = as_law.summary["metrics"]["rmse_position"]
    print(f"{scene}: RMSE built in {builtin:.9f} m")
    print(f"  Python law stepping twmr.Sim: {looped:.9f} m (difference {abs(looped - builtin):.1e} m)")
    print(f"  Python law in twmr.run:       {rmse:.9f} m (difference {abs(rmse - builtin):.1e} m)")
    return 0 if max(abs(looped - builtin), abs(rmse - builtin)) <= 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
