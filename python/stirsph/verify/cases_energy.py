"""V8: the energy balance of a weld.

Metrics: the ledger's mismatch (summary ``energy_mismatch``: stored - stored0 - (heat - loss),
integrated over the run with the scheme's own trapezoidal rule, over the heat generated), bound
1%; and the heat generated over the second half of the run against beta times the work the tool
supplied over it less the change of the kinetic energy (time integrals ``heat_J_per_m``,
``work_J_per_m`` and ``kinetic_J_per_m`` of timeseries.csv), bound 1%. heat = beta x work is an
identity only at steady state; with the explicit scheme's inertia scaling s (4e8 here) the
kinetic energy of the scaled system, s/2 sum m v^2, still swings by about 1% of the work over
the window, so that part, which is not heat at steady state, is taken out; the raw ratio is
quoted in the description (with the tool loads in the lab frame, before they moved to the tool
frame: 1.011 at the reduced size of the test, 1.0025 at the default).

``energy-balance-qs`` runs the same case file with the quasi-static scheme: no inertia, so the
kinetic energy is zero (the ledger reports 0) and the ratio is the raw heat / (beta x work).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .base import QUASI_STATIC, Curve, Metric, Panel, VerifyCase, read_timeseries

BOUND = 0.01


class EnergyBalance(VerifyCase):
    name, label, title = "energy-balance", "V8", "Energy balance of a weld"
    notes = """Settings: those of cases/paper-validation.toml (inertia scaling 4e8, gauge equation of state,
Gaussian kernel, the timesli-2012-al material, the Morris viscous form, which the case file sets as the paper case does, and XSPH 0.5) at
dx = 1 mm for 2 s. The ledger closes to rounding (the heating is derived from the viscous pair
force itself, docs/model.md). T_max reaches 500 C and the scaled Reynolds number 455 (a
warning): this run checks the bookkeeping, not the weld.

**The heat check is missed: heat = 0.550 x beta x (tool work - kinetic energy change)
(0.579 at the fine dx = 0.8 mm; 0.558 and 0.590 before the second-moment renormalisation of
the Morris sum, `physics/laplacian_moment.rs`).** The tool's torque and force are taken in its rigid frame
(`physics/tool_frame_loads.rs`), which V4 needs: with them in the lab frame the V4 torque was
0.509 of the exact one. The heating is the dissipation of the Morris pair forces in the lab
frame, the Laplacian-form dissipation mu grad v : grad v, which is not objective: it balanced the
lab-frame tool power exactly (1.0002 here before the change), but both were those of the
Laplacian stress (0.53 of the full-stress torque and power for V4). Against the tool-frame power
the heating is as far off as the lab-frame torque was. Meeting this check needs an objective
heating (beta 2 mu D:D, the quasi-static scheme's, which misses it at this resolution for another
reason: the entry below) or a full-stress pair operator whose dissipation is 2 mu D:D; neither is
in this version."""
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
        if case["solver"]["scheme"] == "quasi-static":
            # No inertia: the ledger's kinetic energy is 0 and the ratio is the raw one.
            what = "|heat / (beta x tool work) - 1| (no kinetic energy: quasi-static)"
        else:
            what = "|heat / (beta x (tool work - kinetic energy change)) - 1|"
        metrics = {
            "mismatch": Metric(abs(summary["energy_mismatch"]), BOUND,
                               "|stored - stored0 - (heat - loss)| / heat over the run"),
            "heat_vs_beta_work": Metric(
                abs(ratio - 1.0), BOUND,
                f"{what} over t in [{t[i]:g}, {t[-1]:g}] s (ratio {ratio:.5f}; raw heat / "
                f"(beta x work) {dh / (beta * dw):.5f})"),
        }
        panels = [Panel("heat rate against beta x tool power", "t (s)", "W/m",
                        [Curve("", t, ts["heat_W_per_m"], beta * ts["power_W_per_m"])])]
        return metrics, panels


class EnergyBalanceQS(EnergyBalance):
    """V8 with the quasi-static scheme: cases/verify/energy-balance.toml with
    solver.scheme = "quasi-static"; the metrics and bounds of V8 (the kinetic energy is zero:
    the scheme has no inertia)."""

    name, base = "energy-balance-qs", "energy-balance"
    title = "Energy balance, quasi-static scheme"
    overrides = QUASI_STATIC
    notes = """Settings: V8's case file unchanged (dx = 1 mm, Gaussian kernel, timesli-2012-al, 2 s) with
`solver.scheme = "quasi-static"` and its defaults; the file's inertia scaling and equation of
state are explicit-scheme keys and do not apply. The scheme has no inertia, so the ledger's
kinetic energy is zero and the second check is the raw heat / (beta x tool work) over [1, 2] s.
With the defaults of 2026-12-14 (refresh every 20 steps, advection CFL 0.5, the net-rate heat
limit): 929 steps, mostly advection-bound, and 47 solves.

**The heat check is missed: heat / (beta x tool work) - 1 = -0.198 (-0.081 at the fine dx =
0.8 mm; -0.209 and -0.089 before the second-moment renormalisation of the Morris sum,
`physics/laplacian_moment.rs`).** With the older defaults (refresh every 5 steps and on a 30% change of mu, CFL 0.2,
a limit on the heating alone) it was -0.343 and -0.202: the ratio moves with the settings
by as much as its distance from 1, so at this resolution it is set by the discretisation, not
by one term. The heating is beta 2 mu D:D of the solved field's corrected velocity gradient,
the power is the torque and force of the tool pairs; they agree only to the discretisation
error next to the pin, which at this resolution (R1 = 2.5 dx, Gaussian support 3.9 dx) is large.
It is there before anything heats up: the first solve, at uniform cold mu, gives heat / (beta x
power) = 0.671 at dx = 1 mm, 0.918 at 0.5 mm and 0.982 at 0.25 mm (0.638 at 1.25 mm, 0.883 at
0.625 mm: tests/test_verify_quasi_static.py), and in V4 it is -1.7% at dx = 0.25 mm
(docs/model.md). On the 9-s paper weld the heat changes by 0.6% between dx = 0.8 and 0.4 mm
while the tool work changes by 15% (bench/RESULTS.md): the torque, not the heat, is the
unconverged side. The explicit scheme, whose heating is derived from its lab-frame pair
forces, misses the check too since its tool loads are taken in the tool frame (the entry above);
the quasi-static one would need a heating consistent with its discrete operator, or dx well
below R1 / 10. A torque from the same corrected velocity gradient as the heating (a domain
integral over an annulus at the pin, exact in a Stokes flow for any annulus width) was tried and
is worse: in the weld it depends on the width by 30% (bench/RESULTS.md), because the gradient
smears the soft layer at the pin over the kernel support.

The ledger closes to rounding (1.8e-15; 3.9e-16 at dx = 0.8 mm) since shifting's temperature
correction is made conservative (`advection::apply_shift`; before, it left 4.0e-3)."""


CASES = [EnergyBalance(), EnergyBalanceQS()]
