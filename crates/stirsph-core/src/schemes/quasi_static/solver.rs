//! The sparse linear solve: faer's sparse LU (fill-reducing ordering, partial pivoting).
//!
//! Reuse: the last LU factorisation is kept. The next system (same unknowns, particles moved a
//! little, viscosity changed a little) is first solved by preconditioned Richardson iteration
//! x <- x + LU_old^-1 (b - A x), started from the last solution; the iteration is accepted when
//! the relative residual falls below `tol` and abandoned (fresh factorisation) when it converges
//! slower than a factor `STALL` per iteration or takes more than `MAX_IT` iterations.
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::Mat;

/// Relative residual at which a solve is accepted.
pub const TOL: f64 = 1e-10;
const MAX_IT: usize = 30;
const STALL: f64 = 0.5;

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
                let mut x = self.last_x.clone();
                let mut prev = f64::INFINITY;
                for _ in 0..MAX_IT {
                    matvec(&a, &x, &mut r);
                    r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
                    let rel = norm(&r) / bn;
                    if rel < TOL {
                        self.reused += 1;
                        self.last_x = x.clone();
                        return Ok((x, rel));
                    }
                    if rel > STALL * prev {
                        break;
                    }
                    prev = rel;
                    let mut m = Mat::from_fn(n, 1, |i, _| r[i]);
                    lu.solve_in_place(m.as_mut());
                    for i in 0..n {
                        x[i] += m[(i, 0)];
                    }
                    self.iterations += 1;
                }
            }
        }
        let t0 = std::time::Instant::now();
        let lu = a.sp_lu().map_err(|e| format!("sparse LU failed: {e:?}"))?;
        if std::env::var_os("STIRSPH_QS_TIMING").is_some() {
            eprintln!("sparse LU: n = {n}, nnz = {}, {:.3} s", a.val().len(), t0.elapsed().as_secs_f64());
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
