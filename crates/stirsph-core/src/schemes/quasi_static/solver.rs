//! The sparse linear solve of the quasi-static system A x = b (`assembly.rs`): the policy that
//! chooses between the iterative path and the sparse LU, and the solver's state (numerics in
//! `linear_ops.rs`; the measurements behind each choice and the variants tried are in
//! bench/RESULTS.md, "The quasi-static linear solver: measurements and variants").
//!
//! Default (`solver.quasi_static.linear_solver = "ldlt-bicgstab"`): faer's BiCGSTAB on A itself,
//! right-preconditioned by an LDL^T factorisation of a symmetric quasi-definite neighbour S of
//! A (`linear_ops.rs`), started from the last solution.
//!
//! * Scaling. With R = diag(r_a), r_a = sqrt(V_a mu_a) / h on the three unknowns of particle a,
//!   R A R^-1 is the system with every row weighted by V_a, velocities scaled by
//!   h / sqrt(V_a mu_a) and pressures by sqrt(mu_a / V_a) (A's own scalings, h^2/mu_a and h on
//!   the rows and mu_b/h on q, are not symmetric). There the Morris block is exactly symmetric
//!   and the pressure gradient is the transpose of the divergence up to the correction matrices
//!   (B_a^-1 of the workpiece support vs B_b^-1 of the full support); the E term (full stress)
//!   is not symmetric, and the pair entries of the stabilisation block -C are in the ratio
//!   mu_b / mu_a: that ratio is the same in every diagonal scaling that makes the viscous and
//!   the v-q blocks symmetric (eps h^2/mu_a Lap p carries 1/mu_a of its own row).
//! * Preconditioner. S = the symmetric part of R A R^-1, except the q-q pair entries, which take
//!   the geometric mean of the pair (the arithmetic one, (x + 1/x)/2 with x = sqrt(mu_b/mu_a)
//!   up to 30 at the soft layer of the weld, makes C indefinite: BiCGSTAB diverged there, every
//!   solve fell back to the LU). Small pair entries are dropped, those coupling the same
//!   component lumped into the diagonal; faer's supernodal LDL^T (METIS's nested dissection,
//!   `nd_ordering.rs`; its sweeps over the elimination tree's subtrees, `ldlt_sweeps.rs`) factorises S
//!   without pivoting, with fixed pivot signs and dynamic regularisation, as interior-point
//!   solvers factorise quasi-definite matrices. The preconditioner is x <- R^-1 S^-1 R x.
//! * Reuse. The ordering and symbolic factorisation (and the set of kept entries) are kept
//!   while the block pattern of A (the neighbour lists) is unchanged. With
//!   `reuse_factorisation` the LDL^T itself preconditions the next systems (a stale LDL^T needs
//!   about as many iterations as a fresh one: its error is dominated by the asymmetry, not by
//!   the motion) until it needs more than STALE_EXTRA iterations beyond the last fresh one, with
//!   the back-off of `solver_policy.rs` after a failed stale attempt.
//! * Acceptance: true relative residual ||b - A x|| / ||b|| < 10 TOL (BiCGSTAB's recurrence
//!   residual can drift from it: one restart from where it stopped when it does). The cap of a
//!   fresh LDL^T is the number of iterations that cost one LU (`lu_cost_iterations`); beyond
//!   it the fresh sparse LU solves the system (counted in `lu_fallbacks`).
//! * Cost switch, by counted work (`solver_policy.rs`): after two iterative solves in a row that
//!   fell back or cost more than an LU, the next solves go straight to the LU (`lu_direct`), in
//!   spells that double. Both paths give the solution to the same residual.
//!
//! No decision here depends on a measured time: the choice of path is a function of the systems
//! and of the counters in `LinearSolverState`, so a run repeats bit for bit, and a run restored
//! from a checkpoint (which stores that state, the kept S and the kept A) takes the same paths
//! with the same factors. (Until 2026-12-20 the cap and the switch compared measured wall times
//! of the LU and of an iteration: the machine's load chose the path; issue #15.)
//!
//! `"lu"`: faer's sparse LU (COLAMD, partial pivoting) with one step of iterative refinement;
//! with `reuse_factorisation` the last LU is kept and the next system is solved by BiCGSTAB
//! right-preconditioned by the stale LU (at most MAX_IT iterations, else a fresh LU).
//!
//! Environment (diagnostics; they print, they change nothing): `STIRSPH_QS_TIMING=1` prints the
//! time of each part of each solve; `STIRSPH_QS_COMPARE=1` also solves every system by a fresh
//! LU and prints the difference.
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::solvers::Solve;
use faer::matrix_free::bicgstab::{bicgstab, bicgstab_scratch, BicgParams};
use faer::matrix_free::{IdentityPrecond, Precond};
use faer::sparse::linalg::solvers::Lu;
use faer::sparse::SparseColMat;
use faer::Mat;
use serde::{Deserialize, Serialize};

