"""Where the glide deviation's noise enters a 6-DOF autoland law, and what it commands, as a record.

Usage: ``python bench/noise_paths.py [RECIPE]`` (default a310_autoland_ils).  Designs the recipe and,
at the engineering verdict's frozen points (tsdesign.stages.frozen_points), computes the RMS command
of each input from the glide deviation's first-order noise (the aircraft model's ``[sensors]`` h:
σ and its correlation time τ) entering the frozen loop by two paths:

* ``through_the_state``: the law reads h from the ILS (h = the beam's height + the deviation, as
  the landing loop's ILS block gives it), so the noise is on the sensed h wherever the law reads
  it — the sensor break of the verdict (:func:`tsdesign.lmi.engineering.noise_rms`);
* ``through_the_reference``: the law reads h from an altimeter and the guidance makes its glide
  reference from the measured deviation, r_h = H − ΔZ (the beam's height, which the noise now
  moves): the noise enters as r_h, through the reference model, the feed-forward N(β) and the
  loop's response (:func:`tsdesign.lmi.engineering.reference_noise`: the frozen closed loop from
  r_h, u_c = K ξ + N r).

Both are stationary covariances of (loop, noise) from a Lyapunov equation
(:func:`tsdesign.lmi.analysis.first_order_noise_covariance`); the largest over the points, per input
(SI: rad, or EPR).  The same frozen loops as the verdict, without the actuators' lags it adds (the
reference path's loop is the design model's).  A frozen linear figure: it says which path the
noise should take, not what the nonlinear landing does.

Prints JSON and writes bench/results/noise_paths_<recipe>.json (docs/results/studies.md).
"""

from __future__ import annotations

import math
import sys
import time

from records import emit, load_now

from tsdesign.autoland import _design
from tsdesign.lmi.engineering import frozen_loops, noise_rms, reference_noise
from tsdesign.stages import actuator_lags_to_add, frozen_points


def main() -> None:
    args = sys.argv[1:]
    if len(args) > 1 or (args and args[0].startswith("-")):
        sys.stderr.write("noise_paths.py: at most one argument, a 6-DOF autoland recipe (e.g. a310_autoland_ils)\n")
        sys.exit(2)
    recipe = args[0] if args else "a310_autoland_ils"
    load0 = load_now()
    t0 = time.perf_counter()
    bundle, rec, step, aug = _design(recipe, False)
    if step is None or "h" not in bundle.ts_model.state_names:
        sys.stderr.write(f"noise_paths.py: {recipe} has no TS/LMI law reading h\n")
        sys.exit(2)
    errors, taus = step.plant.sensor_errors or {}, step.plant.sensor_noise_time_constants or {}
    if "h" not in errors or "h" not in taus:
        sys.stderr.write("noise_paths.py: the aircraft model's [sensors] gives h no error and correlation time\n")
        sys.exit(2)
    sigma, basis = errors["h"]
    tau = taus["h"]
    d, ts = bundle.design, bundle.ts_model
    points = frozen_points(ts, step.plant, rec)
    state = noise_rms(frozen_loops(d, aug, points, None, None), {"h": errors["h"]}, {"h": tau})
    ref_rows, _ = reference_noise(d, aug, points, "h", sigma, tau, basis)
    ref = {r["input"]: (r["rms_SI"], r["point"]) for r in ref_rows}
    rows = []
    for u in ts.input_names:
        s = next(r for r in state if r["input"] == u)
        deg = u != "epr"
        rows.append({"input": u, "through_the_state_SI": s["rms_SI"], "state_point": s["point"],
                     "through_the_reference_SI": ref[u][0], "reference_point": ref[u][1],
                     "through_the_state_deg": math.degrees(s["rms_SI"]) if deg else None,
                     "through_the_reference_deg": math.degrees(ref[u][0]) if deg else None})
    figures = {"recipe": recipe, "law": f"PDC {d.condition}", "sensor": "h", "sigma_m": sigma, "tau_s": tau,
               "basis": basis, "points": list(points), "inputs": rows,
               "actuator_lags_added": actuator_lags_to_add(ts, step.plant) is not None,
               "wall_s": round(time.perf_counter() - t0, 1)}
    emit(f"noise_paths_{recipe}", figures, load_before=load0)


if __name__ == "__main__":
    main()
