"""V3: steady plane Poiseuille flow of a power-law fluid (strain-rate dependent viscosity), with
n = 0.5 (the case file) and n = 1.5 (the same file with K and the cap changed), against
u(y) = n/(n+1) (G/K)^(1/n) (H^((n+1)/n) - |y - H|^((n+1)/n)).

Metric: relative L2 error of u over the interior points of the ``profile`` line at the end time
(2 s; the 1 s profile is drawn too, as the steady-state check); bound 2%.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import exact
from .base import CASES_DIR, Curve, Metric, Panel, VerifyCase, read_line, rel_l2

BOUND = 0.02
H, G, UMAX = 5.0e-4, 0.2, 2.5e-5


def overrides_for(n: float) -> tuple[str, ...]:
    """K for u_max = 2.5e-5 m/s and the cap 1e3 x the wall viscosity; for a shear-thickening
    law (n > 1) also the floor gamma_dot_min = 1e-2 x the wall shear rate, i.e. mu >= 0.1 x
    (n = 1.5) its wall value, which changes the exact profile only where |y| < 1e-3 H."""
    K = float(exact.power_law_K_for_umax(UMAX, H, G, n))
    gamma_wall = (G * H / K) ** (1.0 / n)
    mu_wall = G * H / gamma_wall
    out = (f"material.power_law.n={n!r}", f"material.power_law.K={K!r}",
           f"material.power_law.mu_max={1e3 * mu_wall!r}")
    if n > 1:
        out += (f"material.power_law.gamma_dot_min={1e-2 * gamma_wall!r}",)
    return out


class PowerLaw(VerifyCase):
    label, title = "V3", "Power-law Poiseuille"
    notes = """Settings: those of V1 and V2 (gauge equation of state, no XSPH, the explicit scheme's default
full-stress viscous form, i.e. Morris with the harmonic-mean viscosity plus
grad(mu).(grad v)^T, with the extrapolated wall velocity) at 20 particles across; mu capped at
1e3 x its wall value, gamma_dot floored at 1e-9 1/s.

n = 0.5 passes: 1.66%, and 0.19% at the fine dx = 25 um (observed order 3.1). With the Morris
form alone (`solver.viscous_form = "morris"`, the default until 2026-12-14) it is 1.38% and
0.53% (order 1.4), and 6.1% at 10 across, where full stress gives 14.0% (docs/model.md). The
strain rate that sets mu sees the Morris-extrapolated wall velocity; before (raw wall velocity
0 in the velocity gradient) the truncated support next to the walls underestimated gamma_dot
there, mu was 20% high within a support of the walls and the Morris error was 10.3%.

n = 1.5 needs a floor on the viscosity. The fluid starts at rest, where a shear-thickening law
gives mu = K gamma_min^0.5: with gamma_dot_min = 1e-9 1/s that is 1e-4 of the wall viscosity,
and the start-up is almost inviscid. The model's reference viscosity for the sound speed is
evaluated at the same zero strain rate, so the body-force velocity estimate is 0.19 m/s and
c_eff = 1.9 m/s (the run is bound by that acoustic limit: 470k steps to 4 s at 20 across), and
after 2-4 s the velocity is noise of a few 1e-6 m/s about a near-zero mean instead of the
2.5e-5 m/s profile: L2 error 1.02. Measured at 10 across with the floor gamma_dot_min = c x the
wall shear rate: mu floor 1e-3 x wall (c = 1e-6): L2 0.56; mu floor 0.1 x wall (c = 1e-2):
0.95%, in 1181 steps. **The case therefore runs with gamma_dot_min = 1e-2 x the wall shear rate**
(it changes the exact profile only where |y| < 1e-3 H, by less than 1e-9 of u_max), the
counterpart of the cap verification.md prescribes for n = 0.5; without such a floor the
explicit scheme does not get the shear-thickening start-up from rest (why an undamped,
near-inviscid start does not settle was not isolated: acoustic and particle noise with no
viscosity to damp them is the candidate).

n = 1.5 passes: 0.14%, and 0.065% at dx = 25 um. With the Morris form alone it missed the
fine-run check: 0.24% at the default dx and 0.35% at 25 um (the profiles at 1 s and 2 s agree to
0.04%; the fine run's flow rate was 0.35% low), and 0.20% / 0.29% without the second-moment
renormalisation of the Morris sum (`physics/laplacian_moment.rs`), so not caused by it. E =
grad(mu).(grad v)^T vanishes analytically in this plane shear flow; what else changes with the
full-stress form is the strain rate that sets mu, taken with the corrected velocity gradient
(exact for linear fields at the one-sided supports next to the walls) instead of the plain one,
the likely cause (not isolated)."""
    order_metric = "l2"
    fine_factors = (2.0,)

    def __init__(self, n: float, name: str):
        self.n, self.name = n, name
        self.title = f"Power-law Poiseuille, n = {n:g}"
        self.overrides = () if n == 0.5 else overrides_for(n)

    @property
    def case_file(self) -> Path:
        return CASES_DIR / "power-law-poiseuille.toml"

    def evaluate(self, run_dir: Path, case: dict):
        p, d = case["material"]["power_law"], case["domain"]
        G_ = d["body_force_x"] * case["material"]["density"]
        H_ = 0.5 * d["width"]
        line = read_line(run_dir, "profile")
        t_end = max(line)
        curves, metrics = [], {}
        for t, cols in line.items():
            y, u = cols["y_m"], cols["vx_m_s"]
            inside = (y > 1e-12 * H_) & (y < 2 * H_ * (1 - 1e-12))
            ue = exact.power_law_poiseuille(y - H_, H_, G_, p["K"], p["n"])
            curves.append(Curve(f"t = {t:g} s", y * 1e3, u, ue))
            if t == t_end:
                metrics["l2"] = Metric(rel_l2(u[inside], ue[inside]), BOUND,
                                       f"relative L2 error of u at t = {t:g} s (n = {p['n']:g})")
        return metrics, [Panel(self.title, "y (mm)", "u (m/s)", curves)]


CASES = [PowerLaw(0.5, "power-law-poiseuille"), PowerLaw(1.5, "power-law-poiseuille-n1.5")]
