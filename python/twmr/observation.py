"""The observation as a numpy record: the native module's flat rows viewed through one
structured dtype, whose fields (names, units, meanings) come from the Rust side."""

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


def record(row: np.ndarray) -> np.record:
    """One observation (``obs.x``, ``obs["x"]``, ``obs.slip_ratio[0]``) of a native row."""
    return np.ascontiguousarray(row).view(OBSERVATION_DTYPE).view(np.recarray)[0]


def records(rows: np.ndarray) -> np.recarray:
    """Observations of a batch, ``obs.x`` of shape (K,), of native rows of shape (K, width)."""
    rows = np.ascontiguousarray(rows)
    return rows.view(OBSERVATION_DTYPE).reshape(rows.shape[0]).view(np.recarray)
