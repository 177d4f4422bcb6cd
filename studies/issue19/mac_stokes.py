"""The weld's flow on a staggered (MAC) grid: what an inf-sup stable discretisation's solver costs
(issue #19, the formulation that could reach its targets).

    python studies/issue19/mac_stokes.py [--cells 100 316 1000] [--tol 1e-8] [--json FILE]

Not the model: a measurement of the linear algebra a different flow discretisation would give on
the same problem, to compare with the SPH system of `bench/scaling.py`. The plate (50 x 20 mm),
the pin (radius 2.5 mm at x = 11 mm, turning at 20 rad/s and travelling at 2 mm/s) and the
viscosity field of the paper weld at t = 2 s (`bench/scaling.py`'s field, dx = 0.5 mm, log mu
interpolated linearly onto the grid, nearest value outside the particles' hull; contrast about
230) on a grid of square cells, --cells across the plate's length:

* u on the vertical faces, v on the horizontal faces, p in the cells (the MAC scheme of Harlow
  and Welch, 1965). The viscous operator is F = G^T W G, with G the discrete strain rates (e_xx,
  e_yy in the cells, e_xy at the interior nodes) and W = 2 mu h^2 (cells) and 4 mu h^2 (nodes):
  symmetric positive definite by construction. The divergence B is the transpose of the
  gradient, so the system [F B^T; B 0] is symmetric, without a stabilisation block.
* Walls: no normal flow (free slip). The pin: its rigid velocity on the faces whose centre lies
  in the disc (staircase), p = 0 in the cells inside it; one pressure cell fixes the gauge.
* The solver: GMRES(100) right-preconditioned by the block triangular [F B^T; 0 -S]^-1 with
  F^-1 one smoothed-aggregation V-cycle (PyAMG, near-null space the two translations and the
  rotation) and S = diag(h^2 / mu) (the pressure mass matrix weighted by 1/mu, the Schur
  approximation whose quality does not depend on the grid for inf-sup stable pairs with variable
  viscosity: Grinevich and Olshanskii, SISC 2009), to a relative residual of --tol from x = 0.

Prints, per grid: unknowns, nonzeros per row, iterations, setup and solve seconds and us per
unknown, and the solve's added memory. Figures: bench/RESULTS.md, "The sweeps in three levels".
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "bench"))
import scaling  # noqa: E402

L, W = 0.05, 0.02
R, XC, YC = 2.5e-3, scaling.WELD_X0, 0.01
OMEGA, TRAVEL = 20.0, 2.0e-3


def viscosity(work: str):
    """log mu of the weld at t = 2 s, as a function of points (n, 2)."""
    from scipy.interpolate import LinearNDInterpolator, NearestNDInterpolator

    z = np.load(scaling.weld_field(work))
    lin = LinearNDInterpolator(z["x"], np.log(z["mu"]))
    near = NearestNDInterpolator(z["x"], np.log(z["mu"]))

    def log_mu(p):
        v = lin(p)
        out = np.isnan(v)
        v[out] = near(p[out])
        return v

    return log_mu


def system(nx: int, log_mu):
    ny = int(round(nx * W / L))
    h = L / nx
    nu, nv, npr = (nx + 1) * ny, nx * (ny + 1), nx * ny
    iu = lambda i, j: i * ny + j  # noqa: E731  u at x = i h, y = (j + 1/2) h
    iv = lambda i, j: nu + i * (ny + 1) + j  # noqa: E731  v at x = (i + 1/2) h, y = j h
    ic = lambda i, j: i * ny + j  # noqa: E731  cell (i, j)
    nvel = nu + nv
    # Strain rates: e_xx, e_yy per cell, e_xy per interior node.
    I, J = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    I, J = I.ravel(), J.ravel()
    cells = ic(I, J)
    rows, cols, vals = [], [], []
    rows += [cells, cells]
    cols += [iu(I + 1, J), iu(I, J)]
    vals += [np.full(npr, 1 / h), np.full(npr, -1 / h)]
    exx = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(npr, nvel))
    eyy = sp.csr_matrix((np.r_[np.full(npr, 1 / h), np.full(npr, -1 / h)], (np.r_[cells, cells], np.r_[iv(I, J + 1), iv(I, J)])), shape=(npr, nvel))
    NI, NJ = np.meshgrid(np.arange(1, nx), np.arange(1, ny), indexing="ij")
    NI, NJ = NI.ravel(), NJ.ravel()
    nn = len(NI)
    k = np.arange(nn)
    exy = sp.csr_matrix((np.r_[np.full(nn, 0.5 / h), np.full(nn, -0.5 / h), np.full(nn, 0.5 / h), np.full(nn, -0.5 / h)],
                         (np.r_[k, k, k, k], np.r_[iu(NI, NJ), iu(NI, NJ - 1), iv(NI, NJ), iv(NI - 1, NJ)])), shape=(nn, nvel))
    mu_c = np.exp(log_mu(np.c_[(I + 0.5) * h, (J + 0.5) * h]))
    mu_n = np.exp(log_mu(np.c_[NI * h, NJ * h]))
    F = (exx.T @ sp.diags(2 * mu_c * h * h) @ exx + eyy.T @ sp.diags(2 * mu_c * h * h) @ eyy + exy.T @ sp.diags(4 * mu_n * h * h) @ exy).tocsr()
    B = ((exx + eyy) * (-h * h)).tocsr()  # -div, times the cell area: B^T is the gradient
    # Prescribed velocities: the walls' normal components and the pin's faces.
    xu = np.c_[np.repeat(np.arange(nx + 1), ny) * h, (np.tile(np.arange(ny), nx + 1) + 0.5) * h]
    xv = np.c_[(np.repeat(np.arange(nx), ny + 1) + 0.5) * h, np.tile(np.arange(ny + 1), nx) * h]
    fixed = np.zeros(nvel, bool)
    value = np.zeros(nvel)
    fixed[:nu] |= (xu[:, 0] == 0) | np.isclose(xu[:, 0], L)
    fixed[nu:] |= (xv[:, 1] == 0) | np.isclose(xv[:, 1], W)
    in_u = (xu[:, 0] - XC) ** 2 + (xu[:, 1] - YC) ** 2 < R * R
    in_v = (xv[:, 0] - XC) ** 2 + (xv[:, 1] - YC) ** 2 < R * R
    fixed[:nu] |= in_u
    fixed[nu:] |= in_v
    value[:nu][in_u] = TRAVEL - OMEGA * (xu[in_u, 1] - YC)
    value[nu:][in_v] = OMEGA * (xv[in_v, 0] - XC)
    xc = np.c_[(I + 0.5) * h, (J + 0.5) * h]
    pfix = (xc[:, 0] - XC) ** 2 + (xc[:, 1] - YC) ** 2 < R * R
    pfix[np.argmax(~pfix)] = True  # the gauge: the first cell outside the pin
    A = sp.bmat([[F, B.T], [B, None]]).tocsr()
    x0 = np.r_[value, np.zeros(npr)]
    b = -(A @ x0)
    fix = np.r_[fixed, pfix]
    keep = np.flatnonzero(~fix)
    A = A[keep][:, keep].tocsr()
    b = b[keep]
    nf = int((~fixed).sum())
    S = sp.diags(h * h / mu_c[~pfix])  # the 1/mu pressure mass matrix, in B and F scaling
    # Near-null space of F on the free velocities: translations in x and y, the rotation.
    free_x = np.r_[xu, xv][~fixed]
    is_u = np.r_[np.ones(nu, bool), np.zeros(nv, bool)][~fixed]
    near = np.c_[is_u.astype(float), (~is_u).astype(float), np.where(is_u, -(free_x[:, 1] - YC), free_x[:, 0] - XC) / L]
    return A, b, nf, S, near


def solve(A, b, nf, S, near, tol):
    import pyamg

    F = A[:nf][:, :nf].tocsr()
    Bt = A[:nf][:, nf:].tocsr()
    t0 = time.perf_counter()
    ml = pyamg.smoothed_aggregation_solver(F, B=near, symmetry="symmetric", strength=("symmetric", {"theta": 0.0}), max_coarse=500)
    f_inv = ml.aspreconditioner(cycle="V")
    s_inv = 1.0 / S.diagonal()
    setup = time.perf_counter() - t0
    n = A.shape[0]

    def apply(r):
        yp = -s_inv * r[nf:]
        yv = f_inv @ (r[:nf] - Bt @ yp)
        return np.r_[yv, yp]

    its = [0]

    def count(_):
        its[0] += 1

    t1 = time.perf_counter()
    x, info = spla.gmres(A, b, M=spla.LinearOperator((n, n), matvec=apply), rtol=tol, restart=100, maxiter=10, callback=count, callback_type="pr_norm")
    t_solve = time.perf_counter() - t1
    res = float(np.linalg.norm(b - A @ x) / np.linalg.norm(b))
    return its[0], setup, t_solve, res, ml


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[100, 316, 1000])
    ap.add_argument("--tol", type=float, default=1e-8)
    ap.add_argument("--json")
    ap.add_argument("--work", default=os.path.join(os.path.dirname(scaling.__file__), ".scaling"))
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    log_mu = viscosity(args.work)
    records = []
    for nx in args.cells:
        A, b, nf, S, near = system(nx, log_mu)
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        its, setup, t_solve, res, ml = solve(A, b, nf, S, near, args.tol)
        rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        n = A.shape[0]
        rec = {"cells_x": nx, "unknowns": n, "nnz_per_row": A.nnz / n, "iterations": its, "residual": res, "setup_s": setup, "solve_s": t_solve,
               "us_per_unknown": 1e6 * (setup + t_solve) / n, "amg_levels": len(ml.levels), "amg_operator_complexity": ml.operator_complexity(),
               "peak_rss_growth_KB_per_unknown": (rss1 - rss0) / n}
        records.append(rec)
        print(f"{nx:5d} cells across: {n:8d} unknowns, {rec['nnz_per_row']:.1f} nonzeros a row, {its:3d} iterations (residual {res:.1e}), "
              f"setup {setup:.2f} s, solve {t_solve:.2f} s: {rec['us_per_unknown']:.1f} us an unknown; AMG {rec['amg_levels']} levels, "
              f"operator complexity {rec['amg_operator_complexity']:.2f}", flush=True)
    if args.json:
        scaling.write_json(args.json, records)
    return 0


if __name__ == "__main__":
    sys.exit(main())
