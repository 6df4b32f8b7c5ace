"""The interface every plant implements: :class:`NonlinearModel`, and the
:class:`Trim` result."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..layout import Layout

__all__ = ["NonlinearModel", "Trim", "finite_difference_jacobian"]

# Central differences: the step eps^(1/3) * max(1, |x_i|) balances truncation
# (O(h^2)) against round-off (O(eps/h)) for smooth models; ~1e-10 relative.
_FD_REL_STEP = np.finfo(float).eps ** (1.0 / 3.0)


def finite_difference_jacobian(fun, z: np.ndarray) -> np.ndarray:
    """Central-difference Jacobian of ``fun`` at ``z``, evaluated in one
    vectorised call over the 2 n perturbed points."""
    z = np.asarray(z, dtype=float)
    n = z.size
    h = _FD_REL_STEP * np.maximum(1.0, np.abs(z))
    pts = np.repeat(z[None, :], 2 * n, axis=0)
    idx = np.arange(n)
    pts[idx, idx] += h
    pts[n + idx, idx] -= h
    f = np.asarray(fun(pts))
    return ((f[:n] - f[n:]) / (2.0 * h[:, None])).T


@dataclass(frozen=True)
class Trim:
    """An equilibrium (or steady glide) of a plant.

    Attributes
    ----------
    x, u : ndarray
        State and input in the model's name order.
    residual : float
        Largest absolute value of the derivatives that trim sets to zero.
    state_names, input_names : tuple of str
    info : dict
        Derived quantities (angle of attack, airspeeds, heights, ...), SI.
    """

    x: np.ndarray
    u: np.ndarray
    residual: float
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    info: dict[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        out.update({n: float(v) for n, v in zip(self.state_names, self.x, strict=True)})
        out.update({n: float(v) for n, v in zip(self.input_names, self.u, strict=True)})
        out.update({k: float(v) for k, v in self.info.items()})
        out["residual"] = float(self.residual)
        return out


class NonlinearModel(ABC):
    """A plant x' = f(t, x, u, wind).

    Subclasses fix ``state_layout`` and ``input_layout`` and implement
    :meth:`derivatives` (vectorised over a leading batch axis) and :meth:`trim`.
    """

    state_layout: Layout
    input_layout: Layout

    @property
    def state_names(self) -> tuple[str, ...]:
        return self.state_layout.names

    @property
    def input_names(self) -> tuple[str, ...]:
        return self.input_layout.names

    @property
    def n_states(self) -> int:
        return len(self.state_layout)

    @property
    def n_inputs(self) -> int:
        return len(self.input_layout)

    @abstractmethod
    def derivatives(self, t: float, x: np.ndarray, u: np.ndarray, wind: np.ndarray | None = None) -> np.ndarray:
        """State derivative, shape of ``x`` (leading batch axes broadcast)."""

    @abstractmethod
    def trim(self, **conditions: Any) -> Trim:
        """Equilibrium at the given flight condition."""

    @property
    def actuators(self):
        """The plant's :class:`~tsdesign.aircraft.actuators.ActuatorSet`, or None."""
        return None

    def project(self, x: np.ndarray) -> np.ndarray:
        """Map a state back onto the model's manifold after a fixed step
        (the identity, except for quaternion attitude)."""
        return x

    def ground_clearance_m(self, x: np.ndarray) -> np.ndarray:
        """Height above the ground of the lowest point (inf: no ground)."""
        return np.full(np.shape(x)[:-1], np.inf)

    def linearize(self, x: np.ndarray, u: np.ndarray, wind: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Jacobians A = df/dx, B = df/du at (x, u) by central differences.

        The step is eps^(1/3) max(1, |z_i|) per variable (about 1e-10 relative
        accuracy on smooth models); all 2(n+m) evaluations run in one batch.
        """
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        n = x.size

        def f(z):
            return self.derivatives(0.0, z[:, :n], z[:, n:], wind)

        J = finite_difference_jacobian(f, np.concatenate([x, u]))
        return J[:, :n], J[:, n:]
