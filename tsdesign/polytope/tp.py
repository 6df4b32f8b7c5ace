"""The TP model transformation ([C] §2.2–2.3; Baranyi 2004; TPtool).

sample on a grid → HOSVD over the parameter modes → truncate → convex hull
per mode → core tensor by pseudo-inverses on the sampled data.

Two kinds of source:

* a qLPV callable ``lpv(P) -> (A, B)`` (P of shape (N, n_params));
* a :class:`JacobianSampler`: the modified Jacobian linearisation of [C]
  eqs. (10)–(13) on a :class:`NonlinearModel`, which also gives the offset
  tensor S_d0 = [x₀; u₀] (HOSVD only, functions interpolated, [C] §2.3).

Decisions the paper leaves open (docs/tp_model_transformation.md §0), as taken here:

* ``grid`` counts points per axis, endpoints included (11 → 11 points).
* "Nearest equilibrium" is the caller's ``equilibria`` map; for aircraft
  :func:`nearest_trim` uses a trim family over the scheduling states (V, h),
  nearest in grid-index distance.
* [A B][d_x; d_u] = −f is solved in the minimum-norm sense, in the model's
  units (δe in rad); ``scale`` only affects the HOSVD of S_d.
* Weights between grid points: linear interpolation, clamped outside the
  domain (``TSModel.weights(p, outside="clamp")``; the default raises).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..aircraft.base import NonlinearModel
from ..errors import InvalidInput, InvalidType
from ..progress import progress_bar
from .hosvd import hosvd_modes, mode_product, truncation_ranks
from .hulls import HULLS, hull_weights
from .ts_model import GridWeights, TPFunction, TSModel

__all__ = ["JacobianSampler", "TPResult", "check_grid_memory", "nearest_trim", "tp_project", "tp_transform"]

_CHUNK = 8192  # grid points per sampling batch (bounds the memory of 21^4 grids)


def nearest_trim(family, *, airspeed: str = "V", altitude: str = "h") -> Callable:
    """An ``equilibria`` map for :class:`JacobianSampler`: the member of a
    trim family (``model.trim_family``) nearest in (airspeed, altitude)."""
    names = tuple(family.state_names)
    iv, ih = names.index(airspeed), names.index(altitude)

    def equilibria(X: np.ndarray):
        return family.nearest(X[:, iv], X[:, ih])

    equilibria.description = (  # type: ignore[attr-defined]
        f"nearest member of a {family.x.shape[0]}x{family.x.shape[1]} level-trim family over "
        f"({airspeed}, {altitude}), grid-index distance"
    )
    return equilibria


@dataclass
class JacobianSampler:
    """The modified Jacobian linearisation of [C] eqs. (10)–(13).

    At each grid point p: x_p holds the gridded states (``params``) and, in
    the free states, the values of the equilibrium (x_eq, u_eq) =
    ``equilibria(x_p)``; then A, B = ∂f/∂(x, u) at (x_p, u_eq) (eq. 11) and
    [A B][d_x; d_u] = −f(x_p, u_eq) (eq. 12, minimum norm) give
    x₀ = x_p + d_x, u₀ = u_eq + d_u, so ẋ ≈ A(x − x₀) + B(u − u₀) (eq. 13).

    Parameters
    ----------
    model : NonlinearModel
    params : sequence of str
        The gridded state names (the TS premises), e.g. ("V", "alpha", "theta", "h").
    equilibria : callable
        (N, n) states → (x_eq (N, n), u_eq (N, m)); see :func:`nearest_trim`.
    side : str
        Jacobian policy at table breakpoints (see ``NonlinearModel.linearize``).
    """

    model: NonlinearModel
    params: Sequence[str]
    equilibria: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    side: str = "central"

    def __post_init__(self) -> None:
        self.params = tuple(self.params)
        self._idx = [self.model.state_names.index(p) for p in self.params]

    def __call__(self, P: np.ndarray, *, progress: bool | None = None) -> dict[str, np.ndarray]:
        """Sample at parameter points P (N, n_params): ``A``, ``B``, ``x0``, ``u0``, ``f``."""
        P = np.atleast_2d(np.asarray(P, dtype=float))
        N = P.shape[0]
        n, m = self.model.n_states, self.model.n_inputs
        out = {"A": np.empty((N, n, n)), "B": np.empty((N, n, m)), "x0": np.empty((N, n)),
               "u0": np.empty((N, m)), "f": np.empty((N, n))}
        bar = progress_bar(N, progress, unit="pt", desc="sampling")
        for a in range(0, N, _CHUNK):
            b = min(N, a + _CHUNK)
            xp = np.zeros((b - a, n))
            xp[:, self._idx] = P[a:b]
            x_eq, u_eq = self.equilibria(xp)
            free = [i for i in range(n) if i not in self._idx]
            xp[:, free] = x_eq[:, free]
            A, B = self.model.linearize(xp, u_eq, side=self.side)
            f = self.model.derivatives(0.0, xp, u_eq)
            AB = np.concatenate([A, B], axis=-1)
            d = -np.einsum("nij,nj->ni", np.linalg.pinv(AB), f)
            out["A"][a:b], out["B"][a:b], out["f"][a:b] = A, B, f
            out["x0"][a:b] = xp + d[:, :n]
            out["u0"][a:b] = u_eq + d[:, n:]
            if bar is not None:
                bar.update(b - a)
        if bar is not None:
            bar.close()
        return out


@dataclass
class TPResult:
    """What :func:`tp_transform` found.

    Attributes
    ----------
    ts_model : TSModel
    singular_values : list of ndarray
        Per parameter, normalised as TPtool prints them: σ / √(∏ N_k).
    ranks : list of int
        Kept singular values per parameter.
    weights_per_mode : list of int
        Weighting functions per parameter after the hull (rank or rank + 1).
    n_vertices : int
    discarded_bound : float
        √(Σ_k Σ_{i > r_k} σ̄_i²): bound on the RMS (Frobenius / √∏N) grid
        error of the (scaled) tensor.
    grid_error : dict
        Max and mean over grid points of ‖[A B] − [Â B̂]‖₂, and the RMS
        Frobenius error of the scaled tensor (compare with the bound).
    offgrid_error : dict
        The same at random points between the grid points.
    offset_singular_values : list of ndarray or None
    offset_ranks : list of int or None
    offset_error : dict or None
        Max/mean |[x₀; u₀] − interpolated| on the grid and off it.
    timings_s : dict
    """

    ts_model: TSModel
    singular_values: list[np.ndarray]
    ranks: list[int]
    weights_per_mode: list[int]
    n_vertices: int
    discarded_bound: float
    grid_error: dict[str, float]
    offgrid_error: dict[str, float]
    hull: str
    grid: list[np.ndarray]
    offset_singular_values: list[np.ndarray] | None = None
    offset_ranks: list[int] | None = None
    offset_error: dict[str, float] | None = None
    timings_s: dict[str, float] = field(default_factory=dict)
    scale: dict[str, list[float]] | None = None

    def summary(self) -> str:
        lines = [f"TP model: {self.n_vertices} vertices, ranks {self.ranks}, weights per mode "
                 f"{self.weights_per_mode}, hull {self.hull!r}"]
        for name, s in zip(self.ts_model.premise_names, self.singular_values, strict=True):
            shown = ", ".join(f"{v:.4g}" for v in s[:8])
            lines.append(f"  sigma[{name}]: {shown}{' ...' if s.size > 8 else ''}")
        lines.append(f"  discarded-singular-value bound (RMS): {self.discarded_bound:.4g}")
        g, o = self.grid_error, self.offgrid_error
        lines.append(f"  grid error ||[A B] - model||_2: max {g['max_2norm']:.4g}, mean {g['mean_2norm']:.4g}, "
                     f"RMS Frobenius (scaled) {g['rms_frobenius_scaled']:.4g}; relative Frobenius "
                     f"{g['relative_frobenius']:.3g}")
        lines.append(f"  off-grid error ({o['points']} random points): max {o['max_2norm']:.4g}, "
                     f"mean {o['mean_2norm']:.4g}")
        if self.offset_ranks is not None and self.offset_error is not None:
            lines.append(f"  offsets x0,u0: ranks {self.offset_ranks}, max error grid "
                         f"{self.offset_error['grid_max']:.3g}, off-grid {self.offset_error['offgrid_max']:.3g}")
        lines.append("  times: " + ", ".join(f"{k} {v:.3f} s" for k, v in self.timings_s.items()))
        return "\n".join(lines)

    def as_dict(self) -> dict[str, Any]:
        return {
            "n_vertices": self.n_vertices, "ranks": self.ranks, "weights_per_mode": self.weights_per_mode,
            "hull": self.hull, "premises": list(self.ts_model.premise_names),
            "singular_values": [s.tolist() for s in self.singular_values],
            "discarded_bound": self.discarded_bound, "grid_error": self.grid_error,
            "offgrid_error": self.offgrid_error,
            "offset_singular_values": None if self.offset_singular_values is None
            else [s.tolist() for s in self.offset_singular_values],
            "offset_ranks": self.offset_ranks, "offset_error": self.offset_error,
            "timings_s": self.timings_s, "scale": self.scale,
        }


def _domain(domain, names_hint: Sequence[str] | None):
    if isinstance(domain, dict):
        names = tuple(domain)
        bounds = [tuple(map(float, domain[k])) for k in names]
    else:
        bounds = [tuple(map(float, b)) for b in domain]
        names = tuple(names_hint) if names_hint is not None else tuple(f"p{k + 1}" for k in range(len(bounds)))
    if names_hint is not None and tuple(names_hint) != names:
        raise InvalidInput(f"domain names {names} must match the sampler's params {tuple(names_hint)}")
    for n, (lo, hi) in zip(names, bounds, strict=True):
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise InvalidInput(f"domain[{n!r}] must be finite with low < high, got ({lo}, {hi})")
    return names, bounds


TP_MEMORY_FACTOR = 6  # copies of the sampled tensor the transformation holds at once (samples, unfoldings, SVDs)


def check_grid_memory(field: str, value, counts: Sequence[int], n_states: int | None, n_inputs: int | None) -> None:
    """Refuse, before sampling, a TP grid of ``counts`` points per parameter whose samples cannot
    fit in memory (:mod:`tsdesign.budget`; ``field`` and ``value`` name it in the message; the
    state and input counts None for a qLPV callable, whose sizes are known only once called)."""
    from ..budget import check_fits

    points = float(np.prod([float(g) for g in counts]))
    per_point = len(counts)
    if n_states is not None and n_inputs is not None:
        per_point += n_states * (n_states + n_inputs) + n_states + n_inputs
    check_fits(field, value, points * per_point * 8.0 * TP_MEMORY_FACTOR,
               f"the TP transformation's {points:.3g} grid points ({' x '.join(map(str, counts))})",
               allowed="use fewer points per parameter")


def tp_transform(
    source: Callable | JacobianSampler,
    domain: Sequence[tuple[float, float]] | dict[str, tuple[float, float]],
    grid: int | Sequence[int],
    *,
    keep: int | Sequence[int] | None = None,
    tol: float | None = None,
    hull: str = "rno-ino",
    scale: tuple[Sequence[float], Sequence[float]] | None = None,
    seed: int = 0,
    offset_tol: float = 1e-6,
    check_points: int = 200,
    state_names: Sequence[str] | None = None,
    input_names: Sequence[str] | None = None,
    progress: bool | None = None,
) -> TPResult:
    """TP model transformation of a qLPV or a nonlinear model.

    Parameters
    ----------
    source : callable or JacobianSampler
        ``lpv(P) -> (A, B)`` with P (N, n_params), or a :class:`JacobianSampler`.
    domain : sequence of (low, high), or dict by parameter name
        The parameter box (for a sampler, in its ``params`` order).
    grid : int or sequence of int
        Grid points per parameter, endpoints included.
    keep : int or sequence of int, optional
        Singular values kept per mode; else ``tol``.
    tol : float, optional
        Keep normalised σ > tol (absolute); default 1e-6 σ₁ per mode.
    hull : {"snnn", "rno-ino", "ino", "cno", "close"}
    scale : (x_scale, u_scale), optional
        States and inputs are divided by these before the HOSVD (x = T_x x_s):
        A_s = T_x⁻¹ A T_x, B_s = T_x⁻¹ B T_u.  This changes which directions
        dominate the singular values, hence what a given rank keeps; the
        vertices are transformed back.
    seed : int
        For ``"cno"``.
    offset_tol : float
        Relative tolerance (× σ₁) for the HOSVD of the offset tensor S_d0.
    check_points : int
        Random off-grid points for the error report.
    """
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    sampler = source if isinstance(source, JacobianSampler) else None
    if isinstance(source, NonlinearModel):
        raise InvalidType("tp_transform needs a qLPV callable or a JacobianSampler(model, params, equilibria)")
    if hull not in HULLS:
        raise InvalidInput(f"hull must be one of {HULLS}, got {hull!r}")
    names, bounds = _domain(domain, sampler.params if sampler is not None else None)
    P_dim = len(bounds)
    Ns = [int(grid)] * P_dim if np.isscalar(grid) else [int(g) for g in grid]
    if len(Ns) != P_dim or any(g < 2 for g in Ns):
        raise InvalidInput(f"grid must give >= 2 points for each of the {P_dim} parameters, got {grid!r}")
    check_grid_memory("grid", grid, Ns, *((len(sampler.model.state_names), len(sampler.model.input_names))
                                          if sampler is not None else (None, None)))
    axes = [np.linspace(lo, hi, N) for (lo, hi), N in zip(bounds, Ns, strict=True)]
    mesh = _mesh(axes)

    # -- sampling ------------------------------------------------------------
    t0 = time.perf_counter()
    offsets = None
    if sampler is not None:
        smp = sampler(mesh, progress=progress)
        A, B = smp["A"], smp["B"]
        offsets = np.concatenate([smp["x0"], smp["u0"]], axis=-1)
        sn_, in_ = sampler.model.state_names, sampler.model.input_names
    else:
        A, B = source(mesh)
        A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
        if A.ndim != 3 or A.shape[0] != mesh.shape[0] or B.shape[:2] != A.shape[:2]:
            raise InvalidInput(f"lpv(P) must return A (N, n, n) and B (N, n, m) for N = {mesh.shape[0]} points, "
                             f"got {A.shape} and {B.shape}")
        n_, m_ = A.shape[1], B.shape[2]
        sn_ = tuple(state_names) if state_names is not None else tuple(f"x{i + 1}" for i in range(n_))
        in_ = tuple(input_names) if input_names is not None else tuple(f"u{i + 1}" for i in range(m_))
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        raise InvalidInput("the sampled system matrices contain non-finite values")
    n, m = A.shape[1], B.shape[2]
    timings["sampling"] = time.perf_counter() - t0

    # -- scaling -----------------------------------------------------------------
    if scale is not None:
        xs = np.asarray(scale[0], dtype=float)
        us = np.asarray(scale[1], dtype=float)
        if xs.shape != (n,) or us.shape != (m,) or np.any(xs <= 0) or np.any(us <= 0):
            raise InvalidInput(f"scale must be (x_scale ({n} positive), u_scale ({m} positive))")
    else:
        xs, us = np.ones(n), np.ones(m)
    S = _scaled_tensor(A, B, xs, us, Ns)

    # -- HOSVD, truncation, hull, core ----------------------------------------------
    t0 = time.perf_counter()
    svds = hosvd_modes(S, P_dim)
    ranks = truncation_ranks(svds, keep, tol)
    timings["hosvd"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    W = [hull_weights(s.U[:, :r], hull, seed=seed) for s, r in zip(svds, ranks, strict=True)]
    timings["hull"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    core, Av, Bv = _vertices(S, W, xs, us)
    q = [Wk.shape[1] for Wk in W]
    R = int(np.prod(q))
    timings["core"] = time.perf_counter() - t0

    modes = [GridWeights(nm, ax, Wk) for nm, ax, Wk in zip(names, axes, W, strict=True)]

    # -- offsets: HOSVD only, interpolated functions ([C] §2.3) --------------------
    offset_fn = off_sv = off_ranks = None
    if offsets is not None:
        T0 = offsets.reshape(*Ns, n + m)
        osvd = hosvd_modes(T0, P_dim)
        off_sv = [s.singular_values for s in osvd]
        off_ranks = truncation_ranks(osvd, None, None) if offset_tol is None else [
            max(1, int(np.sum(s.singular_values > offset_tol * s.singular_values[0]))) for s in osvd]
        Us = [s.U[:, :r] for s, r in zip(osvd, off_ranks, strict=True)]
        core0 = T0
        for k, Uk in enumerate(Us):
            core0 = mode_product(core0, Uk.T, k)
        offset_fn = TPFunction(tuple(GridWeights(nm, ax, Uk) for nm, ax, Uk in zip(names, axes, Us, strict=True)),
                               core0)

    ts = TSModel(Av, Bv, modes, sn_, in_, premise_states=names if sampler is not None else None,
                 offsets=offset_fn)

    # -- error report ----------------------------------------------------------------
    t0 = time.perf_counter()
    recon = core
    for k, Wk in enumerate(W):
        recon = mode_product(recon, Wk, k)
    diff_s = (S - recon).reshape(-1, n, n + m)
    fit = _fit_error(A, B, ts, mesh)
    rms_scaled = float(np.linalg.norm(diff_s) / np.sqrt(mesh.shape[0]))
    grid_error = {"max_2norm": fit["max_2norm"], "mean_2norm": fit["mean_2norm"],
                  "rms_frobenius_scaled": rms_scaled, "relative_frobenius": fit["relative_frobenius"]}
    bound = float(np.sqrt(sum(np.sum(s.singular_values[r:] ** 2) for s, r in zip(svds, ranks, strict=True))))
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    Pr = lo + (hi - lo) * rng.random((check_points, P_dim))
    if sampler is not None:
        chk = sampler(Pr, progress=False)
        A_t, B_t = chk["A"], chk["B"]
    else:
        A_t, B_t = source(Pr)
    AB_t = np.concatenate([A_t, B_t], axis=-1)
    AB_m = np.concatenate([*ts.evaluate(Pr)], axis=-1)
    e_off = np.linalg.norm(AB_t - AB_m, ord=2, axis=(1, 2))
    offgrid = {"max_2norm": float(e_off.max()), "mean_2norm": float(e_off.mean()), "points": int(check_points),
               "relative_frobenius": float(np.linalg.norm(AB_t - AB_m) / max(np.linalg.norm(AB_t), 1e-300))}
    offset_error = None
    if offsets is not None and offset_fn is not None:
        og = np.abs(offset_fn(mesh) - offsets).max()
        oo = np.abs(offset_fn(Pr) - np.concatenate([chk["x0"], chk["u0"]], axis=-1)).max()
        offset_error = {"grid_max": float(og), "offgrid_max": float(oo)}
    timings["error_report"] = time.perf_counter() - t0
    timings["total"] = time.perf_counter() - t_start

    res = TPResult(
        ts_model=ts, singular_values=[s.singular_values for s in svds], ranks=ranks, weights_per_mode=q,
        n_vertices=R, discarded_bound=bound, grid_error=grid_error, offgrid_error=offgrid, hull=hull,
        grid=axes, offset_singular_values=off_sv, offset_ranks=off_ranks, offset_error=offset_error,
        timings_s=timings, scale=None if scale is None else {"x": xs.tolist(), "u": us.tolist()},
    )
    ts.info.update({"builder": "tp_transform", "hull": hull, "ranks": ranks, "grid": Ns,
                    "domain": {nm: list(b) for nm, b in zip(names, bounds, strict=True)},
                    "grid_error": grid_error, "offgrid_error": offgrid, "discarded_bound": bound,
                    "weights_outside_domain": "clamped to the edge by TSModel.weights(outside='clamp'); "
                                              "raises by default"})
    if sampler is not None:
        ts.info["sampler"] = {"params": list(sampler.params), "side": sampler.side,
                              "equilibria": getattr(sampler.equilibria, "description", "user callable")}
    return res


def tp_project(result: TPResult, source: Callable | JacobianSampler, *, progress: bool | None = None
               ) -> tuple[TSModel, dict[str, float]]:
    """Another plant on ``result``'s grid, written on ``result``'s weighting functions: its sampled
    matrices S' (a :class:`JacobianSampler` of the other aircraft, or a qLPV ``lpv(P) -> (A, B)``
    as :func:`tp_transform` takes) times the nominal model's (hull) weighting matrices' pseudo-
    inverses, S' ×_k W_k⁺ — the operation that gave the nominal vertices, hence the least-squares
    fit of S' on the grid by Σβ_i(p)[A_i B_i] (docs/coverage.md §2).  Returns the TS model (the
    nominal's modes, names and premises; the other plant's vertices, no offsets) and its residual on
    the grid (max and mean ‖[A B] − [Â B̂]‖₂, relative Frobenius): the part of the other plant no
    certificate on these weights covers.

    Used by the LMIs' coverage of the dispersions (:mod:`tsdesign.lmi.coverage`): the aircraft at
    a corner of its mass, c.g. or density range, sampled like the nominal one."""
    ts = result.ts_model
    n, m = len(ts.state_names), len(ts.input_names)
    if isinstance(source, JacobianSampler):
        if tuple(source.params) != tuple(ts.premise_states or ()):
            raise InvalidInput(f"tp_project: the sampler's parameters {tuple(source.params)} are not the TP model's "
                               f"premises {tuple(ts.premise_states or ())}")
        if (source.model.n_states, source.model.n_inputs) != (n, m):
            raise InvalidInput(f"tp_project: the plant has {source.model.n_states} states and "
                               f"{source.model.n_inputs} inputs, the TP model {n} and {m}")
    axes = result.grid
    Ns = [a.size for a in axes]
    mesh = _mesh(axes)
    if isinstance(source, JacobianSampler):
        smp = source(mesh, progress=progress)
        A, B = smp["A"], smp["B"]
    else:
        A, B = (np.asarray(v, dtype=float) for v in source(mesh))
        if A.shape != (mesh.shape[0], n, n) or B.shape != (mesh.shape[0], n, m):
            raise InvalidInput(f"tp_project: lpv(P) must return A ({mesh.shape[0]}, {n}, {n}) and B "
                               f"({mesh.shape[0]}, {n}, {m}), got {A.shape} and {B.shape}")
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        raise InvalidInput("tp_project: the other plant's sampled matrices contain non-finite values")
    xs = np.asarray(result.scale["x"], dtype=float) if result.scale else np.ones(n)
    us = np.asarray(result.scale["u"], dtype=float) if result.scale else np.ones(m)
    _, Av, Bv = _vertices(_scaled_tensor(A, B, xs, us, Ns), [mode.values for mode in ts.modes], xs, us)
    out = TSModel(Av, Bv, ts.modes, ts.state_names, ts.input_names, premise_states=ts.premise_states)
    residual = _fit_error(A, B, out, mesh)
    out.info.update({"builder": "tp_project", "projection_residual": residual})
    return out, residual


def _mesh(axes: Sequence[np.ndarray]) -> np.ndarray:
    """Every grid point of ``axes`` (the last axis fastest), (N, P)."""
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))


def _scaled_tensor(A: np.ndarray, B: np.ndarray, xs: np.ndarray, us: np.ndarray, Ns: Sequence[int]) -> np.ndarray:
    """The sampled [A B] in the scaled coordinates x = T_x x_s, u = T_u u_s, as the tensor (N_1, …, n, n + m)."""
    n, m = A.shape[1], B.shape[2]
    As = A * xs[None, None, :] / xs[None, :, None]
    Bs = B * us[None, None, :] / xs[None, :, None]
    return np.concatenate([As, Bs], axis=-1).reshape(*Ns, n, n + m)


def _vertices(S: np.ndarray, W: Sequence[np.ndarray], xs: np.ndarray, us: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The core S ×_k W_k⁺ and the vertex matrices (A_i, B_i) it holds, back in the unscaled coordinates."""
    n = S.shape[-2]
    core = S
    for k, Wk in enumerate(W):
        core = mode_product(core, np.linalg.pinv(Wk), k)
    V = core.reshape(-1, n, S.shape[-1])
    return (core, V[:, :, :n] * xs[None, :, None] / xs[None, None, :],
            V[:, :, n:] * xs[None, :, None] / us[None, None, :])


def _fit_error(A: np.ndarray, B: np.ndarray, ts: TSModel, mesh: np.ndarray) -> dict[str, float]:
    """Max and mean ‖[A B] − [Â B̂]‖₂ over the grid points ``mesh`` and the relative Frobenius error,
    [Â B̂] the TS model ``ts`` there."""
    AB = np.concatenate([A, B], axis=-1)
    AB_hat = np.concatenate([*ts.evaluate(mesh, outside="clamp")], axis=-1)
    e = np.linalg.norm(AB - AB_hat, ord=2, axis=(1, 2))
    return {"max_2norm": float(e.max()), "mean_2norm": float(e.mean()),
            "relative_frobenius": float(np.linalg.norm(AB - AB_hat) / max(np.linalg.norm(AB), 1e-300))}
