"""Scene overrides from Python values: ``{"ground.mu": 0.2, "limiter.mode": "traction"}``
becomes ``["ground.mu=0.2", 'limiter.mode="traction"']``, what ``--set`` takes (TOML values)."""

from __future__ import annotations

import math
import os
from typing import Any, Iterable, List, Mapping, Optional, Union

Overrides = Optional[Union[Mapping[str, Any], Iterable[str]]]


def toml_value(value: Any) -> str:
    """``value`` as a TOML literal: bools, numbers (floats to their shortest round-trip
    form), strings, and lists of them."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, (str, os.PathLike)):
        text = os.fspath(value).replace("\\", "\\\\").replace('"', '\\"')
        return f'"{text}"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if hasattr(value, "item"):  # a numpy scalar
        return toml_value(value.item())
    raise TypeError(f"override value {value!r}: expected a bool, number, string or list")


def override_list(overrides: Overrides) -> List[str]:
    """``KEY=VALUE`` strings of a mapping (values as Python values) or of strings as given."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [f"{key}={toml_value(value)}" for key, value in overrides.items()]
    if isinstance(overrides, str):
        return [overrides]
    return [str(o) for o in overrides]
