"""The benchmark's evaluation protocol as landing settings, its measured-output rule, and what a
campaign leaves out of it (docs/a310_benchmark.md §4; [CALC] §1–§4).

``protocol = "calc"`` ([landing] or ``tsdesign landing --protocol calc``) sets everything the
benchmark's Monte Carlo does: Table 5's dispersions with their clipping, the runway altitude and
the ISA deviation, the approach-speed rule, the start 30 m below the glide path and 20 m beside the
localizer (:func:`~.benchmark.draw_calc`), the mean wind's build-up along the descent
(:class:`~.wind_profile.CalcBuildUp`), the benchmark's turbulence
(:func:`~.turbulence.calc_series`) and ILS noise with the run's LOC displacement
(:meth:`~.ils.ILSReceiver.calc`) — and the **measured-output rule**: the law and the guidance read
only the signals of :data:`MEASURED_SIGNALS`.  A law that reads anything else is refused, naming
the signal (:func:`unmeasured_signals`).

``protocol = "calc-true-states"`` is the same environment without the rule: the law reads the
ILS-derived h and y with the benchmark's noise and every other state true.  It is softer than the
benchmark's test, and every record and report says so (:func:`protocol_gaps`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

from ..polytope.actuators import POSITION_SUFFIX

__all__ = ["MEASURED_SIGNALS", "PROTOCOLS", "DERIVED_STATES", "protocol_gaps", "unmeasured_signals",
           "with_protocol"]

PROTOCOLS = ("tsdesign", "calc", "calc-true-states")

# [CALC] §4: what a law may feed back (the model's measured outputs)
MEASURED_SIGNALS = ("Nx", "Ny", "Nz", "p", "q", "r", "phi", "theta", "psi", "alpha", "Vc", "Vtas", "Vg", "Vz", "H",
                    "HLG", "chi", "dY", "dZ")

# the flight model's states a law may read, and the measured signals each is computed from
DERIVED_STATES = {
    "p": "p", "q": "q", "r": "r", "phi": "phi", "theta": "theta", "psi": "psi",
    # the body velocity over the ground: R_{v->b} of the inertial velocity (Vg, chi, Vz), exact
    "u": "Vg, chi, Vz, phi, theta, psi", "v": "Vg, chi, Vz, phi, theta, psi", "w": "Vg, chi, Vz, phi, theta, psi",
    # the heights: the glide deviation with the radio altimeter near the ground (the ILS block adds the noise), or
    # (landing.glide_reference = "deviation") the altimeter's H, the deviation then reaching the guidance
    "h": "dZ, HLG (through the ILS block), or H", "y": "dY (through the ILS block)",
}

_FIELDS = {"dispersions": "calc", "turbulence": "calc", "wind_profile": "calc", "ils_model": "calc",
           "ils_noise_ua": (2.5, 10.0)}


def with_protocol(settings, protocol: str):
    """``settings`` (LandingSettings) with ``protocol`` applied: "calc" and "calc-true-states" set the
    fields the benchmark's Monte Carlo implies (module docstring); "tsdesign" leaves them as given."""
    from ..errors import InvalidInput

    if protocol not in PROTOCOLS:
        raise InvalidInput(f"protocol must be one of {PROTOCOLS}, got {protocol!r}")
    if protocol == "tsdesign":
        return dataclasses.replace(settings, protocol=protocol)
    return dataclasses.replace(settings, protocol=protocol, **_FIELDS)


def unmeasured_signals(law_states: Sequence[str], settings, *, guidance_reads: Sequence[str] | None = None
                       ) -> list[str]:
    """What the loop of a law reading ``law_states`` (its TS states; actuator positions carry
    :data:`~tsdesign.polytope.actuators.POSITION_SUFFIX`) reads beyond :data:`MEASURED_SIGNALS`,
    one line per signal with why; ``settings``: the landing's (its premises, ILS block and glide
    reference); ``guidance_reads``: states the guidance reads true (None: x, unless the glide height
    comes from the deviation — ``glide_reference = "deviation"``: H − dZ on the path, the radio
    altimeter's height in the flare and the decrab, the ground speed in the leads)."""
    if guidance_reads is None:
        guidance_reads = () if getattr(settings, "glide_reference", "path") == "deviation" else ("x",)
    out = []
    positions = [n for n in law_states if n.endswith(POSITION_SUFFIX)]
    if positions:
        out.append(f"{', '.join(positions)} (surface and engine positions: not among the benchmark's measured "
                   "outputs; the law would need an estimator of its actuators)")
    for name in law_states:
        if not name.endswith(POSITION_SUFFIX) and name not in DERIVED_STATES:
            out.append(f"{name} (not computable from the benchmark's measured outputs)")
    if settings.premises == "air-relative":
        out.append("the run's mean wind (the air-relative premises subtract it; the sideslip beta is not measured)")
    for name in guidance_reads:
        out.append(f"{name} (the distance along the runway: the guidance and the ILS conversion read it true; "
                   "the benchmark measures only the deviations dY, dZ)")
    if settings.ils_model != "calc" and settings.ils_noise_ua is None:
        out.append("h and y (read true: no ILS block with the benchmark's noise)")
    return out


def protocol_gaps(settings, *, law_states: Sequence[str] | None = None) -> list[str]:
    """How a campaign flown with ``settings`` is softer than the benchmark's protocol (empty: none
    tsdesign knows of), each item a phrase for the reports."""
    gaps = []
    if settings.dispersions != "calc":
        gaps.append("Table 5's laws unclipped, no runway altitude or ISA deviation, the approach-speed rule "
                    "not applied, runs start on the beams")
    if settings.wind_profile != "calc":
        gaps.append(f"the mean wind's profile is '{settings.wind_profile}', not the benchmark's build-up")
    if settings.turbulence != "calc":
        gaps.append(f"turbulence '{settings.turbulence}', not the benchmark's (sigma_u = 0.15 |W33|)")
    if settings.ils_model != "calc":
        gaps.append("no ILS noise on what the law reads" if settings.ils_noise_ua is None else
                    "ILS noise not the benchmark's (its time constant, calibration and LOC displacement)")
    if settings.protocol != "calc":
        reads = ", ".join(law_states or ()) or "its states"
        sensed = ("ILS-derived y where the ILS block is on, h from the altimeter with the glide deviation through "
                  "the reference" if getattr(settings, "glide_reference", "path") == "deviation" else
                  "ILS-derived h, y where the ILS block is on")
        gaps.append(f"the measured-output rule is not applied: the law reads {reads} ({sensed}) true")
    if settings.protocol == "tsdesign":  # (nominal_cases flies them under a benchmark protocol)
        gaps.append("the deterministic wind-step cases of the benchmark are not flown")
    return gaps


def describe(settings) -> dict[str, Any]:
    """The protocol part of results.json: its name and what it leaves out."""
    return {"protocol": settings.protocol, "softer_than_benchmark": protocol_gaps(settings)}
