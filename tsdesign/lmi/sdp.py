"""A small primal–dual interior-point solver for block-diagonal LMI problems.

Why it exists: Theorem 1 on the 16-vertex F-16 model is 137 LMIs of size
24 × 24 in 479 variables.  A general conic solver that factors the KKT
system with the PSD cone scalings as dense 300 × 300 blocks (Clarabel's
QDLDL) spends 6–8 s per iteration on it.  Here each LMI is small and
touches few variables, so the classical dense Schur-complement method
(the SDPT3/SeDuMi approach) is the right tool: the Schur matrix is
479 × 479 and each block contributes a 24 × 24 matrix product per active
variable.

Problem (cvxpy's conic form, as it is handed to Clarabel)::

    minimise   c'x
    subject to b - A x = s,   s ∈ {0}^z × R_+^l × S_+^{n_1} × ... (svec, upper
                              triangle column-major, √2 off the diagonal)

written per block as the LMI  S_b(x) = B_b − Σ_i x_i A_{b,i} ⪰ 0, with the
zero rows kept as linear equalities A_eq x = b_eq.  The dual is
max −⟨B, X⟩ − b_eqᵀν  s.t.  A(X) + A_eqᵀν + c = 0,  X ⪰ 0, with
A(X)_i = Σ_b ⟨A_{b,i}, X_b⟩.

Method: infeasible-start path following with the HKM search direction
(Helmberg, Rendl, Vanderbei & Wolkowicz 1996; Kojima, Shindoh & Hara 1997;
Monteiro 1997), ΔX = σμS⁻¹ − X − sym(X ΔS S⁻¹), Mehrotra's predictor–
corrector, Schur matrix M_ij = tr(A_i X A_j S⁻¹), and a primal-infeasibility
certificate check (X ⪰ 0, A(X) + A_eqᵀν ≈ 0, ⟨B, X⟩ + b_eqᵀν < 0).
The starting point follows SDPT3's ``infeaspt`` (Toh, Todd & Tütüncü 1999).

Results are never trusted by :mod:`tsdesign.lmi.synthesis`: every LMI is
rebuilt with numpy and its eigenvalues checked after the solve.  The cvxpy
adapter is :mod:`tsdesign.lmi.sdp_cvxpy`.

(Over 400 lines on purpose: the block data, the Schur-complement assembly
and the iteration share buffers and invariants that read best together.)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from ..errors import InvalidInput

__all__ = ["BlockSDP", "IPMResult", "solve_block_sdp", "SOLVER_NAME"]

SOLVER_NAME = "TSDESIGN_IPM"


def _svec_index(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row/column of each svec entry (upper triangle, column-major) and its
    scale (1 on the diagonal, 1/√2 off it: entry = √2·M_ij)."""
    rows, cols = [], []
    for j in range(n):
        for i in range(j + 1):
            rows.append(i)
            cols.append(j)
    rows_a, cols_a = np.array(rows), np.array(cols)
    scale = np.where(rows_a == cols_a, 1.0, 1.0 / math.sqrt(2.0))
    return rows_a, cols_a, scale


def _smat(vecs: np.ndarray, n: int) -> np.ndarray:
    """(k, n(n+1)/2) svec rows → (k, n, n) symmetric matrices."""
    r, c, sc = _svec_index(n)
    out = np.zeros((vecs.shape[0], n, n))
    out[:, r, c] = vecs * sc
    out[:, c, r] = vecs * sc
    return out


@dataclass
class _Group:
    """Blocks of one size s, padded to a common number of active variables."""

    size: int
    B: np.ndarray      # (nb, s, s)
    A: np.ndarray      # (nb, k, s, s), zero-padded
    idx: np.ndarray    # (nb, k) variable indices, padding → n (a dummy slot)
    Aflat: np.ndarray  # (nb, k, s*s)
    work: Any = None   # Schur-complement buffers, allocated on first use


