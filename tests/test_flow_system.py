"""The quasi-static system taken apart from the run (`schemes/quasi_static/system_export.rs`,
`stirsph._core.FlowSystem`), which `bench/scaling.py` times and hands to other solvers: it must be
the system the run solves, and its scalar CSR form must be that system."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from stirsph import _core
from stirsph.case import core_json, load_case

ROOT = Path(__file__).resolve().parents[1]
WELD = ROOT / "cases" / "paper-validation.toml"
SETS = ["particles.dx=1.5e-3"]


def _csr(arrays: dict, n: int) -> sp.csr_matrix:
    return sp.csr_matrix((arrays["data"], arrays["indices"].astype(np.int64), arrays["indptr"].astype(np.int64)),
                         shape=(n, n))


def _residual(A, x, b) -> float:
    return float(np.linalg.norm(b - A @ x) / np.linalg.norm(b))


def test_the_run_solves_the_exported_system():
    """After the first solve, the exported system is the one the run solved: the run's v and
    q = p h / mu satisfy its momentum rows at the solve's tolerance, and solving it afresh gives
    the run's v and its p up to the constant the run removes (it shifts p to a zero mean; the
    gauge row delta q_a sees that shift at 1e-8)."""
    case = load_case(WELD, SETS)
    sim = _core.Simulation(core_json(case))
    fs = sim.flow_system()
    a = fs.arrays()
    n = fs.n
    w = sim.fields("workpiece")
    assert n == 3 * len(w["mu"])
    np.testing.assert_array_equal(a["mu"], w["mu"])
    h = case["particles"]["h_over_dx"] * case["particles"]["dx"]
    x = np.empty(n)
    x[0::3], x[1::3] = w["v"][:, 0], w["v"][:, 1]
    x[2::3] = w["p"] * h / w["mu"]
    A = _csr(a, n)
    r = a["rhs"] - A @ x
    momentum = np.hypot(np.linalg.norm(r[0::3]), np.linalg.norm(r[1::3]))
    assert momentum < 1e-9 * np.linalg.norm(a["rhs"])
    # A velocity off by 1% is far from solving it.
    y = x.copy()
    y[0::3] *= 1.01
    r = a["rhs"] - A @ y
    assert np.hypot(np.linalg.norm(r[0::3]), np.linalg.norm(r[1::3])) > 1e-4 * np.linalg.norm(a["rhs"])
    s = fs.solve()["x"]
    vmax = np.max(np.abs(x[0::3]))
    assert np.max(np.abs(s[0::3] - x[0::3])) <= 1e-12 * vmax
    assert np.max(np.abs(s[1::3] - x[1::3])) <= 1e-12 * vmax
    dp = (s[2::3] - x[2::3]) * w["mu"] / h
    assert np.max(np.abs(dp - dp.mean())) <= 1e-9 * np.max(np.abs(w["p"]))


def test_the_production_solve_of_an_unsolved_case():
    """`flow_system_of_case` builds the t = 0 system without solving; `solve` solves it to the
    production tolerance, checked in the scalar CSR form."""
    case = load_case(WELD, SETS)
    fs = _core.flow_system_of_case(core_json(case))
    a = fs.arrays()
    r = fs.solve()
    assert r["residual"] < 1e-9
    assert _residual(_csr(a, fs.n), r["x"], a["rhs"]) < 1e-9
    assert r["krylov_iterations"] > 0 or r["lu_factorisations"] > 0


def test_a_given_viscosity_enters_the_system():
    """With mu given, the system is that of that mu: doubling mu everywhere halves the scaled
    momentum rows' viscous part, so the solution's velocity is unchanged and q = p h / mu too
    (Stokes flow is linear in mu with q scaled by it), while the matrix entries change."""
    case = load_case(WELD, SETS)
    cj = core_json(case)
    base = _core.flow_system_of_case(cj)
    mu = base.arrays()["mu"]
    twice = _core.flow_system_of_case(cj, (2.0 * mu).tolist())
    np.testing.assert_array_equal(twice.arrays()["mu"], 2.0 * mu)
    x1, x2 = base.solve()["x"], twice.solve()["x"]
    assert np.max(np.abs(x2 - x1)) <= 1e-7 * np.max(np.abs(x1))
    with pytest.raises(ValueError, match="viscosities for"):
        _core.flow_system_of_case(cj, mu[:-1].tolist())
    with pytest.raises(ValueError, match="allowed"):
        base.solve("cholesky")


def test_the_iteration_cost_times_the_solvers_own_factor():
    """`iteration_cost` (`bench/iteration_cost.py`) factorises the system as the solver does and
    times its parts: the factor holds at least the diagonal of the n unknowns and at most the
    dense lower triangle, A's blocks hold its scalar nonzeros (at most 9 a block, at least one a
    particle), and every time is a positive median."""
    case = load_case(WELD, SETS)
    fs = _core.flow_system_of_case(core_json(case))
    a = fs.arrays()
    n = fs.n
    c = fs.iteration_cost(3)
    assert n <= c["nnz_l"] <= n * (n + 1) // 2
    assert n // 3 <= c["blocks"] and len(a["data"]) <= 9 * c["blocks"]
    for k in ("precond_s", "matvec_s", "stream_s"):
        assert 0.0 < c[k] < 10.0, (k, c[k])
    # The share of the factor the sweeps take alone, outside the subtrees swept at once, within
    # the share on their critical path (each level's heaviest task and the top), which with four
    # tasks a level is at least a quarter of the factor.
    assert 0.0 <= c["top_fraction"] <= c["span_fraction"] <= 1.0
    assert c["span_fraction"] >= 0.25 - 1e-12


def test_the_step_cost_times_the_parts_of_a_step():
    """`Simulation.step_cost` (`bench/step_cost.py`) builds the step's lists as a step does: every
    workpiece particle lists its neighbours (at least a few, within the support and the skin),
    the pairs inside the support are among them, and every time is a positive median. The heat's
    sub-step limit lies within conduction's own bound 1 / max_a d_a (stable, and a convex average
    of the neighbours), at about half of it (2.1 times on the weld at 0.5 mm, bench/RESULTS.md)."""
    case = load_case(WELD, SETS)
    sim = _core.Simulation(core_json(case))
    c = sim.step_cost(3)
    assert c["particles"] > 0
    assert 8 * c["particles"] <= c["support_pairs"] <= c["pairs"]
    for k in ("lists_s", "pair_weights_s", "heat_substep_s", "gather_s"):
        assert 0.0 < c[k] < 10.0, (k, c[k])
    assert 1.5 < c["heat_dt_gershgorin_s"] / c["heat_dt_limit_s"] < 3.0, (c["heat_dt_limit_s"], c["heat_dt_gershgorin_s"])
