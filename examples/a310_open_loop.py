"""Trim the A310, fly an aileron pulse through the actuators, compare the
nonlinear and the exact fuzzy model.  Run: python examples/a310_open_loop.py"""

import math

import numpy as np

import tsdesign
from tsdesign.sim import Pulses

aircraft = tsdesign.load_aircraft("a310")
plant = aircraft.model()  # quaternion attitude, stability-axes aerodynamics
fuzzy = tsdesign.fuzzy_model(aircraft)  # Tables 1-13 of Brusola et al. 2024

trim = plant.trim(flight_path_angle_rad=math.radians(-3.0), gear_height_m=500.0)
print({k: round(v, 5) for k, v in trim.as_dict().items() if k in ("epr", "de", "alpha_rad", "residual")})

pulse = Pulses(trim.u, [("da", 1.0, 3.0, math.radians(10.0))], plant.input_names)
runs = {name: tsdesign.simulate(m, trim.x, 20.0, dt=0.05, inputs=pulse, actuators=True)
        for name, m in (("nonlinear", plant), ("fuzzy", fuzzy))}
gap = np.max(np.abs(runs["nonlinear"].x - runs["fuzzy"].x))
print(f"largest state difference after 20 s: {gap:.2e}")
print(fuzzy.format_rules(runs["fuzzy"].x[-1]).split("\n\n")[0])  # Table 1 evaluated at the final state
