"""The sensors an aircraft model declares: which states are measured, and a typical error of each.

A model file's ``[sensors]`` table has one inline table per measured state,
``V = { sigma_m_s = 0.5, basis = "air data airspeed, 0.5 m/s" }``: the state's name in the
aircraft's state layout (or a TS-model state, e.g. ``y`` or ``h`` read through the ILS), its 1-σ
error with its unit in the key (``sigma_m``, ``sigma_m_s``, ``sigma_deg``, ``sigma_deg_s``,
``sigma_rad``, ``sigma_rad_s``; converted to SI here), where the figure comes from, and optionally
``tau_s``, the noise's correlation time (first-order noise, e.g. the benchmark's ILS noise, 0.5 s):
with it the verdict also gives the RMS command the noise makes through the loop.  The
engineering verdict's noise-to-command table multiplies these by the law's gains
(:func:`tsdesign.lmi.engineering.noise_to_command`); a state without an entry has no row there
(its sensor is not modelled).
"""

from __future__ import annotations

import math

from ..errors import ModelDefinitionError
from .reader import TableReader

__all__ = ["SENSOR_UNITS", "read_sensors"]

SENSOR_UNITS = {"sigma_m": 1.0, "sigma_m_s": 1.0, "sigma_rad": 1.0, "sigma_rad_s": 1.0,
                "sigma_deg": math.pi / 180.0, "sigma_deg_s": math.pi / 180.0}


def read_sensors(t: TableReader) -> dict[str, tuple]:
    """``[sensors]`` → {state: (σ in SI, basis) or (σ, basis, τ in s)} (module docstring)."""
    out: dict[str, tuple] = {}
    for name in t.keys():
        sub = t.table(name)
        keys = [k for k in sub.keys() if k not in ("basis", "tau_s")]
        if len(keys) != 1 or keys[0] not in SENSOR_UNITS:
            raise ModelDefinitionError(f"{sub.source}: table '{sub.prefix.rstrip('.')}' needs one error field, one of "
                                       f"{list(SENSOR_UNITS)}, and a basis; got {sub.keys()}")
        sigma = sub.number(keys[0], low=0.0, low_open=True)
        basis = sub.string("basis")
        tau = sub.optional_number("tau_s", low=0.0, low_open=True)
        unit = keys[0]
        sub.finish()
        si = sigma * SENSOR_UNITS[unit]
        out[name] = (si, basis) if tau is None else (si, basis, tau)
    t.finish()
    return out