use super::assembly::System;
use super::solver_policy::{lu_cost_iterations, LdltWork, PathSwitch, StaleBackoff, STALE_EXTRA};
use super::linear_ops::{build_s, csc_of, lu_of, transpose_positions, BlockOp, CscParts, LdltFactor, LdltParts, LuPrecond};
use crate::case::LinearSolverKind;

/// The number of tasks faer splits its parallel work into (sparse factorisations, triangular
/// solves, the Krylov method's reductions), whatever the thread count: faer's arithmetic depends
/// on this number, not on the threads that run the tasks, so a fixed number gives the same bits
/// on 1, 2 or 16 threads (issue #15). With its default (one task per thread) the 0.5 mm weld on
/// 1 and 2 threads differed from the first solve on (1.3 K at most along A-A at 9 s, window
/// torque 0.5%; bench/RESULTS.md).
pub const FAER_TASKS: usize = 4;

/// Makes faer split its work into FAER_TASKS tasks (its global setting; `Simulation::new` and
/// `restore` call it).
pub fn fix_faer_parallelism() {
    faer::set_global_parallelism(faer::Par::rayon(FAER_TASKS));
}

/// Default relative residual of the iteration (`solver.quasi_static.linear_tolerance`); a solve
/// is accepted below 10 times the tolerance.
pub const TOL: f64 = 1e-10;
/// Most BiCGSTAB iterations of a reused LU before a fresh one is made (`"lu"`).
pub const MAX_IT: usize = 40;
/// The solver with what it keeps between solves: the factorisations and the counters that its
/// decisions read (`LinearSolverState` is the part a checkpoint stores).
#[derive(Default)]
pub struct LinearSolver {
    /// `"lu"` with reuse: the last LU and the matrix it factorises.
    lu: Option<(Lu<usize, f64>, SparseColMat<usize, f64>)>,
    ldlt: Option<LdltFactor>,
    n: usize,
    pub last_x: Vec<f64>,
    /// Fresh LU factorisations (the `"lu"` method and the fallback).
    pub factorisations: u64,
    /// `"lu"`: solves by the stale LU and their BiCGSTAB iterations.
    pub reused: u64,
    pub iterations: u64,
    /// `"ldlt-bicgstab"`: accepted solves, numeric LDL^T factorisations, solves by the LDL^T of
    /// an earlier system, BiCGSTAB iterations, numeric factorisations that reused the symbolic
    /// analysis, and solves that fell back to the LU.
    pub ldlt_solves: u64,
    pub ldlt_factorisations: u64,
    pub ldlt_reused: u64,
    pub krylov_iterations: u64,
    pub symbolic_reused: u64,
    pub lu_fallbacks: u64,
    /// Most BiCGSTAB iterations of the LDL^T path (`lu_cost_iterations` when None; tests lower it).
    pub max_krylov_iterations: Option<usize>,
    /// Relative residual of the iteration (TOL when None; `flow.rs` sets the case's).
    pub tolerance: Option<f64>,
    /// Iterations of the last solve with a fresh LDL^T, and whether the next solve refactorises.
    fresh_iterations: usize,
    refactor_due: bool,
    /// Back-off of the stale LDL^T (`solver_policy.rs`).
    backoff: StaleBackoff,
    /// The switch to the LU (`solver_policy.rs`).
    switch: PathSwitch,
    /// Solves that went straight to the LU during such spells.
    pub lu_direct: u64,
}

