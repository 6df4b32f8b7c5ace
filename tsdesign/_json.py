"""JSON encoding of numpy values (shared by the writers of .json files)."""

from __future__ import annotations

from typing import Any

import numpy as np


def json_default(o: Any) -> Any:
    """``json.dumps(..., default=json_default)``: arrays as lists, numpy
    scalars as Python numbers, anything else as its ``str``."""
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    return str(o)
