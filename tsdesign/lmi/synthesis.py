"""``synthesize``: model-reference H∞ controllers for a TS polytope.

Conditions (theorem1.md §2.5, §3, §4; what each certifies is
:data:`CERTIFIES`):

``"T1-Q"``        Theorem 1 with one Lyapunov matrix P̃ (sound as printed).
``"T1-phi"``      Theorem 1 with P̃_k and Mozelli's term Σφ_k(P̃_k + X) for
                  |β̇_k| ≤ φ_k.
``"T1-LI"``       Theorem 1 with the line-integral structure P̃_i = M0 + diag,
                  R diagonal on the premise states (block-diagonal), ties on
                  the diagonal; refused unless valid.
``"T1-printed"``  the printed LMIs (rule-dependent P̃_i, no derivative term):
                  a frozen-weight guarantee only.
``"nonPDC-phi"``  u = F(β)X(β)⁻¹ξ + N(β)r, dual fuzzy Lyapunov conditions.
``"quadratic"``   quadratic PDC (Tanaka–Wang or Tuan relaxation).
``"lti"``         LTI bounded-real lemma (one model).

Strict LMIs are imposed as ⪯ −εI (ε = ``strictness``, default 1e-6, ten
times Clarabel's feasibility tolerance 1e-7 used here).  After every solve
each LMI block is rebuilt with numpy from the returned values and its
eigenvalues checked, independently of the solver's status.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InfeasibleDesign, SolverFailed
from ..progress import progress_bar
from .conditions import symmetric, theta_blocks, upsilon_blocks
from .reference import AugmentedTS
from .sdp import SOLVER_NAME, TsdesignIPM

__all__ = ["CONDITIONS", "CERTIFIES", "Design", "DesignStatus", "synthesize", "MU_GRID"]

_DIAG_BOX = 1e6  # |decision variables| bound of the infeasibility diagnosis

CONDITIONS = ("T1-Q", "T1-phi", "T1-LI", "T1-printed", "nonPDC-phi", "quadratic", "lti")
MU_GRID = (0.01, 0.1, 1.0)     # first bracket of the automatic search
MU_LIMITS = (1e-4, 1e3)         # the bracket is extended by decades up to these
MU_REFINE = 3                   # bounded-Brent evaluations after the bracket
LIFT_MIN_RULES = 4              # from this many rules the φ term is a lifted variable (see _Problem)

CERTIFIES = {
    "T1-Q": "stability and ||z||_2 < gamma ||w_a||_2 for arbitrarily time-varying weights "
            "(common quadratic Lyapunov function; Theorem 1 with one P)",
    "T1-phi": "stability and the H-infinity bound for weights with |d beta_k/dt| <= phi_k "
              "(fuzzy Lyapunov function); local: phi must hold along the closed-loop trajectories",
    "T1-LI": "stability and the H-infinity bound for time-varying weights (line-integral Lyapunov function; "
             "premises are components of the certified state, R diagonal on them, tied diagonals)",
    "T1-printed": "FROZEN WEIGHTS ONLY: every constant beta gives a stable loop with ||T||_inf < gamma; "
                  "nothing for time-varying beta (the printed Theorem 1 drops the membership-derivative term)",
    "nonPDC-phi": "stability and the H-infinity bound for |d beta_k/dt| <= phi_k (dual fuzzy Lyapunov "
                  "function, non-PDC law); local",
    "quadratic": "stability and the H-infinity bound for arbitrarily time-varying weights (quadratic PDC)",
    "lti": "H-infinity bound of the single LTI model (bounded-real lemma, exact for state feedback)",
}

CITATIONS = {
    "T1": "Campos et al., Theorem 1, eqs. (1)-(7) (shared/papers/campos_f16_mrc.txt), corrected as in "
          "shared/references/theorem1.md",
    "phi": "Mozelli, Palhares & Avellar (2009), Information Sciences 179(8):1149-1162",
    "LI": "Rhee & Won (2006), Fuzzy Sets and Systems 157(9):1211-1228",
    "nonPDC": "Guerra & Vermeiren (2004), Automatica 40(5):823-829",
    "TW": "Tanaka & Wang (2001), Fuzzy Control Systems Design and Analysis, Wiley",
    "Tuan": "Tuan, Apkarian, Narikiyo & Yamamoto (2001), IEEE TFS 9(2):324-332",
    "BRL": "Boyd, El Ghaoui, Feron & Balakrishnan (1994), LMIs in System and Control Theory, SIAM",
}


class DesignStatus(StrEnum):
    VERIFIED = "verified"
    VERIFICATION_FAILED = "verification failed"
    INFEASIBLE = "infeasible"
    INACCURATE = "inaccurate"
    SOLVER_FAILED = "solver failed"
    ITERATION_LIMIT = "iteration limit"


@dataclass
class Design:
    """A synthesised controller and its certificate.

    ``K[j]`` (m × n_a) and ``N[j]`` (m × n_r) are the gains of rule j for the
    law u = Σβ_j (K_j ξ + N_j r), ξ = [x; x_m; e_i] ([C] eq. 2).  For
    ``"nonPDC-phi"`` the law is u = F(β)X(β)⁻¹ξ + N(β)r: ``F``, ``X`` hold
    the rule matrices and ``K`` the vertex values F_j X_j⁻¹ (for reference);
    use :meth:`gains`.
    """

    condition: str
    certifies: str
    status: DesignStatus
    gamma: float
    K: list[np.ndarray]
    N: list[np.ndarray]
    mu: float | None
    phi: np.ndarray | None
    margins: dict[str, float]
    min_margin: float
    cond_R: float | None
    solver: str
    solver_status: str
    iterations: int | None
    compile_time_s: float
    solve_time_s: float
    citations: list[str]
    n_lmis: int
    lmi_size: int
    relaxation: str | None = None
    F: list[np.ndarray] | None = None
    X: list[np.ndarray] | None = None
    mu_search: list[dict[str, Any]] = field(default_factory=list)
    backoff: float | None = None
    diagnostics: str = ""
    partition_sizes: tuple[int, int, int] = (0, 0, 0)
    state_scaling: list[float] | None = None  # T of ξ = T ξ_s used to solve (None: unscaled)

    @property
    def ok(self) -> bool:
        return self.status is DesignStatus.VERIFIED

    @property
    def r(self) -> int:
        return len(self.N)

    def gains(self, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(K(β), N(β)) of the law u = K(β)ξ + N(β)r at weights β (r,)."""
        beta = np.asarray(beta, dtype=float)
        Nb = np.tensordot(beta, np.stack(self.N), axes=1)
        if self.F is not None and self.X is not None:
            Fb = np.tensordot(beta, np.stack(self.F), axes=1)
            Xb = np.tensordot(beta, np.stack(self.X), axes=1)
            return np.linalg.solve(Xb.T, Fb.T).T, Nb
        return np.tensordot(beta, np.stack(self.K), axes=1), Nb

    def partitioned(self, j: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(K_1j, K_2j, K_3j, N_j) on (x, x_m, ∫e) and r ([C] eq. 7)."""
        n, nm, ny = self.partition_sizes
        K = self.K[j]
        return K[:, :n], K[:, n:n + nm], K[:, n + nm:n + nm + ny], self.N[j]

    def summary(self) -> str:
        g = f"{self.gamma:.6g}" if math.isfinite(self.gamma) else "-"
        mu = f"{self.mu:.4g}" if self.mu is not None else "-"
        cr = f"{self.cond_R:.3g}" if self.cond_R is not None else "-"
        return (f"{self.condition:<11} {self.status.value:<20} gamma {g:<10} mu {mu:<7} min margin "
                f"{self.min_margin:.3g}  cond(R) {cr}  LMIs {self.n_lmis} x {self.lmi_size}  "
                f"compile {self.compile_time_s:.2f} s  solve {self.solve_time_s:.2f} s")

    def save(self, path) -> Path:
        """``<path>.npz`` (gains, F, X, φ) + ``<path>.json`` (everything else)."""
        import json

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {"K": np.stack(self.K), "N": np.stack(self.N)}
        if self.F is not None and self.X is not None:
            arrays["F"], arrays["X"] = np.stack(self.F), np.stack(self.X)
        if self.phi is not None:
            arrays["phi"] = self.phi
        np.savez(path.with_suffix(".npz"), **arrays)
        meta = self.as_dict()
        meta["margins"] = self.margins
        meta["partition_sizes"] = list(self.partition_sizes)
        path.with_suffix(".json").write_text(json.dumps(meta, indent=1, default=float))
        return path.with_suffix(".npz")

    @classmethod
    def load(cls, path) -> Design:
        import json

        path = Path(path)
        meta = json.loads(path.with_suffix(".json").read_text())
        with np.load(path.with_suffix(".npz")) as z:
            arr = {k: z[k] for k in z.files}
        return cls(
            condition=meta["condition"], certifies=meta["certifies"], status=DesignStatus(meta["status"]),
            gamma=float(meta["gamma"]), K=list(arr["K"]), N=list(arr["N"]), mu=meta["mu"],
            phi=arr.get("phi"), margins=meta.get("margins", {}), min_margin=float(meta["min_margin"]),
            cond_R=meta["cond_R"], solver=meta["solver"], solver_status=meta["solver_status"],
            iterations=meta["iterations"], compile_time_s=meta["compile_time_s"],
            solve_time_s=meta["solve_time_s"], citations=meta["citations"], n_lmis=meta["n_lmis"],
            lmi_size=meta["lmi_size"], relaxation=meta["relaxation"],
            F=list(arr["F"]) if "F" in arr else None, X=list(arr["X"]) if "X" in arr else None,
            mu_search=meta.get("mu_search", []), backoff=meta.get("backoff"),
            diagnostics=meta.get("diagnostics", ""), partition_sizes=tuple(meta.get("partition_sizes", (0, 0, 0))),
            state_scaling=meta.get("state_scaling"))

    def as_dict(self) -> dict[str, Any]:
        return {
            "condition": self.condition, "certifies": self.certifies, "status": self.status.value,
            "gamma": self.gamma, "mu": self.mu, "phi": None if self.phi is None else self.phi.tolist(),
            "min_margin": self.min_margin, "cond_R": self.cond_R, "solver": self.solver,
            "solver_status": self.solver_status, "iterations": self.iterations,
            "compile_time_s": self.compile_time_s, "solve_time_s": self.solve_time_s,
            "citations": self.citations, "n_lmis": self.n_lmis, "lmi_size": self.lmi_size,
            "relaxation": self.relaxation, "mu_search": self.mu_search, "backoff": self.backoff,
            "diagnostics": self.diagnostics, "state_scaling": self.state_scaling,
        }


# -- the LMI system of each condition ---------------------------------------------

def _pairs(r: int, relaxation: str):
    """(name, [(i, j, coefficient), ...]) of the double-sum relaxation."""
    out = [(f"[{i + 1},{i + 1}]", [(i, i, 1.0)]) for i in range(r)]
    if relaxation == "tanaka-wang":
        out += [(f"[{i + 1},{j + 1}]+[{j + 1},{i + 1}]", [(i, j, 1.0), (j, i, 1.0)])
                for i in range(r) for j in range(i + 1, r)]
    elif relaxation == "tuan":
        c = 2.0 / (r - 1) if r > 1 else 0.0
        out += [(f"tuan[{i + 1},{j + 1}]", [(i, i, c), (i, j, 1.0), (j, i, 1.0)])
                for i in range(r) for j in range(r) if i != j]
    else:
        raise ValueError(f"relaxation must be 'tanaka-wang' or 'tuan', got {relaxation!r}")
    return out


def _li_structure(aug: AugmentedTS) -> list[list[int | None]]:
    """For T1-LI: for every rule i and augmented state k, the index of the
    tied diagonal parameter (the rule's index along the premise dimension of
    ξ_k), or None if ξ_k is not a premise (rule-independent diagonal).

    Raises ValueError when the line-integral conditions cannot hold."""
    ts = aug.ts_model
    if ts.offsets is not None:
        raise ValueError(
            "T1-LI is not valid for this model: the certified state is x - x0(p) while the premises are p "
            "themselves (offset model of [C] eq. 14), so V is not a line integral (theorem1.md §2.5, condition 3)"
        )
    if ts.premise_states is None or not ts.modes:
        raise ValueError("T1-LI needs premises that are state components (TSModel.premise_states), "
                         "condition 1 of theorem1.md §2.5")
    if len(set(ts.premise_states)) != len(ts.premise_states):
        raise ValueError("T1-LI needs each premise to be a different state component")
    shape = ts.shape
    multi = np.array(np.unravel_index(np.arange(ts.n_vertices), shape)).T  # (r, P)
    out = []
    for i in range(aug.r):
        row: list[int | None] = [None] * aug.n_a
        for n_, s in enumerate(ts.premise_states):
            row[ts.state_names.index(s)] = int(multi[i, n_])
        out.append(row)
    return out


def _lmis(aug: AugmentedTS, cond: str, V: dict, mu, phi, relaxation: str, backend: str):
    """(name, sense, matrix) for every LMI of ``cond``; sense '<' (⪯ −εI),
    '>' (⪰ εI) or '>=' (⪰ 0)."""
    r = aug.r
    out = []
    if cond.startswith("T1"):
        R, S, N, delta = V["R"], V["S"], V["N"], V["delta"]
        P = V["P"]
        Delta = None
        if cond == "T1-phi":
            X = V["Xphi"]
            Delta = V["Dphi"] if "Dphi" in V and backend == "cvxpy" else _phi_term(phi, P, X)
        for name, terms in _pairs(r, relaxation):
            mats = [c * symmetric(theta_blocks(aug, i, j, R, S[j], N[j], P[i], delta, mu, Delta, backend), backend)
                    for i, j, c in terms]
            out.append((f"Theta{name}", "<", sum(mats[1:], mats[0])))
        for k in range(len(P) if cond != "T1-Q" else 1):
            out.append((f"P[{k + 1}]", ">", P[k]))
        if cond == "T1-phi":
            for k in range(r):
                out.append((f"P[{k + 1}]+X", ">=", P[k] + V["Xphi"]))
    else:
        Xs, Fs, N, delta = V["Xs"], V["Fs"], V["N"], V["delta"]
        Xphi = None
        if cond == "nonPDC-phi":
            Xphi = V["Dphi"] if "Dphi" in V and backend == "cvxpy" else _phi_term(phi, Xs, V["Y"])
        name_of = "Upsilon" if cond == "nonPDC-phi" else "Xi"
        for name, terms in _pairs(r, relaxation):
            mats = [c * symmetric(upsilon_blocks(aug, i, j, Xs[j], Fs[j], N[j], delta, Xphi, backend), backend)
                    for i, j, c in terms]
            out.append((f"{name_of}{name}", "<", sum(mats[1:], mats[0])))
        for k in range(len(Xs) if cond == "nonPDC-phi" else 1):
            out.append((f"X[{k + 1}]", ">", Xs[k]))
        if cond == "nonPDC-phi":
            for k in range(r):
                out.append((f"X[{k + 1}]+Y", ">=", Xs[k] + V["Y"]))
    return out


def _phi_term(phi, P, X):
    """Σ_k φ_k (P_k + X), the membership-derivative bound of Mozelli et al."""
    return sum(float(phi[k]) * (P[k] + X) for k in range(len(phi)))


def _variables(aug: AugmentedTS, cond: str):
    import cvxpy as cp

    r, na, m, nr = aug.r, aug.n_a, aug.m, aug.n_r
    V: dict[str, Any] = {"delta": cp.Variable(nonneg=True, name="delta"),
                         "N": [cp.Variable((m, nr), name=f"N{j}") for j in range(r)]}
    if cond.startswith("T1"):
        if cond == "T1-LI":
            ties = _li_structure(aug)
            # R block-diagonal: diagonal on the premise states, full on the others,
            # zero between the groups.  Then R^-T (M0 + D_i) R^-1 keeps "constant
            # off-diagonal + premise-only diagonal" (condition 1 of theorem1.md §2.5).
            # A fully diagonal R (the note's choice) zeroes the (e_i, e_i) entry of
            # -He(A R + B S) (A and B have zero e_i diagonal rows), which makes
            # Theta infeasible for every plant with integral action.
            prem = sorted({k for row in ties for k in range(na) if row[k] is not None})
            rest = [k for k in range(na) if k not in prem]
            rd = cp.Variable(len(prem), name="Rdiag")
            W = cp.Variable((len(rest), len(rest)), name="Rrest")
            Ep = np.zeros((na, len(prem)))
            Ep[prem, np.arange(len(prem))] = 1.0
            Er_ = np.zeros((na, len(rest)))
            Er_[rest, np.arange(len(rest))] = 1.0
            V["R"] = Ep @ cp.diag(rd) @ Ep.T + Er_ @ W @ Er_.T
            M0 = cp.Variable((na, na), symmetric=True, name="M0")
            shape = aug.ts_model.shape
            c = {}
            for k in range(na):
                used = {row[k] for row in ties if row[k] is not None}
                if used:
                    n_dim = [aug.ts_model.state_names.index(s) for s in aug.ts_model.premise_states].index(k)
                    c[k] = cp.Variable(shape[n_dim], name=f"c{k}")
            P = []
            for i in range(r):
                Pi = M0
                for k in range(na):
                    if ties[i][k] is not None:
                        E = np.zeros((na, na))
                        E[k, k] = 1.0
                        Pi = Pi + c[k][ties[i][k]] * E
                P.append(Pi)
            V["P"] = P
        else:
            V["R"] = cp.Variable((na, na), name="R")
            if cond == "T1-Q":
                Pc = cp.Variable((na, na), symmetric=True, name="P")
                V["P"] = [Pc] * r
            else:
                V["P"] = [cp.Variable((na, na), symmetric=True, name=f"P{k}") for k in range(r)]
            if cond == "T1-phi":
                V["Xphi"] = cp.Variable((na, na), symmetric=True, name="Xphi")
                if r >= LIFT_MIN_RULES:
                    V["Dphi"] = cp.Variable((na, na), symmetric=True, name="Dphi")
        V["S"] = [cp.Variable((m, na), name=f"S{j}") for j in range(r)]
    else:
        if cond == "nonPDC-phi":
            V["Xs"] = [cp.Variable((na, na), symmetric=True, name=f"X{k}") for k in range(r)]
            V["Y"] = cp.Variable((na, na), symmetric=True, name="Y")
            if r >= LIFT_MIN_RULES:
                V["Dphi"] = cp.Variable((na, na), symmetric=True, name="Dphi")
        else:
            Xc = cp.Variable((na, na), symmetric=True, name="X")
            V["Xs"] = [Xc] * r
        V["Fs"] = [cp.Variable((m, na), name=f"F{j}") for j in range(r)]
    return V


def _values(V: dict) -> dict:
    out = {}
    for k, v in V.items():
        if isinstance(v, list):
            out[k] = [np.asarray(x.value, dtype=float) if x.value is not None else None for x in v]
        else:
            out[k] = None if v.value is None else np.asarray(v.value, dtype=float) if k != "delta" else float(v.value)
    return out


class _Problem:
    """One compiled cvxpy problem (μ is a Parameter: a new μ re-solves only)."""

    def __init__(self, aug, cond, phi, relaxation, eps, solver, solver_opts, *, margin_delta: float | None = None,
                 diagnose: bool = False):
        import cvxpy as cp

        self.aug, self.cond, self.phi, self.relaxation = aug, cond, phi, relaxation
        self.solver, self.solver_opts = solver, solver_opts
        self.mu = cp.Parameter(nonneg=True, name="mu", value=0.1)
        self.V = _variables(aug, cond)
        lm = _lmis(aug, cond, self.V, self.mu, phi, relaxation, "cvxpy")
        self.names = [(name, sense, int(M.shape[0])) for name, sense, M in lm]
        cons = []
        if "Dphi" in self.V:
            # the derivative term Σ_k φ_k (P_k + X) enters every LMI; as its own variable (with this
            # equality) each LMI touches one symmetric matrix instead of all r P_k, which cuts the
            # Schur complement of the interior-point solver by ~(r·n²/2)² per block
            other = self.V["P"] if cond == "T1-phi" else self.V["Xs"]
            base = self.V["Xphi"] if cond == "T1-phi" else self.V["Y"]
            cons.append(self.V["Dphi"] == _phi_term(phi, other, base))
        if diagnose:
            # bounded phase-1 problem: the largest common margin t with every
            # decision variable in a box; t* < 0 means no strictly feasible point there
            self.t = cp.Variable(name="t")
            for _name, sense, M in lm:
                I = np.eye(M.shape[0])
                cons.append(M << -self.t * I if sense == "<" else (M >> self.t * I if sense == ">" else M >> 0))
            for v in self.problem_variables():
                cons.append(cp.abs(v) <= _DIAG_BOX)
            cons.append(self.t <= 1.0)
            objective = cp.Maximize(self.t)
        elif margin_delta is None:
            for _name, sense, M in lm:
                I = np.eye(M.shape[0])
                # the non-strict '>=' LMIs (P_k + X ⪰ 0) are imposed with a margin eps/10 as well: a
                # (sound) tightening that keeps the numpy verification clear of solver round-off
                cons.append(M << -eps * I if sense == "<" else (M >> eps * I if sense == ">" else M >> 0.1 * eps * I))
            objective = cp.Minimize(self.V["delta"])
        else:
            self.t = cp.Variable(name="t")
            self.delta_fixed = cp.Parameter(nonneg=True, value=margin_delta)
            for _name, sense, M in lm:
                I = np.eye(M.shape[0])
                cons.append(M << -self.t * I if sense == "<" else (M >> self.t * I if sense == ">" else M >> 0))
            cons += [self.V["delta"] == self.delta_fixed, self.t <= 1.0]
            objective = cp.Maximize(self.t)
        self.problem = cp.Problem(objective, cons)
        self.compiled = False

    def problem_variables(self):
        import cvxpy as cp

        seen, out = set(), []
        for v in self.V.values():
            for x in (v if isinstance(v, list) else [v]):
                for var in (x.variables() if isinstance(x, cp.Expression) else [x]):
                    if var.id not in seen:
                        seen.add(var.id)
                        out.append(var)
        return out

    def solve(self, mu: float | None) -> dict[str, Any]:
        import cvxpy as cp

        if mu is not None:
            self.mu.value = float(mu)
        t0 = time.perf_counter()
        status, error = None, ""
        try:
            with warnings.catch_warnings():  # "may be inaccurate": we verify every point ourselves
                warnings.filterwarnings("ignore", message="Solution may be inaccurate")
                self.problem.solve(solver=_solver_object(self.solver), **self.solver_opts)
            status = self.problem.status
        except cp.error.SolverError as exc:
            status, error = "solver_error", str(exc)
        wall = time.perf_counter() - t0
        stats = self.problem.solver_stats if status != "solver_error" else None  # stale after an error
        comp = float(getattr(self.problem, "compilation_time", 0.0) or 0.0)
        solve_t = float(stats.solve_time) if stats is not None and stats.solve_time is not None else wall - comp
        iters = int(stats.num_iters) if stats is not None and stats.num_iters is not None else None
        return {"status": status, "error": error, "values": _values(self.V), "compile_s": comp,
                "solve_s": solve_t, "wall_s": wall, "iters": iters}


def _canonical_solver(name: str) -> str:
    """``"TSDESIGN-IPM"``/``"tsdesign_ipm"``... → :data:`SOLVER_NAME`; other names unchanged."""
    return SOLVER_NAME if name.upper().replace("-", "_") == SOLVER_NAME else name


def _solver_object(name: str):
    """cvxpy's solver argument for ``name`` (our IPM is a custom solver object)."""
    return TsdesignIPM() if _canonical_solver(name) == SOLVER_NAME else name


def _verify(aug, cond, vals, mu, phi, relaxation) -> tuple[dict[str, float], str, bool]:
    """Rebuild every LMI with numpy and check its eigenvalues.

    Returns (margins, diagnostics, ok): margin = −λmax for '<' LMIs, λmin for
    '>' and '>=' ones (ok requires > 0, > 0 and ≥ −1e-9·scale)."""
    lm = _lmis(aug, cond, vals, mu, phi, relaxation, "numpy")
    margins, bad = {}, []
    for name, sense, M in lm:
        Ms = 0.5 * (M + M.T)
        asym = float(np.max(np.abs(M - M.T)))
        ev = np.linalg.eigvalsh(Ms)
        scale = max(1.0, float(np.max(np.abs(ev))))
        if sense == "<":
            marg = -float(ev[-1])
            ok = marg > 1e-12 * scale
        else:
            marg = float(ev[0])
            ok = marg > 1e-12 * scale if sense == ">" else marg >= -1e-9 * scale
        if asym > 1e-9 * scale:
            ok = False
            bad.append(f"{name}: assembled matrix not symmetric ({asym:.2g})")
        margins[name] = marg
        if not ok:
            bad.append(f"{name} {'<= 0' if sense == '<' else '>= 0'} violated by {abs(marg):.3g}")
    return margins, "; ".join(bad[:10]) + (f" (+{len(bad) - 10} more)" if len(bad) > 10 else ""), not bad


def _gains(aug, cond, vals):
    r = aug.r
    if cond.startswith("T1"):
        R = vals["R"]
        Rinv = np.linalg.inv(R)
        K = [S @ Rinv for S in vals["S"]]
        return K, None, None, float(np.linalg.cond(R))
    Xs = vals["Xs"][:r] if cond == "nonPDC-phi" else [vals["Xs"][0]] * r
    K = [np.linalg.solve(X.T, F.T).T for X, F in zip(Xs, vals["Fs"], strict=True)]
    if cond == "nonPDC-phi":
        return K, list(vals["Fs"]), list(Xs), float(max(np.linalg.cond(X) for X in Xs))
    return K, None, None, float(np.linalg.cond(Xs[0]))


def _citations(cond: str, relaxation: str | None) -> list[str]:
    out = []
    if cond.startswith("T1"):
        out.append(CITATIONS["T1"])
    if cond in ("T1-phi", "nonPDC-phi"):
        out.append(CITATIONS["phi"])
    if cond == "T1-LI":
        out.append(CITATIONS["LI"])
    if cond == "nonPDC-phi":
        out.append(CITATIONS["nonPDC"])
    if cond == "lti":
        out.append(CITATIONS["BRL"])
    elif relaxation:
        out.append(CITATIONS["Tuan" if relaxation == "tuan" else "TW"])
    return out


def _status(solver_status: str | None, verified: bool, has_values: bool) -> DesignStatus:
    if solver_status in ("infeasible", "infeasible_inaccurate", "unbounded", "unbounded_inaccurate"):
        return DesignStatus.INFEASIBLE
    if solver_status in ("user_limit",):
        return DesignStatus.ITERATION_LIMIT
    if solver_status in (None, "solver_error") or not has_values:
        return DesignStatus.SOLVER_FAILED
    if verified:
        return DesignStatus.VERIFIED
    if solver_status == "optimal_inaccurate":
        return DesignStatus.INACCURATE
    return DesignStatus.VERIFICATION_FAILED


def _balance_vector(M: np.ndarray, max_sweeps: int = 50) -> np.ndarray:
    """Osborne balancing with powers of 2 (as LAPACK gebal): d such that
    diag(d) M diag(d)^-1 has comparable row and column norms (off-diagonal);
    nodes without a row or a column stay at 1."""
    M = np.abs(np.asarray(M, dtype=float)).copy()
    np.fill_diagonal(M, 0.0)
    n = M.shape[0]
    d = np.ones(n)
    for _ in range(max_sweeps):
        changed = False
        for k in range(n):
            c = M[:, k].sum()
            r = M[k, :].sum()
            if c == 0.0 or r == 0.0:
                continue
            f = 2.0 ** np.round(0.5 * np.log2(r / c))
            if f != 1.0:
                # d_k -> d_k / f: row k scaled by 1/f, column k by f
                M[k, :] /= f
                M[:, k] *= f
                d[k] /= f
                changed = True
        if not changed:
            break
    return d


def _balanced(aug: AugmentedTS) -> tuple[AugmentedTS, np.ndarray]:
    """The augmented system in balanced state coordinates ξ = T ξ_s (T
    diagonal, powers of 2).  The balanced graph is Σ|Ā_i| plus a port node
    linked to the states through B̄_u, B̄_w (in) and C_z (out), so the
    integral states (no column in Ā) are balanced through C_z.  The H∞
    problem is unchanged (a similarity of the state); only its numerical
    conditioning improves."""
    from dataclasses import replace

    na = aug.n_a
    G = np.zeros((na + 1, na + 1))
    G[:na, :na] = np.mean(np.abs(aug.A), axis=0)
    G[:na, na] = np.mean(np.abs(aug.Bu), axis=0).sum(axis=1) + np.mean(np.abs(aug.Bw0), axis=0).sum(axis=1)
    G[na, :na] = np.abs(aug.Cz).sum(axis=0)
    d = _balance_vector(G)
    d = d[:na] / d[na]  # the port keeps its scale
    t = 1.0 / d  # xi = T xi_s with xi_s = D xi, D = T^-1
    scaled = replace(aug, A=aug.A * t[None, None, :] * d[None, :, None], Bu=aug.Bu * d[None, :, None],
                     Bw0=aug.Bw0 * d[None, :, None], Cz=aug.Cz * t[None, :])
    return scaled, t


def synthesize(
    aug: AugmentedTS,
    *,
    condition: str,
    mu: float | Sequence[float] | None = None,
    phi: float | Sequence[float] | None = None,
    solver: str = "CLARABEL",
    margin: float | None = None,
    throw: bool = True,
    relaxation: str = "tanaka-wang",
    strictness: float = 1e-6,
    solver_options: dict[str, Any] | None = None,
    scaling: bool = True,
    progress: bool | None = None,
) -> Design:
    """Synthesise and verify a model-reference H∞ controller.

    Parameters
    ----------
    aug : AugmentedTS
        From :func:`~tsdesign.lmi.model_reference`.
    condition : str
        One of :data:`CONDITIONS`.
    mu : float, sequence, or None
        Theorem 1's scalar (μ > 0): one value, a list to try, or None for the
        automatic search: the log grid :data:`MU_GRID`, extended by decades
        (within :data:`MU_LIMITS`) while the best verified point is at an
        end, then :data:`MU_REFINE` bounded-Brent steps in log μ between the
        best point's neighbours.  Every point is verified; the best verified
        one is returned and all are listed in ``Design.mu_search``.  Ignored by the other
        conditions.
    phi : float or sequence of r floats
        Bounds |β̇_k| ≤ φ_k (required by ``"T1-phi"`` and ``"nonPDC-phi"``).
    solver : str
        ``"CLARABEL"`` (default; tolerances 1e-7), ``"TSDESIGN-IPM"``
        (:mod:`tsdesign.lmi.sdp`; relative gap 1e-5, i.e. γ within ~5e-6 of
        the optimum at that μ, primal residual 1e-8 — the many-rule problems),
        ``"SCS"`` or ``"MOSEK"``
        when installed; never trusted without the verification.
    margin : float, optional
        Back-off fraction η: re-solve with γ² fixed at (1 + η)γ*² maximising
        the common margin t (Θ ⪯ −tI, P ⪰ tI, t ≤ 1), for better-conditioned
        gains.  ``gamma`` then reports the backed-off value.
    throw : bool
        Raise :class:`InfeasibleDesign` / :class:`SolverFailed` (with the
        diagnostics) instead of returning an unverified design.
    relaxation : {"tanaka-wang", "tuan"}
        Relaxation of the double sum over (i, j).
    strictness : float
        ε of ⪯ −εI.
    scaling : bool
        Solve in balanced state coordinates (a diagonal similarity of ξ; the
        certificate and γ are the same, the conditioning is much better for
        plants with mixed units such as V in m/s and h in m).  The LMIs are
        verified in the coordinates they were solved in; the gains are
        returned for the original ξ.

    Returns
    -------
    Design
    """
    if condition not in CONDITIONS:
        raise ValueError(f"condition must be one of {CONDITIONS}, got {condition!r}")
    r = aug.r
    if condition == "lti" and r != 1:
        raise ValueError(f"condition 'lti' needs a one-vertex model (r = 1), got r = {r}; "
                         "use TSModel.from_lti on a vertex or a trim linearisation")
    phi_arr = None
    if condition in ("T1-phi", "nonPDC-phi"):
        if phi is None:
            raise ValueError(f"condition {condition!r} needs phi, the bounds |d beta_k/dt| <= phi_k (1/s)")
        phi_arr = np.broadcast_to(np.asarray(phi, dtype=float), (r,)).copy()
        if np.any(phi_arr < 0) or not np.all(np.isfinite(phi_arr)):
            raise ValueError(f"phi must be finite and >= 0, got {phi_arr}")
    if condition == "T1-LI":
        _li_structure(aug)  # refuse early with the reason
    uses_mu = condition.startswith("T1")
    if uses_mu:
        if mu is None:
            mus, search = list(MU_GRID), True
        else:
            mus = [float(v) for v in np.atleast_1d(np.asarray(mu, dtype=float))]
            search = False
            if any(v <= 0 for v in mus):
                raise ValueError(f"mu must be > 0 (mu <= 0 makes mu He(R) < 0 infeasible), got {mus}")
    else:
        mus, search = [None], False
    solver = _canonical_solver(solver)
    opts = {"CLARABEL": {"tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-7, "max_iter": 100},
            SOLVER_NAME: {"tol_gap": 1e-5, "tol_feas": 1e-8, "max_iter": 100}}.get(solver, {})
    opts.update(solver_options or {})
    rel = relaxation if condition != "lti" else "tanaka-wang"

    tvec = np.ones(aug.n_a)
    if scaling:
        aug, tvec = _balanced(aug)
    t0 = time.perf_counter()
    prob = _Problem(aug, condition, phi_arr, rel, strictness, solver, opts)
    build_s = time.perf_counter() - t0
    compile_total, solve_total = build_s, 0.0
    trials: list[dict[str, Any]] = []

    def attempt(m):
        nonlocal compile_total, solve_total
        res = prob.solve(m)
        compile_total += res["compile_s"]
        solve_total += res["solve_s"]
        vals = res["values"]
        has = vals.get("delta") is not None and all(v is not None for v in vals["N"])
        margins, diag, ok = ({}, res["error"], False)
        if has:
            margins, diag, ok = _verify(aug, condition, vals, m if m is not None else 0.0, phi_arr, rel)
        st = _status(res["status"], ok, has)
        gamma = math.sqrt(vals["delta"]) if has and vals["delta"] is not None else math.inf
        rec = {"mu": m, "gamma": gamma if st is DesignStatus.VERIFIED else None, "status": st.value,
               "solver_status": res["status"], "solve_s": res["solve_s"], "iterations": res["iters"]}
        trials.append(rec)
        return st, gamma, vals, margins, diag, res

    bar = progress_bar(len(mus) + (MU_REFINE + 2 if search else 0), progress, unit="solve",
                       desc=f"{condition} mu")
    best = None
    done: dict[float, float] = {}

    def evaluate(m):
        nonlocal best
        out = attempt(m)
        if bar is not None:
            bar.update(1)
        if out[0] is DesignStatus.VERIFIED and (best is None or out[1] < best[1][1]):
            best = (m, out)
        done[m] = out[1] if out[0] is DesignStatus.VERIFIED else math.inf
        return done[m]

    for m in mus:
        evaluate(m)
    if search:
        # extend the bracket by decades while the best verified point is at an end
        while best is not None:
            lo_m, hi_m = min(done), max(done)
            if best[0] == lo_m and lo_m / 10 >= MU_LIMITS[0]:
                evaluate(lo_m / 10)
            elif best[0] == hi_m and hi_m * 10 <= MU_LIMITS[1]:
                evaluate(hi_m * 10)
            else:
                break
    if search and best is not None:
        # bounded Brent (golden + parabolic steps) in log10(mu) between the best point's neighbours
        from scipy.optimize import minimize_scalar

        grid = sorted(done)
        k = grid.index(best[0])
        lo = math.log10(grid[max(k - 1, 0)])
        hi = math.log10(grid[min(k + 1, len(grid) - 1)])
        if hi > lo:
            big = 1e3 * best[1][1]

            def f(logmu):
                g = evaluate(float(10.0**logmu))
                return g if math.isfinite(g) else big

            minimize_scalar(f, bounds=(lo, hi), method="bounded",
                            options={"maxiter": MU_REFINE, "xatol": 0.02})
    if bar is not None:
        bar.close()

    chosen_mu, out = best if best is not None else (mus[-1] if trials else None, None)
    if out is None:
        # report the last attempt's failure
        last = trials[-1]
        st = DesignStatus(last["status"])
        msg = (f"{condition}: no verified design; attempts: "
               + ", ".join(f"mu={t['mu']}: {t['status']} ({t['solver_status']})" for t in trials))
        diag_mu = chosen_mu if chosen_mu is not None else None
        t1 = time.perf_counter()
        dprob = _Problem(aug, condition, phi_arr, rel, strictness, solver, opts, diagnose=True)
        dres = dprob.solve(diag_mu)
        compile_total += time.perf_counter() - t1 - dres["solve_s"]
        solve_total += dres["solve_s"]
        tval = None if dprob.t.value is None else float(dprob.t.value)
        if tval is not None and dres["status"] in ("optimal", "optimal_inaccurate"):
            dv = dres["values"]
            margins_d, diag_d, _ = _verify(aug, condition, dv, diag_mu if diag_mu is not None else 0.0, phi_arr, rel)
            worst = sorted(margins_d.items(), key=lambda kv: kv[1])[:5]
            msg += (f"; diagnosis (max common margin t with |variables| <= {_DIAG_BOX:g}, mu={diag_mu}): "
                    f"t* = {tval:.3g}; tightest LMIs " + ", ".join(f"{k} margin {v:.3g}" for k, v in worst))
            if tval < 0:
                st = DesignStatus.INFEASIBLE
                msg += " -> no strictly feasible point: infeasible"
        else:
            msg += f"; diagnosis problem: {dres['status']}"
        design = Design(condition=condition, certifies=CERTIFIES[condition], status=st, gamma=math.inf, K=[], N=[],
                        mu=chosen_mu, phi=phi_arr, margins={}, min_margin=-math.inf, cond_R=None, solver=solver,
                        solver_status=str(last["solver_status"]), iterations=last["iterations"],
                        compile_time_s=compile_total, solve_time_s=solve_total,
                        citations=_citations(condition, rel if condition != "lti" else None),
                        n_lmis=len(prob.names), lmi_size=max(s for _, _, s in prob.names), relaxation=rel,
                        mu_search=trials, diagnostics=msg, partition_sizes=(aug.n, aug.n_m, aug.n_y))
        if throw:
            if st in (DesignStatus.SOLVER_FAILED, DesignStatus.ITERATION_LIMIT):
                raise SolverFailed(msg)
            raise InfeasibleDesign(msg)
        return design

    st, gamma, vals, margins, diag, res = out
    backoff = None
    if margin is not None:
        if not margin > 0:
            raise ValueError(f"margin (the back-off fraction) must be > 0, got {margin}")
        t1 = time.perf_counter()
        mprob = _Problem(aug, condition, phi_arr, rel, strictness, solver, opts,
                         margin_delta=(1.0 + margin) * gamma**2)
        compile_total += time.perf_counter() - t1
        mres = mprob.solve(chosen_mu)
        compile_total += mres["compile_s"]
        solve_total += mres["solve_s"]
        mv = mres["values"]
        if mv.get("delta") is not None and all(v is not None for v in mv["N"]):
            m2, d2, ok2 = _verify(aug, condition, mv, chosen_mu if chosen_mu is not None else 0.0, phi_arr, rel)
            if ok2:
                vals, margins, diag, res = mv, m2, d2, mres
                gamma = math.sqrt(mv["delta"])
                backoff = float(margin)
    K, F, X, condR = _gains(aug, condition, vals)
    # back to the original coordinates: u = K_s xi_s = K_s T^-1 xi
    K = [Kj / tvec[None, :] for Kj in K]
    if X is not None:
        X = [tvec[:, None] * Xk for Xk in X]  # F (T X)^-1 = F X^-1 T^-1
    design = Design(
        condition=condition, certifies=CERTIFIES[condition], status=st, gamma=gamma, K=K, N=list(vals["N"]),
        mu=chosen_mu, phi=phi_arr, margins=margins, min_margin=min(margins.values()) if margins else -math.inf,
        cond_R=condR, solver=solver, solver_status=str(res["status"]), iterations=res["iters"],
        compile_time_s=compile_total, solve_time_s=solve_total,
        citations=_citations(condition, rel if condition != "lti" else None), n_lmis=len(prob.names),
        lmi_size=max(s for _, _, s in prob.names), relaxation=rel if condition != "lti" else None, F=F, X=X,
        mu_search=trials, backoff=backoff, diagnostics=diag, partition_sizes=(aug.n, aug.n_m, aug.n_y),
        state_scaling=tvec.tolist() if scaling else None,
    )
    return design
