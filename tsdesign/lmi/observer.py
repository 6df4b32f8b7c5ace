"""A TS observer for laws that read measured outputs only: its gains by LMIs, its certificate, and
what it certifies of the observer-based PDC loop (docs/observer.md).

The plant's TS model ẋ = Σβ_i(p)(A_i x + B_i u) is measured through y = C x (C selects the
measured states).  With premises p that are themselves measured, the observer

    x̂̇ = Σβ_i(p)(A_i x̂ + B_i u + L_i (y − C x̂))                                  (eq. O-1)

leaves the error e = x − x̂ the autonomous TS system ė = Σβ_i(p)(A_i − L_i C) e: neither u nor
the reference enters it.  ``design_observer`` finds one P ≻ 0 and M_i with

    He(P A_i − M_i C) + 2α P ≺ 0   for every vertex i,   L_i = P⁻¹ M_i            (eq. O-2)

(affine in β, so the vertices suffice: V = eᵀPe decays at least as e^{−2αt} for arbitrarily
time-varying weights), minimising a bound t on every ‖M_i‖ with P ⪰ I, so ‖L_i‖ ≤ t: the smallest
gains that give the decay, which keeps measurement noise out of the estimate.

**The observer-based law.** u = u0 + K(β)[x̂ − x0; x_m − x_m0; e_i] + N(β)(r − y0) with the
design's gains.  The loop is the cascade ξ̇ = (A_cl)(β) ξ − B(β)K₁(β) e, ė = (A − LC)(β) e: the
state-feedback certificate (a Lyapunov function of ξ for time-varying weights: T1-Q, quadratic,
T1-phi within its φ) and eq. O-2 make it exponentially stable, and since e does not depend on
r, the gain from r to z is the state-feedback loop's: γ still bounds it (from e(0) = 0).  What the
observer adds: an initial estimation error's transient, and the response to what it does not
model (sensor noise through L, model error, disturbances) — not in γ.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InfeasibleDesign, InvalidInput
from ..polytope.ts_model import TSModel

__all__ = ["ObserverDesign", "design_observer", "estimate_noise", "observer_covers", "observer_loop"]


@dataclass
class ObserverDesign:
    """The observer of eq. (O-1): gains ``L`` (r, n, p) for the measured states ``measured``
    (C = their selector, (p, n)), the decay α certified, the Lyapunov matrix P, each LMI's
    verified margin, and the gain bound t (‖L_i‖ ≤ t)."""

    L: np.ndarray
    C: np.ndarray
    measured: tuple[str, ...]
    decay_rad_s: float
    P: np.ndarray
    margins: dict[str, float]
    gain_bound: float
    state_names: tuple[str, ...]
    certifies: str = ("the estimation error decays at least as exp(-decay t) in the norm of P for arbitrarily "
                      "time-varying weights, the premises being measured (one Lyapunov matrix, eq. O-2)")
    info: dict[str, Any] = field(default_factory=dict)
    # what the observer-based law feeds back: "estimate", x̂ of every state; "measured", the measured states
    # as measured and x̂ of the others (u = K₁(S y + (I − S) x̂) + ..., S = CᵀC; docs/observer.md, section 3)
    law_reads: str = "estimate"
    model_only: tuple[str, ...] = ()  # states estimated by the model alone (their rows of L zero)

    def gains(self, beta: np.ndarray) -> np.ndarray:
        """L(β) = Σβ_i L_i (n, p)."""
        return np.tensordot(np.asarray(beta, dtype=float), self.L, axes=1)

    def as_dict(self) -> dict[str, Any]:
        return {"measured": list(self.measured), "estimated": [s for s in self.state_names if s not in self.measured],
                "decay_rad_s": self.decay_rad_s, "gain_bound": self.gain_bound,
                "min_margin": min(self.margins.values()), "certifies": self.certifies, "law_reads": self.law_reads,
                "model_only": list(self.model_only)}


def _selector(ts: TSModel, measured: Sequence[str]) -> np.ndarray:
    names = list(ts.state_names)
    bad = [s for s in measured if s not in names]
    if bad or not measured:
        raise InvalidInput(f"measured must name states of the TS model {names}, got {list(measured)}")
    C = np.zeros((len(measured), len(names)))
    for k, s in enumerate(measured):
        C[k, names.index(s)] = 1.0
    return C


def design_observer(ts: TSModel, measured: Sequence[str], *, decay_rad_s: float = 0.5, solver: str = "CLARABEL",
                    strictness: float = 1e-6, model_only: Sequence[str] = ()) -> ObserverDesign:
    """The observer gains of eq. (O-2) for ``ts`` measured in the states ``measured``.

    ``model_only``: unmeasured states the observer estimates by its model alone, without the
    innovation (their rows of every L_i are zero): e.g. the actuators' positions, whose model (the
    command through the lag) is exact where the TS model of the aircraft is not.  The LMIs then
    take P block-diagonal between these states and the others and M_i zero on their rows, so that
    L_i = P⁻¹M_i is zero there (eq. O-2 with that structure: sufficient, as before).

    Raises InvalidInput when a premise is not measured (the separation of eq. O-1 needs the
    premises measured) or the arguments are bad, InfeasibleDesign when no P gives the decay (the
    unmeasured states are not detectable at that rate)."""
    import cvxpy as cp

    measured = tuple(measured)
    C = _selector(ts, measured)
    if not (isinstance(decay_rad_s, int | float) and math.isfinite(decay_rad_s) and decay_rad_s >= 0):
        raise InvalidInput(f"decay_rad_s must be a number >= 0, got {decay_rad_s!r}")
    premise_states = getattr(ts, "premise_states", None)
    if ts.modes and premise_states is None and set(measured) != set(ts.state_names):
        raise InvalidInput("the TS model's premises are a function of the state without named premise states: "
                           "an observer needs them measured (measure every state, or name premise_states)")
    unmeasured = [s for s in (premise_states or ()) if s not in measured]
    if ts.modes and unmeasured:
        raise InvalidInput(f"the premises {unmeasured} are not measured: the observer's error dynamics are "
                           "autonomous only when the weights come from measured signals")
    names = list(ts.state_names)
    model_only = tuple(model_only)
    bad = [s for s in model_only if s not in names or s in measured]
    if bad:
        raise InvalidInput(f"model_only must name unmeasured states of the TS model, got {bad} (measured: "
                           f"{list(measured)})")
    q = np.array([names.index(s) for s in model_only], dtype=int)
    rest = np.array([k for k in range(len(names)) if k not in set(q.tolist())], dtype=int)
    n, p, r = ts.n_states, C.shape[0], ts.n_vertices
    P = cp.Variable((n, n), symmetric=True)
    M = [cp.Variable((n, p)) for _ in range(r)]
    t = cp.Variable(nonneg=True)
    eps = float(strictness)
    lmis = _observer_lmis(ts.A, C, P, M, t, decay_rad_s, "cvxpy")
    cons = [m << -eps * np.eye(m.shape[0]) if sense == "<" else m >> eps * np.eye(m.shape[0])
            for _, sense, m in lmis]
    if q.size:  # the model-only rows: P block-diagonal, M_i zero there (L_i's rows zero)
        cons += [P[np.ix_(q, rest)] == 0] + [Mi[q, :] == 0 for Mi in M]
    prob = cp.Problem(cp.Minimize(t), cons)
    try:
        prob.solve(solver=solver)
    except cp.error.SolverError as exc:
        raise InfeasibleDesign(f"observer: the solver failed ({exc})") from None
    if P.value is None or prob.status not in ("optimal", "optimal_inaccurate"):
        raise InfeasibleDesign(f"observer: no P gives the decay {decay_rad_s} rad/s with the measured states "
                               f"{list(measured)} (solver status {prob.status})")
    Pv, Mv, tv = 0.5 * (P.value + P.value.T), [m.value for m in M], float(t.value)
    if q.size:  # the structure exactly (the solver leaves round-off there); the check below is on these values
        Pv[np.ix_(q, rest)] = 0.0
        Pv[np.ix_(rest, q)] = 0.0
        for Mi in Mv:
            Mi[q, :] = 0.0
    margins = {}
    bad = []
    for name, sense, mat in _observer_lmis(ts.A, C, Pv, Mv, tv * (1 + 1e-6), decay_rad_s, "numpy"):
        ev = np.linalg.eigvalsh(0.5 * (mat + mat.T))
        margins[name] = float(-ev[-1] if sense == "<" else ev[0])
        if margins[name] < 0.1 * eps:
            bad.append(f"{name} margin {margins[name]:.3g}")
    if bad:
        raise InfeasibleDesign("observer: the solver's answer fails the numpy check: " + "; ".join(bad[:5]))
    L = np.stack([np.linalg.solve(Pv, m) for m in Mv])
    if q.size:
        L[:, q, :] = 0.0  # (P block-diagonal: exactly zero up to the solve's round-off)
    return ObserverDesign(L=L, C=C, measured=measured, decay_rad_s=float(decay_rad_s), P=Pv, margins=margins,
                          gain_bound=float(max(np.linalg.norm(x, 2) for x in L)), state_names=tuple(ts.state_names),
                          model_only=model_only)


def observer_covers(observer: ObserverDesign, nominal: TSModel, others: Sequence[tuple[str, TSModel]], *,
                    rtol: float = 1e-9) -> list[str]:
    """Why ``observer`` (designed on ``nominal``) does not serve the law on the TS models ``others``
    ((label, model) on the same weighting functions: the [lmi.coverage] corners), one line each;
    empty when it does (docs/observer.md, section 8).

    The estimate the law reads is then the same function of the commands on every model: the law
    reads its measured states as measured (``law_reads = "measured"``), every state it does not
    measure is estimated by the model alone (``model_only``), and those states' rows of every vertex
    system (A_i, B_i) are the nominal's and do not read the other states (A_i[q, rest] = 0).  The
    estimation error of those states then obeys ė_q = Σβ_i A_i[q, q] e_q on every model of the hull,
    whose decay the observer's certificate gives (the q block of eq. O-2 with P block-diagonal is a
    principal submatrix of a negative definite matrix), and the law on each model is its
    state-feedback loop plus that decaying error: the certificate the covered LMIs give it."""
    names = list(observer.state_names)
    out = []
    if observer.law_reads != "measured":
        out.append(f"the law reads the estimate of every state (law_reads = {observer.law_reads!r}): the estimate "
                   "of a measured state follows the nominal model, not the covered ones; give law_reads = 'measured'")
    unmeasured = [s for s in names if s not in observer.measured]
    loose = [s for s in unmeasured if s not in observer.model_only]
    if loose:
        out.append(f"the unmeasured states {loose} are estimated through the innovation of the nominal model; "
                   "list them in model_only (their model, e.g. an actuator's lag, must be the same on every "
                   "covered aircraft)")
    q = [names.index(s) for s in observer.model_only]
    rest = [k for k in range(len(names)) if k not in set(q)]
    if not q or out:
        return out
    A0, B0 = np.asarray(nominal.A)[:, q, :], np.asarray(nominal.B)[:, q, :]
    scale = max(1.0, float(np.max(np.abs(A0))), float(np.max(np.abs(B0))))
    for label, ts in [("nominal", nominal), *others]:
        if tuple(ts.state_names) != tuple(names) or np.shape(ts.A) != np.shape(nominal.A):
            out.append(f"{label}: its TS model's states or vertices are not the nominal's")
            continue
        A, B = np.asarray(ts.A)[:, q, :], np.asarray(ts.B)[:, q, :]
        coupled = float(np.max(np.abs(A[:, :, rest]))) if rest else 0.0
        if coupled > rtol * scale:
            out.append(f"{label}: the model-only states' rows read the other states (|A_i[q, rest]| = "
                       f"{coupled:.3g}), so their estimate depends on estimates of the measured states")
        moved = max(float(np.max(np.abs(A - A0))), float(np.max(np.abs(B - B0))))
        if moved > rtol * scale:
            out.append(f"{label}: the model-only states' rows differ from the nominal's by {moved:.3g}")
    return out


def _observer_lmis(A: np.ndarray, C: np.ndarray, P: Any, M: list[Any], t: Any, alpha: float,
                   backend: str) -> list[tuple[str, str, Any]]:
    """(name, sense, matrix) of eq. (O-2), P ⪰ I and [[tI, Mᵢᵀ], [Mᵢ, tI]] ⪰ 0."""
    from .conditions.blocks import symmetric

    n, p = C.shape[1], C.shape[0]
    out = []
    for i in range(A.shape[0]):
        PA = P @ A[i] - M[i] @ C
        out.append((f"decay[{i + 1}]", "<", PA + PA.T + 2.0 * alpha * P))
        out.append((f"gain[{i + 1}]", ">", symmetric([[t * np.eye(p)], [M[i], t * np.eye(n)]], backend)))
    out.append(("P>=I", ">", P - np.eye(n)))
    return out


def observer_loop(design, aug, observer: ObserverDesign, beta: np.ndarray):
    """(A, B, C, D) of the observer-based loop frozen at β, state (ξ, e) with e = x − x̂, from the
    references and disturbances to z: the separation of the module docstring, as matrices (the
    independent check: its poles are the state-feedback loop's and the observer's, its transfer
    from w_a to z the state-feedback loop's)."""
    from .analysis import frozen_closed_loop

    beta = np.asarray(beta, dtype=float)
    A_cl, B_cl, C_cl, D_cl = frozen_closed_loop(design, aug, beta)
    K, _ = design.gains(beta)
    n, na = aug.n, aug.n_a
    A = np.tensordot(beta, aug.ts_model.A, 1)
    Bu = np.tensordot(beta, aug.Bu, 1)
    L = observer.gains(beta)
    # u = K ξ̂ = K ξ − K₁ e: the plant rows of ξ see −B K₁ e; z sees −D_zu K₁ e
    top = np.hstack([A_cl, -Bu @ K[:, :n]])
    bottom = np.hstack([np.zeros((n, na)), A - L @ observer.C])
    return (np.vstack([top, bottom]), np.vstack([B_cl, np.zeros((n, B_cl.shape[1]))]),
            np.hstack([C_cl, -aug.Dzu @ K[:, :n]]), D_cl)


def estimate_noise(observer: ObserverDesign, ts: TSModel, points: dict[str, np.ndarray],
                   errors: dict[str, tuple[float, str]], time_constants: dict[str, float] | None = None
                   ) -> list[dict[str, Any]]:
    """What the measured sensors' errors do to the estimate (docs/observer.md, §7): at each frozen
    point β the error obeys ė = A_o e − L n with A_o = A(β) − L(β)C (eq. O-1 with y = Cx + n), so

    * a sensor error held at its 1-σ value σ_j gives the steady estimation error
      e_∞ = A_o⁻¹ L_j σ_j (``steady_SI``, every state's);                              (eq. O-3)
    * first-order noise of variance σ_j² and correlation time τ_j (``time_constants``:
      n' = −n/τ + √(2/τ) σ w) gives the stationary covariance S of (e, n_j) from
      A S + S Aᵀ + B Bᵀ = 0 with A = [[A_o, −L_j], [0, −1/τ_j]], B = [0; √(2/τ_j) σ_j],
      and the RMS estimation error √S_kk (``rms_SI``).                                   (eq. O-4)

    One row per (sensor, state), the largest over ``points`` (name -> β), SI units; the measured
    states' own rows included (the observer filters what it is given).  Sensors ``errors`` does
    not list are left out."""
    from .analysis import first_order_noise_covariance

    taus = time_constants or {}
    names = list(observer.state_names)
    rows: dict[tuple[str, str], dict[str, Any]] = {}
    for point, beta in points.items():
        beta = np.asarray(beta, dtype=float)
        L = observer.gains(beta)
        Ao = np.tensordot(beta, ts.A, 1) - L @ observer.C
        if np.max(np.linalg.eigvals(Ao).real) >= 0:
            continue  # (eq. O-2 certifies the decay: not reached for a verified observer)
        for j, s in enumerate(observer.measured):
            if s not in errors:
                continue
            sigma, basis = errors[s][:2]
            steady = np.abs(np.linalg.solve(Ao, L[:, j])) * sigma
            rms = None
            if s in taus:
                S = first_order_noise_covariance(Ao, -L[:, j], sigma, float(taus[s]))
                rms = np.sqrt(np.maximum(np.diag(S)[:-1], 0.0))
            for k, state in enumerate(names):
                key = (s, state)
                row = rows.setdefault(key, {"sensor": s, "state": state, "sigma_SI": float(sigma), "basis": basis,
                                            "tau_s": taus.get(s), "steady_SI": 0.0, "steady_point": point,
                                            "rms_SI": None, "rms_point": None})
                if steady[k] > row["steady_SI"]:
                    row["steady_SI"], row["steady_point"] = float(steady[k]), point
                if rms is not None and (row["rms_SI"] is None or rms[k] > row["rms_SI"]):
                    row["rms_SI"], row["rms_point"] = float(rms[k]), point
    return list(rows.values())
