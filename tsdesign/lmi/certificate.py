"""The interior-point solver's infeasibility certificate, checked with numpy and
read as the diagnosis of a failed design.

When the design problem min δ s.t. S_q(x) ⪰ 0 (every LMI q with its imposed
margin, δ ≥ 0, A_eq x = b_eq) has no solution, the block-SDP solver stops
with a Farkas certificate (:mod:`tsdesign.lmi.sdp`): blocks X_q ⪰ 0 and a
multiplier ν with

    r = A(X) + A_eqᵀν  small,   d = −⟨B, X⟩ − b_eqᵀν > 0.

For every x with A_eq x = b_eq the identity

    Σ_q ⟨S_q(x), X_q⟩ = −d − xᵀr                                        (C1)

holds, and its left side is ≥ 0 at a feasible x.  Two statements follow,
both exact (no tolerance enters them):

* **radius**: no feasible x has ‖x‖₂ < d / ‖r‖₂;
* **margin bound**: the bounded phase-1 problem of the diagnosis (every
  strict LMI at a common margin t instead of its imposed one, the others at
  0, every decision entry in the box |x_i| ≤ DIAG_BOX;
  :class:`tsdesign.lmi.problem.Problem`) has, from (C1) with S_q replaced by
  S_q + (m_q − t·[q strict]) I,

      t* ≤ (−d + Σ_q m_q tr X_q + DIAG_BOX ‖r‖₁) / Σ_{q strict} tr X_q,      (C2)

  so a negative right side proves what the phase-1 solve would: no strictly
  feasible point in the box.

The blocks' shares tr X_q / Σ tr X carry the certificate: the LMIs with
the largest shares are the ones that cannot hold together.

What is checked before any of it is used (never the solver's word alone):
every X_q ⪰ 0 by numpy eigenvalues, and (C1)'s left side, with S_q(x)
rebuilt by the condition's own numpy LMIs (the code verification uses),
against the assembled right side at x = 0 and at a seeded random x (an
assembly error shows as a mismatch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .direct import DirectProblem
    from .sdp import BlockSDP, IPMResult

__all__ = ["Certificate", "EARLY_RADIUS", "EarlyInfeasibility", "infeasibility_certificate", "PROBE_RTOL"]

PROBE_RTOL = 1e-8  # (C1) at the probes: |numpy − assembled| ≤ PROBE_RTOL · Σ_q |⟨S_q, X_q⟩|
# The solver may stop at an iterate whose (C2) bound is already negative once its radius is at
# least this (ten times the diagnosis box, so a design whose every feasible point lies beyond
# it, γ² ≥ 1e7, is the only one this can call infeasible; the recipes' largest δ is 1.16e6):
# docs/lmi_solver.md §5, measured there (r = 64: 45 iterations instead of 66).
EARLY_RADIUS = 1e7


@dataclass(frozen=True)
class Certificate:
    """A checked infeasibility certificate of one design problem (module docstring)."""

    mu: float | None
    radius: float                      # no feasible x with ‖x‖₂ below this
    margin_bound: float                # t* of the bounded phase-1 problem is at most this (C2)
    box: float                         # the phase-1 box |x_i| ≤ box of the bound
    shares: tuple[tuple[str, float], ...]  # the LMIs' shares of tr X, largest first
    probe_error: float                 # the largest relative mismatch of (C1) at the probes

    def describe(self, n: int = 5) -> str:
        """One clause for the Design's diagnostics."""
        top = ", ".join(f"{name} {100 * w:.0f} %" for name, w in self.shares[:n])
        return (f"diagnosis (the solver's infeasibility certificate at mu={self.mu}, checked with numpy; "
                f"no second solve): max common margin t* <= {self.margin_bound:.3g} with |variables| <= "
                f"{self.box:g}; no feasible point within norm {self.radius:.3g}; LMIs carrying the "
                f"certificate {top} -> no strictly feasible point: infeasible")


def _owners(dp: DirectProblem) -> dict[int, list[int | None]]:
    """Per block size: the LMI index q of each block of that group (None: a 1 × 1
    linear block — a nonnegative variable or a row of ``dp._linear``), in the order
    :meth:`DirectProblem.block_sdp` appends them."""
    out: dict[int, list[int | None]] = {1: [None] * (len(dp._leaves.nonneg) + len(dp._linear))}
    for q, (s, *_rest) in enumerate(dp._blocks):
        out.setdefault(s, []).append(q)
    return out


