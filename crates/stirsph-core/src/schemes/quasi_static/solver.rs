//! The sparse linear solve: faer's sparse LU (fill-reducing ordering, partial pivoting).
//!
//! Reuse: the last LU factorisation is kept. The next system (same unknowns, particles moved a
//! little, viscosity changed a little) is solved by faer's BiCGSTAB right-preconditioned by the
//! stale LU, started from the last solution; it is accepted when the relative residual falls
//! below `TOL` within `MAX_IT` iterations, else the matrix is factorised afresh. A stale LU is an
//! exact inverse of a nearby matrix, so the preconditioned operator is the identity plus a
//! perturbation confined to the rows whose neighbours or viscosity changed.
use faer::dyn_stack::{self, MemBuffer, MemStack};
use faer::linalg::solvers::Solve;
use faer::matrix_free::bicgstab::{bicgstab, bicgstab_scratch, BicgParams};
use faer::matrix_free::{IdentityPrecond, LinOp, Precond};
use faer::sparse::linalg::solvers::Lu;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, MatMut, MatRef, Par};

/// Relative residual at which a solve is accepted.
pub const TOL: f64 = 1e-10;
/// Most BiCGSTAB iterations of a reused factorisation before a fresh one is made.
pub const MAX_IT: usize = 40;

/// The stale LU as a preconditioner (x <- LU^-1 x).
#[derive(Debug)]
struct LuPrecond<'a>(&'a Lu<usize, f64>, usize);

impl LinOp<f64> for LuPrecond<'_> {
    fn apply_scratch(&self, _k: usize, _par: Par) -> dyn_stack::StackReq {
        dyn_stack::StackReq::EMPTY
    }
    fn nrows(&self) -> usize {
        self.1
    }
    fn ncols(&self) -> usize {
        self.1
    }
    fn apply(&self, mut out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _par: Par, _stack: &mut MemStack) {
        out.copy_from(rhs);
        self.0.solve_in_place(out);
    }
    fn conj_apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, par: Par, stack: &mut MemStack) {
        self.apply(out, rhs, par, stack)
    }
}

impl Precond<f64> for LuPrecond<'_> {
    fn apply_in_place_scratch(&self, _k: usize, _par: Par) -> dyn_stack::StackReq {
        dyn_stack::StackReq::EMPTY
    }
    fn apply_in_place(&self, rhs: MatMut<'_, f64>, _par: Par, _stack: &mut MemStack) {
        self.0.solve_in_place(rhs);
    }
    fn conj_apply_in_place(&self, rhs: MatMut<'_, f64>, par: Par, stack: &mut MemStack) {
        self.apply_in_place(rhs, par, stack)
    }
}

#[derive(Default)]
pub struct LinearSolver {
    lu: Option<faer::sparse::linalg::solvers::Lu<usize, f64>>,
    n: usize,
    pub last_x: Vec<f64>,
    /// Counters: fresh factorisations, reused solves, Richardson iterations.
    pub factorisations: u64,
    pub reused: u64,
    pub iterations: u64,
}

fn matvec(a: &SparseColMat<usize, f64>, x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    let cp = a.symbolic().col_ptr();
    let ri = a.symbolic().row_idx();
    let val = a.val();
    for j in 0..a.ncols() {
        let xj = x[j];
        if xj == 0.0 {
            continue;
        }
        for k in cp[j]..cp[j + 1] {
            y[ri[k]] += val[k] * xj;
        }
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

impl LinearSolver {
    /// Drops the factorisation (the unknowns were reordered or their number changed).
    pub fn invalidate(&mut self) {
        self.lu = None;
    }

    /// Solves A x = b; returns x and the relative residual.
    pub fn solve(&mut self, n: usize, triplets: &[Triplet<usize, usize, f64>], b: &[f64], reuse: bool) -> Result<(Vec<f64>, f64), String> {
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, triplets).map_err(|e| format!("sparse matrix: {e:?}"))?;
        let bn = norm(b).max(f64::MIN_POSITIVE);
        let mut r = vec![0.0; n];
        if reuse && self.n == n && self.last_x.len() == n {
            if let Some(lu) = &self.lu {
                let t0 = std::time::Instant::now();
                let pre = LuPrecond(lu, n);
                let id = IdentityPrecond { dim: n };
                let mut x = Mat::from_fn(n, 1, |i, _| self.last_x[i]);
                let rhs = Mat::from_fn(n, 1, |i, _| b[i]);
                let mut params = BicgParams::default();
                params.rel_tolerance = TOL;
                params.max_iters = MAX_IT;
                let par = Par::rayon(0);
                let mut mem = MemBuffer::new(bicgstab_scratch(id, &pre, a.as_ref(), 1, par));
                let res = bicgstab(x.as_mut(), id, &pre, a.as_ref(), rhs.as_ref(), params, |_| {}, par, MemStack::new(&mut mem));
                let timing = std::env::var_os("STIRSPH_QS_TIMING").is_some();
                match res {
                    Ok(info) => {
                        self.iterations += info.iter_count as u64;
                        let x: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
                        matvec(&a, &x, &mut r);
                        r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
                        let rel = norm(&r) / bn;
                        if timing {
                            eprintln!("BiCGSTAB with the stale LU: {} iterations, residual {rel:.2e}, {:.3} s", info.iter_count, t0.elapsed().as_secs_f64());
                        }
                        if rel < 10.0 * TOL && x.iter().all(|v| v.is_finite()) {
                            self.reused += 1;
                            self.last_x = x.clone();
                            return Ok((x, rel));
                        }
                    }
                    Err(_) => {
                        self.iterations += MAX_IT as u64;
                        if timing {
                            eprintln!("BiCGSTAB with the stale LU: no convergence in {MAX_IT} iterations, {:.3} s", t0.elapsed().as_secs_f64());
                        }
                    }
                }
            }
        }
        let t0 = std::time::Instant::now();
        let sym = faer::sparse::linalg::solvers::SymbolicLu::try_new(a.symbolic()).map_err(|e| format!("sparse LU (symbolic) failed: {e:?}"))?;
        let t_sym = t0.elapsed().as_secs_f64();
        let lu = Lu::try_new_with_symbolic(sym, a.as_ref()).map_err(|e| format!("sparse LU failed: {e:?}"))?;
        if std::env::var_os("STIRSPH_QS_TIMING").is_some() {
            eprintln!("sparse LU: n = {n}, nnz = {}, {:.3} s (symbolic {t_sym:.3} s)", a.val().len(), t0.elapsed().as_secs_f64());
        }
        self.factorisations += 1;
        let mut m = Mat::from_fn(n, 1, |i, _| b[i]);
        lu.solve_in_place(m.as_mut());
        let mut x: Vec<f64> = (0..n).map(|i| m[(i, 0)]).collect();
        // One step of iterative refinement.
        matvec(&a, &x, &mut r);
        r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
        let mut m = Mat::from_fn(n, 1, |i, _| r[i]);
        lu.solve_in_place(m.as_mut());
        for i in 0..n {
            x[i] += m[(i, 0)];
        }
        matvec(&a, &x, &mut r);
        r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
        let rel = norm(&r) / bn;
        if !x.iter().all(|v| v.is_finite()) {
            return Err("the sparse LU solve gave a non-finite solution (singular system?)".into());
        }
        self.lu = Some(lu);
        self.n = n;
        self.last_x = x.clone();
        Ok((x, rel))
    }
}
