"""Gain scheduling vs PDC on the nonlinear F-16, same reference model,
weights, actuators and manoeuvre (README, "Closing the loop").

    python examples/compare_gs_vs_pdc.py

The full comparison with a report: `tsdesign compare synthesis/f16_gs_vs_pdc.toml`.
TSDESIGN_SMOKE=1 uses coarser grids and a short flight.
"""

import os

import numpy as np

import tsdesign
from tsdesign.lmi import ReferenceModel, gain_schedule, model_reference, synthesize
from tsdesign.polytope import JacobianSampler, nearest_trim, tp_transform
from tsdesign.sim import GainScheduledLaw, PDCLaw, RampSequence, closed_loop

SMOKE = os.environ.get("TSDESIGN_SMOKE") == "1"
plant = tsdesign.load_aircraft("f16").model()
reference = ReferenceModel(-0.2 * np.eye(2), 0.2 * np.eye(2), np.eye(2))
trim = plant.trim(airspeed_m_s=130.0, altitude_m=3000.0)
offset = (trim.x, trim.u)  # the same eq. (14) offsets for both laws

# classical gain schedule on (V, h)
gs = gain_schedule(plant, reference, outputs=["V", "h"], airspeeds_m_s=np.linspace(100, 160, 3 if SMOKE else 5),
                   altitudes_m=np.linspace(2000, 4100, 2 if SMOKE else 4), effort_weight=10.0)
print(f"gain schedule: {gs.gamma.size} LTI designs, max gamma {gs.gamma.max():.3g}, {gs.wall_time_s:.1f} s")

# PDC on the TP polytope
box = {"V": (100.0, 160.0), "alpha": (np.radians(-10), np.radians(15)),
       "theta": (np.radians(-10), np.radians(15)), "h": (2000.0, 4100.0)}
family = plant.trim_family(np.linspace(100, 160, 11), np.linspace(2000, 4100, 11))
tp = tp_transform(JacobianSampler(plant, tuple(box), nearest_trim(family)), box, 6 if SMOKE else 11, keep=1)
aug = model_reference(tp.ts_model, reference, outputs=["V", "h"], effort_weight=10.0)
design = synthesize(aug, condition="T1-Q", mu=0.16, solver="TSDESIGN-IPM")
print(design.summary())

r = RampSequence([130.0, 3000.0], [(5.0, 0, 145.0, 1.0), (40.0, 1, 3300.0, 10.0)])
laws = {"gain scheduling": GainScheduledLaw.from_schedule(gs, offset=offset),
        "PDC T1-Q": PDCLaw(design, tp.ts_model, offset=offset)}
print(f"{'law':<16} {'IAE V':>8} {'IAE h':>8} {'peak e_h':>9} {'saturated':>9}")
for name, law in laws.items():
    res = closed_loop(plant, law, reference, outputs=["V", "h"], trim=trim, reference=r,
                      t_final=30.0 if SMOKE else 100.0)
    m = res.metrics()
    c = m["channels"]
    print(f"{name:<16} {c['V']['IAE']:8.3g} {c['h']['IAE']:8.3g} {c['h']['peak_error']:9.3g} "
          f"{m['saturated_fraction']:9.1%}")