/// Everything of a `LinearSolver` that its later solves depend on, as plain data: the counters,
/// the warm start, and the matrices of the kept factorisations (S of the LDL^T, A of a kept LU),
/// which `LinearSolver::from_state` factorises again to the same factors.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct LinearSolverState {
    pub n: usize,
    pub last_x: Vec<f64>,
    pub counters: [u64; 10],
    pub max_krylov_iterations: Option<usize>,
    pub tolerance: Option<f64>,
    pub fresh_iterations: usize,
    pub refactor_due: bool,
    pub stale_failures: u32,
    pub stale_skip: u32,
    pub slow_streak: u32,
    pub lu_spells: u32,
    pub lu_spell_left: u32,
    pub ldlt: Option<LdltParts>,
    pub lu: Option<CscParts>,
}

impl LinearSolver {
    fn tol(&self) -> f64 {
        self.tolerance.unwrap_or(TOL)
    }

    /// Drops the factorisations (the unknowns were reordered or their number changed).
    pub fn invalidate(&mut self) {
        self.lu = None;
        self.ldlt = None;
        self.refactor_due = false;
    }

    fn counters(&self) -> [u64; 10] {
        [self.factorisations, self.reused, self.iterations, self.ldlt_solves, self.ldlt_factorisations, self.ldlt_reused, self.krylov_iterations, self.symbolic_reused, self.lu_fallbacks, self.lu_direct]
    }

    /// The state a checkpoint stores.
    pub fn state(&self) -> LinearSolverState {
        LinearSolverState {
            n: self.n,
            last_x: self.last_x.clone(),
            counters: self.counters(),
            max_krylov_iterations: self.max_krylov_iterations,
            tolerance: self.tolerance,
            fresh_iterations: self.fresh_iterations,
            refactor_due: self.refactor_due,
            stale_failures: self.backoff.failures,
            stale_skip: self.backoff.skip,
            slow_streak: self.switch.slow_streak,
            lu_spells: self.switch.spells,
            lu_spell_left: self.switch.left,
            ldlt: self.ldlt.as_ref().map(LdltFactor::parts),
            lu: self.lu.as_ref().map(|(_, a)| CscParts::of(a)),
        }
    }

    /// The solver of a checkpoint's state: the kept factorisations redone from the stored
    /// matrices (the same deterministic analysis and numeric factorisation).
    pub fn from_state(s: LinearSolverState) -> Result<LinearSolver, String> {
        let c = s.counters;
        let ldlt = s.ldlt.map(LdltFactor::from_parts).transpose()?;
        let lu = match s.lu {
            Some(p) => {
                let a = p.matrix()?;
                Some((lu_of(&a)?, a))
            }
            None => None,
        };
        Ok(LinearSolver {
            lu,
            ldlt,
            n: s.n,
            last_x: s.last_x,
            factorisations: c[0],
            reused: c[1],
            iterations: c[2],
            ldlt_solves: c[3],
            ldlt_factorisations: c[4],
            ldlt_reused: c[5],
            krylov_iterations: c[6],
            symbolic_reused: c[7],
            lu_fallbacks: c[8],
            lu_direct: c[9],
            max_krylov_iterations: s.max_krylov_iterations,
            tolerance: s.tolerance,
            fresh_iterations: s.fresh_iterations,
            refactor_due: s.refactor_due,
            backoff: StaleBackoff { failures: s.stale_failures, skip: s.stale_skip },
            switch: PathSwitch { slow_streak: s.slow_streak, spells: s.lu_spells, left: s.lu_spell_left },
        })
    }

    /// Solves A x = b; returns x and the relative residual.
    pub fn solve(&mut self, sys: &System, method: LinearSolverKind, reuse: bool) -> Result<(Vec<f64>, f64), String> {
        let n = sys.n;
        let timing = std::env::var_os("STIRSPH_QS_TIMING").is_some();
        let t0 = std::time::Instant::now();
        let tpos = transpose_positions(sys);
        let lu_spell = method == LinearSolverKind::LdltBicgstab && self.switch.take_lu_solve();
        if lu_spell {
            self.lu_direct += 1;
            if timing {
                eprintln!("ldlt-bicgstab: LU spell ({} solves left)", self.switch.left);
            }
        }
        if method == LinearSolverKind::LdltBicgstab && !lu_spell {
            let res = match &tpos {
                Some(tp) => self.solve_ldlt(sys, tp, reuse, timing),
                None => Err("the block pattern is not symmetric".to_string()),
            };
            match res {
                Ok((x, rel, work)) => {
                    if std::env::var_os("STIRSPH_QS_COMPARE").is_some() {
                        self.compare_with_lu(sys, tpos.as_deref(), &x, rel, &work, t0.elapsed().as_secs_f64())?;
                    }
                    self.ldlt_solves += 1;
                    self.krylov_iterations += work.iterations as u64;
                    self.switch.note(work.cost() > lu_cost_iterations(n));
                    self.n = n;
                    self.last_x = x.clone();
                    return Ok((x, rel));
                }
                Err(e) => {
                    if timing {
                        eprintln!("ldlt-bicgstab failed ({e}) after {:.3} s: LU fallback", t0.elapsed().as_secs_f64());
                    }
                    self.lu_fallbacks += 1;
                    self.refactor_due = true;
                    self.switch.note(true);
                }
            }
        }
        if method == LinearSolverKind::Lu && reuse && self.n == n && self.last_x.len() == n {
            if let Some(x) = self.solve_stale_lu(sys, timing) {
                return Ok(x);
            }
        }
        // The fallback's LU is not kept (the next solve tries the LDL^T path again).
        let (x, rel) = self.solve_lu_fresh(sys, tpos.as_deref(), method == LinearSolverKind::Lu, true)?;
        self.n = n;
        self.last_x = x.clone();
        Ok((x, rel))
    }

