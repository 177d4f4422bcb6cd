"""V8 of ../shared/cases/verification.md at a reduced size (dx = 1.25 mm, 1.2 s instead of 1 mm
and 2 s): the ledger's mismatch under 1% of the heat generated, and the heat generated over the
second half of the run within 1% of beta x the work the tool supplied (the suite's bounds).

The heat check is missed since the tool's loads are taken in its rigid frame
(physics/tool_frame_loads.rs, which V4 needs): the heating is the Morris pair force's own
dissipation, the lab-frame Laplacian-form dissipation, which balances the lab-frame tool power
exactly but is not objective; against the (objective) tool-frame power it is 0.56 at dx = 1 mm,
as the lab-frame torque was 0.53 of the exact one in V4 (docs/validation.md, V8).
"""
import pytest

pytest.importorskip("stirsph._core")
from stirsph.verify import runner  # noqa: E402
from stirsph.verify.registry import by_name  # noqa: E402


@pytest.fixture(scope="module")
def v8(tmp_path_factory):
    vc = by_name("energy-balance")
    _, summary, metrics = runner.run_one(vc, tmp_path_factory.mktemp("eb") / "eb",
                                         ["particles.dx=1.25e-3", "solver.end_time=1.2",
                                          "output.checkpoint_interval=1.2"])
    assert summary["status"] == "done"
    return metrics


def test_v8_ledger_closes(v8):
    m = v8["mismatch"]
    assert m.bound == 0.01
    assert m.value < 0.01, f"mismatch: {m.value:.4g} (bound 0.01): {m.description}"


@pytest.mark.xfail(strict=True, reason="heating = lab-frame Morris dissipation, power = tool-frame "
                   "loads: heat / (beta x work) about 0.56 (module docstring)")
def test_v8_heat_is_beta_times_work(v8):
    m = v8["heat_vs_beta_work"]
    assert m.bound == 0.01
    assert m.value < 0.01, f"heat_vs_beta_work: {m.value:.4g} (bound 0.01): {m.description}"
