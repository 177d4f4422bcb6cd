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
    notes = """Settings: those of V1-V3 (gauge equation of state, no XSPH, the default Morris viscous form
with the extrapolated wall velocity, cubic spline, h = 1.3 dx); rho = 1000 kg/m3 (the steady
state does not depend on it; Re = 3.8e-6), 30 particles across the gap on concentric rings.

**The torque bound is missed, by design of the default viscous form.** u_theta is within 0.22%,
but the torque is 0.509 of the exact one. The Morris form is a Laplacian operator: its pair force
lies along v_ab, so the traction the tool particles exchange with the fluid is mu grad(v).n,
without the mu grad(v)^T.n half of the stress. For Taylor-Couette flow the velocity
A r + B / r is harmonic, so the profile is right whatever the split, but the wall traction of
the Laplacian stress is mu (du/dr) instead of mu (du/dr - u/r): its torque is
(R1^2 + R2^2) / (2 R2^2) = 0.531 of the exact one. Measured: 0.509 at dx = 0.25 mm, 0.518 at
dx = 0.167 mm (the fine run), approaching 0.531. It is not the boundary extrapolation, the
rings or the kernel: with `solver.viscous_form = "cleary"` (pair force along x_ab, exact
angular momentum, the full stress) the same run gives u_theta within 0.32% and the torque at
0.898 of the exact one, the lattice factor of Cleary's fourth-moment form (0.86-0.93 of the
viscosity, docs/model.md). Neither form meets 2%: that needs a full-stress operator with a
second-moment-accurate normalisation (e.g. the stress form sum m_b (tau_a/rho_a^2 +
tau_b/rho_b^2) . grad W with a corrected gradient), not in this version. The quasi-static
scheme's solve meets both bounds (`taylor-couette-qs`)."""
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
    notes = """Settings: as V4 (Morris viscous form, extrapolated wall velocity, gauge equation of
state, no XSPH), mu(r) = mu1 (r/R1)^-2 by the `radial-power` law (`[material.radial_power]`), run to 4e-6 s.

This case tells a Laplacian-form viscous operator from a full-stress one: where mu varies,
div(mu (grad v + grad v^T)) has the term grad(mu).(grad v)^T, which both of the scheme's
forms (Morris, Cleary) leave out (docs/model.md). **Both bounds are missed, by design of the
operator**: the Morris sum tends to div(mu grad v), whose azimuthal component for
mu ~ r^-2 gives u'' - u'/r - u/r^2 = 0, i.e. u = C1 r^(1+sqrt 2) + C2 r^(1-sqrt 2), not the
exact W r ln(R2/r)/ln(R2/R1). The SPH profile follows that Laplacian-form solution (0.47%
from it at the default 30 particles across, 2.4% at 15 across, against 32% from the exact one;
tests/test_verify_taylor_couette.py),
and the torque carries the Laplacian-stress error of V4 besides. Meeting V4b needs a
full-stress viscous operator; the quasi-static scheme has one (`taylor-couette-variable-mu-qs`)."""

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
`solver.scheme = "quasi-static"` and that scheme's defaults (full-stress operator, pressure
stabilisation 0.5, Morris-extrapolated wall velocity, a re-solve every 5 steps); the file's
explicit-scheme keys (gauge equation of state, XSPH) do not apply. Without inertia the steady
state is the one solve at t = 0. The step is bound by advection (0.2 h / |v|max = 1.3 ms), so
each 1e-7 s output interval is one step: 10 steps, 2 solves, 1 LU; the particles move 2e-4 dx.

u_theta is measured as for V4, on the `radial` line at the end time: 0.90% at the default
dx = 0.25 mm, close to the 1% bound. The solved field is better: 0.31% on the same line at
t = 0 (0.30% particle-weighted, `quasi_static/tests.rs`). After a step a particle carries the
velocity it was advected with, the first-order moving-least-squares sample of the solved cloud
(`advection.rs`), whose support next to the pin takes in the tool particles' rigid velocity:
at the first sample (r = 2.75 mm) the error grows from -0.44% to -1.8% of W R1, while away from
the pin (r > R1 + 3 dx) the line error is 0.26-0.27% either way. At dx = 0.375 mm the line
gives 0.90% for the solved field and 2.3% after a step, so the test suite runs this entry at
the default dx with two steps (tests/test_verify_quasi_static.py). That sample is also the
velocity the weld's particles are advected with next to the pin.

The torque is +0.18% (bound 2%). The fine run (dx = 0.167 mm) gives +0.35%, docs/model.md
+0.40% at 0.125 mm: the torque error is small but does not fall with dx, so the fine run's
"does better" check fails while both runs are more than five times inside the bound. (The
torque moves 0.85% per 0.01 mm of R1, verification.md; +0.4% is what an effective wall 0.005 mm
outside R1 would give. Where the offset comes from was not isolated.)"""


class TaylorCouetteVariableMuQS(TaylorCouetteVariableMu):
    """V4b with the quasi-static scheme: cases/verify/taylor-couette-variable-mu.toml with
    solver.scheme = "quasi-static"; the metrics and bounds of V4b."""

    name, base = "taylor-couette-variable-mu-qs", "taylor-couette-variable-mu"
    title = "Taylor-Couette, mu ~ r^-2, quasi-static scheme"
    overrides = QUASI_STATIC
    notes = """Settings: V4b's case file unchanged (to 4e-6 s: 20 steps, 4 solves, 1 LU) with
`solver.scheme = "quasi-static"` and its defaults, as V4 with the quasi-static scheme. Its default
full-stress operator carries grad(mu).(grad v)^T, which both explicit forms leave out, so this
entry meets the bounds the explicit one misses: u_theta 0.56% on the line (the solved field
0.067% particle-weighted, `quasi_static/tests.rs`; the difference is the sampling next to the
pin after a step, described under V4 with the quasi-static scheme), torque +1.5% (bound 3%),
+1.2% at the fine dx = 0.167 mm. With `solver.quasi_static.viscous_operator = "laplacian"`
u_theta is 34% off (docs/model.md)."""


CASES = [TaylorCouette(), TaylorCouetteQS(), TaylorCouetteVariableMu(), TaylorCouetteVariableMuQS()]
