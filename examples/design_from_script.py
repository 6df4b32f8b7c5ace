"""Design a controller from a script: F-16 TP polytope -> Theorem 1 (T1-Q) ->
the nonlinear closed loop with actuators and saturation.

    python examples/design_from_script.py

TSDESIGN_SMOKE=1 (set by the test suite) uses a coarser grid and a short flight.
"""

import os

import numpy as np

import tsdesign
from tsdesign.lmi import ReferenceModel, model_reference, synthesize
from tsdesign.polytope import JacobianSampler, nearest_trim, tp_transform
from tsdesign.sim import PDCLaw, RampSequence, closed_loop

SMOKE = os.environ.get("TSDESIGN_SMOKE") == "1"

plant = tsdesign.load_aircraft("f16").model()  # V [m/s], alpha [rad], q [rad/s], theta [rad], h [m]
box = {"V": (100.0, 160.0), "alpha": (np.radians(-10), np.radians(15)),
       "theta": (np.radians(-10), np.radians(15)), "h": (2000.0, 4100.0)}
family = plant.trim_family(np.linspace(100, 160, 11), np.linspace(2000, 4100, 11))
sampler = JacobianSampler(plant, tuple(box), nearest_trim(family))  # [C] eqs. (10)-(13)
tp = tp_transform(sampler, box, 6 if SMOKE else 11, keep=1, hull="rno-ino")
print(tp.summary())

reference = ReferenceModel(-0.2 * np.eye(2), 0.2 * np.eye(2), np.eye(2))  # [C] Section 3.3
aug = model_reference(tp.ts_model, reference, outputs=["V", "h"], effort_weight=10.0)
design = synthesize(aug, condition="T1-Q", mu=0.16, solver="TSDESIGN-IPM")
print(design.summary())
print("certifies:", design.certifies)

trim = plant.trim(airspeed_m_s=130.0, altitude_m=3000.0)
law = PDCLaw(design, tp.ts_model, offset=(trim.x, trim.u))
r = RampSequence([130.0, 3000.0], [(5.0, 0, 145.0, 1.0), (40.0, 1, 3300.0, 10.0)])  # (t, channel, target, rate)
res = closed_loop(plant, law, reference, outputs=["V", "h"], trim=trim, reference=r,
                  t_final=30.0 if SMOKE else 100.0)
for name, m in res.metrics()["channels"].items():
    print(f"{name}: IAE {m['IAE']:.3g}, peak |y - y_m| {m['peak_error']:.3g}")
