"""The one JSON writer of the package: numpy values as Python numbers and
lists, and standard JSON only — a non-finite float (inf, nan) is written as
``null`` (``JSON.parse`` and most tools reject ``Infinity``)."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

__all__ = ["json_default", "dumps"]


def json_default(o: Any) -> Any:
    """``json.dumps(..., default=json_default)``: arrays as lists, numpy
    scalars as Python numbers, anything else as its ``str``."""
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    return str(o)


def _finite(o: Any) -> Any:
    if isinstance(o, float | np.floating):
        return float(o) if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_finite(v) for v in o]
    if isinstance(o, np.ndarray):
        return _finite(o.tolist())
    return o


def dumps(obj: Any, *, indent: int | None = 1) -> str:
    """Standard JSON text of ``obj`` (module docstring)."""
    return json.dumps(_finite(obj), indent=indent, default=json_default, allow_nan=False)
