"""Our side: the twmr binary on the repository's scenes (or a scene written here), read back.

TWMR_SET is the one place that says how twmr is set up for the comparison: rigid tyres (point
contacts with Coulomb friction, `tyre.model = "rigid"`, the default). Every twmr run of these
scripts gets these overrides.
"""
from __future__ import annotations

import csv
import json
import os
import subprocess

from robot import REPO, URDF

TWMR_SET = [
    'tyre.model="rigid"',   # point contacts, Coulomb friction
]


def run(twmr, scene, out_dir, name, sets=()):
    """Run one scene; return (summary, columns) with columns a dict name -> list of floats
    (the CSV header without its unit)."""
    args = [twmr, "run", scene, "--out", out_dir, "--no-rrd", "--set", f'name="{name}"']
    for s in list(TWMR_SET) + list(sets):
        args += ["--set", s]
    res = subprocess.run(args, capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"twmr failed ({res.returncode}): {' '.join(args)}\n{res.stderr}")
    with open(os.path.join(out_dir, f"{name}.summary.json")) as f:
        summary = json.load(f)
    cols = {}
    with open(os.path.join(out_dir, f"{name}.csv")) as f:
        rd = csv.reader(f)
        header = [h.split(" [")[0] for h in next(rd)]
        for h in header:
            cols[h] = []
        for row in rd:
            for h, v in zip(header, row):
                cols[h].append(float(v))
    return summary, cols


def traction_scene(out_dir, mu, duration):
    """Equal, constant torques from rest on level ground, open loop through the controller:
    the reference speed is 100 m/s from t = 0 with the robot at rest, the rate limiter turns that
    into v_d rising at exactly a_max, and with every feedback gain (k1, k2, k3, k_a, k_b) zero and the
    COM terms off the paper law's torque is tau = (R/2)(m + 2 I_w/R^2) a_max on each wheel,
    whatever the robot does. The motor limits are lifted so the torque-speed line never cuts it.
    The torque level is set per run with --set controller.a_max=..."""
    path = os.path.join(out_dir, f"traction_mu{mu}.toml")
    with open(path, "w") as f:
        f.write(f"""# written by scripts/cross_engine: an open-loop constant wheel torque on level ground
duration = {duration}

[robot]
urdf = "{URDF}"
motor_peak_torque = 1000.0
motor_no_load_speed = 1.0e6

[trajectory]
type = "line"
start = [0.0, 0.0]
heading = 0.0
speed = 100.0

[ground]
mu = {mu}

[controller]
k1 = 0.0
k2 = 0.0
k3 = 0.0
k_a = 0.0
k_b = 0.0
v_max = 1000.0
omega_max = 1000.0
a_max = 1.0
com_compensation = false

[limiter]
mode = "off"

[record]
rate = 1000.0
""")
    return path


def scene(name):
    return os.path.join(REPO, "scenes", name)
