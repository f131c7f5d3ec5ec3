"""The observation: the native module's flat rows, read through one layout whose fields
(names, units, meanings) come from the Rust side: an ``Observation`` for one row, a numpy
record array for a batch's rows."""

from __future__ import annotations

from typing import Dict, NamedTuple

import numpy as np

from . import _twmr


class Field(NamedTuple):
    """One field of an observation."""

    name: str
    values: int  # 1, or 2 for a per-wheel field [right, left]
    unit: str
    meaning: str


#: The observation's fields, in row order.
FIELDS: Dict[str, Field] = {f[0]: Field(*f) for f in _twmr.observation_fields()}

#: The structured dtype of an observation: per-wheel fields are (2,) subarrays.
OBSERVATION_DTYPE = np.dtype(
    [(f.name, "f8") if f.values == 1 else (f.name, "f8", (f.values,)) for f in FIELDS.values()]
)


class Observation:
    """One observation: each field of ``FIELDS`` as an attribute, ``obs.x`` a float and a
    per-wheel field an array ``[right, left]`` (``obs.slip_ratio[0]``), or by name,
    ``obs["x"]``. ``values`` is the row, in ``FIELDS`` order. Light to make and to read (a law
    in Python reads it at every step); ``as_record()`` gives a numpy record of
    ``OBSERVATION_DTYPE``."""

    __slots__ = ("values",)

    def __init__(self, values):
        self.values = values if type(values) is list else list(values)

    def __getitem__(self, name: str):
        if name not in FIELDS:
            raise KeyError(f"{name!r}: not a field of an observation (twmr.FIELDS)")
        return getattr(self, name)

    def __eq__(self, other) -> bool:
        return isinstance(other, Observation) and self.values == other.values

    def __repr__(self) -> str:
        return "Observation(" + ", ".join(f"{n}={self[n]!r}" for n in ("t", "x", "y", "theta")) + ", ...)"

    def copy(self) -> "Observation":
        return Observation(list(self.values))

    def as_record(self) -> np.record:
        return record(np.array(self.values))


class Observations:
    """The observations of a batch, one row per run: each field as an attribute gives its
    column, ``obs.x`` of shape (K,) and a per-wheel field of shape (K, 2); ``obs[k]`` is run
    k's ``Observation``; ``array`` is the (K, width) float64 array of rows, in ``FIELDS``
    order; ``as_records()`` a numpy record array of ``OBSERVATION_DTYPE``."""

    __slots__ = ("array",)

    def __init__(self, array: np.ndarray):
        self.array = array

    def __len__(self) -> int:
        return self.array.shape[0]

    def __getitem__(self, k):
        if isinstance(k, str):
            if k not in FIELDS:
                raise KeyError(f"{k!r}: not a field of an observation (twmr.FIELDS)")
            return getattr(self, k)
        return Observation(self.array[k].tolist())

    def __setitem__(self, k: int, observation: Observation):
        self.array[k] = observation.values

    def copy(self) -> "Observations":
        return Observations(self.array.copy())

    def as_records(self) -> np.recarray:
        return records(self.array)


def _field_properties():
    offset = 0
    for f in FIELDS.values():
        doc = f"{f.meaning} ({f.unit})"
        if f.values == 1:
            one = (lambda i: lambda self: self.values[i])(offset)
            column = (lambda i: lambda self: self.array[:, i])(offset)
        else:
            one = (lambda i, n: lambda self: np.array(self.values[i : i + n]))(offset, f.values)
            column = (lambda i, n: lambda self: self.array[:, i : i + n])(offset, f.values)
        setattr(Observation, f.name, property(one, doc=doc))
        setattr(Observations, f.name, property(column, doc=doc))
        offset += f.values


_field_properties()


def record(row: np.ndarray) -> np.record:
    """One observation as a numpy record (``rec.x``, ``rec["x"]``) of a row."""
    return np.ascontiguousarray(row).view(OBSERVATION_DTYPE).view(np.recarray)[0]


def records(rows: np.ndarray) -> np.recarray:
    """Observations of a batch as a numpy record array of rows of shape (K, width)."""
    rows = np.ascontiguousarray(rows)
    return rows.view(OBSERVATION_DTYPE).reshape(rows.shape[0]).view(np.recarray)
