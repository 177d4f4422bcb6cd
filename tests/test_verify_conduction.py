"""V5 (a)-(d) of docs/verification.md at their default resolution (dx = 0.25 mm: the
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

# Regression bounds (issue #15), at about 3x the value measured on 2026-12-20 (the run of this
# test, runner.run_one in a Python script, metrics printed; `python -m pytest
# tests/test_verify_conduction.py -q` checks them), where that is below the suite's 1%: measured
# V5a l2_t0.05 0.146%, V5b l2_t0.01 0.229% and l2_t0.05 0.220%, V5c interface_t0.1 0.133%, V5d
# l2_t0.2 0.229%. The others (V5a l2_t0.01 0.59%, V5c l2 0.56% and 0.58%, V5d l2_t1 0.56%) are
# within 2x of the suite's bound, which is their regression bound.
REGRESSION = {("conduction-gaussian", "l2_t0.05"): 0.005,
              ("conduction-square", "l2_t0.01"): 0.007, ("conduction-square", "l2_t0.05"): 0.007,
              ("conduction-bimaterial", "interface_t0.1"): 0.005,
              ("conduction-robin", "l2_t0.2"): 0.007}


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
        bound = REGRESSION.get((name, key), m.bound)
        assert m.value < bound, f"{name} {key}: {m.value:.4g} (regression bound {bound:g})"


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
    assert abs(stored + loss) / loss < 1e-14  # measured 6.1e-16 (2026-12-20): rounding


@pytest.mark.parametrize("kernel,printed_above", [("gaussian", 0.003), ("wendland-c2", 0.015)])
def test_v5a_quasi_static_conduction_is_lattice_normalised(kernel, printed_above, tmp_path):
    """V5a through the quasi-static scheme's sub-cycled conduction (`schemes/quasi_static/heat.rs`)
    with the weld's kernels at h = 1.3 dx, at a small thermal step (cfl_thermal = 0.02, so that
    the explicit Euler sub-steps' own diffusion does not hide the operator's): the printed
    Cleary-Monaghan sum conducts with m_L k (0.9906 k for the Gaussian, 0.9627 k for Wendland C2),
    the lattice-normalised one with k. Measured 2026-12-21, relative L2 error at t = 0.05 s:
    Gaussian 0.26% normalised against 0.37% printed, Wendland C2 0.16% against 2.20%."""
    vc = by_name("conduction-gaussian")
    common = ['solver.scheme="quasi-static"', f'particles.kernel="{kernel}"', "solver.cfl_thermal=0.02"]
    errs = {}
    for form in ("lattice-normalised", "cleary-monaghan"):
        _, summary, metrics = runner.run_one(vc, tmp_path / form, common + [f'thermal.conduction="{form}"'])
        assert summary["status"] == "done"
        errs[form] = metrics["l2_t0.05"].value
    assert errs["lattice-normalised"] < 0.004, errs
    assert errs["cleary-monaghan"] > printed_above, errs
    assert errs["lattice-normalised"] < errs["cleary-monaghan"], errs