    /// `"lu"` with reuse: BiCGSTAB preconditioned by the kept LU of an earlier system, from the
    /// last solution; None when it does not reach the acceptance within MAX_IT.
    fn solve_stale_lu(&mut self, sys: &System, timing: bool) -> Option<(Vec<f64>, f64)> {
        let n = sys.n;
        let (lu, _) = self.lu.as_ref()?;
        let t1 = std::time::Instant::now();
        let op = BlockOp::new(sys);
        let pre = LuPrecond(lu, n);
        let mut x = Mat::from_fn(n, 1, |i, _| self.last_x[i]);
        let (it, conv) = self.iterate_with(sys, &mut x, MAX_IT, &pre);
        self.iterations += it as u64;
        if !conv {
            if timing {
                eprintln!("BiCGSTAB with the stale LU: no convergence in {MAX_IT} iterations, {:.3} s", t1.elapsed().as_secs_f64());
            }
            return None;
        }
        let x: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
        let rel = op.rel_residual(&x, &sys.rhs);
        if timing {
            eprintln!("BiCGSTAB with the stale LU: {it} iterations, residual {rel:.2e}, {:.3} s", t1.elapsed().as_secs_f64());
        }
        if rel < 10.0 * self.tol() && x.iter().all(|v| v.is_finite()) {
            self.reused += 1;
            self.last_x = x.clone();
            return Some((x, rel));
        }
        None
    }

    /// `STIRSPH_QS_COMPARE`: the same system by a fresh LU, and the difference printed.
    fn compare_with_lu(&mut self, sys: &System, tpos: Option<&[usize]>, x: &[f64], rel: f64, work: &LdltWork, t_ldlt: f64) -> Result<(), String> {
        let n = sys.n;
        let t1 = std::time::Instant::now();
        let (xl, rel_l) = self.solve_lu_fresh(sys, tpos, false, false)?;
        let t_lu = t1.elapsed().as_secs_f64();
        let np = n / 3;
        let vmax = (0..np).map(|p| x[3 * p].hypot(x[3 * p + 1])).fold(0.0, f64::max);
        let dv = (0..np).map(|p| (x[3 * p] - xl[3 * p]).hypot(x[3 * p + 1] - xl[3 * p + 1])).fold(0.0, f64::max);
        eprintln!("COMPARE n = {n}: LU {t_lu:.3} s (residual {rel_l:.2e}); ldlt-bicgstab {t_ldlt:.3} s, {} iterations, residual {rel:.2e}; max|v - v_LU|/max|v| = {:.3e}", work.iterations, dv / vmax.max(f64::MIN_POSITIVE));
        Ok(())
    }

