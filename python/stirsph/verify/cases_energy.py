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


def span_ratio(ts: dict, beta: float, a: int, b: int) -> tuple[float, float]:
    """(ratio, raw) of the time series ``ts`` between rows a and b: heat / (beta x (tool work -
    kinetic and elastic energy change)) and heat / (beta x work)."""
    dh = ts["heat_J_per_m"][b] - ts["heat_J_per_m"][a]
    dw = ts["work_J_per_m"][b] - ts["work_J_per_m"][a]
    dk = ts["kinetic_J_per_m"][b] - ts["kinetic_J_per_m"][a]
    # The elastic energy of the weakly compressible system (runs written before the column
    # existed have none: 0).
    el = ts.get("elastic_J_per_m")
    de = 0.0 if el is None else el[b] - el[a]
    return dh / (beta * (dw - dk - de)), dh / (beta * dw)


def second_half_ratio(ts: dict, beta: float) -> tuple[int, float, float]:
    """(i, ratio, raw) of the time series ``ts`` over its second half (rows i to the last), as
    :func:`span_ratio`."""
    t = ts["t_s"]
    i = int(np.argmin(np.abs(t - 0.5 * t[-1])))
    return (i, *span_ratio(ts, beta, i, len(t) - 1))


def batch_standard_error(ts: dict, beta: float, batches: int = 5) -> float:
    """The standard error of :func:`second_half_ratio`'s ratio: the second half split into
    ``batches`` spans of equal duration (at the nearest rows), the same ratio over each span,
    and their sample standard deviation over sqrt(batches) (the method of batch means). The
    quasi-static scheme's ratio moves from solve to solve with the work of the pressure forces,
    so a 1-s window carries a spread of 1e-4 (V8-qs); differences between runs below it are not
    resolved."""
    t = ts["t_s"]
    idx = [int(np.argmin(np.abs(t - e))) for e in np.linspace(0.5 * t[-1], t[-1], batches + 1)]
    r = np.array([span_ratio(ts, beta, a, b)[0] for a, b in zip(idx[:-1], idx[1:])])
    return float(np.std(r, ddof=1) / np.sqrt(batches))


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
        se = batch_standard_error(ts, beta)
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
                f"{what} over t in [{t[i]:g}, {t[-1]:g}] s (ratio {ratio:.5f}, standard error "
                f"{se:.1e} from five batches; raw heat / "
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
`solver.scheme = "quasi-static"` and its defaults (the central operator, a velocity solve every
20 steps); the file's inertia scaling, equation of state and viscous form are explicit-scheme
keys and do not apply. The scheme has no inertia, so the ledger's kinetic energy is zero and the
second check is the raw heat / (beta x tool work) over [1, 2] s.

