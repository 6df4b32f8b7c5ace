"""Comparison metrics of simulated trajectories."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInput

__all__ = ["vaf"]


def vaf(reference, estimate) -> np.ndarray:
    """Variance accounted for, [B24] eq. (33), in percent, per column.

    .. math::  VAF_i = \\left(1 - \\frac{\\mathrm{var}(y_i - \\hat y_i)}{\\mathrm{var}(y_i)}\\right) 100\\%

    A column with zero variance in ``reference`` gets 100 % when the estimate
    matches it exactly and -inf otherwise.  Angles must be unwrapped first.
    """
    y = np.asarray(reference, dtype=float)
    yh = np.asarray(estimate, dtype=float)
    if y.shape != yh.shape:
        raise InvalidInput(f"reference and estimate must have the same shape, got {y.shape} and {yh.shape}")
    if y.ndim == 1:
        y, yh = y[:, None], yh[:, None]
    var_y = np.var(y, axis=0)
    var_e = np.var(y - yh, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = (1.0 - var_e / var_y) * 100.0
    out = np.where(var_y > 0, out, np.where(var_e == 0, 100.0, -np.inf))
    return out if np.ndim(reference) > 1 else out[:1]
