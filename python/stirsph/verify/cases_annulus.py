"""V4 and V4b (Taylor-Couette), each with both schemes (the ``-qs`` entries run the same case
files with the quasi-static scheme). V4: rotating tool particles, curved walls and the torque diagnostic, against
u_theta = A r + B / r and T' = 4 pi mu W R1^2 R2^2 / (R2^2 - R1^2).

Metrics: relative L2 error of u_theta over the interior points of the ``radial`` line (the end
points are the walls' boundary values) at the end time, bound 1%; relative error of the torque the
inner cylinder supplies (last row of timeseries.csv, ``torque_N_m_per_m``, positive along its
rotation), bound 2%.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import exact
from .base import (QUASI_STATIC, Curve, Metric, Panel, VerifyCase, read_line, read_timeseries,
                   rel_l2)


class TaylorCouette(VerifyCase):
    name, label, title = "taylor-couette", "V4", "Taylor-Couette"
    notes = """Settings: those of V1-V3 (gauge equation of state, no XSPH, the default full-stress viscous
form, which is the Morris form where mu is uniform, with the extrapolated wall velocity, cubic
spline, h = 1.3 dx); rho = 1000 kg/m3 (the steady
state does not depend on it; Re = 3.8e-6), 30 particles across the gap on concentric rings.

