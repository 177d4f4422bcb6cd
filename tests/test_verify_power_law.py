"""V3 of ../shared/cases/verification.md (power-law Poiseuille, n = 0.5) at a reduced size: 10
particles across the channel instead of 20, the period 0.8 mm (three kernel supports at that dx).

Bound asserted here: relative L2 < 7% at this size. The suite's bound, 2%, is for the default
resolution (20 across), where the error is 1.3%; at 10 across it is 6.1% (observed order 2.2).
Before the strain rate saw the Morris-extrapolated wall velocity, the default run was at 10.3%:
the truncated support next to the walls underestimated gamma_dot there, so mu was 20% high
within a support of the walls. n = 1.5 (with its floor gamma_dot_min = 1e-2 x the wall shear
rate, see cases_power_law.py) meets the suite's bound, 2%, already at this size (0.95%).
"""
import pytest

pytest.importorskip("stirsph._core")
from stirsph.verify import runner  # noqa: E402
from stirsph.verify.registry import by_name  # noqa: E402

REDUCED = ["particles.dx=1e-4", "domain.length=8e-4"]


def test_v3_power_law_n05_reduced(tmp_path):
    vc = by_name("power-law-poiseuille")
    _, summary, metrics = runner.run_one(vc, tmp_path / "pl", REDUCED)
    assert summary["status"] == "done"
    m = metrics["l2"]
    assert m.value < 0.07, f"V3 n = 0.5 at 10 across: L2 {m.value:.4g} (bound 0.07 at this size)"


def test_v3_power_law_n15_reduced(tmp_path):
    vc = by_name("power-law-poiseuille-n1.5")
    _, summary, metrics = runner.run_one(vc, tmp_path / "pl", REDUCED)
    assert summary["status"] == "done"
    m = metrics["l2"]
    assert m.bound == 0.02
    assert m.value < 0.02, f"V3 n = 1.5 at 10 across: L2 {m.value:.4g} (bound 0.02)"
