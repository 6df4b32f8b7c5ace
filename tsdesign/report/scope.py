"""What a certificate covers and what it leaves out, beside what the report's flights include.

Every report carries this table: the LMI certificate is a statement about a model (the TS
polytope, the signals and the exogenous inputs written into the LMIs); the flights are the
nonlinear aircraft with whatever the closed loop adds (actuator limits, wind, ILS receivers).
A row where the two differ is a gap the flights test and the certificate does not.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Scope", "coverage_phrase", "scope_rows", "SCOPE_HEADER"]

SCOPE_HEADER = ["aspect", "in the certificate (the LMIs)", "in the flights of this report"]


@dataclass(frozen=True)
class Scope:
    """The facts :func:`scope_rows` states; each a short phrase.

    Parameters
    ----------
    certifies : str
        The condition's own statement (``Design.certifies``); None: no certificate (a gain
        schedule or vertex blend of independent LTI designs).
    model : str
        The model the LMIs hold on ("the TP polytope, 16 vertices").
    plant : str
        The aircraft flown ("the nonlinear F-16 (Stevens & Lewis)").
    actuator_lags : bool
        Whether the actuators' lags are states of the design model.
    flown_actuators : str
        What the flights' actuators are ("first-order lags, position and rate limits").
    law_reads : str
        The signals the law reads in flight ("true states", "ILS deviations through the
        receiver model").
    exogenous : str
        What w_a holds in the LMIs ("the references r").
    flown_disturbances : str
        Wind, turbulence and noise in the flights ("none").
    dispersions : str
        What the flights disperse ("none: one nominal aircraft").
    constraints : str
        Pole-region and input-bound constraints of the design ("" if none).
    design_sampling, flown_sampling : str
        The sampling in the certificate and in the flights.
    design_dispersions : str
        The aircraft the certificate covers (:func:`coverage_phrase` of the design's constraints).
    """

    certifies: str | None
    model: str
    plant: str
    actuator_lags: bool
    flown_actuators: str
    law_reads: str = "true states (no sensor model)"
    exogenous: str = "the references r"
    flown_disturbances: str = "none"
    dispersions: str = "none: one nominal aircraft"
    constraints: str = ""
    design_sampling: str = "none: a continuous-time law"
    flown_sampling: str = "none: the law evaluated continuously"
    design_dispersions: str = "none: one polytope"


def coverage_phrase(constraints: dict | None) -> str:
    """What a design's certificate covers of the aircraft's dispersions (its ``constraints``'
    "coverage" entry, tsdesign.lmi.coverage): one polytope, or the hull of the nominal and the
    covered corners, with their projection residual (outside the certificate) where recorded."""
    cov = (constraints or {}).get("coverage")
    if not cov:
        return "none: one polytope"
    text = (f"every plant in the convex hull of the nominal polytope and {len(cov['covered'])} covered corner(s) "
            f"({'; '.join(cov['covered'])}), one law for all")
    res = [c["projection_residual"]["relative_frobenius"] for c in cov.get("corners", [])
           if c.get("projection_residual")]
    if res:
        text += (f"; each corner's Jacobians fitted on the nominal weighting functions within {100 * max(res):.3g} % "
                 "(relative Frobenius; the residual is outside the certificate)")
    return text


def scope_rows(s: Scope) -> list[list[str]]:
    """The rows of the covers / leaves-out table."""
    none = "no certificate: each point's LTI design is certified alone, at its frozen point"
    cert = s.certifies if s.certifies is not None else none
    return [
        ["statement", cert, "a converged integration of each run (verdicts stated only where it passed)"],
        ["model", s.model if s.model.startswith("none") else
         s.model + " (its approximation error of the aircraft is outside the certificate)", s.plant],
        ["actuators", "first-order lags as states of the model; no position or rate limits" if s.actuator_lags
         else "none: the law's command is the surface (no lag, no position or rate limits)", s.flown_actuators],
        ["signals the law reads", "the whole augmented state ξ = (x, x_m, e_i), exactly", s.law_reads],
        ["sensor noise and bias", "none", "none" if "true" in s.law_reads else "as the receiver model says"],
        ["sampling and computation delay", s.design_sampling, s.flown_sampling],
        ["exogenous inputs", s.exogenous, s.flown_disturbances],
        ["dispersions (mass, c.g., wind, runway)", s.design_dispersions, s.dispersions],
        ["design constraints", s.constraints or "none", "–"],
    ]
