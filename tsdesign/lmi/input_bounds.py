"""Input-amplitude bounds on an invariant ellipsoid (Boyd, El Ghaoui, Feron &
Balakrishnan 1994, §7.2.3; Tanaka & Wang 2001, §3.3).

``InputBounds(limits, initial_box)``: |u_k − u_k,trim| ≤ ū_k for every
trajectory that starts in the box |ξ_l| ≤ d_l of augmented-state deviations
(plant states from their trim, reference-model states ``xm1``…, integrator
states ``int_<output>``), with the exogenous input held at zero (w_a = 0:
the reference at the trim value, no disturbance).

**Why it holds.** Every condition's H∞ LMI implies that its Lyapunov
function V decreases when w_a = 0, so the sub-level set {V ≤ 1} is
invariant.  Two LMI families, per vertex j (affine in the rule matrices, so
they hold for every weight vector β):

* **containment** of each box vertex ξ₀ in {V ≤ 1};
* **the input bound** on {V ≤ 1}: max |e_kᵀ u| over the ellipsoid ≤ ū_k.

Dual conditions (V = ξᵀX(β)⁻¹ξ, u = F(β)X(β)⁻¹ξ; X(β) = X for quadratic/lti):

.. math::

    \\begin{bmatrix} 1 & \\xi_0^T \\\\ \\xi_0 & X_j \\end{bmatrix} \\succeq 0, \\qquad
    \\begin{bmatrix} X_j & F_j^T e_k \\\\ e_k^T F_j & \\bar u_k^2 \\end{bmatrix} \\succeq 0

(Schur complements of ξ₀ᵀX⁻¹ξ₀ ≤ 1 and e_kᵀF X⁻¹Fᵀe_k ≤ ū_k²: exact).

Theorem 1 (V = ξᵀ𝒫(β)ξ with P̃ = Rᵀ𝒫R, u = S(β)R⁻¹ξ): with η = R⁻¹ξ,
V = ηᵀP̃η and u = Sη, so the bound is exactly
[[P̃_j, S_jᵀe_k], [e_kᵀS_j, ū_k²]] ⪰ 0.  Containment, ξ₀ᵀR⁻ᵀP̃R⁻¹ξ₀ ≤ 1, is
[[1, ξ₀ᵀ], [ξ₀, R P̃⁻¹ Rᵀ]] ⪰ 0 (Schur, then the congruence diag(1, R)); Θ's
(2,2) block μHe(R) ≺ 0 makes R negative definite and, for small μ, close
to −P̃, so we use the bound R P̃⁻¹ Rᵀ ⪰ −(R + Rᵀ) − P̃ (expand
(Rᵀ + P̃)ᵀP̃⁻¹(Rᵀ + P̃) ⪰ 0) and impose
[[1, ξ₀ᵀ], [ξ₀, −(R + Rᵀ) − P̃_j]] ⪰ 0: sufficient, exact when R = −P̃.

**Rate bounds** (``rates``): |δ̇_k| ≤ r̄_k for an actuator position δ_k that is a state of the
design model (``<input>_position``, the model built with its lags): δ̇_k = a_kᵀξ + b_kᵀu with
the model's own row (the same at every vertex: a lag does not depend on the premises), so on
{V ≤ ρ}, with u = F X⁻¹ ξ, max |δ̇_k| = ‖(a_kᵀX_j + b_kᵀF_j) X_j^{-1/2}‖ √ρ, and

.. math::

    \\begin{bmatrix} X_j & (a_k^T X_j + b_k^T F_j)^T \\\\ a_k^T X_j + b_k^T F_j & \\bar r_k^2/\\rho
    \\end{bmatrix} \\succeq 0

(Theorem 1: ξ = Rη, so the row is a_kᵀR + b_kᵀS_j beside P̃_j).  Inside the invariant set
the actuators never reach their rate limits: the rate limiter, outside the LMIs, does not act
on the certified trajectories (docs/gain_bounds.md, "Rate bounds").

**What is certified.** The storage function's unit level set is used:
the H∞ LMI gives V̇ + γ⁻²|z|² < 0 when w_a = 0, so containment also
certifies ∫|z|²dt ≤ γ² from every point of the box — the box is tied to
the H∞ normalisation, and even a limit that never binds costs γ (the
double integrator of ``tests/test_input_bounds.py``: γ 0.52 → 2.40 with
the box pos ±1, vel ±0.5).  For conditions certifying time-varying weights
(T1-Q, quadratic, T1-phi and nonPDC-phi while |β̇_k| ≤ φ_k) the bound holds
along the scheduled trajectories; for T1-printed and lti, on each frozen
loop.  It says nothing about reference commands (w_a ≠ 0): a ramp in the
reference moves the equilibrium and the feed-forward N r; those are covered
by :func:`tsdesign.sim.feasibility.reference_feasibility` and the runtime's
anti-windup.  Units: SI, deviations from the trim.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InvalidInput

__all__ = ["InputBounds", "ResolvedInputBounds", "augmented_state_names", "MAX_BOX_DIMENSIONS"]

MAX_BOX_DIMENSIONS = 8  # 2^8 = 256 containment LMIs per Lyapunov matrix


def augmented_state_names(aug=None, *, states=(), n_m: int = 0, outputs=()) -> tuple[str, ...]:
    """Names of ξ = [x; x_m; e_i]: the plant's state names, ``xm1``…, ``int_<output>``
    (of ``aug``, or of the given plant states, reference-model size and outputs)."""
    if aug is not None:
        states, n_m, outputs = aug.ts_model.state_names, aug.n_m, aug.output_names
    return tuple(states) + tuple(f"xm{k + 1}" for k in range(n_m)) + tuple(f"int_{o}" for o in outputs)


@dataclass(frozen=True)
class InputBounds:
    """|u_k − u_k,trim| ≤ ū_k from the initial box (module docstring).

    Parameters
    ----------
    limits : mapping input name → ū_k > 0 (SI: rad for surfaces, the
        throttle's own fraction)
        The inputs not named are not bounded.
    initial_box : mapping augmented-state name → d_l ≥ 0 (SI)
        Half-widths of the box of initial deviations; at most
        :data:`MAX_BOX_DIMENSIONS` nonzero entries (the box's 2^k vertices
        are imposed).
    level : float, optional
        ρ of the invariant set {V ≤ ρ}; None (default): searched for the
        smallest γ (:func:`tsdesign.lmi.mu_search.search_log`, a cvxpy
        parameter, so each value re-solves without recompiling).
    rates : mapping input name → r̄_k > 0 (SI per second), optional
        |δ̇_k| ≤ r̄_k for the actuator position state ``<input>_position`` of the
        design model (module docstring); limits may then be empty.
    """

    limits: Mapping[str, float]
    initial_box: Mapping[str, float] = field(default_factory=dict)
    level: float | None = None
    rates: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.level is not None and not (isinstance(self.level, (int, float)) and math.isfinite(self.level)
                                           and self.level > 0):
            raise InvalidInput(f"InputBounds.level must be a number > 0 or None (searched), got {self.level!r}")
        for k, v in self.limits.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InvalidInput(f"InputBounds.limits[{k!r}] must be a number > 0 (SI), got {v!r}")
        for k, v in self.rates.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InvalidInput(f"InputBounds.rates[{k!r}] must be a number > 0 (SI per second), got {v!r}")
        if not self.limits and not self.rates:
            raise InvalidInput("InputBounds.limits (or rates) must name at least one input")
        for k, v in self.initial_box.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise InvalidInput(f"InputBounds.initial_box[{k!r}] must be a number >= 0 (SI), got {v!r}")
        nz = sum(1 for v in self.initial_box.values() if v > 0)
        if nz == 0:
            raise InvalidInput("InputBounds.initial_box must give at least one nonzero half-width "
                             "(the deviations the bound is certified from)")
        if nz > MAX_BOX_DIMENSIONS:
            raise InvalidInput(f"InputBounds.initial_box has {nz} nonzero entries; at most {MAX_BOX_DIMENSIONS} "
                             "(each doubles the containment LMIs)")

    def resolve(self, aug) -> ResolvedInputBounds:
        """Indices and the box vertices in the coordinates of ``aug``."""
        inputs = tuple(aug.ts_model.input_names)
        states = augmented_state_names(aug)
        for k in self.limits:
            if k not in inputs:
                raise InvalidInput(f"InputBounds.limits: {k!r} is not an input of the design model {list(inputs)}")
        for k in self.initial_box:
            if k not in states:
                raise InvalidInput(f"InputBounds.initial_box: {k!r} is not an augmented state {list(states)}")
        rate_rows = []
        for k, rbar in self.rates.items():
            pos = f"{k}_position"
            if k not in inputs:
                raise InvalidInput(f"InputBounds.rates: {k!r} is not an input of the design model {list(inputs)}")
            if pos not in states:
                raise InvalidInput(f"InputBounds.rates: {k!r} has no position state {pos!r} in the design model "
                                   "(design with its actuator lags: [lmi] actuator_lags = true)")
            s_i = states.index(pos)
            a, b = aug.A[:, s_i, :], aug.Bu[:, s_i, :]
            if not (np.allclose(a, a[0]) and np.allclose(b, b[0])):
                raise InvalidInput(f"InputBounds.rates: the row of {pos!r} differs between the vertices (its rate is "
                                   "not one linear function of the state and command)")
            rate_rows.append((k, a[0].copy(), b[0].copy(), float(rbar)))
        idx = [states.index(k) for k, v in self.initial_box.items() if v > 0]
        half = np.array([v for v in self.initial_box.values() if v > 0], dtype=float)
        verts = []
        for signs in itertools.product((1.0, -1.0), repeat=len(idx)):
            if signs[0] < 0:  # ±ξ₀ give the same LMI: keep one of each pair
                continue
            v = np.zeros(aug.n_a)
            v[idx] = np.asarray(signs) * half
            verts.append(v)
        return ResolvedInputBounds(inputs=tuple(inputs.index(k) for k in self.limits),
                                   ubar=np.array(list(self.limits.values()), dtype=float),
                                   vertices=np.array(verts), names=tuple(self.limits),
                                   level=1.0 if self.level is None else float(self.level), rate_rows=tuple(rate_rows))

    def as_dict(self, level: float | None = None) -> dict[str, Any]:
        """The record saved in the Design (``level``: the one used, when searched)."""
        out = {"limits_SI": dict(self.limits), "initial_box_SI": dict(self.initial_box),
               "level": self.level if level is None else float(level), "level_searched": self.level is None,
               "certifies": "|u_k - u_k,trim| <= limit and the output energy int |z|^2 dt <= level * gamma^2 "
                            "from every initial deviation in the box, reference held (w_a = 0): the invariant "
                            "set {V <= level}"}
        if self.rates:
            out["rates_SI_per_s"] = dict(self.rates)
            out["certifies"] += "; every actuator named in rates within its rate there (the rate limiter inactive)"
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> InputBounds:
        searched = d.get("level_searched", False)
        return cls(dict(d["limits_SI"]), dict(d.get("initial_box_SI") or {}),
                   None if searched else d.get("level"), dict(d.get("rates_SI_per_s") or {}))


@dataclass(frozen=True)
class ResolvedInputBounds:
    """:class:`InputBounds` on one augmented system: input indices, ū, the
    box vertices (one of each ± pair), rows ξ₀ in that system's coordinates."""

    inputs: tuple[int, ...]
    ubar: np.ndarray
    vertices: np.ndarray
    names: tuple[str, ...]
    level: float = 1.0
    rate_rows: tuple[tuple[str, np.ndarray, np.ndarray, float], ...] = ()  # (input, a_k, b_k, r̄_k): δ̇ = aξ + bu

    def scaled(self, t: np.ndarray) -> ResolvedInputBounds:
        """The same bounds for ξ = T ξ_s (T = diag(t)): vertices ξ₀/t; a rate's row a ξ = (a T) ξ_s."""
        t = np.asarray(t)
        return ResolvedInputBounds(self.inputs, self.ubar, self.vertices / t[None, :], self.names,
                                   self.level, tuple((k, a * t, b, rb) for k, a, b, rb in self.rate_rows))

    def lmis(self, lyap: list[Any], gain: list[Any], backend: str, *, theorem1_R: Any = None, level: Any = None,
             inv_level: Any = None):
        """(name, matrix) of the containment and bound LMIs (all ⪰ 0).

        ``lyap[j]``, ``gain[j]``: X_j, F_j (dual) or P̃_j, S_j (Theorem 1,
        with ``theorem1_R`` = R for the containment)."""
        from .conditions.blocks import symmetric

        rho = self.level if level is None else level          # ρ (a cvxpy Parameter in synthesis)
        inv = 1.0 / self.level if inv_level is None else inv_level  # 1/ρ, its own Parameter (DPP)
        out, seen = [], []
        for j, (L, G) in enumerate(zip(lyap, gain, strict=True)):
            if not any(L is M or (isinstance(L, np.ndarray) and np.array_equal(L, M)) for M in seen):
                seen.append(L)  # one containment per distinct Lyapunov matrix (the same in both back-ends)
                Q = L if theorem1_R is None else -(theorem1_R + theorem1_R.T) - L
                for v, x0 in enumerate(self.vertices):
                    col = x0.reshape(-1, 1)
                    out.append((f"contain{v + 1}[{j + 1}]", symmetric([[rho * np.ones((1, 1))], [col, Q]], backend)))
            for k, ub, name in zip(self.inputs, self.ubar, self.names, strict=True):
                row = G[k:k + 1, :]
                out.append((f"ubound[{name},{j + 1}]",
                            symmetric([[L], [row, (ub**2 * inv) * np.ones((1, 1))]], backend)))
            for name, a, b, rb in self.rate_rows:  # δ̇ = a ξ + b u = (a X + b F) X⁻¹ ξ, or (a R + b S) η
                row = a[None, :] @ (L if theorem1_R is None else theorem1_R) + b[None, :] @ G
                out.append((f"rbound[{name},{j + 1}]",
                            symmetric([[L], [row, (rb**2 * inv) * np.ones((1, 1))]], backend)))
        return out