    /// Fresh LU with one step of iterative refinement; `keep` stores it for reuse, `count` counts
    /// it in `factorisations` (not the comparison of `STIRSPH_QS_COMPARE`).
    fn solve_lu_fresh(&mut self, sys: &System, tpos: Option<&[usize]>, keep: bool, count: bool) -> Result<(Vec<f64>, f64), String> {
        let n = sys.n;
        let b = &sys.rhs;
        let t0 = std::time::Instant::now();
        let a = csc_of(sys, tpos)?;
        let t_csc = t0.elapsed().as_secs_f64();
        let lu = lu_of(&a)?;
        let t_lu = t0.elapsed().as_secs_f64() - t_csc;
        if count {
            self.factorisations += 1;
        }
        let op = BlockOp::new(sys);
        let mut r = vec![0.0; n];
        let mut m = Mat::from_fn(n, 1, |i, _| b[i]);
        lu.solve_in_place(m.as_mut());
        let mut x: Vec<f64> = (0..n).map(|i| m[(i, 0)]).collect();
        // One step of iterative refinement.
        op.mul(&x, &mut r);
        r.iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
        let mut m = Mat::from_fn(n, 1, |i, _| r[i]);
        lu.solve_in_place(m.as_mut());
        for i in 0..n {
            x[i] += m[(i, 0)];
        }
        let rel = op.rel_residual(&x, b);
        if std::env::var_os("STIRSPH_QS_TIMING").is_some() {
            eprintln!("sparse LU: n = {n}, nnz = {}, csc {t_csc:.3} s, LU {t_lu:.3} s, total with the solves {:.3} s, residual {rel:.2e}", a.val().len(), t0.elapsed().as_secs_f64());
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err("the sparse LU solve gave a non-finite solution (singular system?)".into());
        }
        if keep {
            self.lu = Some((lu, a));
        }
        Ok((x, rel))
    }

    /// Factorises S of `sys` (the symbolic analysis reused while the block pattern is the same);
    /// returns the times of building S, the symbolic and the numeric factorisation (for
    /// `STIRSPH_QS_TIMING`), and whether the symbolic analysis was reused.
    fn factorise_s(&mut self, sys: &System, tpos: &[usize]) -> Result<([f64; 3], bool), String> {
        let t0 = std::time::Instant::now();
        let same = matches!(&self.ldlt, Some(f) if f.ptr == sys.ptr && f.cols == sys.cols);
        let s = match (&self.ldlt, same) {
            (Some(f), true) => build_s(sys, tpos, Some((f.s.symbolic().col_ptr(), f.s.symbolic().row_idx()))),
            _ => build_s(sys, tpos, None),
        };
        let t_build = t0.elapsed().as_secs_f64();
        let t1 = std::time::Instant::now();
        let r: Vec<f64> = (0..sys.n).map(|i| sys.scale[i / 3]).collect();
        if same {
            self.symbolic_reused += 1;
            let f = self.ldlt.as_mut().unwrap();
            f.s = s;
            f.r = r;
        } else {
            self.ldlt = None;
            self.ldlt = Some(LdltFactor::analyse(sys.ptr.clone(), sys.cols.clone(), s, r)?);
        }
        let t_sym = t1.elapsed().as_secs_f64();
        let t2 = std::time::Instant::now();
        if let Err(e) = self.ldlt.as_mut().unwrap().factorise() {
            self.ldlt = None;
            return Err(e);
        }
        self.ldlt_factorisations += 1;
        Ok(([t_build, t_sym, t2.elapsed().as_secs_f64()], same))
    }

    /// BiCGSTAB from `x` (updated in place) preconditioned by the current LDL^T; the number of
    /// iterations and whether it converged.
    fn iterate(&self, sys: &System, x: &mut Mat<f64>, max_it: usize) -> (usize, bool) {
        let pre = self.ldlt.as_ref().unwrap().precond();
        self.iterate_with(sys, x, max_it, &pre)
    }

    fn iterate_with<P: Precond<f64>>(&self, sys: &System, x: &mut Mat<f64>, max_it: usize, pre: &P) -> (usize, bool) {
        let n = sys.n;
        let par = faer::get_global_parallelism();
        let op = BlockOp::new(sys);
        let id = IdentityPrecond { dim: n };
        let rhs = Mat::from_fn(n, 1, |i, _| sys.rhs[i]);
        let mut params = BicgParams::default();
        params.rel_tolerance = self.tol();
        params.max_iters = max_it;
        let mut mem = MemBuffer::new(bicgstab_scratch(id, pre, &op, 1, par));
        match bicgstab(x.as_mut(), id, pre, &op, rhs.as_ref(), params, |_| {}, par, MemStack::new(&mut mem)) {
            Ok(info) => (info.iter_count, true),
            Err(_) => (max_it, false),
        }
    }

