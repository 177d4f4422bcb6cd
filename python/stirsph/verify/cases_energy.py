"""V8: the energy balance of a weld.

Metrics: the ledger's mismatch (summary ``energy_mismatch``: stored - stored0 - (heat - loss),
integrated over the run with the scheme's own trapezoidal rule, over the heat generated), bound
1%; and the heat generated over the second half of the run against beta times the work the tool
supplied over it less the change of the kinetic and elastic energies (time integrals
``heat_J_per_m``, ``work_J_per_m``, and ``kinetic_J_per_m`` and ``elastic_J_per_m`` of
timeseries.csv), bound 1%. heat = beta x work is an identity only at steady state; with the
explicit scheme's inertia scaling s (4e8 here) the kinetic energy of the scaled system, s/2 sum m
v^2, still swings by about 1% of the work over the window, and the compression of the weakly
compressible material stores work too, so those parts, which are not heat, are taken out; the
raw ratio is quoted in the description.

``energy-balance-qs`` runs the same case file with the quasi-static scheme: no inertia, so the
kinetic energy is zero (the ledger reports 0) and the ratio is the raw heat / (beta x work).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .base import QUASI_STATIC, Curve, Metric, Panel, VerifyCase, read_timeseries
from .wall_layer import wall_layer

BOUND = 0.01


def second_half_ratio(ts: dict, beta: float) -> tuple[int, float, float]:
    """(i, ratio, raw) of the time series ``ts`` over its second half (rows i to the last):
    heat / (beta x (tool work - kinetic and elastic energy change)) and heat / (beta x work)."""
    t = ts["t_s"]
    i = int(np.argmin(np.abs(t - 0.5 * t[-1])))
    dh = ts["heat_J_per_m"][-1] - ts["heat_J_per_m"][i]
    dw = ts["work_J_per_m"][-1] - ts["work_J_per_m"][i]
    dk = ts["kinetic_J_per_m"][-1] - ts["kinetic_J_per_m"][i]
    # The elastic energy of the weakly compressible system (runs written before the column
    # existed have none: 0).
    el = ts.get("elastic_J_per_m")
    de = 0.0 if el is None else el[-1] - el[i]
    return i, dh / (beta * (dw - dk - de)), dh / (beta * dw)


class EnergyBalance(VerifyCase):
    name, label, title = "energy-balance", "V8", "Energy balance of a weld"
    notes = """Settings: those of cases/paper-validation.toml (inertia scaling 4e8, gauge equation of state,
Gaussian kernel, the timesli-2012-al material, Cleary's central viscous form with the
fourth-moment correction (`"cleary"`, the paper's eq 49 corrected, `physics/central_moment.rs`),
which the case file sets as the paper case does, and XSPH 0.5) at dx = 1 mm for 2 s. The ledger
closes to rounding (the heating is derived from the viscous pair force itself, docs/model.md).
T_max reaches 500 C and the scaled Reynolds number 455 (a warning): this run checks the
bookkeeping, not the weld.

The heat check passes: heat = 1.000004 x beta x (tool work - kinetic and elastic energy change)
over [1, 2] s.
The central pair forces are objective, so the tool's torque and force are the lab-frame pair
forces, whose power the heating (their dissipation) balances. With the Morris form it was
missed: 0.550 (0.579 at dx = 0.8 mm), because the Morris heating is the lab-frame
Laplacian-form dissipation mu grad v : grad v, not objective, while V4 needs the Morris tool
loads in the tool's rigid frame (with them in the lab frame the V4 torque was 0.509 of the exact
one).

