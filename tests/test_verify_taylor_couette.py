"""V4 and V4b (Taylor-Couette, uniform and r^-2 viscosity) of ../shared/cases/verification.md with wcsph-verlet at 2/3 of the default
resolution (dx = 0.375 mm, 20 particles across the gap; at 15 across the u_theta error is 1.8%),
through the verification runner.

Bounds (the suite's): u_theta relative L2 < 1%; torque within 2%. The torque bound is missed with
the scheme's default viscous form (Morris et al. 1997) and the test says so (strict xfail): that
form is a Laplacian operator whose pair force lies along v_ab, so the traction it exchanges with
the tool particles is mu grad(v).n, without the mu grad(v)^T.n half of the stress. The velocity
field is right (A r + B / r is harmonic), but the torque is that of the Laplacian stress,
(R1^2 + R2^2) / (2 R2^2) = 0.531 of the exact one. Cleary's form (pair force along x_ab, exact
angular momentum) carries the full stress and gives the torque to its lattice factor (0.86-0.93 of
the viscosity, docs/model.md).
"""
import pytest

pytest.importorskip("stirsph._core")
from stirsph.verify import runner  # noqa: E402
from stirsph.verify.registry import by_name  # noqa: E402

REDUCED = ["particles.dx=3.75e-4"]
R1, R2 = 2.5e-3, 1.0e-2


@pytest.fixture(scope="module")
def morris(tmp_path_factory):
    vc = by_name("taylor-couette")
    _, summary, metrics = runner.run_one(vc, tmp_path_factory.mktemp("tc") / "m", REDUCED)
    assert summary["status"] == "done"
    return metrics


def test_v4_u_theta_within_one_percent(morris):
    m = morris["u_theta_l2"]
    assert m.bound == 0.01
    assert m.value < 0.01, f"u_theta L2 {m.value:.4g} (bound 0.01)"


@pytest.mark.xfail(strict=True, reason="Morris viscous form: torque of the Laplacian stress, "
                   "0.53 of the exact one (see the module docstring and docs/validation.md)")
def test_v4_torque_within_two_percent(morris):
    m = morris["torque"]
    assert m.bound == 0.02
    assert m.value < 0.02, m.description


def test_v4_torque_diagnosis(morris, tmp_path):
    """The measured Morris torque is the Laplacian-stress torque (within 10% at this resolution;
    4% at the default one), and Cleary's form (run at dx = 0.5 mm: three times the steps) gives
    the full-stress torque within its lattice factor (within 15%)."""
    laplacian = (R1**2 + R2**2) / (2 * R2**2)
    ratio_morris = 1.0 - morris["torque"].value
    assert abs(ratio_morris / laplacian - 1.0) < 0.10, ratio_morris
    vc = by_name("taylor-couette")
    _, _, cleary = runner.run_one(vc, tmp_path / "c", ["particles.dx=5e-4",
                                                     'solver.viscous_form="cleary"'])
    assert cleary["torque"].value < 0.15, cleary["torque"].description


@pytest.fixture(scope="module")
def variable_mu(tmp_path_factory):
    vc = by_name("taylor-couette-variable-mu")
    run_dir = tmp_path_factory.mktemp("tcv") / "m"
    _, summary, metrics = runner.run_one(vc, run_dir, ["particles.dx=5e-4"])
    assert summary["status"] == "done"
    return run_dir, metrics


@pytest.mark.xfail(strict=True, reason="Laplacian-form viscous operator: grad(mu).(grad v)^T is "
                   "missing, u_theta follows div(mu grad v) = 0 (33% off), torque 0.6 of exact")
def test_v4b_within_bounds(variable_mu):
    """V4b at 15 particles across: the suite's bounds (u_theta L2 < 2%, torque within 3%)."""
    _, metrics = variable_mu
    assert metrics["u_theta_l2"].bound == 0.02 and metrics["torque"].bound == 0.03
    assert metrics["u_theta_l2"].value < 0.02 and metrics["torque"].value < 0.03


def test_v4b_follows_the_laplacian_form(variable_mu):
    """The diagnosis: the SPH profile is the solution of div(mu grad v) = 0 (within 4% at this
    resolution), not of the full-stress equation."""
    import numpy as np

    from stirsph.verify.base import read_line, rel_l2
    from stirsph.verify.cases_annulus import laplacian_form_u

    run_dir, _ = variable_mu
    line = read_line(run_dir, "radial")
    cols = line[max(line)]
    r, u = cols["x_m"], cols["vy_m_s"]
    inside = (r > R1 * 1.0001) & (r < R2 * 0.9999)
    err = rel_l2(u[inside], laplacian_form_u(r[inside], R1, R2, 20.0))
    assert err < 0.04, err
    assert np.all(np.isfinite(u[inside]))
