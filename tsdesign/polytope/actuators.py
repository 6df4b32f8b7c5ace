"""First-order actuator lags in the design model.

An actuator with time constant τ_j turns the command u_c,j into the
position δ_j with δ̇_j = (u_c,j − δ_j)/τ_j.  Adding those states to every
vertex,

    d/dt [x; δ_L] = [[A_i, B_i,L], [0, −T_L⁻¹]] [x; δ_L] + [[B_i,D, 0], [0, T_L⁻¹]] [u_D; u_c,L],

(L: the lagged inputs, D: the lag-free ones, columns kept in input order)
makes a certificate of the augmented TS model cover the lags.  The law then
feeds back the actuator positions too; the closed-loop runtime gives the
state ``<input>_position`` of a lagged channel from its actuator model.
Rate and position limits stay outside the certificate.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..errors import InvalidInput
from .ts_model import TPFunction, TSModel

__all__ = ["POSITION_SUFFIX", "with_actuator_lags"]

POSITION_SUFFIX = "_position"


def with_actuator_lags(ts: TSModel, time_constants_s: Mapping[str, float]) -> TSModel:
    """``ts`` with a lag state for every input whose time constant is > 0
    (module docstring); inputs absent or with τ = 0 stay direct.

    Raises ValueError naming an unknown input or a negative time constant."""
    unknown = [k for k in time_constants_s if k not in ts.input_names]
    if unknown:
        raise InvalidInput(f"actuator lags for {unknown}: not inputs of the TS model {ts.input_names}")
    bad = {k: v for k, v in time_constants_s.items() if not (np.isfinite(v) and v >= 0)}
    if bad:
        raise InvalidInput(f"actuator time constants must be finite and >= 0 s, got {bad}")
    lag = [j for j, u in enumerate(ts.input_names) if time_constants_s.get(u, 0.0) > 0]
    if not lag:
        return ts
    R, n, m = ts.n_vertices, ts.n_states, ts.n_inputs
    nl = len(lag)
    inv = np.array([1.0 / time_constants_s[ts.input_names[j]] for j in lag])
    A = np.zeros((R, n + nl, n + nl))
    A[:, :n, :n] = ts.A
    A[:, :n, n:] = ts.B[:, :, lag]
    A[:, n:, n:] = -np.diag(inv)
    B = np.zeros((R, n + nl, m))
    direct = [j for j in range(m) if j not in lag]
    B[:, :n, direct] = ts.B[:, :, direct]
    for q, j in enumerate(lag):
        B[:, n + q, j] = inv[q]
    pad = lambda M, axis: None if M is None else np.concatenate(  # noqa: E731
        [M, np.zeros(M.shape[:axis] + (nl,) + M.shape[axis + 1:])], axis=axis)
    offsets = None
    if ts.offsets is not None:  # [x0; u0] -> [x0; u0_L; u0]: a lagged actuator rests at its trim input
        idx = list(range(n)) + [n + j for j in lag] + list(range(n, n + m))
        offsets = TPFunction(ts.offsets.modes, ts.offsets.core[..., idx])
    premise = ts.premise
    if premise is not None:
        base = premise
        premise = lambda X: base(np.asarray(X)[..., :n])  # noqa: E731
    info = dict(ts.info)
    info["actuator_lags_s"] = {ts.input_names[j]: float(time_constants_s[ts.input_names[j]]) for j in lag}
    return TSModel(A, B, ts.modes, tuple(ts.state_names) + tuple(ts.input_names[j] + POSITION_SUFFIX for j in lag),
                   ts.input_names, Bw=pad(ts.Bw, 1), C=pad(ts.C, 2), D=ts.D, premise_states=ts.premise_states,
                   premise=premise, offsets=offsets, info=info)
