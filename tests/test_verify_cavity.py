"""V7 of ../shared/cases/verification.md (lid-driven cavity, Re = 100) at a reduced size: 16
particles across instead of 50, 10 s instead of 20 s.

Bound asserted here: the largest deviation from Ghia et al. (1982) < 0.2 of the lid speed, and a
run that stays stable (the lid's corners once drew particles out of the box: its tangential
velocity faked a divergence in continuity at its ends). The suite's bound, 0.02, is for the
default resolution and is missed there (0.037 at 50 across, docs/validation.md).
"""
import pytest

pytest.importorskip("stirsph._core")
from stirsph.verify import runner  # noqa: E402
from stirsph.verify.registry import by_name  # noqa: E402

REDUCED = ["particles.dx=0.0625", "solver.end_time=10.0", "output.checkpoint_interval=10.0",
           'output.lines=[{name="vertical",start=[0.5,0.0],end=[0.5,1.0],points=101,'
           'times=["end"]},{name="horizontal",start=[0.0,0.5],end=[1.0,0.5],points=101,'
           'times=["end"]}]']


def test_v7_cavity_reduced(tmp_path):
    vc = by_name("cavity-re100")
    _, summary, metrics = runner.run_one(vc, tmp_path / "cav", REDUCED)
    assert summary["status"] == "done", summary.get("diagnosis")
    m = metrics["max_dev"]
    assert m.value < 0.2, f"V7 at 16 across: {m.value:.4g} (bound 0.2 at this size)"
