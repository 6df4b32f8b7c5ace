"""The interface every plant implements: :class:`NonlinearModel`, and the
:class:`Trim` result."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InvalidInput
from ..layout import Layout

__all__ = ["NonlinearModel", "Trim", "finite_difference_jacobian"]

# Central differences: the step eps^(1/3) * max(1, |x_i|) balances truncation
# (O(h^2)) against round-off (O(eps/h)) for smooth models; ~1e-10 relative.
_FD_REL_STEP = np.finfo(float).eps ** (1.0 / 3.0)


def finite_difference_jacobian(fun, z: np.ndarray, side: str = "central") -> np.ndarray:
    """Jacobian of ``fun`` at ``z`` by finite differences, in one vectorised call.

    ``z`` has shape (k,) or (N, k) (a batch); ``fun`` maps (M, k) points to
    (M, n) values.  Returns (n, k) or (N, n, k).

    ``side = "central"``: (f(z+h) - f(z-h)) / 2h.  At a kink of a
    piecewise-linear table this is exactly the mean of the two one-sided
    slopes.  ``"right"`` / ``"left"``: the second-order one-sided formula
    (-3 f(z) + 4 f(z+h) - f(z+2h)) / 2h with h > 0 or h < 0, which returns
    the slope of the piece on that side of a kink (steps are ~1e-5 relative,
    far below any table spacing).
    """
    z = np.asarray(z, dtype=float)
    single = z.ndim == 1
    Z = z[None, :] if single else z
    N, k = Z.shape
    h = _FD_REL_STEP * np.maximum(1.0, np.abs(Z))  # (N, k)
    eye = np.eye(k)
    if side == "central":
        pts = np.concatenate([Z[None] + h[None] * eye[:, None, :], Z[None] - h[None] * eye[:, None, :]])
        f = np.asarray(fun(pts.reshape(-1, k))).reshape(2, k, N, -1)
        J = (f[0] - f[1]) / (2.0 * h.T[:, :, None])  # (k, N, n)
    elif side in ("right", "left"):
        s = 1.0 if side == "right" else -1.0
        hs = s * h
        pts = np.concatenate([Z[None], Z[None] + hs[None] * eye[:, None, :], Z[None] + 2 * hs[None] * eye[:, None, :]])
        f = np.asarray(fun(pts.reshape(-1, k)))
        f0 = f[:N]
        f1 = f[N:N + k * N].reshape(k, N, -1)
        f2 = f[N + k * N:].reshape(k, N, -1)
        J = (-3.0 * f0[None] + 4.0 * f1 - f2) / (2.0 * hs.T[:, :, None])
    else:
        raise InvalidInput(f"side must be 'central', 'right' or 'left', got {side!r}")
    J = np.moveaxis(J, 0, -1)  # (N, n, k)
    return J[0] if single else J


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

    @property
    def sensor_errors(self) -> dict[str, tuple[float, str]] | None:
        """The model file's ``[sensors]`` (:mod:`.sensors`): measured state -> (1-σ error in SI,
        basis); None when the model declares none (its ``params.sensors``, or its full model's)."""
        params = getattr(self, "params", None)
        if params is None and getattr(self, "full", None) is not None:
            params = getattr(self.full, "params", None)
        found = getattr(params, "sensors", None)
        return {k: v[:2] for k, v in found.items()} if found else None

    @property
    def sensor_noise_time_constants(self) -> dict[str, float]:
        """The ``tau_s`` of the model file's ``[sensors]`` entries that give one (first-order noise)."""
        params = getattr(self, "params", None)
        if params is None and getattr(self, "full", None) is not None:
            params = getattr(self.full, "params", None)
        found = getattr(params, "sensors", None) or {}
        return {k: float(v[2]) for k, v in found.items() if len(v) > 2}

    def check_state(self, x: np.ndarray) -> None:  # noqa: B027 - optional hook
        """Raise (naming the quantity, its value and the allowed range) when a
        single state ``x`` cannot start a simulation of this model; the
        default accepts any finite state."""

    def project(self, x: np.ndarray) -> np.ndarray:
        """Map a state back onto the model's manifold after a fixed step
        (the identity, except for quaternion attitude)."""
        return x

    def ground_clearance_m(self, x: np.ndarray) -> np.ndarray:
        """Height above the ground of the lowest point (inf: no ground)."""
        return np.full(np.shape(x)[:-1], np.inf)

    def linearize(
        self, x: np.ndarray, u: np.ndarray, wind: np.ndarray | None = None, *, side: str = "central"
    ) -> tuple[np.ndarray, np.ndarray]:
        """Jacobians A = df/dx, B = df/du at (x, u) by finite differences.

        ``x`` (n,) and ``u`` (m,), or batches (N, n) and (N, m), which return
        (N, n, n) and (N, n, m).  The step is eps^(1/3) max(1, |z_i|) per
        variable (about 1e-10 relative accuracy on smooth models); all
        evaluations run in one batch.  ``side`` is the policy where f is not
        differentiable (table breakpoints): ``"central"`` gives the mean of
        the one-sided slopes, ``"right"``/``"left"`` the slope on that side
        (see :func:`finite_difference_jacobian`).
        """
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        if x.ndim != u.ndim or x.shape[-1] != self.n_states or u.shape[-1] != self.n_inputs:
            raise InvalidInput(
                f"linearize needs x (..., {self.n_states}) and u (..., {self.n_inputs}) with the same batch shape, "
                f"got {x.shape} and {u.shape}"
            )
        n = self.n_states

        def f(z):
            return self.derivatives(0.0, z[:, :n], z[:, n:], wind)

        J = finite_difference_jacobian(f, np.concatenate([x, u], axis=-1), side=side)
        return J[..., :n], J[..., n:]
