"""The stepping API: a scene as an open loop (``Sim``), and many at once (``SimBatch``)."""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _twmr
from .actions import KIND_NAMES, Action, encode
from .observation import Observation, Observations
from .overrides import Overrides, override_list

PathLike = Union[str, "os.PathLike[str]"]


class Sim:
    """A scene stepped from outside, as MuJoCo, PyBullet and Gymnasium step theirs.

    ``step(action)`` applies the action from the current instant over one physics step
    (``n`` steps with ``n=``) and returns the observation after it. When the scene's
    ``controller.rate`` is below the physics rate, an action counts at the control updates
    only (``steps_per_control`` steps apart) and the last is held between them, as in a run.
    A run stepped with ``twmr.Builtin()`` throughout is ``twmr run``'s bit for bit.

    ``record="out"`` writes what ``twmr run`` writes (``<scene>.rrd`` with ``rrd``, ``.csv``
    with ``csv``, the summary; ``.compare.json`` with ``analytic.enabled``) into that folder,
    committed when the run ends (or at ``finish()``).
    """

    def __init__(
        self,
        scene: PathLike,
        set: Overrides = None,
        record: Optional[PathLike] = None,
        rrd: bool = True,
        csv: bool = True,
    ):
        self._raw = _twmr.RawSim(os.fspath(scene), override_list(set))
        self._record = (os.fspath(record), rrd, csv) if record is not None else None
        if self._record:
            self._raw.record(*self._record)
        self._observation = Observation(self._raw.observation())

    def reset(self) -> Observation:
        """Starts the scene again (bit for bit as a new ``Sim``); the first observation. With
        ``record=``, the run so far is written as interrupted and the new one recorded."""
        self._observation = Observation(self._raw.reset())
        if self._record:
            self._raw.record(*self._record)
        return self._observation

    def finish(self) -> Optional[Dict[str, Any]]:
        """With ``record=``: ends the recording (a run still going is written as interrupted)
        and returns what was written, ``{"summary", "csv", "rrd", "compare"}``; the files are
        committed by themselves when the run ends. ``None`` without a recording."""
        written = self._raw.finish()
        if written is None:
            return None
        summary, csv_path, rrd_path, compare_path, _ = written
        return {"summary": json.loads(summary), "csv": csv_path, "rrd": rrd_path, "compare": compare_path}

    def step(self, action: Action = None, n: int = 1) -> Observation:
        """Applies ``action`` (``None``: the built-in controller) over ``n`` physics steps;
        the observation after them. Once the run has ended it changes nothing."""
        kind, a, b = encode(action)
        self._observation = Observation(self._raw.step(kind, a, b, n))
        return self._observation

    @property
    def observation(self) -> Observation:
        """The current observation (fields and units: ``twmr.FIELDS``)."""
        return self._observation

    @property
    def status(self) -> Optional[Tuple[str, str]]:
        """``None`` while the run goes on, else ``(name, reason)``: ``("completed", "")``,
        ``("tipped_over", ...)``, ``("diverged", ...)``."""
        return self._raw.status()

    @property
    def done(self) -> bool:
        """Whether the run has ended."""
        return self._raw.status() is not None

    def summary(self) -> Dict[str, Any]:
        """The summary of the steps taken so far, as ``twmr run`` writes it."""
        return json.loads(self._raw.summary())

    @property
    def scene(self) -> Dict[str, Any]:
        """The scene being run, every value resolved (as a dict of its tables)."""
        return json.loads(self._raw.scene())

    @property
    def steps_per_control(self) -> int:
        """Physics steps per control update (1 at ``controller.rate = 0``)."""
        return self._raw.steps_per_control()


class SimBatch:
    """Many scenes stepped together, their robots in one Rapier world (``docs/batch.md``):
    ``step(values, kind=...)`` takes one ``(a, b)`` row per run and returns one observation
    per run (``Observations``: ``obs.x`` has shape (K,), ``obs[k]`` is run k's). A batch of one is ``Sim`` bit
    for bit; in a larger one each run is within a stated bound of the run alone.

    ``scenes``: one entry per run, a scene path or ``(path, overrides)``.
    """

    def __init__(self, scenes: Sequence[Union[PathLike, Tuple[PathLike, Overrides]]]):
        self._specs: List[Tuple[str, List[str]]] = []
        for s in scenes:
            if isinstance(s, tuple):
                path, overrides = s
            else:
                path, overrides = s, None
            self._specs.append((os.fspath(path), override_list(overrides)))
        self._raw = _twmr.RawSimBatch(self._specs)
        self._observations = Observations(self._raw.observations())

    def __len__(self) -> int:
        return len(self._specs)

    def reset(self) -> Observations:
        """Starts every run again; their first observations."""
        self._observations = Observations(self._raw.reset())
        return self._observations

    def reset_run(self, k: int, set: Overrides = None) -> Observation:
        """Starts run ``k`` again while the others go on (a vector environment's reset), with
        ``set`` on top of its scene's overrides if given (anything but what shapes the shared
        world: ``[robot]``, ``[physics]``, ``ground.half_size``, ``ground.slope``)."""
        if set is None:
            self._raw.reset_run(k)
        else:
            path, overrides = self._specs[k]
            self._raw.reset_run(k, path, overrides + override_list(set))
        self._observations = Observations(self._raw.observations())
        return self._observations[k]

    def step(
        self, values: Optional[np.ndarray] = None, kind: str = "velocity", n: int = 1
    ) -> Observations:
        """``n`` physics steps of every run: ``values`` of shape (K, 2), each run's ``(v,
        omega)`` (``kind="velocity"``), ``(right, left)`` torques (``"torque"``,
        ``"limited_torque"``), or nothing with ``kind="builtin"``."""
        code = KIND_NAMES.get(kind)
        if code is None:
            raise ValueError(f"kind {kind!r}: expected one of {', '.join(KIND_NAMES)}")
        if values is None:
            values = np.zeros((len(self), 2))
        values = np.ascontiguousarray(values, dtype=np.float64).reshape(len(self), 2)
        self._observations = Observations(self._raw.step(code, values, n))
        return self._observations

    @property
    def observations(self) -> Observations:
        """Every run's current observation."""
        return self._observations

    def status(self, k: int) -> Optional[Tuple[str, str]]:
        """How run ``k`` ended, or ``None`` while it goes on."""
        return self._raw.status(k)

    def summary(self, k: int) -> Dict[str, Any]:
        """The summary of run ``k``'s steps so far, as ``twmr run`` writes it."""
        return json.loads(self._raw.summary(k))

    @property
    def finished(self) -> bool:
        """Whether every run has ended."""
        return self._raw.finished()