Both checks pass at both sizes. The `--fine` run misses the suite's rule that a finer run do
better (2026-12-21, sixteenth session, with the wall layer's heating rising between solves and a
solve every 40 steps, `schemes/quasi_static/wall_layer.rs`): heat / (beta x tool work) - 1 is
+4.68e-4 at 1 mm and +8.06e-4 at 0.8 mm, with batch standard errors of 3.7e-4 and 3.8e-4: the two
differ by less than one combined standard error, at a twelfth of the bound. In the fifteenth
session (the layer's heating never rising, a solve every 20 steps) they were -1.85e-4 and
+2.61e-4, and with the excess held at the solve's 5.8e-4 and 2.9e-4. At this level the metric is
the pressure forces' work, which changes from solve to solve and with the between-solve model.
Before the layer the fine run
did better: the ratio fell with dx, at
about first order (eighth session, 2026-12-14, 2 threads, other runs sharing the cores; `python
studies/v8qs_wall_layer.py --floor 1e-3`, which runs `stirsph run cases/verify/energy-balance.toml
--set solver.scheme="quasi-static" --set particles.dx=DX` and measures the pin's wall layer on
the last frame):

| dx (mm) | heat / (beta work) - 1 | batch SE | S / P | T_max (C) | first layer | l_floor (mm) | dx / l_floor | solves | wall (s) |
|---|---|---|---|---|---|---|---|---|---|
| 1 | -1.92e-03 | 2.3e-04 | -2.08e-03 | 501.1 | 42% | 0.0716 | 14.0 | 47 | 7 |
| 0.8 | -1.57e-03 | 1.8e-04 | -2.19e-03 | 501.1 | 45% | 0.0682 | 11.7 | 47 | 10 |
| 0.625 | -1.48e-03 | 1.9e-04 | -2.24e-03 | 501.2 | 51% | 0.0690 | 9.1 | 48 | 22 |
| 0.5 | -1.04e-03 | 7.6e-05 | -2.13e-03 | 501.3 | 54% | 0.0692 | 7.2 | 48 | 39 |
| 0.35 | -7.32e-04 | 7.8e-05 | -2.30e-03 | 501.3 | 62% | 0.0716 | 4.9 | 48 | 107 |
| 0.25 | -4.77e-04 | 5.0e-05 | -1.82e-03 | 501.4 | 68% | 0.0664 | 3.8 | 48 | 342 |

(batch SE: the standard error of the window's ratio from five 0.2-s batches, the spread the
solve-to-solve fluctuation of the pressure work leaves on a 1-s mean; first layer: the mean
tangential speed of the particles within dx of the pin over the rim speed omega R; l_floor =
U mu_floor / tau_w, the length over which the wall stress tau_w = M / (2 pi R^2) takes up the rim
speed at the law's floor, 1e-3 A: `python/stirsph/post/wall_layer.py`). Observed order from 1 to
0.25 mm: 1.0. The step from 1 to 0.8 mm (the `--fine` run) is 3.5e-4, about one combined
standard error; the trend over the six sizes is the evidence. The shear layer at the pin stays
thinner than every spacing (dx / l_floor 3.8-14), and no particle reaches the law's floor
(T_max below 501.5 C, where mu = 1e-3 A, at every size).

**What made the residual grow with dx before** (found in the eighth session; the seventh had
traced it to the 20-step interval between solves): between solves a particle's plastic heating
is the solve's power density q_loc where the particle now is, scaled by mu(T_a) / mu_ref,a as the
particle softens (`schemes/quasi_static/heat.rs`). mu_ref,a was the particle's own viscosity at
the solve. A particle that was soft at the solve and has since moved to where the solve's
material was stiffer thus took that material's whole power density, although its own viscosity
is far lower, and once at the law's floor its heating no longer fell as it heated: at dx =
0.35 mm single particles next to the pin heated at about 0.4 K per step past the floor (up to
503 C, T_melt 502 C) before each solve, and conduction flattened the spot within one step after
it (probed on the run's 2-s checkpoint, stepped by hand). The particles next to the pin move
about 1 mm through the frozen field in the 20 steps (one spacing at 1 mm, four at 0.25 mm), so the
error grew as dx fell. mu_ref,a is now the viscosity the solve had where the particle is
(sampled as q_loc / (q / mu)_loc, `advection::heating_viscosity`), so the heating is the
particle's own viscosity at the location's strain rate, capped at the location's power density.
With the old reference (seventh session's runs, same command): -1.14e-3, -1.31e-3, -1.60e-3,
-1.47e-3, -2.79e-3, -4.00e-3 at the six sizes, S / P growing from -2.1e-3 to -7.4e-3 and T_max
to 507.3 and 514.3 C at 0.35 and 0.25 mm. Continuing that 0.35 mm run from its 2-s checkpoint
with a solve at every step brought the ratio to -1.0e-3 to -1.4e-3 (means over 20-step
spans) from the first 20 steps on, against -2.8e-3 over six solves continued with the old
interval: the state at the old solves, not a slow drift of the
temperature field, carried the excess. A solve at every step (`--set
solver.quasi_static.refresh_every=1`), where the heating is each particle's own right after its
solve either way, gives -2.23e-3, -2.00e-3, -1.85e-3, -1.48e-3, -1.08e-3 at 1 to 0.35 mm
(15 times the cost); the default interval now does as well or better at 20 times fewer solves.
With the new heating the interval no longer decides the trend (1 and 0.8 mm, `--set
solver.quasi_static.refresh_every=N`): every 5 steps -2.15e-3, -1.63e-3, every 10 -1.82e-3,
-1.66e-3, every 20 -1.92e-3, -1.57e-3; with the old heating every 5 and every 10 grew too
(-1.92e-3, -2.36e-3 and -1.70e-3, -1.87e-3).

Why there is a residual at all (sixth session, `schemes/quasi_static/pressure_work.rs`; the time
series carry the terms at each solve, and the metric's text above quotes them for this run): the
central operator's heating is its own pair dissipation (docs/model.md), so the balance is an
identity of its viscous part (V4: -2.8e-6), and between solves the tool's loads follow the
heating of the frozen field as the material softens, on the step right after a solve too
(without that, -0.0038 at dx = 0.8 mm instead of -0.0018, fifth session). What is left,
heat / beta - tool power, is exactly the pressure forces' part -(Pi + P_p) of the discrete
balance (test: `pressure_work_is_the_whole_energy_residual`, to 1e-11): the pressure
stabilisation's work S = sum V p (D v) plus an integration-by-parts defect R of the opposite
sign (the corrected gradient and divergence are not exact adjoints). The two do not converge
separately: S stays at -1.8e-3 to -2.3e-3 of the tool power at every size above, and R rises
from about +2e-4 to +1.3e-3, so their sum falls. S is not set by the stabilisation coefficient
(0.5 mm, old heating: -2.67e-3, -2.67e-3, -2.55e-3 at eps = 0.25, 0.5, 1; more at eps = 0.05,
where the odd-even modes come back); five variants of the stabilisation and of the boundary
treatment (numbers in `pressure_work.rs`) changed it without making it converge.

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

class EnergyBalanceCoupled(EnergyBalance):
    """V8 with the coupled model (issue #16): the quasi-static run of V8 with the flow solved in a
    zone of radius 7 mm around the pin only, the rest of the plate rigid and conducting; the
    metrics and bounds of V8."""

    name, base = "energy-balance-coupled", "energy-balance"
    title = "Energy balance, coupled model"
    overrides = (*QUASI_STATIC, "coupling.enabled=true", "coupling.zone_radius=7e-3")
    notes = """Settings: V8's case file with `solver.scheme = "quasi-static"` (as
`energy-balance-qs`) and `coupling.enabled = true`, `coupling.zone_radius = 7 mm` (the smallest
zone at dx = 1 mm is the pin radius plus one kernel support, 2.5 + 3.9 mm): the velocity is solved
in the zone around the pin, a ring one support wide held at rest outside it, and the rest of the
plate only conducts (docs/model.md, "The coupled model"). The ledger checks that the energy that
crosses the zone's edge is the same on both sides (one conduction operator over the plate, its
fixed pairs built once); the second check that the work the tool supplies to the zone comes out as
its heat, the held ring included (its particles take their half of the dissipation of their pairs
with the zone).

Both checks pass at both sizes, and the `--fine` run meets the suite's rule that a finer run do
better (2026-12-21, sixteenth session, with the wall layer's heating rising between solves and a
solve every 40 steps): heat / (beta x tool work) - 1 is -5.98e-4 at 1 mm and -2.78e-4 at 0.8 mm,
with batch standard errors of 4.9e-4 and 2.4e-4, so the step is within one standard error. In
the fifteenth session (the layer's heating never rising, every 20 steps) they were -4.99e-4 and
-5.43e-4 (the rule missed), and with the wall layer's excess held at the solve's between solves
3.2e-4 and 1.07e-3. At this level the metric is the work of the pressure forces, which changes
from solve to solve and with the heating trigger: with `refresh_heating_change = 0.1` the
fifteenth session's two runs gave 4.6e-4 and 2.2e-4."""


CASES = [EnergyBalance(), EnergyBalanceQS(), EnergyBalanceCoupled()]
