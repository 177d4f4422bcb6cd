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
from ..post.wall_layer import wall_layer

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
above the default run's 0.0011 (0.0018 and 0.0016 before the pin change). **What makes it grow
is the solve interval, not the shear layer at the pin** (seventh session, 2026-12-14, 2 threads;
`python studies/v8qs_wall_layer.py --dx 1e-3 8e-4 6.25e-4 5e-4 3.5e-4 2.5e-4 --floor 1e-3 3e-3
1e-2`, and `--refresh 1` with the five largest spacings and the case's floor). The study runs
the case at each spacing and floor of the viscosity law (`material.linear_temperature.
mu_min_fraction`; 1e-3 is the case's) and measures the pin's wall layer on each run's last frame
(`python/stirsph/post/wall_layer.py`, also the last part of the metric's text above and
`pin_wall_layer` in every weld's summary.json): the first particle layer's speed over the rim
speed U = omega R, the wall stress tau_w = M / (2 pi R^2), and the length l = U mu_floor / tau_w
over which the wall's velocity gradient at the law's floor takes up the rim speed. With the
scheme's defaults (a velocity solve every 20 steps):

| dx (mm) | floor / A | heat / (beta work) - 1 | S / P | T_max (C) | first layer | mu first layer (Pa s) | tau_w (Pa) | l (mm) | dx / l | wall (s) |
|---|---|---|---|---|---|---|---|---|---|---|
| 1 | 0.001 | -1.14e-03 | -2.09e-03 | 501.3 | 41% | 3.26e+05 | 1.44e+08 | 0.0692 | 14.45 | 5 |
| 0.8 | 0.001 | -1.31e-03 | -2.21e-03 | 501.3 | 44% | 5.53e+05 | 1.46e+08 | 0.0684 | 11.69 | 9 |
| 0.625 | 0.001 | -1.60e-03 | -2.91e-03 | 501.5 | 51% | 3.29e+05 | 1.87e+08 | 0.0536 | 11.67 | 16 |
| 0.5 | 0.001 | -1.47e-03 | -3.38e-03 | 501.6 | 55% | 3.89e+05 | 1.49e+08 | 0.0671 | 7.45 | 32 |
| 0.35 | 0.001 | -2.79e-03 | -5.74e-03 | 507.3 | 65% | 2e+05 | 1.73e+08 | 0.0578 | 6.06 | 138 |
| 0.25 | 0.001 | -4.00e-03 | -7.42e-03 | 514.3 | 72% | 2e+05 | 1.5e+08 | 0.0665 | 3.76 | 443 |
| 1 | 0.003 | -1.14e-03 | -2.08e-03 | 503.4 | 41% | 6e+05 | 1.45e+08 | 0.208 | 4.82 | 7 |
| 0.8 | 0.003 | -1.30e-03 | -2.21e-03 | 503.2 | 44% | 6e+05 | 1.46e+08 | 0.206 | 3.88 | 10 |
| 0.625 | 0.003 | -1.61e-03 | -2.87e-03 | 505.9 | 50% | 6e+05 | 1.85e+08 | 0.162 | 3.86 | 18 |
| 0.5 | 0.003 | -1.52e-03 | -3.38e-03 | 507.1 | 54% | 6e+05 | 1.48e+08 | 0.203 | 2.46 | 34 |
| 0.35 | 0.003 | -2.64e-03 | -5.18e-03 | 513.3 | 64% | 6e+05 | 1.56e+08 | 0.193 | 1.82 | 124 |
| 0.25 | 0.003 | -3.19e-03 | -5.89e-03 | 521.8 | 72% | 6e+05 | 1.48e+08 | 0.202 | 1.23 | 352 |
| 1 | 0.01 | -2.02e-03 | -3.70e-03 | 524.0 | 45% | 2e+06 | 1.52e+08 | 0.656 | 1.52 | 5 |
| 0.8 | 0.01 | -1.82e-03 | -3.80e-03 | 524.0 | 50% | 2e+06 | 1.57e+08 | 0.638 | 1.25 | 8 |
| 0.625 | 0.01 | -1.72e-03 | -4.36e-03 | 525.1 | 55% | 2e+06 | 1.8e+08 | 0.556 | 1.12 | 14 |
| 0.5 | 0.01 | -1.73e-03 | -4.96e-03 | 527.1 | 61% | 2e+06 | 1.61e+08 | 0.62 | 0.81 | 30 |
| 0.35 | 0.01 | -1.61e-03 | -5.78e-03 | 529.0 | 71% | 2e+06 | 1.8e+08 | 0.556 | 0.63 | 126 |
| 0.25 | 0.01 | -1.54e-03 | -5.28e-03 | 531.0 | 78% | 2e+06 | 1.6e+08 | 0.624 | 0.40 | 291 |

At the case's floor l is 0.05-0.07 mm, 4 to 14 times below the spacing: the shear at the pin is
a layer the particles do not resolve (the first layer slips by 59% of the rim speed at 1 mm, 28%
at 0.25 mm), and the residual grows as dx falls (-1.1e-3 to -4.0e-3). With the floor at 1e-2 A
(l 0.56-0.66 mm, about the spacing) it falls (-2.02e-3 to -1.54e-3, flat between 0.625 and
0.5 mm; S grows there too and R, of the opposite sign, faster); at 3e-3 A (l about 0.2 mm) it
grows down to dx / l = 1.2. That pointed at the layer, but with a velocity solve at every step
(`--set solver.quasi_static.refresh_every=1`) and the layer just as unresolved, the residual
falls with dx:

| dx (mm) | floor / A | heat / (beta work) - 1 | S / P | T_max (C) | first layer | mu first layer (Pa s) | tau_w (Pa) | l_floor (mm) | dx / l_floor | solves | wall (s) |
|---|---|---|---|---|---|---|---|---|---|---|---|
| 1 | 0.001 | -2.23e-03 | -2.32e-03 | 501.2 | 39% | 3.3e+05 | 1.47e+08 | 0.068 | 14.70 | 937 | 74 |
| 0.8 | 0.001 | -2.00e-03 | -2.54e-03 | 501.1 | 42% | 4.05e+05 | 1.5e+08 | 0.0667 | 11.99 | 943 | 120 |
| 0.625 | 0.001 | -1.85e-03 | -2.39e-03 | 501.1 | 47% | 3.96e+05 | 1.51e+08 | 0.0664 | 9.42 | 944 | 217 |
| 0.5 | 0.001 | -1.48e-03 | -2.30e-03 | 501.3 | 50% | 3.3e+05 | 1.5e+08 | 0.0667 | 7.49 | 946 | 450 |
| 0.35 | 0.001 | -1.08e-03 | -2.37e-03 | 501.3 | 56% | 2.78e+05 | 1.5e+08 | 0.0665 | 5.26 | 950 | 2197 |

With a solve at every step T_max also stays below T_melt at 0.35 mm (501.3 C, against 507.3 C with
the default). With a solve at every step the residual is the pressure forces' work at the solves alone
(-2.25e-3 of the tool power at 1 mm against the ratio's -2.23e-3). With the default the work at
the solves is -1.38e-3 and -1.52e-3 at 1 and 0.8 mm, and the steps between solves add +2.4e-4
and +2.1e-4. Other intervals, ratio - 1 at 1 and 0.8 mm (`--set
solver.quasi_static.refresh_every=N`): every 2 steps -2.44e-3, -2.04e-3 (falls; 30 and 52 s),
every 5 -1.92e-3, -2.36e-3, every 10 -1.70e-3, -1.87e-3, every 20 -1.14e-3, -1.31e-3 (grow): the
rule holds with a solve every step or every other step, not from 5 steps on. Twice the particle
shifting (`--set solver.quasi_static.shifting=2`, every 20 steps) gives -1.32e-3, -1.20e-3,
-0.97e-3, -1.29e-3, -2.37e-3 at 1, 0.8, 0.625, 0.5, 0.35 mm: it falls to 0.625 mm, then grows.
Refining the step with dx (`solver.quasi_static.advection_angle_max` 0.05 x dx / 1 mm, so that
the 20-step interval shrinks as dx does) gives -1.65e-3 at 0.8 mm and -1.18e-3 at 0.5 mm, against
-1.14e-3 at 1 mm: not monotone either.
The scheme's step is bound here by the pin's rotation (advection_angle_max / |omega| = 2.5 ms at
every spacing: 932-996 steps for 2 s), so 20 steps is 0.05 s and 1 rad of pin rotation at every
dx: the particles next to the pin move about 1 mm through the frozen field between solves, one
spacing at 1 mm and four at 0.25 mm. Shrinking that interval with dx through the step alone
(above) does not make the residual monotone, so its length in time is not all that matters: the
residual falls cleanly only with a solve every step or every other step. Why the frozen-field
steps make the work at the solves grow with dx was not found. The arrangement at 2 s barely
differs: within 3 dx of the pin the nearest-neighbour distance has a median of 0.59 dx at 1 mm
with both intervals (0.60 and 0.66 dx at 0.5 mm, the default's first layer down to 0.25 dx
against 0.42 dx with a solve every step), and the neighbour count within 1.5 dx is 5.4-5.8 with
both (6.0-6.5 farther out; 8 on the lattice). Meeting
the fine-run rule with the scheme's defaults needs a solve interval that shrinks with dx (a
re-solve once the particles have moved a fraction of h through the frozen field, say): a solve at
every step costs 15 times the default at 1 mm (74 s against 5 s), 14 times at 0.5 mm and 16 times at 0.35 mm (2197 s against 138 s), every
other step 6 times at 1 mm; an interval bound to a tenth of h of motion through the frozen field
would mean a solve at about every step of the default weld (its first layer turns at 57% of the
0.05 m/s rim speed, 0.07 mm in a 2.5-ms step, against h / 10 = 0.065 mm at dx = 0.5 mm), 20 times
its 189 solves, against the speed that #4 asks for. Not done this session: the default stays
20 steps, which keeps the weld's probe temperatures within 4.5 K of a solve every 2 steps (docs/model.md). The floor is the
case's material parameter, not a numerical one, so it stays too.

Why (sixth session, `schemes/quasi_static/pressure_work.rs`; the time series now carry the
terms at each solve, and the metric's text above quotes them for this run): heat / beta - tool
power is exactly the pressure forces' part -(Pi + P_p) of the discrete balance (test:
`pressure_work_is_the_whole_energy_residual`, to 1e-11), and that part is the pressure
stabilisation's work S = sum V p (D v) plus an integration-by-parts defect R of the opposite
sign: S = -1.71e-3, -1.86e-3, -2.34e-3, -2.67e-3, -3.93e-3, -4.74e-3 of the tool power at the
six sizes above (sixth session's runs, means over the solves; the table's S / P is the mean
over the time-series rows), R = +5.9e-4 to +1.2e-3. To 0.5 mm 86-91% of S comes from the particles that
see the pin. The case's law (the paper's eq 52, linear in T_melt - T, floored at 1e-3 A)
reaches its floor there at dx <= 0.625 mm (T_max 505.7 C and 513.8 C at 0.35 and 0.25 mm, over
T_melt = 502 C), and the weld's shear localises into a layer thinner than the particle spacing:
at 2 s the first particle layer turns at 41%, 55%, 64% of the rim speed at dx = 1, 0.5,
0.35 mm, so the flow at the pin is not resolved at any size that was run, and the pressure there
is rough at the particle scale (h^2 Lap p / p of 0.7, 0.35, 0.26 in that layer). S is not set
by the stabilisation coefficient (0.5 mm: -2.67e-3, -2.67e-3, -2.55e-3 at eps = 0.25, 0.5, 1;
more at eps = 0.05, where the odd-even modes come back). With the floor at 1e-2 A (`--set
material.linear_temperature.mu_min_fraction=1e-2`, reached at every size) the residual does fall
with dx (the first table); at the case's floor it falls as well once the velocity is solved at
every step (the second table), so the floor alone does not make it grow. Tried without a
residual that falls
with dx (numbers in `pressure_work.rs`): the stabilisation Laplacian corrected for its first
moment at the wall, the divergence with the boundary ghost turned with the pin, twice the
particle shifting, and the consistent (projection) stabilisation eps (h^2/mu) (Lap p - D G p)
with D G p of the last pressure, and (seventh session) a symmetric pair coefficient in the
stabilisation, which moves no net volume.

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
