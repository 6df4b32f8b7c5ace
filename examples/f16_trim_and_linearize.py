"""F-16 (Stevens & Lewis): trim, a trim family, and the linear model at a trim."""

import numpy as np

import tsdesign

f16 = tsdesign.load_aircraft("f16")            # models/f16.toml, xcg = 0.35
plant = f16.model()                           # static thrust; f16.model(engine="lag") adds "power"
trim = plant.trim(airspeed_m_s=150.0, altitude_m=3000.0)
print({k: f"{v:.6g}" for k, v in trim.as_dict().items()})

A, B = plant.linearize(trim.x, trim.u)        # central differences (mean slope at table breakpoints)
print("open-loop poles:", np.round(np.linalg.eigvals(A), 4))

family = plant.trim_family(np.linspace(100.0, 160.0, 7), np.linspace(2000.0, 4100.0, 5))
alpha_deg = np.degrees(family.x[..., 1])
print(f"trim family: alpha {alpha_deg.min():.2f} to {alpha_deg.max():.2f} deg, "
      f"worst residual {family.residual.max():.1e}")