@dataclass
class BlockSDP:
    """min c'x s.t. A_eq x = b_eq, B_b − Σ_i x_i A_{b,i} ⪰ 0 for every block b."""

    c: np.ndarray
    groups: list[_Group]
    A_eq: np.ndarray | None
    b_eq: np.ndarray | None
    n_blocks: int

    @property
    def n(self) -> int:
        return int(self.c.size)

    @classmethod
    def from_conic(cls, c: np.ndarray, A: sp.spmatrix, b: np.ndarray, zero: int, nonneg: int,
                   psd: list[int]) -> BlockSDP:
        A = sp.csr_array(A)
        b = np.asarray(b, dtype=float)
        n = int(np.asarray(c).size)
        A_eq = b_eq = None
        if zero:
            A_eq = A[:zero].toarray()
            b_eq = b[:zero].copy()
            # keep a row basis: redundant equalities (e.g. both triangles of a symmetric matrix
            # equality) make the saddle system singular
            _, R, piv = sla.qr(A_eq.T, mode="economic", pivoting=True)
            d = np.abs(np.diag(R))
            rank = int(np.sum(d > 1e-12 * max(1.0, d[0]))) if d.size else 0
            keep = np.sort(piv[:rank])
            A_eq, b_eq = A_eq[keep], b_eq[keep]
        blocks: dict[int, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
        row = zero
        for _ in range(nonneg):
            Ar = A[[row]].tocoo()
            blocks.setdefault(1, []).append((np.array([[b[row]]]), Ar.col.astype(int),
                                             Ar.data.reshape(-1, 1, 1)))
            row += 1
        for s in psd:
            ns = s * (s + 1) // 2
            Ab = A[row:row + ns].tocsc()
            active = np.flatnonzero(np.diff(Ab.indptr))
            cols = Ab[:, active].toarray().T  # (k, ns)
            blocks.setdefault(s, []).append((_smat(b[row:row + ns][None, :], s)[0], active, _smat(cols, s)))
            row += ns
        if row != A.shape[0]:
            raise InvalidInput(f"cone dimensions cover {row} rows, the data has {A.shape[0]}")
        groups = []
        for s, items in sorted(blocks.items()):
            k = max(1, max(len(it[1]) for it in items))
            nb = len(items)
            Bg = np.stack([it[0] for it in items])
            Ag = np.zeros((nb, k, s, s))
            idx = np.full((nb, k), n, dtype=int)
            for q, (_B, act, mats) in enumerate(items):
                Ag[q, :len(act)] = mats
                idx[q, :len(act)] = act
            groups.append(_Group(s, Bg, Ag, idx, Ag.reshape(nb, k, s * s)))
        return cls(np.asarray(c, dtype=float).ravel(), groups, A_eq, b_eq, sum(len(v) for v in blocks.values()))

    # -- linear maps ------------------------------------------------------------
    def slack(self, x: np.ndarray) -> list[np.ndarray]:
        """S_b = B_b − Σ x_i A_{b,i} per group."""
        return [g.B - self.apply_group(g, x) for g in self.groups]

    def apply_group(self, g: _Group, x: np.ndarray) -> np.ndarray:
        """Σ_i x_i A_{b,i} for the blocks of group g."""
        xp = np.append(x, 0.0)
        nb, k = g.idx.shape
        return np.matmul(xp[g.idx][:, None, :], g.Aflat).reshape(nb, g.size, g.size)

    def adjoint(self, W: list[np.ndarray]) -> np.ndarray:
        """A(W)_i = Σ_b ⟨A_{b,i}, W_b⟩."""
        out = np.zeros(self.n + 1)
        for g, Wg in zip(self.groups, W, strict=True):
            vals = np.matmul(g.Aflat, Wg.reshape(Wg.shape[0], -1, 1))[:, :, 0]
            np.add.at(out, g.idx.ravel(), vals.ravel())
        return out[:-1]

    def schur(self, X: list[np.ndarray], Sinv: list[np.ndarray]) -> np.ndarray:
        """M_ij = Σ_b tr(A_{b,i} X_b A_{b,j} S_b⁻¹) (HKM), formed as the Gram
        matrix ⟨Z_i, Z_j⟩ of Z_iᵀ = (A_i L_S)ᵀ L_X, X = L_X L_Xᵀ,
        S⁻¹ = L_S L_Sᵀ (symmetric positive semidefinite by construction).
        Both products are GEMMs over stacked blocks into reused buffers."""
        n = self.n
        M = np.zeros((n + 1, n + 1))
        for g, Xg, Sg in zip(self.groups, X, Sinv, strict=True):
            nb, k = g.idx.shape
            s = g.size
            if g.work is None:
                flat = (g.idx[:, :, None] * (n + 1) + g.idx[:, None, :]).ravel()
                g.work = (np.empty((nb, k * s, s)), np.empty((nb, k, s, s)), np.empty((nb, k, k)), flat)
            U, Z, Mb, flat = g.work
            LX = np.linalg.cholesky(Xg)
            LS = np.linalg.cholesky(Sg)
            np.matmul(g.A.reshape(nb, k * s, s), LS, out=U)  # A_i L_S, stacked
            np.matmul(U.reshape(nb, k, s, s).transpose(0, 1, 3, 2), LX[:, None], out=Z)  # (A_i L_S)ᵀ L_X
            Zf = Z.reshape(nb, k, s * s)
            np.matmul(Zf, Zf.transpose(0, 2, 1), out=Mb)
            M += np.bincount(flat, weights=Mb.ravel(), minlength=(n + 1) ** 2).reshape(n + 1, n + 1)
        return M[:n, :n]


@dataclass
class IPMResult:
    status: str  # "Solved", "AlmostSolved", "PrimalInfeasible", "MaxIterations", "NumericalError"
    x: np.ndarray
    X: list[np.ndarray]
    nu: np.ndarray | None
    primal_objective: float
    dual_objective: float
    iterations: int
    solve_time: float
    primal_infeasibility: float
    dual_infeasibility: float
    relative_gap: float
    history: list[dict[str, float]]


def _inner(U: list[np.ndarray], V: list[np.ndarray]) -> float:
    return float(sum(np.sum(u * v) for u, v in zip(U, V, strict=True)))


def _max_step(Z: list[np.ndarray], dZ: list[np.ndarray]) -> float:
    """Largest α ≤ ∞ with Z + α dZ ⪰ 0 (Z ≻ 0)."""
    amax = math.inf
    for Zg, dg in zip(Z, dZ, strict=True):
        L = np.linalg.cholesky(Zg)
        Li = np.linalg.inv(L)
        T = np.matmul(np.matmul(Li, dg), Li.transpose(0, 2, 1))
        lam = np.linalg.eigvalsh(0.5 * (T + T.transpose(0, 2, 1)))[:, 0].min()
        if lam < 0:
            amax = min(amax, -1.0 / lam)
    return amax


@dataclass
class _Newton:
    """The HKM Newton system at one iterate (shared by predictor and corrector)."""

    prob: BlockSDP
    X: list[np.ndarray]
    Sinv: list[np.ndarray]
    Rp: list[np.ndarray]
    XRpSi: list[np.ndarray]
    base_h: np.ndarray
    msolve: Any
    eq: tuple | None

    def direction(self, sigma_mu: float, corr: list[np.ndarray] | None):
        """(Δx, Δν, ΔX, ΔS) for target σμ and Mehrotra term ``corr`` = ΔX_a ΔS_a S⁻¹."""
        corr_l = corr if corr is not None else [None] * len(self.X)
        # one adjoint of the combined matrix: A(X Rp S⁻¹ − σμ S⁻¹ + corr)
        W = [xr - sigma_mu * si + (cg if cg is not None else 0.0)
             for xr, si, cg in zip(self.XRpSi, self.Sinv, corr_l, strict=True)]
        h = self.base_h + self.prob.adjoint(W)
        dx0 = self.msolve(h)
        if self.eq is not None:
            A_eq, MiAt, Seq_inv, req = self.eq
            dnu = Seq_inv @ (A_eq @ dx0 - req)
            dx = dx0 - MiAt @ dnu
        else:
            dnu, dx = np.zeros(0), dx0
        dS = [rp - self.prob.apply_group(g, dx) for rp, g in zip(self.Rp, self.prob.groups, strict=True)]
        dX = []
        for xg, dsg, sig, cg in zip(self.X, dS, self.Sinv, corr_l, strict=True):
            T = sigma_mu * sig - xg - np.matmul(np.matmul(xg, dsg), sig)
            if cg is not None:
                T = T - cg
            dX.append(0.5 * (T + T.transpose(0, 2, 1)))
        return dx, dnu, dX, dS


BLAS_THREADS = 1  # measured: bench/lmi_scaling.py --threads (README, "LMI at scale")


def solve_block_sdp(prob: BlockSDP, *, threads: int | None = BLAS_THREADS, **options: Any) -> IPMResult:
    """Solve a :class:`BlockSDP` (:func:`_solve_block_sdp` has the options)
    with the BLAS limited to ``threads`` threads for the duration of the
    solve (threadpoolctl; None leaves the process setting alone).  The
    Schur-complement GEMMs are small and many: on 2 cores one thread is
    faster, and far faster when another process shares the machine."""
    if threads is None:
        return _solve_block_sdp(prob, **options)
    from threadpoolctl import threadpool_limits

    if not (isinstance(threads, int) and threads >= 1):
        raise InvalidInput(f"{SOLVER_NAME} option 'threads' must be an integer >= 1 or None, got {threads!r}")
    with threadpool_limits(limits=threads, user_api="blas"):
        return _solve_block_sdp(prob, **options)


def _solve_block_sdp(prob: BlockSDP, *, tol_gap: float = 1e-8, tol_feas: float = 1e-8, max_iter: int = 100,
                     step_fraction: float = 0.0, x0_scale: float = 1e-2,
                     stall_iterations: int = 6, loose_factor: float = 1e3,
                     feasible_gap: float = 1e-4, loose_dual: float = 1e-5, verbose: bool = False) -> IPMResult:
    """Solve a :class:`BlockSDP` by the HKM predictor–corrector method.

    Stops ("Solved") when the relative gap |c'x − dual| / (1 + |c'x| + |dual|)
    ≤ tol_gap and the relative residuals ≤ tol_feas ("AlmostSolved" when only
    the dual residual is above tol_feas but below ``loose_dual``).  When the merit
    max(gap/tol_gap, residuals/tol_feas) has not improved by 10 % for
    ``stall_iterations`` (the Schur complement loses accuracy near the
    optimum of ill-conditioned problems) or the iterations run out, the best
    iterate is returned, "AlmostSolved" if its merit is ≤ ``loose_factor``,
    or else the best primal-feasible iterate (residual ≤ tol_feas) whose
    relative gap is ≤ ``feasible_gap`` (so c'x is within that of the
    optimum); the same happens when c'x of such iterates stops decreasing.
    Iterates are interior (S ≻ 0): once the primal residual is at round-off,
    every iterate is a feasible point and c'x an upper bound.
    """
    t0 = time.perf_counter()
    n = prob.n
    c = prob.c
    groups = prob.groups
    normB = math.sqrt(sum(float(np.sum(g.B**2)) for g in groups))
    normc = float(np.linalg.norm(c))
    # SDPT3-style start: X = ξ I, S = η I per group
    X, S = [], []
    for g in groups:
        s = g.size
        normA = np.sqrt(np.sum(g.Aflat**2, axis=2))  # (nb, k)
        real = g.idx < n
        cmax = np.max(np.where(real, (1.0 + np.abs(np.append(c, 0.0)[g.idx])) / (1.0 + normA), 0.0))
        xi = x0_scale * max(10.0, math.sqrt(s), s * float(cmax))
        eta = max(10.0, math.sqrt(s), float(np.max(normA)), float(np.sqrt(np.max(np.sum(g.B**2, axis=(1, 2))))))
        X.append(np.broadcast_to(xi * np.eye(s), g.B.shape).copy())
        S.append(np.broadcast_to(eta * np.eye(s), g.B.shape).copy())
    x = np.zeros(n)
    A_eq, b_eq = prob.A_eq, prob.b_eq
    neq = 0 if A_eq is None else A_eq.shape[0]
    nu = np.zeros(neq)
    ntot = sum(g.B.shape[0] * g.size for g in groups)
    history: list[dict[str, float]] = []
    status = "MaxIterations"
    best: dict[str, Any] = {"merit": math.inf, "iter": 0}
    feasible: dict[str, Any] | None = None
    pobj_hist: list[float] = []
    it = 0

    def sym(Ms):
        return [0.5 * (m + m.transpose(0, 2, 1)) for m in Ms]

    for it in range(1, max_iter + 1):
        Sx = prob.slack(x)
        Rp = [sx - s_ for sx, s_ in zip(Sx, S, strict=True)]  # B - A*(x) - S
        AX = prob.adjoint(X)
        rd = -c - AX - (A_eq.T @ nu if neq else 0.0)
        req = b_eq - A_eq @ x if neq else np.zeros(0)
        pobj = float(c @ x)
        dobj = -_inner([g.B for g in groups], X) - (float(b_eq @ nu) if neq else 0.0)
        gap = _inner(X, S)
        mu = gap / ntot
        pinf = math.sqrt(sum(float(np.sum(r**2)) for r in Rp) + float(req @ req)) / (1.0 + normB)
        dinf = float(np.linalg.norm(rd)) / (1.0 + normc)
        relgap = abs(pobj - dobj) / (1.0 + abs(pobj) + abs(dobj))
        history.append({"iter": it, "pobj": pobj, "dobj": dobj, "pinf": pinf, "dinf": dinf, "relgap": relgap,
                        "mu": mu})
        if verbose:
            print(f"{it:3d} pobj {pobj: .8e} dobj {dobj: .8e} pinf {pinf:.2e} dinf {dinf:.2e} gap {relgap:.2e}")
        if relgap <= tol_gap and pinf <= tol_feas and dinf <= tol_feas:
            status = "Solved"
            break
        # with a dual residual rd, c'x − dobj = <X,S> − rdᵀx: the gap only brackets the optimum
        # when rdᵀx is small too
        relgap_eff = relgap + abs(float(rd @ x)) / (1.0 + abs(pobj) + abs(dobj))
        if relgap_eff <= tol_gap and pinf <= tol_feas and dinf <= loose_dual:
            # primal feasible, gap closed, dual residual small but above tol_feas (the Schur
            # complement's accuracy limit on ill-conditioned problems): as good as it gets
            status = "AlmostSolved"
            break
        # primal infeasibility certificate: X ⪰ 0, A(X) + A_eqᵀν ≈ 0, dual objective → +∞
        if dobj > 0:
            res = float(np.linalg.norm(AX + (A_eq.T @ nu if neq else 0.0)))
            if res / dobj < tol_feas and dobj > 1e8 * (1.0 + normc):
                status = "PrimalInfeasible"
                break
        merit = max(relgap / tol_gap, pinf / tol_feas, dinf / tol_feas)
        if merit < 0.9 * best["merit"]:
            best = {"merit": merit, "iter": it, "x": x.copy(), "X": [xg.copy() for xg in X], "nu": nu.copy(),
                    "stats": history[-1]}
        elif (it - best["iter"] >= stall_iterations and best["merit"] <= loose_factor
              and best["stats"]["relgap"] <= feasible_gap):
            status = "Stalled"
            break
        # a primal-feasible iterate (S ≻ 0 and B − A*(x) = S to round-off) is a valid point
        # whatever the dual residual; with the gap bracketed within feasible_gap it is
        # near-optimal.  The Schur complement of ill-conditioned LMI problems loses accuracy
        # near the optimum, which shows as a growing dual residual while c'x has converged.
        if pinf <= tol_feas and relgap <= feasible_gap and (feasible is None or pobj <= feasible["pobj"]):
            feasible = {"pobj": pobj, "iter": it, "x": x.copy(), "X": [xg.copy() for xg in X], "nu": nu.copy(),
                        "stats": history[-1]}
            pobj_hist.append(pobj)
            if (len(pobj_hist) > stall_iterations
                    and pobj_hist[-1 - stall_iterations] - pobj <= 1e-7 * (1.0 + abs(pobj))):
                status = "Stalled"
                break
        try:
            Sinv = [np.linalg.inv(sg) for sg in S]
            Sinv = sym(Sinv)
            M = prob.schur(X, Sinv)
            diag = np.sqrt(np.maximum(np.diag(M), 1e-300))
            Ms = M / diag[:, None] / diag[None, :]
            Ms[np.abs(Ms) < 1e-200] = 0.0  # subnormal entries make LAPACK crawl (10-20x)
            Ms[np.diag_indices(n)] += 1e-14
            cho = sla.cho_factor(Ms, lower=True, check_finite=False)
        except (np.linalg.LinAlgError, sla.LinAlgError):
            status = "NumericalError"
            break

        def msolve(v, cho=cho, diag=diag):
            return sla.cho_solve(cho, v / diag, check_finite=False) / diag

        eq = None
        if neq:
            MiAt = np.column_stack([msolve(a) for a in A_eq])
            eq = (A_eq, MiAt, np.linalg.pinv(A_eq @ MiAt, rcond=1e-13), req)
        XRpSi = [np.matmul(np.matmul(xg, rg), sg) for xg, rg, sg in zip(X, Rp, Sinv, strict=True)]
        base_h = -c - (A_eq.T @ nu if neq else 0.0)
        step = _Newton(prob, X, Sinv, Rp, XRpSi, base_h, msolve, eq)
        direction = step.direction

        # predictor
        dx_a, dnu_a, dX_a, dS_a = direction(0.0, None)
        ap = min(1.0, _max_step(X, dX_a))
        ad = min(1.0, _max_step(S, dS_a))
        mu_aff = _inner([xg + ap * d for xg, d in zip(X, dX_a, strict=True)],
                        [sg + ad * d for sg, d in zip(S, dS_a, strict=True)]) / ntot
        sigma = min(1.0, max(0.0, (mu_aff / mu) ** 3)) if mu > 0 else 0.0
        corr = [np.matmul(np.matmul(dxa, dsa), sg) for dxa, dsa, sg in zip(dX_a, dS_a, Sinv, strict=True)]
        dx, dnu, dX, dS = direction(sigma * mu, corr)
        frac = step_fraction if step_fraction > 0 else 0.9 + 0.09 * min(ap, ad)
        ap = min(1.0, frac * _max_step(X, dX))
        ad = min(1.0, frac * _max_step(S, dS))
        history[-1].update(alpha_p=ap, alpha_d=ad, sigma=sigma)
        if verbose:
            print(f"      alpha_p {ap:.3f} alpha_d {ad:.3f} sigma {sigma:.3g}")
        X = [xg + ap * d for xg, d in zip(X, dX, strict=True)]
        # the dual step: x, S together keep B − A*(x) − S on its linear path
        x = x + ad * dx
        nu = nu + ap * dnu if neq else nu
        S = [sg + ad * d for sg, d in zip(S, dS, strict=True)]
        if not np.all(np.isfinite(x)):
            status = "NumericalError"
            break
    else:
        it = max_iter

    last = history[-1]
    if status in ("MaxIterations", "NumericalError", "Stalled"):
        # progress stopped short of the tolerances: return the best iterate,
        # "AlmostSolved" when it is within loose_factor of them
        if best["merit"] <= loose_factor and "x" in best and best["stats"]["relgap"] <= feasible_gap:
            x, X, nu, last = best["x"], best["X"], best["nu"], best["stats"]
            status = "AlmostSolved"
        elif feasible is not None:
            x, X, nu, last = feasible["x"], feasible["X"], feasible["nu"], feasible["stats"]
            status = "AlmostSolved"
        elif status == "Stalled":
            status = "InsufficientProgress"
    return IPMResult(status=status, x=x, X=X, nu=nu if neq else None, primal_objective=last["pobj"],
                     dual_objective=last["dobj"], iterations=it, solve_time=time.perf_counter() - t0,
                     primal_infeasibility=last["pinf"], dual_infeasibility=last["dinf"],
                     relative_gap=last["relgap"], history=history)
