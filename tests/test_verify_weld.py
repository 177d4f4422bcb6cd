"""V9 (`stirsph verify paper-weld`): the metrics of the paper weld against the mesh reference,
checked on run folders written here from the reference itself, where every metric is known
exactly. The 9-s weld is not run in the test suite (6-12 min at the default dx); the case is
kept out of the suite run without names, and that is asserted too."""
from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from stirsph.case import load_case
from stirsph.verify import reference_weld as ref
from stirsph.verify.registry import CASES, by_name


def write_run(d, rise_factor=1.0, heat_factor=1.0, torque=ref.TORQUE_N_M_PER_M, wobble=0.0):
    """A run folder whose lines are the reference's rise times rise_factor, whose cumulative heat
    is the reference's times heat_factor (piecewise linear through the reference's times, then
    the window at the reference rate), and whose revolution means wobble by +-wobble."""
    d.mkdir(parents=True)
    for name, coord, pts in (("AA", "x_m", ref.LINE_AA_C), ("BB", "y_m", ref.LINE_BB_C)):
        s = np.linspace(min(pts), max(pts), 41)
        p = np.array(list(pts))
        T = ref.T0_C + rise_factor * (np.interp(s, p, np.array(list(pts.values()))) - ref.T0_C)
        with open(d / f"line_{name}.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["t_s", "x_m", "y_m", "T_C"])
            for si, Ti in zip(s, T):
                w.writerow([9.0, si if coord == "x_m" else 0.025, si if coord == "y_m" else 0.01, Ti])
    t = np.round(np.arange(0.0, 9.0 + 1e-9, 0.05), 10)
    times = [0.0, *ref.HEAT_J_PER_M]
    q = [0.0, *ref.HEAT_J_PER_M.values()]
    # The window [8.5, 9] s at the reference's rate: the cumulative heat is linear there.
    times.insert(-1, 8.5)
    q.insert(-1, q[-1] - 0.5 * ref.HEAT_W_PER_M)
    heat = heat_factor * np.interp(t, times, q)
    with open(d / "timeseries.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "heat_J_per_m", "torque_integral_N_m_s_per_m"])
        for ti, hi in zip(t, heat):
            w.writerow([ti, hi, torque * ti])
    with open(d / "loads_revolution.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "torque_N_m_per_m", "heat_W_per_m"])
        for i, ti in enumerate(t[7:]):
            sign = 1.0 if i % 2 else -1.0
            w.writerow([ti, torque * (1 + sign * wobble), ref.HEAT_W_PER_M])
    return d


@pytest.fixture(scope="module")
def v9():
    vc = by_name("paper-weld")
    return vc, load_case(vc.case_file, [])


def test_v9_reference_run_meets_every_bound(v9, tmp_path):
    vc, case = v9
    metrics, panels = vc.evaluate(write_run(tmp_path / "r"), case)
    assert set(metrics) == {"T_rms_AA", "T_rms_BB", "heat_window", "torque_window", "heat_to_1s",
                            "heat_to_2s", "heat_to_4s", "heat_to_9s", "torque_row_change",
                            "heat_row_change"}
    for k, m in metrics.items():
        assert m.value < 1e-9 and m.passed, (k, m.value, m.description)
    assert metrics["T_rms_AA"].bound == 0.005 and metrics["heat_to_1s"].bound == 0.02
    assert len(panels) == 3


def test_v9_metrics_measure_what_they_say(v9, tmp_path):
    """A rise 1% high everywhere is 1% RMS; heat 1.5% high everywhere passes the cumulative
    bounds (2%) but not the window's (1%); a revolution mean that alternates by +-1.5% changes by
    about 3% from row to row."""
    vc, case = v9
    metrics, _ = vc.evaluate(write_run(tmp_path / "r", rise_factor=1.01, heat_factor=1.015,
                                       torque=1.005 * ref.TORQUE_N_M_PER_M, wobble=0.015), case)
    assert math.isclose(metrics["T_rms_AA"].value, 0.01, rel_tol=1e-6)
    assert math.isclose(metrics["T_rms_BB"].value, 0.01, rel_tol=1e-6)
    assert not metrics["T_rms_AA"].passed
    assert math.isclose(metrics["heat_to_4s"].value, 0.015, rel_tol=1e-9)
    assert metrics["heat_to_1s"].passed
    assert math.isclose(metrics["heat_window"].value, 0.015, rel_tol=1e-6)
    assert not metrics["heat_window"].passed
    assert math.isclose(metrics["torque_window"].value, 0.005, rel_tol=1e-6)
    assert math.isclose(metrics["torque_row_change"].value, 0.03 / 0.985, rel_tol=1e-6)  # relative to the lower, later row
    assert not metrics["torque_row_change"].passed
    assert metrics["heat_row_change"].value == 0.0


def test_v9_runs_only_when_named():
    vc = by_name("paper-weld")
    assert vc in CASES and not vc.in_suite
    assert vc.case_file.name == "paper-validation.toml" and vc.case_file.is_file()
    assert vc.case_file_label == "cases/paper-validation.toml"
    assert all(c.in_suite for c in CASES if c is not vc)