The weakly compressible system stores the tool's work in two reversible reservoirs besides
heat: the kinetic energy of the scaled system and the elastic energy of compression, sum m e(rho)
with de/drho = P / rho^2 over the workpiece and the boundary particles (`physics/pressure.rs`,
the ledger's `elastic_J_per_m`); both changes over the window are taken out. With them the
balance closes to 4e-6 at dx = 1 mm and at 0.8 mm (negligible against the bound, so the fine-run
rule holds). Before the elastic energy was counted (2026-12-14, fourth session, same runs) the
check read 0.0011 at 1 mm and 0.0028 at 0.8 mm with XSPH 0.5, and 0.0115 / 0.0205 without XSPH
(`--set solver.xsph=0`; 1.3e-4 at 1 mm with the elastic energy): the compression that builds up
under the tool over [1, 2] s (about 1550 J/m of the 1.6e5 J/m of work at 1 mm without XSPH, from the VTU files at 1 and 2 s) was the whole
residual, not XSPH, which only moved it."""
    fine_factors = (1.25,)
    order_metric = "heat_vs_beta_work"

    def evaluate(self, run_dir: Path, case: dict):
        summary = json.loads((Path(run_dir) / "summary.json").read_text())
        ts = read_timeseries(run_dir)
        t, beta = ts["t_s"], case["material"]["beta"]
        i, ratio, raw = second_half_ratio(ts, beta)
        if case["solver"]["scheme"] == "quasi-static":
            # No inertia: the ledger's kinetic energy is 0 and the ratio is the raw one.
            what = "|heat / (beta x tool work) - 1| (no kinetic energy: quasi-static)"
        else:
            what = "|heat / (beta x (tool work - kinetic and elastic energy change)) - 1|"
        extra = ""
        if "pressure_power_W_per_m" in ts:
            # Quasi-static: the pressure forces' part of the balance at the solves
            # (schemes/quasi_static/pressure_work.rs), as shares of the tool power, window means.
            w = slice(i, None)
            pw = float(np.mean(ts["power_W_per_m"][w]))
            share = {k: float(np.mean(ts[k][w])) / pw for k in (
                "pressure_power_W_per_m", "stabilisation_power_W_per_m",
                "stabilisation_near_tool_W_per_m")}
            extra = (f"; at the solves the pressure forces take {share['pressure_power_W_per_m']:.2e} "
                     f"of the tool power, the stabilisation {share['stabilisation_power_W_per_m']:.2e} "
                     f"({share['stabilisation_near_tool_W_per_m']:.2e} from the particles that see "
                     "the pin)")
            try:
                extra += "; " + wall_layer(Path(run_dir), case).text()
            except FileNotFoundError:
                pass
        metrics = {
            "mismatch": Metric(abs(summary["energy_mismatch"]), BOUND,
                               "|stored - stored0 - (heat - loss)| / heat over the run"),
            "heat_vs_beta_work": Metric(
                abs(ratio - 1.0), BOUND,
                f"{what} over t in [{t[i]:g}, {t[-1]:g}] s (ratio {ratio:.5f}; raw heat / "
                f"(beta x work) {raw:.5f}){extra}"),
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
`solver.scheme = "quasi-static"` and its defaults (the central operator); the file's inertia
scaling, equation of state and viscous form are explicit-scheme keys and do not apply. The
scheme has no inertia, so the ledger's kinetic energy is zero and the second check is the raw
heat / (beta x tool work) over [1, 2] s.

The heat check passes: heat / (beta x tool work) - 1 = -0.0011 (-0.0016 before the sampled field
was made tangent to the pin, fifth session). The central operator's heating is
its own pair dissipation (docs/model.md), so the balance is an identity of its viscous part
(V4: -2.8e-6); what is left is the work of the pressure forces, whose corrected gradient and
divergence are not exact adjoints and whose tool pair forces carry the pressure gauge (first
solve: -5.4e-4 at dx = 1.25 mm, 3.9e-3 at 0.625 mm, tests/test_verify_quasi_static.py). Between
solves the tool's loads follow the heating of the frozen field as the material softens, on the
step right after a solve too (without that, -0.0038 at dx = 0.8 mm instead of -0.0018).

**The fine-run rule is missed:** at dx = 0.8 mm the mismatch is 0.0013, below the 1% bound but
above the default run's 0.0011 (0.0018 and 0.0016 before the pin change). A scan (`stirsph run
cases/verify/energy-balance.toml --set solver.scheme="quasi-static" --set particles.dx=DX`, the
ratio over [1, 2] s): -0.00114, -0.00131, -0.00160, -0.00147, -0.00288, -0.00392 at dx = 1,
0.8, 0.625, 0.5, 0.35, 0.25 mm (sixth session): it grows as dx falls, within the bound.

Why (sixth session, `schemes/quasi_static/pressure_work.rs`; the time series now carry the
terms at each solve, and the metric's text above quotes them for this run): heat / beta - tool
power is exactly the pressure forces' part -(Pi + P_p) of the discrete balance (test:
`pressure_work_is_the_whole_energy_residual`, to 1e-11), and that part is the pressure
stabilisation's work S = sum V p (D v) plus an integration-by-parts defect R of the opposite
sign: S = -1.71e-3, -1.86e-3, -2.34e-3, -2.67e-3, -3.93e-3, -4.74e-3 of the tool power at the
six sizes above, R = +5.9e-4 to +1.2e-3. To 0.5 mm 86-91% of S comes from the particles that
see the pin. The case's law (the paper's eq 52, linear in T_melt - T, floored at 1e-3 A)
reaches its floor there at dx <= 0.625 mm (T_max 505.7 C and 513.8 C at 0.35 and 0.25 mm, over
T_melt = 502 C), and the weld's shear localises into a layer thinner than the particle spacing:
at 2 s the first particle layer turns at 41%, 55%, 64% of the rim speed at dx = 1, 0.5,
0.35 mm, so the flow at the pin is not resolved at any size that was run, and the pressure there
is rough at the particle scale (h^2 Lap p / p of 0.7, 0.35, 0.26 in that layer). S is not set
by the stabilisation coefficient (0.5 mm: -2.67e-3, -2.67e-3, -2.55e-3 at eps = 0.25, 0.5, 1;
more at eps = 0.05, where the odd-even modes come back). With the floor at 1e-2 A (`--set
material.linear_temperature.mu_min_fraction=1e-2`, reached at every size) the residual does fall
with dx, slowly: -0.00202, -0.00173, -0.00161 at 1, 0.5, 0.35 mm; the growth goes with the
1000-fold contrast at the wall that the case's floor allows and only the finer runs reach. The
floor is the case's material parameter, not a numerical one, so it stays. Tried without a residual that falls
with dx (numbers in `pressure_work.rs`): the stabilisation Laplacian corrected for its first
moment at the wall, the divergence with the boundary ghost turned with the pin, twice the
particle shifting, and the consistent (projection) stabilisation eps (h^2/mu) (Lap p - D G p)
with D G p of the last pressure. Meeting the fine-run rule needs the shear layer at the pin
resolved (or a pressure-velocity pair whose stabilisation does no work); not done.

At the first solve of the weld (uniform cold mu; fifth session, a throw-away test) it reads
+1.2e-3, -3.9e-3, -1.4e-3 and +5.6e-4 at dx = 1.25, 0.625, 0.4 and 0.3 mm: it changes sign and
does not fall steadily with dx, a few 1e-3 that depend on how the particles sit against the
pin (R / dx = 2, 4, 6.25, 8.3). Taking the pressure pair forces out of the torque (on a circular
pin the pressure traction has no moment) moves it by 3e-4 at most (+1.6e-3, -3.7e-3, -1.6e-3,
+4.7e-4): the gauge-dependent pressure torque is not the cause.

With the full-stress operator (the default until 2026-12-14; heating beta 2 mu D:D of the
corrected velocity gradient, not the operator's dissipation) the check was missed by far:
-0.198 (-0.081 at dx = 0.8 mm); at the first solve heat / (beta x power) was 0.671 at 1 mm,
0.918 at 0.5 mm and 0.982 at 0.25 mm, a discretisation error of D:D next to the pin
(R1 = 2.5 dx)."""

CASES = [EnergyBalance(), EnergyBalanceQS()]
