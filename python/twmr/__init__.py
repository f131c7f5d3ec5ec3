"""twmr: a three-wheeled mobile robot with wheel slip in contact physics (Rapier), beside the
analytic slip model, from Python.

- ``twmr.run(scene, set=...)``: one scene as ``twmr run`` runs it; the summary as a dict and the
  CSV columns as numpy arrays (``.dataframe()`` with pandas).
- ``twmr.sweep(file, ...)``, ``twmr.tune(file, ...)``: the command line's studies, same files.
- ``twmr.Sim(scene, set=...)``: the stepping API, ``reset()``, ``step(action)``,
  ``observation`` (named fields, units in ``twmr.FIELDS``).
- ``twmr.SimBatch([...])``: many scenes stepped at once in one world.
- ``twmr.env``: the Gymnasium environment ``twmr/SlipTracking-v0`` and its vector form.

Frames are REP-103 (world x east, y north, z up; robot x forward, y left); poses are those of
Q, the axle midpoint; per-wheel fields are ``[right, left]``.
"""

from __future__ import annotations

from ._twmr import TwmrError, version as _version
from .actions import Builtin, LimitedTorque, Torque, Velocity
from .observation import FIELDS, OBSERVATION_DTYPE, Observation
from .stepping import Sim, SimBatch
from .studies import RunResult, SweepResult, TuneResult, run, sweep, tune

__version__ = _version()

__all__ = [
    "Builtin",
    "FIELDS",
    "LimitedTorque",
    "OBSERVATION_DTYPE",
    "Observation",
    "RunResult",
    "Sim",
    "SimBatch",
    "SweepResult",
    "Torque",
    "TuneResult",
    "TwmrError",
    "Velocity",
    "run",
    "sweep",
    "tune",
]

try:  # The environment registers itself where Gymnasium is installed.
    from .env import register_envs as _register_envs

    _register_envs()
except ImportError:
    pass
