"""V8: the energy balance of a weld.

Metrics: the ledger's mismatch (summary ``energy_mismatch``: stored - stored0 - (heat - loss),
integrated over the run with the scheme's own trapezoidal rule, over the heat generated), bound
1%; and the heat generated over the second half of the run against beta times the work the tool
supplied over it less the change of the kinetic energy (time integrals ``heat_J_per_m``,
``work_J_per_m`` and ``kinetic_J_per_m`` of timeseries.csv), bound 1%. heat = beta x work is an
identity only at steady state; with the explicit scheme's inertia scaling s (4e8 here) the
kinetic energy of the scaled system, s/2 sum m v^2, still swings by about 1% of the work over
the window, so that part, which is not heat at steady state, is taken out; the raw ratio is
quoted in the description (1.011 at the reduced size of the test, 1.0025 at the default).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .base import Curve, Metric, Panel, VerifyCase, read_timeseries

BOUND = 0.01


class EnergyBalance(VerifyCase):
    name, label, title = "energy-balance", "V8", "Energy balance of a weld"
    notes = """Settings: those of cases/paper-validation.toml (inertia scaling 4e8, gauge equation of state,
Gaussian kernel, the timesli-2012-al material, the default Morris viscous form and XSPH 0.5) at
dx = 1 mm for 2 s. The ledger closes to rounding (the heating is derived from the viscous pair
force itself, docs/model.md). The raw ratio heat / (beta x tool work) over [1, 2] s is 1.0025;
with the change of the scaled kinetic energy removed 1.0002. T_max reaches 500 C and the scaled
Reynolds number 455 (a warning): this run checks the bookkeeping, not the weld. The fine run
(dx = 0.8 mm) gives 0.0022 for the heat ratio, above the default run's 0.0002, so its "fine
does better" check fails: this metric measures how steady the window is (the elastic energy of
the weakly compressible particles and the scaled kinetic energy still swing by a few 0.1% of the
work), not a discretisation error, and does not converge in dx; both runs are within the
bound."""
    fine_factors = (1.25,)
    order_metric = "heat_vs_beta_work"

    def evaluate(self, run_dir: Path, case: dict):
        summary = json.loads((Path(run_dir) / "summary.json").read_text())
        ts = read_timeseries(run_dir)
        t, beta = ts["t_s"], case["material"]["beta"]
        i = int(np.argmin(np.abs(t - 0.5 * t[-1])))
        dh = ts["heat_J_per_m"][-1] - ts["heat_J_per_m"][i]
        dw = ts["work_J_per_m"][-1] - ts["work_J_per_m"][i]
        dk = ts["kinetic_J_per_m"][-1] - ts["kinetic_J_per_m"][i]
        ratio = dh / (beta * (dw - dk))
        metrics = {
            "mismatch": Metric(abs(summary["energy_mismatch"]), BOUND,
                               "|stored - stored0 - (heat - loss)| / heat over the run"),
            "heat_vs_beta_work": Metric(
                abs(ratio - 1.0), BOUND,
                f"|heat / (beta x (tool work - kinetic energy change)) - 1| over t in "
                f"[{t[i]:g}, {t[-1]:g}] s (ratio {ratio:.5f}; raw heat / (beta x work) "
                f"{dh / (beta * dw):.5f})"),
        }
        panels = [Panel("heat rate against beta x tool power", "t (s)", "W/m",
                        [Curve("", t, ts["heat_W_per_m"], beta * ts["power_W_per_m"])])]
        return metrics, panels


CASES = [EnergyBalance()]
