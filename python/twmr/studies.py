"""The command line's studies from Python: ``run``, ``sweep`` and ``tune`` take the same files
and keys as ``twmr run``, ``twmr sweep`` and ``twmr tune`` and write the same outputs."""

from __future__ import annotations

import csv
import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from . import _twmr
from .actions import Action, encode
from .observation import Observation
from .overrides import Overrides, override_list, toml_value

PathLike = Union[str, "os.PathLike[str]"]

#: A law written in Python: ``law(observation, dt) -> action``, called at every control
#: update with the observation (fields of ``twmr.FIELDS``) and the control period (s).
Law = Callable[[Observation, float], Action]


def read_table(path: PathLike) -> Tuple[Dict[str, np.ndarray], Dict[str, str]]:
    """The columns of a CSV table written by twmr, by name (``"x"`` for ``"x [m]"``): float
    arrays where every value is a number, else arrays of strings; and the units by name."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}, {}
    columns: Dict[str, np.ndarray] = {}
    units: Dict[str, str] = {}
    for i, head in enumerate(rows[0]):
        name, unit = head, ""
        if head.endswith("]") and " [" in head:
            name, unit = head[:-1].split(" [", 1)
        values = [r[i] if i < len(r) else "" for r in rows[1:]]
        try:
            columns[name] = np.array([float(v) for v in values], dtype=np.float64)
        except ValueError:
            columns[name] = np.array(values, dtype=str)
        units[name] = unit
    return columns, units


@dataclass
class RunResult:
    """What one run wrote: the summary, the CSV's columns and the paths of its files."""

    summary: Dict[str, Any]
    columns: Dict[str, np.ndarray]
    units: Dict[str, str]
    csv_path: Optional[Path]
    rrd_path: Optional[Path]
    compare: Optional[Dict[str, Any]] = None
    compare_path: Optional[Path] = None
    mcap_path: Optional[Path] = None

    def dataframe(self):
        """The CSV's columns as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(self.columns)


def run(
    scene: PathLike,
    set: Overrides = None,
    out: Optional[PathLike] = None,
    rrd: bool = False,
    csv: bool = True,
    compare: bool = False,
    law: Optional[Law] = None,
    mcap: bool = False,
) -> RunResult:
    """Runs ``scene`` (with ``set``: ``{"ground.mu": 0.2}`` or ``["ground.mu=0.2"]``) as
    ``twmr run`` does and returns its summary and CSV columns.

    ``out``: the folder of the run's files (``<scene>.csv``, ``.summary.json``, ``.rrd`` with
    ``rrd=True``, ``.compare.json`` with ``compare=True``, the ROS 2 bag ``.mcap`` with
    ``mcap=True``); ``None`` reads them from a
    temporary folder removed afterwards. ``law``: a Python law in place of the built-in
    controller (``law(observation, dt) -> twmr.Velocity(...)`` or another action), run by the
    same loop with the same outputs. Ctrl-C stops the run as it stops ``twmr run`` (its files
    written, its status ``interrupted``) and raises ``KeyboardInterrupt``.
    """
    overrides = override_list(set)
    if compare:
        overrides.append("analytic.enabled=true")
    native_law = None
    if law is not None:

        def native_law(row: List[float], dt: float) -> Tuple[int, float, float]:
            return encode(law(Observation(row), dt))

    if out is None:
        with tempfile.TemporaryDirectory(prefix="twmr-run-") as tmp:
            return _run(scene, overrides, tmp, rrd, csv, native_law, mcap, keep_paths=False)
    return _run(scene, overrides, out, rrd, csv, native_law, mcap, keep_paths=True)


def _run(scene, overrides, out, rrd, csv, law, mcap, keep_paths) -> RunResult:
    summary, csv_path, rrd_path, compare_path, mcap_path = _twmr.run(
        os.fspath(scene), overrides, os.fspath(out), rrd, csv, law, mcap
    )
    columns, units = read_table(csv_path) if csv_path else ({}, {})
    compare = json.loads(Path(compare_path).read_text()) if compare_path else None
    path = (lambda p: Path(p) if p and keep_paths else None)
    return RunResult(
        summary=json.loads(summary),
        columns=columns,
        units=units,
        csv_path=path(csv_path),
        rrd_path=path(rrd_path),
        compare=compare,
        compare_path=path(compare_path),
        mcap_path=path(mcap_path),
    )


@dataclass
class SweepResult:
    """A sweep's folder and table: one row per run, its values, status and figures."""

    dir: Path
    table: Dict[str, np.ndarray]
    done: int
    failed: int
    runs: int

    def dataframe(self):
        """The table as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(self.table)


def sweep(
    file: PathLike,
    out: PathLike = "out",
    vary: Optional[Mapping[str, Any]] = None,
    set: Overrides = None,
    jobs: int = 0,
    batch: int = 1,
    force: bool = False,
    rrd: bool = False,
    compare: bool = False,
    shard: Optional[str] = None,
    table: Optional[List[str]] = None,
) -> SweepResult:
    """Runs a sweep as ``twmr sweep`` does: an experiment file (``scenes/sweeps/*.toml``), or
    a scene with ``vary={"ground.mu": [0.1, 0.2, 0.7]}`` (or ``{"ground.mu": "0.1:0.7:0.1"}``,
    the ``--vary`` form). Writes ``<out>/<name>.sweep/`` and resumes as the CLI does (runs
    whose results are there for the same inputs are kept; ``force=True`` runs them again).
    ``jobs`` runs at once (0: one per core), ``batch`` runs per world, ``shard="I/N"``."""
    variations = []
    for key, values in (vary or {}).items():
        if isinstance(values, str):
            variations.append(f"{key}={values}")
        else:
            variations.append(f"{key}=" + ",".join(toml_value(v) for v in values))
    folder, done, failed, runs = _twmr.sweep(
        os.fspath(file),
        os.fspath(out),
        variations,
        override_list(set),
        jobs,
        batch,
        force,
        rrd,
        compare,
        shard,
        list(table or []),
    )
    folder = Path(folder)
    name = "table.csv" if shard is None else "table.shard-{}-of-{}.csv".format(*shard.split("/"))
    columns, _ = read_table(folder / name) if (folder / name).exists() else ({}, {})
    return SweepResult(dir=folder, table=columns, done=done, failed=failed, runs=runs)


@dataclass
class TuneResult:
    """A tune's folder, its log of evaluations, and the best feasible gains."""

    dir: Path
    interrupted: bool
    evaluations: Dict[str, np.ndarray] = field(default_factory=dict)
    best_index: Optional[int] = None
    best_score: Optional[float] = None
    best: Dict[str, float] = field(default_factory=dict)


def tune(
    file: PathLike,
    set: Overrides = None,
    out: PathLike = "out",
    jobs: int = 0,
    batch: int = 1,
    force: bool = False,
    evaluations: Optional[int] = None,
    method: Optional[str] = None,
) -> TuneResult:
    """Runs a tune as ``twmr tune`` does (``scenes/tune/*.toml``), resuming from its log;
    ``evaluations`` and ``method`` (``"nsga2"``, ``"cmaes"``) as the CLI's options. Returns
    the best feasible gains by key (empty if none was feasible)."""
    folder, interrupted, best = _twmr.tune(
        os.fspath(file),
        override_list(set),
        os.fspath(out),
        jobs,
        batch,
        force,
        evaluations,
        method,
    )
    folder = Path(folder)
    log = folder / "evaluations.csv"
    columns, _ = read_table(log) if log.exists() else ({}, {})
    result = TuneResult(dir=folder, interrupted=interrupted, evaluations=columns)
    if best is not None:
        result.best_index, result.best_score, values = best
        result.best = dict(values)
    return result
