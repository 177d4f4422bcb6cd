"""Preconditioners tried for the quasi-static system (issue #19), on the systems of
bench/scaling.py, with PyAMG and SciPy (`pip install pyamg`):

    python studies/issue19/preconditioner_variants.py weld 1e4 simple-exact simple-amg ...
    python studies/issue19/preconditioner_variants.py weld 1e5 --export DIR   # for the HYPRE study

The system is A = [F Bt; B Cm] (velocities, pressures; `bench/scaling.py` builds it), solved by
right-preconditioned GMRES(300) to a relative residual of 1e-10 from x = 0. Variants (the block
ones are block upper triangular, [F Bt; 0 S]^-1, with S an approximation of the Schur complement
Cm - B F^-1 Bt):
* `simple-exact` / `simple-amg`: S = Cm - B diag(F)^-1 Bt (SIMPLE); F and S by sparse LU / by one
  smoothed-aggregation V-cycle each (F with 2 x 2 nodal blocks, theta 0.1; S theta 0.25);
* `diag-amg`: S = diag(Cm - B diag(F)^-1 Bt), F by AMG;
* `bfbt-exact`: S^-1 = -L^-1 (B D^-1 F D^-1 Bt) L^-1 with L = B D^-1 Bt - Cm, D = diag(F) (the
  scaled BFBT of Elman / Rudi et al. with diagonal weights, with the stabilisation only in L);
* `lsc-stab-exact` / `lsc-stab-amg`: a least-squares commutator that sees the stabilisation
  (after Elman, Howle, Shadid, Silvester and Tuminaro, SISC 2008, with the stabilisation C = -Cm
  in the outer and in the middle operator): S^-1 = -L^-1 (B D^-1 F D^-1 Bt + C) L^-1 with
  L = B D^-1 Bt + C, D = diag(F). On the smooth modes it is BFBT; on the checkerboard modes, where
  B x ~ 0 and C is the Schur complement, it is C^-1. L by sparse LU / by one V-cycle;
* `mono-bgs`: one smoothed-aggregation V-cycle of the whole system with 3 x 3 nodal blocks and
  block Gauss-Seidel smoothing (no splitting).
`--export DIR` writes A, F, Bt, -S (SIMPLE) and b as raw CSR arrays for
`studies/issue19/hypre_block_gmres.c`. Figures: bench/RESULTS.md, "The linear solve alone".
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bench"))
import scaling  # noqa: E402


def blocks(A):
    n = A.shape[0]
    m = n // 3
    vi = np.sort(np.r_[3 * np.arange(m), 3 * np.arange(m) + 1])
    pi = 3 * np.arange(m) + 2
    Av, Ap = A[vi], A[pi]
    return vi, pi, Av[:, vi].tocsr(), Av[:, pi].tocsr(), Ap[:, vi].tocsr(), Ap[:, pi].tocsr()


def amg(M, theta, nodal=False):
    import pyamg

    if nodal:
        m = M.shape[0] // 2
        return pyamg.smoothed_aggregation_solver(M.tobsr(blocksize=(2, 2)), symmetry="nonsymmetric",
                                                 B=np.kron(np.ones((m, 1)), np.eye(2)),
                                                 strength=("symmetric", {"theta": theta}),
                                                 max_coarse=300).aspreconditioner(cycle="V").matvec
    return pyamg.smoothed_aggregation_solver(M.tocsr(), symmetry="nonsymmetric", strength=("symmetric", {"theta": theta}),
                                             max_coarse=300).aspreconditioner(cycle="V").matvec


def preconditioner(A, variant: str):
    n = A.shape[0]
    if variant == "mono-bgs":
        import pyamg

        near = np.zeros((n, 3))
        for i in range(3):
            near[i::3, i] = 1.0
        ml = pyamg.smoothed_aggregation_solver(A.tobsr(blocksize=(3, 3)), symmetry="nonsymmetric", B=near,
                                               strength=("symmetric", {"theta": 0.1}), max_coarse=300,
                                               presmoother=("block_gauss_seidel", {}),
                                               postsmoother=("block_gauss_seidel", {}))
        return ml.aspreconditioner().matvec
    vi, pi, F, Bt, B, Cm = blocks(A)
    Di = sp.diags(1.0 / F.diagonal())
    L = (B @ Di @ Bt - Cm).tocsc()  # -S of SIMPLE
    exact = variant.endswith("-exact")
    f_inv = spla.splu(F.tocsc()).solve if exact else amg(F, 0.1, nodal=True)
    if variant == "diag-amg":
        d = L.diagonal()

        def s_inv(r):
            return -r / d
    elif variant in ("simple-exact", "simple-amg"):
        l_inv = spla.splu(L).solve if exact else amg(L, 0.25)

        def s_inv(r):
            return -l_inv(r)
    elif variant in ("lsc-stab-exact", "lsc-stab-amg"):
        l_inv = spla.splu(L).solve if exact else amg(L, 0.25)
        mid = (B @ Di @ F @ Di @ Bt - Cm).tocsr()

        def s_inv(r):
            return -l_inv(mid @ l_inv(r))
    elif variant == "bfbt-exact":
        l_inv = spla.splu(L).solve

        def s_inv(r):
            return -l_inv(B @ (Di @ (F @ (Di @ (Bt @ l_inv(r))))))
    else:
        raise SystemExit(f"unknown variant {variant!r}")

    def apply(r):
        yp = s_inv(r[pi])
        y = np.empty(n)
        y[vi] = f_inv(r[vi] - Bt @ yp)
        y[pi] = yp
        return y

    return apply


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("system", choices=["weld", "taylor-couette"])
    ap.add_argument("unknowns", type=float)
    ap.add_argument("variants", nargs="*")
    ap.add_argument("--export", help="write the blocks for hypre_block_gmres.c to this folder")
    ap.add_argument("--work", default=os.path.join(os.path.dirname(scaling.__file__), ".scaling"))
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    fs, dx, what = scaling.build(args.system, args.unknowns, args.work)
    a = fs.arrays()
    n = fs.n
    A = sp.csr_matrix((a["data"], a["indices"].astype(np.int64), a["indptr"].astype(np.int64)), shape=(n, n))
    b = a["rhs"]
    print(f"{what}: dx = {dx:.3e} m, {n} unknowns, {A.nnz / n:.1f} nonzeros per row")
    if args.export:
        os.makedirs(args.export, exist_ok=True)
        vi, pi, F, Bt, B, Cm = blocks(A)
        S = (Cm - B @ sp.diags(1.0 / F.diagonal()) @ Bt).tocsr()
        for name, M in [("A", A), ("F", F), ("Bt", Bt), ("S", (-S).tocsr())]:
            M.sort_indices()
            M.indptr.astype(np.int32).tofile(os.path.join(args.export, f"{name}_indptr.bin"))
            M.indices.astype(np.int32).tofile(os.path.join(args.export, f"{name}_indices.bin"))
            M.data.tofile(os.path.join(args.export, f"{name}_data.bin"))
        b.tofile(os.path.join(args.export, "rhs.bin"))
        print(f"exported to {args.export}")
    for v in args.variants:
        t0 = time.perf_counter()
        apply = preconditioner(A, v)
        t1 = time.perf_counter()
        its = [0]

        def count(_):
            its[0] += 1

        x, _ = spla.gmres(A, b, M=spla.LinearOperator((n, n), matvec=apply), rtol=1e-10, restart=300, maxiter=3,
                          callback=count, callback_type="pr_norm")
        res = np.linalg.norm(b - A @ x) / np.linalg.norm(b)
        print(f"{v:14s} iterations {its[0]:5d}  residual {res:.1e}  setup {t1 - t0:.2f} s  solve {time.perf_counter() - t1:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
