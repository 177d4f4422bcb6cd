"""V6: a moving line source in a thin plate with face losses (Rosenthal-Rykalin).

Metric: the relative L2 error of T - T0 over the samples of the lines ``axis`` (along the path,
40 mm behind to 20 mm ahead of the source at the end) and ``cross`` (across the wake 10 mm behind
the source), leaving out the points within 2 dx of the source; bound 3%.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import exact
from .base import Curve, Metric, Panel, VerifyCase, read_line, rel_l2


class Rosenthal(VerifyCase):
    name, label, title = "rosenthal", "V6", "Moving line source (Rosenthal-Rykalin)"
    notes = """Settings: thermal only (`solver.flow = false`), cubic spline, h = 1.3 dx, dx = 1 mm, the
Gaussian source radius = dx (its difference from a point source is E1(r^2/r_s^2)/(4 pi k d),
0.1% of the solution at r = 2 dx); face losses 2 h_s (T - T0)/d; adiabatic plate edges. The
SPH runs slightly warm on the flanks of the cross line (y = 10-20 mm and 40-50 mm), and the
error hardly changes with dx (1.33% at dx = 1 mm, 1.28% at 0.67 mm: observed order 0.1), so it
is not discretisation error; the candidates are the adiabatic edges at y = 0 and 60 mm
(reflecting the tail of the field) and the finite run (the exact solution is the quasi-steady
state of a source that has always moved); not separated in this version (a wider plate and a
longer run would)."""
    fine_factors = (1.5,)
    order_metric = "l2"
    bound = 0.03

    def exact(self, x, y, t, case):
        m, th, s = case["material"], case["thermal"], case["source"]
        a = m["conductivity"] / (m["density"] * m["specific_heat"])
        d = th["thickness"]
        xi = x - (s["x0"] + s["speed"] * t)
        return exact.rosenthal_thin_plate(xi, y - s["y0"], s["power"] * d, s["speed"],
                                          m["conductivity"], d, a, th["h_face"], th["T0_C"])

    def evaluate(self, run_dir: Path, case: dict):
        s, T0 = case["source"], case["thermal"]["T0_C"]
        dx = case["particles"]["dx"]
        sph, ref, panels = [], [], []
        for name, coord, label in (("axis", "x_m", "x (mm)"), ("cross", "y_m", "y (mm)")):
            data = read_line(run_dir, name)
            t = max(data)
            cols = data[t]
            x, y = cols["x_m"], cols["y_m"]
            r = np.hypot(x - (s["x0"] + s["speed"] * t), y - s["y0"])
            keep = r > 2 * dx
            Te = self.exact(x, y, t, case)
            sph.append(cols["T_C"][keep] - T0)
            ref.append(Te[keep] - T0)
            Tp = np.where(keep, Te, np.nan)
            panels.append(Panel(f"line {name} at t = {t:g} s", label, "T (C)",
                                [Curve("", cols[coord] * 1e3, cols["T_C"], Tp)]))
        err = rel_l2(np.concatenate(sph), np.concatenate(ref))
        return {"l2": Metric(err, self.bound, "relative L2 error of T - T0 on the lines axis and "
                             "cross, r > 2 dx from the source")}, panels


CASES = [Rosenthal()]
