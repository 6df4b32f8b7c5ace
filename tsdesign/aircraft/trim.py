"""Families of equilibria and the contract of a plant that has them.

:class:`TrimFamily` holds trims on a grid of airspeeds × altitudes (the
"nearest equilibrium" of the modified Jacobian linearisation, [C] eq. 10,
and the scheduled offsets of eq. 14); :class:`TrimmablePlant` is what the
design path needs of a plant to build one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import TrimError
from .base import Trim

__all__ = ["TrimFamily", "TrimmablePlant"]


@runtime_checkable
class TrimmablePlant(Protocol):
    """A plant with level trims at (airspeed, altitude) and families of them
    (the F-16, the A310 longitudinal channel).  ``speed_state`` and
    ``altitude_state`` name the states the family's axes correspond to."""

    speed_state: str
    altitude_state: str

    @property
    def state_names(self) -> tuple[str, ...]: ...

    def trim(self, *, airspeed_m_s: float, altitude_m: float, flight_path_angle_rad: float = 0.0) -> Trim: ...

    def trim_family(self, airspeeds_m_s: np.ndarray, altitudes_m: np.ndarray, *,
                    flight_path_angle_rad: float = 0.0) -> TrimFamily: ...


@dataclass(frozen=True)
class TrimFamily:
    """Equilibria on a grid of airspeeds × altitudes (same flight-path angle).

    Attributes
    ----------
    airspeeds_m_s, altitudes_m : ndarray
        The grid axes.
    x, u : ndarray
        Shapes (n_V, n_h, n_states) and (n_V, n_h, n_inputs).
    residual : ndarray
        (n_V, n_h), the largest |derivative| trim sets to zero at each point.
    flight_path_angle_rad : float
    """

    airspeeds_m_s: np.ndarray
    altitudes_m: np.ndarray
    x: np.ndarray
    u: np.ndarray
    residual: np.ndarray
    flight_path_angle_rad: float
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]

    @classmethod
    def from_grid(cls, label: str, airspeeds_m_s, altitudes_m,
                  solve: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]], *,
                  tol: float, flight_path_angle_rad: float,
                  state_names: tuple[str, ...], input_names: tuple[str, ...]) -> TrimFamily:
        """Trim every point of the grid (sorted) airspeeds × altitudes with
        ``solve(V, h) -> (x, u, residual)`` on the flattened grid.

        Raises
        ------
        TrimError
            Naming (up to 5 of) the points whose residual exceeds ``tol``.
        """
        Vs = np.sort(np.atleast_1d(np.asarray(airspeeds_m_s, dtype=float)))
        hs = np.sort(np.atleast_1d(np.asarray(altitudes_m, dtype=float)))
        VV, HH = np.meshgrid(Vs, hs, indexing="ij")
        x, u, res = solve(VV.ravel(), HH.ravel())
        bad = res > tol
        if np.any(bad):
            pts = ", ".join(f"(V {v:g} m/s, h {hh:g} m)" for v, hh in zip(VV.ravel()[bad][:5], HH.ravel()[bad][:5],
                                                                         strict=True))
            raise TrimError(f"{label} trim family: {int(bad.sum())} point(s) did not converge to {tol:g}, e.g. {pts}")
        shape = VV.shape
        return cls(airspeeds_m_s=Vs, altitudes_m=hs, x=x.reshape(*shape, -1), u=u.reshape(*shape, -1),
                   residual=res.reshape(shape), flight_path_angle_rad=float(flight_path_angle_rad),
                   state_names=tuple(state_names), input_names=tuple(input_names))

    def nearest(self, airspeed_m_s: np.ndarray, altitude_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The family member nearest to each (V, h), grid-index distance
        (each axis scaled by its spacing).  Returns (x_eq, u_eq), batched."""
        iv = _nearest_index(self.airspeeds_m_s, np.asarray(airspeed_m_s, dtype=float))
        ih = _nearest_index(self.altitudes_m, np.asarray(altitude_m, dtype=float))
        return self.x[iv, ih], self.u[iv, ih]


def _nearest_index(axis: np.ndarray, v: np.ndarray) -> np.ndarray:
    if axis.size == 1:
        return np.zeros(v.shape, dtype=np.intp)
    k = np.clip(np.searchsorted(axis, v), 1, axis.size - 1)
    left_closer = (v - axis[k - 1]) <= (axis[k] - v)
    return np.where(left_closer, k - 1, k)
