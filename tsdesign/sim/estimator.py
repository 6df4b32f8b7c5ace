"""The observer of :mod:`tsdesign.lmi.observer` as a block of the closed loop (docs/observer.md, §5).

With an estimator, the loop's state gains x̂ (the TS model's states, after the other states) and
the law feeds back x̂ where it read the TS states: u = u0 + K(β)[x̂ − x0; x_m − x_m0; e_i] +
N(β)(r − y0), its weights β from the premises as measured.  The estimate follows eq. (O-1) in the
law's deviation coordinates,

    x̂̇ = Σβ_i (A_i (x̂ − x0) + B_i (u − u0) + L_i (y − C x̂)),

with u the command within its position limits (the signal the law knows it sent) and y the
measured states as the loop's sensors report them.  The estimator reads nothing else of the
plant.  A block has no per-run data (``take`` returns itself).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InvalidInput
from .rows import matvec

__all__ = ["Estimator"]


class Estimator:
    """x̂̇ of the module docstring for a TS model (A_i, B_i) and an observer's (L_i, measured)."""

    def __init__(self, ts_model, observer: Any):
        names = tuple(ts_model.state_names)
        if tuple(observer.state_names) != names:
            raise InvalidInput(f"the observer was designed for the states {list(observer.state_names)}, the TS "
                               f"model has {list(names)}")
        self.A, self.B, self.L = np.asarray(ts_model.A), np.asarray(ts_model.B), np.asarray(observer.L)
        self.state_names = names
        self.n = len(names)
        self.measured = tuple(observer.measured)
        self._mi = np.array([names.index(s) for s in self.measured], dtype=int)
        self.estimated = tuple(s for s in names if s not in self.measured)
        self.observer = observer

    def derivative(self, x_hat: np.ndarray, x_seen: np.ndarray, u: np.ndarray, beta: np.ndarray, x0: np.ndarray,
                   u0: np.ndarray) -> np.ndarray:
        """x̂̇ (R, n) from the estimate, the TS states as sensed (only the measured ones are read),
        the command u (R, m), the weights β (R, r) and the offsets x0 (R, n), u0 (R, m)."""
        if beta is None:
            raise InvalidInput("an estimator needs a PDC law (its weights schedule the observer)")
        A = np.einsum("ri,ijk->rjk", beta, self.A)
        B = np.einsum("ri,ijk->rjk", beta, self.B)
        L = np.einsum("ri,ijk->rjk", beta, self.L)
        innovation = x_seen[:, self._mi] - x_hat[:, self._mi]
        return matvec(A, x_hat - x0) + matvec(B, u - u0) + matvec(L, innovation)

    def fed(self, x_seen: np.ndarray, x_hat: np.ndarray) -> np.ndarray:
        """The TS states the law feeds back (R, n): ``x_hat``, or with the observer's ``law_reads =
        "measured"`` its measured columns replaced by ``x_seen``'s (the states as the sensors report them)."""
        if self.observer.law_reads == "estimate":
            return x_hat
        out = np.array(x_hat, dtype=float, copy=True)
        out[:, self._mi] = x_seen[:, self._mi]
        return out

    def take(self, idx: np.ndarray) -> Estimator:
        return self
