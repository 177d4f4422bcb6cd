"""V5 (a)-(d) of ../shared/cases/verification.md at their default resolution (dx = 0.25 mm: the
thermal-only runs take a few seconds each, so no reduced size is needed; at dx = 0.5 mm the
errors are 1.2-2.4%, above the bound, as second order predicts), thermal only
(solver.flow = false), through the verification runner: each case's own metrics against the
suite's bounds (relative L2 error < 1% at every sampled time; the bimaterial interface
temperature within 1% of T1 - T2)."""
import pytest

pytest.importorskip("stirsph._core")
from stirsph.verify import runner  # noqa: E402
from stirsph.verify.registry import by_name  # noqa: E402

REDUCED: list[str] = []  # the default resolution (see the module docstring)


@pytest.mark.parametrize("name", ["conduction-gaussian", "conduction-square",
                                  "conduction-bimaterial", "conduction-robin"])
def test_v5_conduction_within_bounds(name, tmp_path):
    vc = by_name(name)
    case, summary, metrics = runner.run_one(vc, tmp_path / name, REDUCED)
    assert summary["status"] == "done"
    assert summary["dt_limit"] == "thermal"  # flow = false: the thermal limit alone
    for key, m in metrics.items():
        assert m.bound == 0.01
        assert m.value < 0.01, f"{name} {key}: {m.value:.4g} (bound 0.01): {m.description}"


def test_fixed_walls_count_the_heat_they_take_as_loss(tmp_path):
    """V5b: the heat leaving through the fixed walls is the ledger's loss, so the stored heat
    closes the balance (the energy mismatch, relative to the heat lost here, stays at rounding)."""
    import json

    vc = by_name("conduction-square")
    _, summary, _ = runner.run_one(vc, tmp_path / "sq", ["particles.dx=5e-4"])
    rows = (tmp_path / "sq" / "timeseries.csv").read_text().splitlines()
    header = rows[0].split(",")
    last = dict(zip(header, rows[-1].split(",")))
    # stored_J_per_m is the change of the stored heat since t = 0
    stored, loss = float(last["stored_J_per_m"]), float(last["loss_J_per_m"])
    c = json.loads((tmp_path / "sq" / "summary.json").read_text())
    assert c["status"] == "done"
    initial = 2780.0 * 875.0 * 1e-4 * 100.0  # stored heat of the 10 mm square at 100 C (J/m)
    assert 0.3 * initial < loss < initial
    assert abs(stored + loss) / loss < 1e-9