    /// The `"ldlt-bicgstab"` solve; (x, relative residual, work). With `reuse`, the last
    /// LDL^T (of an earlier system) preconditions first; it is replaced by a fresh one when it
    /// needs more than STALE_EXTRA iterations beyond the fresh one's, or does not converge
    /// within 2 STALE_EXTRA beyond (the iteration then goes on from where it stopped).
    fn solve_ldlt(&mut self, sys: &System, tpos: &[usize], reuse: bool, timing: bool) -> Result<(Vec<f64>, f64, LdltWork), String> {
        let n = sys.n;
        let t0 = std::time::Instant::now();
        let op = BlockOp::new(sys);
        let warm = self.last_x.len() == n;
        let mut x = Mat::from_fn(n, 1, |i, _| if warm { self.last_x[i] } else { 0.0 });
        let finite = |x: &Mat<f64>| (0..n).all(|i| x[(i, 0)].is_finite());
        let max_it = self.max_krylov_iterations.unwrap_or_else(|| lu_cost_iterations(n));
        let mut work = LdltWork { iterations: 0, factorisations: 0 };
        let mut stale = reuse && !self.refactor_due && matches!(&self.ldlt, Some(f) if f.r.len() == n);
        if stale && self.backoff.take_skip() {
            stale = false;
        }
        if stale {
            let x0: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
            let rel0 = op.rel_residual(&x0, &sys.rhs);
            let cap = (self.fresh_iterations + 2 * STALE_EXTRA).min(max_it);
            let (it, conv) = self.iterate(sys, &mut x, cap);
            work.iterations += it;
            let xs: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
            let rel = op.rel_residual(&xs, &sys.rhs);
            if timing {
                eprintln!("ldlt-bicgstab, last LDL^T: {it} iterations {:.3} s, residual {rel:.2e}{}", t0.elapsed().as_secs_f64(), if conv { "" } else { " (not converged: fresh LDL^T)" });
            }
            // Accepted on the true residual (BiCGSTAB may stop at its cap just above TOL).
            if rel < 10.0 * self.tol() && finite(&x) {
                self.ldlt_reused += 1;
                self.backoff.succeeded();
                if it > self.fresh_iterations + STALE_EXTRA {
                    self.refactor_due = true;
                }
                return Ok((xs, rel, work));
            }
            // Back off: the systems change faster than the kept LDL^T follows.
            self.backoff.failed();
            // Go on from where it stopped unless it went astray.
            if !finite(&x) || !(rel < rel0) {
                x = Mat::from_fn(n, 1, |i, _| x0[i]);
            }
        }
        let (t_f, sym_reused) = self.factorise_s(sys, tpos)?;
        work.factorisations += 1;
        self.refactor_due = false;
        let t3 = std::time::Instant::now();
        let (mut it, mut conv) = self.iterate(sys, &mut x, max_it);
        let mut xs: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
        let mut rel = op.rel_residual(&xs, &sys.rhs);
        // BiCGSTAB's recurrence residual can drift from the true one: when it stops "converged"
        // above the acceptance, one restart from where it stopped (within the cap).
        if conv && !(rel < 10.0 * self.tol()) && finite(&x) && it < max_it {
            let (it2, conv2) = self.iterate(sys, &mut x, max_it - it);
            it += it2;
            conv = conv2;
            xs = (0..n).map(|i| x[(i, 0)]).collect();
            rel = op.rel_residual(&xs, &sys.rhs);
        }
        work.iterations += it;
        self.fresh_iterations = it;
        if timing {
            let f = self.ldlt.as_ref().unwrap();
            eprintln!(
                "ldlt-bicgstab: n = {n}, nnz(S upper) = {}, nnz(L) = {}, build S {:.3} s, symbolic {:.3} s{}, numeric {:.3} s, BiCGSTAB {it} iterations {:.3} s, total {:.3} s, residual {rel:.2e}{}",
                f.s.val().len(),
                f.symbolic.len_val(),
                t_f[0],
                t_f[1],
                if sym_reused { " (reused)" } else { "" },
                t_f[2],
                t3.elapsed().as_secs_f64(),
                t0.elapsed().as_secs_f64(),
                if conv { "" } else { " (not converged)" }
            );
        }
        if !(rel < 10.0 * self.tol()) || !finite(&x) {
            return Err(format!("BiCGSTAB: {it} iterations, residual {rel:.2e}"));
        }
        Ok((xs, rel, work))
    }
}
