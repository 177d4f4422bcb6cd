"""V4 (Taylor-Couette) of ../shared/cases/verification.md with wcsph-verlet at 2/3 of the default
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
