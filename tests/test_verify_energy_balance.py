"""V8 of ../shared/cases/verification.md at a reduced size (dx = 1.25 mm, 1.2 s instead of 1 mm
and 2 s): the ledger's mismatch under 1% of the heat generated, and the heat generated over the
second half of the run within 1% of beta x the work the tool supplied (the suite's bounds)."""
import pytest

pytest.importorskip("stirsph._core")
from stirsph.verify import runner  # noqa: E402
from stirsph.verify.registry import by_name  # noqa: E402


def test_v8_energy_balance(tmp_path):
    vc = by_name("energy-balance")
    _, summary, metrics = runner.run_one(vc, tmp_path / "eb", ["particles.dx=1.25e-3",
                                                                "solver.end_time=1.2",
                                                                "output.checkpoint_interval=1.2"])
    assert summary["status"] == "done"
    for key in ("mismatch", "heat_vs_beta_work"):
        m = metrics[key]
        assert m.bound == 0.01
        assert m.value < 0.01, f"{key}: {m.value:.4g} (bound 0.01): {m.description}"