def _probe(dp: DirectProblem, prob: BlockSDP, X: list[np.ndarray], owner: dict[int, list[int | None]],
           x: np.ndarray, mu: float | None) -> float:
    """The relative mismatch of Σ_b ⟨S_b(x), X_b⟩ between the condition's numpy LMIs
    (plus the 1 × 1 blocks from the assembled data, which are the variables
    themselves) and the assembled ⟨B, X⟩ − xᵀA(X)."""
    assembled = sum(float(np.sum(g.B * Xg)) for g, Xg in zip(prob.groups, X, strict=True)) - float(
        x @ prob.adjoint(X))
    values = dp._values(x)
    lmis = dp.condition.lmis(dp.aug, values, 0.0 if mu is None else mu, "numpy")
    Xq: dict[int, np.ndarray] = {}
    lin = 0.0
    for g, Xg in zip(prob.groups, X, strict=True):
        for b, q in enumerate(owner[g.size]):
            if q is None:  # 1 × 1 linear block: B − a·x from the assembled data
                lin += float((g.B[b, 0, 0] - (g.rows[[b]] @ x)[0]) * Xg[b, 0, 0])
            else:
                Xq[q] = Xg[b]
    total, scale = lin, abs(lin)
    for q, lmi in enumerate(lmis):
        s, margin = dp._blocks[q][0], dp._blocks[q][1]
        F = 0.5 * (lmi.matrix + lmi.matrix.T)
        S = (-F if lmi.sense == "<" else F) - margin * np.eye(s)
        v = float(np.sum(S * Xq[q]))
        total += v
        scale += abs(v)
    return abs(total - assembled) / max(scale, 1e-300)


class EarlyInfeasibility:
    """The exact test the solver applies at each iterate with d > 0 (``infeasible_test``
    of :func:`tsdesign.lmi.sdp.solve_block_sdp`): True when the iterate's blocks,
    read as a certificate, already give a negative (C2) bound and a radius of at
    least :data:`EARLY_RADIUS`.  The iterates are interior (X ≻ 0), so (C2) holds
    for them exactly, whatever the iteration; the certificate the solver then
    returns is checked as every other (:func:`infeasibility_certificate`)."""

    def __init__(self, dp: DirectProblem, prob: BlockSDP):
        owner = _owners(dp)
        strict = {q for q, (_name, sense, _s) in enumerate(dp.names) if sense in ("<", ">")}
        self.ok = [len(owner.get(g.size, [])) for g in prob.groups] == [g.B.shape[0] for g in prob.groups]
        # per group: each block's imposed margin, and whether it is a strict LMI (1 × 1 linear blocks: 0, no)
        self.margin = [np.array([0.0 if q is None else dp._blocks[q][1] for q in owner.get(g.size, [])])
                       for g in prob.groups]
        self.strict = [np.array([q is not None and q in strict for q in owner.get(g.size, [])], dtype=bool)
                       for g in prob.groups]

    def bound(self, X: list[np.ndarray], r: np.ndarray, d: float) -> float:
        """(C2)'s right side for blocks X ⪰ 0, residual r and d."""
        from .problem import DIAG_BOX

        tr = [np.trace(Xg, axis1=1, axis2=2) for Xg in X]
        t_strict = sum(float(t[s].sum()) for t, s in zip(tr, self.strict, strict=True))
        if not t_strict > 0:
            return math.inf
        margins = sum(float(t @ m) for t, m in zip(tr, self.margin, strict=True))
        return (-d + margins + DIAG_BOX * float(np.sum(np.abs(r)))) / t_strict

    def __call__(self, X: list[np.ndarray], r: np.ndarray, d: float) -> bool:
        if not (self.ok and d > 0):
            return False
        rnorm = float(np.linalg.norm(r))
        return d >= EARLY_RADIUS * rnorm and self.bound(X, r, d) < 0


def infeasibility_certificate(dp: DirectProblem, prob: BlockSDP, res: IPMResult, mu: float | None,
                              seed: int = 0) -> Certificate | None:
    """The checked certificate of a design problem the solver found primal
    infeasible, or None when a check fails (module docstring)."""
    from .problem import DIAG_BOX

    X, nu = res.X, res.nu
    owner = _owners(dp)
    reading = EarlyInfeasibility(dp, prob)
    if not reading.ok:
        return None  # the block layout is not the one this reading assumes
    for Xg in X:
        if not np.all(np.isfinite(Xg)) or float(np.min(np.linalg.eigvalsh(0.5 * (Xg + Xg.transpose(0, 2, 1))))) < 0:
            return None
    r = prob.adjoint(X) + (prob.A_eq.T @ nu if prob.A_eq is not None else 0.0)
    d = -sum(float(np.sum(g.B * Xg)) for g, Xg in zip(prob.groups, X, strict=True)) - (
        float(prob.b_eq @ nu) if prob.A_eq is not None else 0.0)
    if not d > 0:
        return None
    rng = np.random.default_rng(seed)
    err = max(_probe(dp, prob, X, owner, x, mu) for x in (np.zeros(prob.n), rng.standard_normal(prob.n)))
    if not err <= PROBE_RTOL:
        return None
    tr = {q: float(np.trace(Xg[b])) for g, Xg in zip(prob.groups, X, strict=True)
          for b, q in enumerate(owner[g.size]) if q is not None}
    bound = reading.bound(X, r, d)
    if not math.isfinite(bound):
        return None
    total = sum(tr.values())
    shares = tuple(sorted(((dp.names[q][0], tr[q] / total) for q in tr), key=lambda kv: -kv[1]))
    rnorm = float(np.linalg.norm(r))
    return Certificate(mu=mu, radius=d / rnorm if rnorm > 0 else math.inf, margin_bound=bound, box=DIAG_BOX,
                       shares=shares, probe_error=err)