u_theta is within 0.22% and the torque +0.13% (bound 2%): the torque, force and power are those
of the tool pairs' forces with their viscous part in the tool's rigid frame,
v'_aB = beta (v_a - v_tool(x_a)), and the arm at the pair midpoint projected on the pin surface
(`physics/tool_frame_loads.rs`, as the quasi-static scheme's loads). The Morris form is a
Laplacian operator, whose traction mu dv/dn is not objective: with the same pair forces in the
lab frame the torque was 0.509 of the exact one (0.518 at dx = 0.167 mm), approaching
(R1^2 + R2^2) / (2 R2^2) = 0.531, the ratio of the Laplacian-stress traction mu du/dr to the
full-stress one mu (du/dr - u/r) for u = A r + B / r; in the frame of the no-slip pin the two are
equal. The velocity field is right either way (A r + B / r is harmonic), and the momentum
equation keeps the lab-frame pair force. The fine run (dx = 0.167 mm) gives 0.023%.

Before the second-moment renormalisation of the Morris sum (`physics/laplacian_moment.rs`,
2026-12-14) the torque was +0.18% here and +0.35% at the fine dx, tending to +0.4%: the sum's
second moment on these concentric rings is 1.0032 on average at every dx (h/dx is fixed), a
viscosity bias that never fell with dx, and the fine run's "does better" check failed. Each
pair coefficient is now divided by the mean moment of its pair."""
    order_metric = "u_theta_l2"
    fine_factors = (1.5,)
    u_bound, torque_bound = 0.01, 0.02

    def geometry(self, case):
        return (case["tool"]["radius"], case["domain"]["outer_radius"],
                case["tool"]["angular_velocity"])

    def exact_u(self, r, case):
        R1, R2, W = self.geometry(case)
        return exact.taylor_couette(r, R1, R2, W)

    def exact_torque(self, case):
        R1, R2, W = self.geometry(case)
        return exact.taylor_couette_torque(case["material"]["viscosity"], R1, R2, W)

    def evaluate(self, run_dir: Path, case: dict):
        R1, R2, W = self.geometry(case)
        line = read_line(run_dir, "radial")
        cols = line[max(line)]
        cx, cy = case["tool"]["x0"], case["tool"]["y0"]
        dx_, dy_ = cols["x_m"] - cx, cols["y_m"] - cy
        r = np.hypot(dx_, dy_)
        u = (dx_ * cols["vy_m_s"] - dy_ * cols["vx_m_s"]) / r
        inside = (r > R1 * (1 + 1e-9)) & (r < R2 * (1 - 1e-9))
        ue = self.exact_u(r, case)
        ts = read_timeseries(run_dir)
        torque = float(ts["torque_N_m_per_m"][-1]) * np.sign(W)
        t_exact = float(self.exact_torque(case))
        metrics = {
            "u_theta_l2": Metric(rel_l2(u[inside], ue[inside]), self.u_bound,
                                 "relative L2 error of u_theta on the radial line at the end time"),
            "torque": Metric(abs(torque / t_exact - 1.0), self.torque_bound,
                             f"relative torque error (SPH {torque:.5g}, exact {t_exact:.5g} N m/m)"),
        }
        panels = [
            Panel("u_theta along the radial line", "r (mm)", "u_theta (m/s)",
                  [Curve(f"t = {max(line):g} s", r * 1e3, u, ue)]),
            # from the second row: the impulsive start at t = 0 is off the scale
            Panel("torque on the inner cylinder", "t (s)", "T' (N m/m)",
                  [Curve("", ts["t_s"][1:], ts["torque_N_m_per_m"][1:] * np.sign(W),
                         np.full_like(ts["t_s"][1:], t_exact))]),
        ]
        return metrics, panels



def laplacian_form_u(r, R1, R2, W):
    """u_theta of div(mu grad v) = 0 for mu ~ r^-2 (what a Laplacian-form operator solves):
    u = C1 r^(1 + sqrt 2) + C2 r^(1 - sqrt 2) with u(R1) = W R1, u(R2) = 0."""
    m1, m2 = 1.0 + np.sqrt(2.0), 1.0 - np.sqrt(2.0)
    c = np.linalg.solve(np.array([[R1**m1, R1**m2], [R2**m1, R2**m2]]), [W * R1, 0.0])
    return c[0] * np.asarray(r) ** m1 + c[1] * np.asarray(r) ** m2


class TaylorCouetteVariableMu(TaylorCouette):
    """V4b: mu(r) = mu1 (r/R1)^-2, against u_theta = W r ln(R2/r)/ln(R2/R1) and
    T' = 2 pi W mu1 R1^2/ln(R2/R1). Bounds: u_theta L2 < 2%, torque within 3%."""

    name, label, title = "taylor-couette-variable-mu", "V4b", "Taylor-Couette, mu ~ r^-2"
    u_bound, torque_bound = 0.02, 0.03
    fine_factors = (1.5,)
    notes = """Settings: as V4 (extrapolated wall velocity, gauge equation of state, no XSPH, the default
`solver.viscous_form = "full-stress"`); mu(r) = mu1 (r/R1)^-2 by the
`radial-power` law (`[material.radial_power]`), run to 4e-6 s.

This case tells a Laplacian-form viscous operator from a full-stress one: where mu varies,
div(mu (grad v + grad v^T)) has the term grad(mu).(grad v)^T, which the Morris and Cleary forms
leave out. With the default Morris form the SPH profile solves div(mu grad v) = 0, whose
azimuthal component for mu ~ r^-2 gives u'' - u'/r - u/r^2 = 0, i.e.
u = C1 r^(1+sqrt 2) + C2 r^(1-sqrt 2), not the exact W r ln(R2/r)/ln(R2/R1): u_theta 32% off
(0.47% from that Laplacian-form solution at the default 30 particles across; at 15 across 33%
off, tool-frame torque +74%; tests/test_verify_taylor_couette.py). The full-stress form adds
E_a = grad(mu).(grad v)^T from the corrected velocity gradient and grad mu
(`physics/viscous_full_stress.rs`), with the boundary pairs' mu continued to the pair midpoint,
as the quasi-static operator: u_theta 0.16% and torque +0.79% at the default dx (bounds 2% and
3%), 0.15% and +0.50% at dx = 0.167 mm (+1.5% and +1.2% before the second-moment
renormalisation of the Morris sum, V4). The torque is taken in the tool frame as in V4. Full
stress is the explicit scheme's default since 2026-12-14; until then this case file selected
it (docs/model.md has the V3 comparison that decided it)."""

    def check_exponent(self, case):
        rp = case["material"]["radial_power"]
        if case["material"]["viscosity_law"] != "radial-power" or rp["exponent"] != -2.0 or rp["r1"] != case["tool"]["radius"]:
            raise ValueError("taylor-couette-variable-mu: the exact solution is for mu = mu1 (r/R1)^-2")

    def exact_u(self, r, case):
        self.check_exponent(case)
        R1, R2, W = self.geometry(case)
        u, _ = exact.taylor_couette_inverse_square_mu(r, R1, R2, W, case["material"]["radial_power"]["mu1"])
        return u

    def exact_torque(self, case):
        R1, R2, W = self.geometry(case)
        _, t = exact.taylor_couette_inverse_square_mu(np.array([R1]), R1, R2, W,
                                                      case["material"]["radial_power"]["mu1"])
        return t


class TaylorCouetteQS(TaylorCouette):
    """V4 with the quasi-static scheme: cases/verify/taylor-couette.toml with
    solver.scheme = "quasi-static"; the metrics and bounds of V4."""

    name, base = "taylor-couette-qs", "taylor-couette"
    title = "Taylor-Couette, quasi-static scheme"
    overrides = QUASI_STATIC
    notes = """Settings: V4's case file unchanged (end time 1e-6 s and its output schedule included) with
`solver.scheme = "quasi-static"` and that scheme's defaults (the central operator: Cleary's pair
form with the fourth-moment correction, `physics/central_moment.rs`; pressure stabilisation 0.5,
Morris-extrapolated wall velocity turned with the curved walls, a re-solve every 40 steps); the
file's explicit-scheme keys (gauge equation of state, XSPH, viscous form) do not apply. Without
inertia the steady state is the one solve at t = 0; each 1e-7 s output interval is one step.

u_theta is measured as for V4, on the `radial` line at the end time: 0.83% at the default
dx = 0.25 mm, 0.26% at the fine dx = 0.167 mm. The solved field is 0.31% particle-weighted
(`quasi_static/tests.rs`: 1.23% / 0.31% / 0.079% at dx = 0.5 / 0.25 / 0.125 mm, second order).
After a step a particle carries the velocity it was advected with, the first-order moving-least-
squares sample of the solved cloud (`advection.rs`), whose support next to the pin takes in the
tool particles' rigid velocity: that is the difference between the line's 0.83% and the solve's
0.31% (tests/test_verify_quasi_static.py, test_v4_sampling_after_a_step). That sample is also
the velocity the weld's particles are advected with next to the pin.

The torque is -0.30% (bound 2%), -0.13% at the fine dx (-1.21% / -0.30% / -0.076% at
0.5 / 0.25 / 0.125 mm for the solve). The central pair forces are objective: the torque is that
of the lab-frame pair forces, with no frame or arm choice. Heat = beta x tool power to 3e-6.
With the full-stress operator (the default until 2026-12-14): -0.13% and +0.024%, u_theta 0.83%
on the line; its heating missed the tool power by 1.4% here."""


class TaylorCouetteVariableMuQS(TaylorCouetteVariableMu):
    """V4b with the quasi-static scheme: cases/verify/taylor-couette-variable-mu.toml with
    solver.scheme = "quasi-static"; the metrics and bounds of V4b."""

    name, base = "taylor-couette-variable-mu-qs", "taylor-couette-variable-mu"
    title = "Taylor-Couette, mu ~ r^-2, quasi-static scheme"
    overrides = QUASI_STATIC
    notes = """Settings: V4b's case file unchanged (to 4e-6 s: 20 steps, 1 solve) with
`solver.scheme = "quasi-static"` and its defaults, as V4 with the quasi-static scheme (the file's
`solver.viscous_form` is an explicit-scheme key). The default central operator is a divergence
form, div(mu (2 D + tr D I)) with mu at each pair, so grad(mu).(grad v)^T is in it without an
extra term: u_theta 0.92% on the line (0.50% for the solved field, particle-weighted,
`quasi_static/tests.rs`; the difference is the sampling next to the pin after a step, described
under V4 with the quasi-static scheme), 0.41% at the fine dx = 0.167 mm; torque -0.54% (bound 3%),
-0.24% at the fine dx (solve: -2.04% / -0.54% / -0.14% at 0.5 / 0.25 / 0.125 mm, second order).
The full-stress operator (Morris + E, the default until 2026-12-14) gave u_theta 0.41% and torque
+0.78% (+0.50% fine; first order). With `solver.quasi_static.viscous_operator = "laplacian"`
u_theta is 34% off (docs/model.md)."""

CASES = [TaylorCouette(), TaylorCouetteQS(), TaylorCouetteVariableMu(), TaylorCouetteVariableMuQS()]
