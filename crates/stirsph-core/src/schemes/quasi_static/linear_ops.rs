//! The numerics of the quasi-static linear solve (`solver.rs` holds the policy that uses them):
//! A as a matrix-free block operator, its CSC for the sparse LU, the symmetric quasi-definite
//! neighbour S of the scaled system and its LDL^T, and the preconditioners built from them.
//!
//! With R = diag(r_a), r_a = sqrt(V_a mu_a) / h on the three unknowns of particle a, R A R^-1 is
//! the system with every row weighted by V_a. S = sym(R A R^-1) except the q-q pair entries,
//! which take the geometric mean of the pair; pair entries with |s_ij| < DROP_TOL
//! sqrt(|s_ii s_jj|) are dropped, those coupling the same component lumped into the diagonal.
//! The LDL^T preconditioner is x <- R^-1 S^-1 R x (the reasons for each choice, and the variants
//! tried, are in `solver.rs` and bench/RESULTS.md).
use faer::dyn_stack::{self, MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::solvers::Solve;
use faer::matrix_free::{LinOp, Precond};
use faer::sparse::linalg::cholesky::supernodal::SupernodalLdltRef;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Conj, Mat, MatMut, MatRef, Par, Side};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::assembly::{Block, System};
use super::ldlt_sweeps::{self, SweepPlan};
use super::nd_ordering::nested_dissection;

/// Pair entries of S below DROP_TOL sqrt(|s_ii s_jj|) are left out of the factorised matrix.
pub const DROP_TOL: f64 = 1e-2;
/// Dynamic regularisation of the LDL^T: a pivot of the wrong sign or below REG_EPS in magnitude
/// becomes +-REG_DELTA (S is O(1) in its scaling).
pub const REG_EPS: f64 = 1e-13;
pub const REG_DELTA: f64 = 1e-8;

/// A as a matrix-free operator (block matvec, parallel over particles).
#[derive(Debug)]
pub(super) struct BlockOp<'a> {
    n: usize,
    ptr: &'a [usize],
    cols: &'a [u32],
    blocks: &'a [[[f64; 3]; 3]],
}

impl<'a> BlockOp<'a> {
    pub(super) fn new(sys: &'a System) -> Self {
        BlockOp { n: sys.n, ptr: &sys.ptr, cols: &sys.cols, blocks: &sys.blocks }
    }

    pub(super) fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.par_chunks_mut(3).enumerate().with_min_len(64).for_each(|(a, ya)| {
            let mut s = [0.0; 3];
            for k in self.ptr[a]..self.ptr[a + 1] {
                let b = 3 * self.cols[k] as usize;
                let m = &self.blocks[k];
                for i in 0..3 {
                    s[i] += m[i][0] * x[b] + m[i][1] * x[b + 1] + m[i][2] * x[b + 2];
                }
            }
            ya.copy_from_slice(&s);
        });
    }

    pub(super) fn rel_residual(&self, x: &[f64], b: &[f64]) -> f64 {
        let mut r = vec![0.0; self.n];
        self.mul(x, &mut r);
        let rn: f64 = r.iter().zip(b).map(|(ri, bi)| (bi - ri) * (bi - ri)).sum::<f64>().sqrt();
        rn / norm(b).max(f64::MIN_POSITIVE)
    }
}

impl LinOp<f64> for BlockOp<'_> {
    fn apply_scratch(&self, _k: usize, _par: Par) -> dyn_stack::StackReq {
        dyn_stack::StackReq::EMPTY
    }
    fn nrows(&self) -> usize {
        self.n
    }
    fn ncols(&self) -> usize {
        self.n
    }
    fn apply(&self, mut out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _par: Par, _stack: &mut MemStack) {
        for j in 0..rhs.ncols() {
            let x: Vec<f64> = (0..self.n).map(|i| rhs[(i, j)]).collect();
            let mut y = vec![0.0; self.n];
            self.mul(&x, &mut y);
            for i in 0..self.n {
                out[(i, j)] = y[i];
            }
        }
    }
    fn conj_apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, par: Par, stack: &mut MemStack) {
        self.apply(out, rhs, par, stack)
    }
}

/// The stale LU as a preconditioner (x <- LU^-1 x).
#[derive(Debug)]
pub(super) struct LuPrecond<'a>(pub(super) &'a Lu<usize, f64>, pub(super) usize);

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

/// The LDL^T of S with what it was built from. S itself is kept (its upper triangle, about 6%
/// of the factor's nonzeros on the weld), so that a checkpoint can store it and a restored run
/// refactorise it to the same factor (`LdltFactor::from_parts`).
pub(super) struct LdltFactor {
    /// Block pattern of A it was built for (the key of the symbolic reuse).
    pub(super) ptr: Vec<usize>,
    pub(super) cols: Vec<u32>,
    /// S: kept pattern and values (upper triangle, CSC).
    pub(super) s: SparseColMat<usize, f64>,
    pub(super) symbolic: SymbolicCholesky<usize>,
    pub(super) values: Vec<f64>,
    /// The sweeps' schedule over the elimination tree (`ldlt_sweeps.rs`; None: faer's serial
    /// sweeps, for a simplicial factor).
    pub(super) plan: Option<SweepPlan>,
    /// r per unknown.
    pub(super) r: Vec<f64>,
}

impl LdltFactor {
    /// The symbolic analysis of S's pattern (METIS's nested dissection of the particles,
    /// `nd_ordering.rs`, or faer's AMD if METIS fails; deterministic) with the values not yet
    /// factorised.
    pub(super) fn analyse(ptr: Vec<usize>, cols: Vec<u32>, s: SparseColMat<usize, f64>, r: Vec<f64>) -> Result<LdltFactor, String> {
        let nd = nested_dissection(&ptr, &cols).filter(|(f, _)| f.len() == s.nrows());
        let ordering = match &nd {
            Some((fwd, inv)) => SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(fwd, inv, fwd.len())),
            None => SymmetricOrdering::Amd,
        };
        let symbolic = factorize_symbolic_cholesky(s.symbolic(), Side::Upper, ordering, CholeskySymbolicParams::default()).map_err(|e| format!("symbolic Cholesky: {e:?}"))?;
        let len = symbolic.len_val();
        let plan = match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(sn) => SweepPlan::new(sn),
            SymbolicCholeskyRaw::Simplicial(_) => None,
        };
        Ok(LdltFactor { ptr, cols, s, symbolic, values: vec![0.0; len], plan, r })
    }

    /// The numeric LDL^T of the current S: no pivoting, fixed pivot signs (+1 velocity, -1
    /// pressure), dynamic regularisation.
    pub(super) fn factorise(&mut self) -> Result<(), String> {
        let n = self.r.len();
        let par = faer::get_global_parallelism();
        let signs: Vec<i8> = (0..n).map(|i| if i % 3 == 2 { -1 } else { 1 }).collect();
        let reg = LdltRegularization { dynamic_regularization_signs: Some(&signs), dynamic_regularization_delta: REG_DELTA, dynamic_regularization_epsilon: REG_EPS };
        let mut mem = MemBuffer::try_new(self.symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Default::default())).map_err(|e| format!("{e:?}"))?;
        self.symbolic
            .factorize_numeric_ldlt(&mut self.values, self.s.as_ref(), Side::Upper, reg, par, MemStack::new(&mut mem), Default::default())
            .map(|_| ())
            .map_err(|e| format!("LDL^T: {e:?}"))
    }

    pub(super) fn precond(&self) -> LdltPrecond<'_> {
        LdltPrecond { f: LdltRef::new(&self.symbolic, &self.values), plan: self.plan.as_ref(), values: &self.values, r: &self.r }
    }

    /// What a checkpoint stores of it.
    pub(super) fn parts(&self) -> LdltParts {
        LdltParts { ptr: self.ptr.clone(), cols: self.cols.clone(), s: CscParts::of(&self.s), r: self.r.clone() }
    }

    /// The factor of stored parts: the same analysis and numeric factorisation of the same S.
    pub(super) fn from_parts(p: LdltParts) -> Result<LdltFactor, String> {
        let mut f = LdltFactor::analyse(p.ptr, p.cols, p.s.matrix()?, p.r)?;
        f.factorise()?;
        Ok(f)
    }
}

/// A sparse matrix in CSC as plain vectors (a checkpoint's copy of S or of A).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CscParts {
    pub n: usize,
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
    pub values: Vec<f64>,
}

impl CscParts {
    pub(super) fn of(m: &SparseColMat<usize, f64>) -> CscParts {
        CscParts { n: m.nrows(), col_ptr: m.symbolic().col_ptr().to_vec(), row_idx: m.symbolic().row_idx().to_vec(), values: m.val().to_vec() }
    }

    pub(super) fn matrix(self) -> Result<SparseColMat<usize, f64>, String> {
        let sym = SymbolicSparseColMat::new_checked(self.n, self.n, self.col_ptr, None, self.row_idx);
        if sym.row_idx().len() != self.values.len() {
            return Err("checkpointed sparse matrix: pattern and values differ in length".into());
        }
        Ok(SparseColMat::new(sym, self.values))
    }
}

/// The stored parts of an LDL^T factor (see `LdltFactor::parts`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LdltParts {
    pub ptr: Vec<usize>,
    pub cols: Vec<u32>,
    pub s: CscParts,
    pub r: Vec<f64>,
}

/// A fresh sparse LU of `a` (COLAMD ordering, partial pivoting).
pub(super) fn lu_of(a: &SparseColMat<usize, f64>) -> Result<Lu<usize, f64>, String> {
    let sym = SymbolicLu::try_new(a.symbolic()).map_err(|e| format!("sparse LU (symbolic) failed: {e:?}"))?;
    Lu::try_new_with_symbolic(sym, a.as_ref()).map_err(|e| format!("sparse LU failed: {e:?}"))
}

/// x <- R^-1 S^-1 R x, an approximate inverse of A = R^-1 (R A R^-1) R.
#[derive(Debug)]
pub(super) struct LdltPrecond<'a> {
    f: LdltRef<'a, usize, f64>,
    plan: Option<&'a SweepPlan>,
    values: &'a [f64],
    r: &'a [f64],
}

impl LdltPrecond<'_> {
    fn run(&self, mut x: MatMut<'_, f64>, par: Par, stack: &mut MemStack) {
        for j in 0..x.ncols() {
            for i in 0..x.nrows() {
                x[(i, j)] *= self.r[i];
            }
        }
        let sym = self.f.symbolic();
        match (self.plan, sym.raw(), sym.perm()) {
            // One column (BiCGSTAB's): the sweeps over the elimination tree's subtrees at once,
            // the same bits as faer's serial sweeps (`ldlt_sweeps.rs`).
            (Some(plan), SymbolicCholeskyRaw::Supernodal(sn), Some(perm)) if x.ncols() == 1 => {
                let (fwd, inv) = perm.arrays();
                let mut y = Mat::<f64>::from_fn(x.nrows(), 1, |i, _| x[(fwd[i], 0)]);
                ldlt_sweeps::solve_in_place(plan, SupernodalLdltRef::new(sn, self.values), &mut y, par);
                for i in 0..x.nrows() {
                    x[(i, 0)] = y[(inv[i], 0)];
                }
            }
            _ => self.f.solve_in_place_with_conj(Conj::No, x.as_mut(), par, stack),
        }
        for j in 0..x.ncols() {
            for i in 0..x.nrows() {
                x[(i, j)] /= self.r[i];
            }
        }
    }
}

impl LinOp<f64> for LdltPrecond<'_> {
    fn apply_scratch(&self, k: usize, par: Par) -> dyn_stack::StackReq {
        self.f.symbolic().solve_in_place_scratch::<f64>(k, par)
    }
    fn nrows(&self) -> usize {
        self.r.len()
    }
    fn ncols(&self) -> usize {
        self.r.len()
    }
    fn apply(&self, mut out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, par: Par, stack: &mut MemStack) {
        out.copy_from(rhs);
        self.run(out, par, stack);
    }
    fn conj_apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, par: Par, stack: &mut MemStack) {
        self.apply(out, rhs, par, stack)
    }
}

impl Precond<f64> for LdltPrecond<'_> {
    fn apply_in_place_scratch(&self, k: usize, par: Par) -> dyn_stack::StackReq {
        self.f.symbolic().solve_in_place_scratch::<f64>(k, par)
    }
    fn apply_in_place(&self, rhs: MatMut<'_, f64>, par: Par, stack: &mut MemStack) {
        self.run(rhs, par, stack);
    }
    fn conj_apply_in_place(&self, rhs: MatMut<'_, f64>, par: Par, stack: &mut MemStack) {
        self.apply_in_place(rhs, par, stack)
    }
}

pub(super) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Position, for every block (a, b) of A, of the block (b, a); None when the block pattern is
/// not symmetric (b a neighbour of a but not a of b).
pub(super) fn transpose_positions(sys: &System) -> Option<Vec<usize>> {
    let np = sys.ptr.len() - 1;
    let per: Vec<Option<Vec<usize>>> = (0..np)
        .into_par_iter()
        .map(|a| {
            let mut v = Vec::with_capacity(sys.ptr[a + 1] - sys.ptr[a]);
            for k in sys.ptr[a]..sys.ptr[a + 1] {
                let b = sys.cols[k] as usize;
                let row = &sys.cols[sys.ptr[b]..sys.ptr[b + 1]];
                v.push(sys.ptr[b] + row.binary_search(&(a as u32)).ok()?);
            }
            Some(v)
        })
        .collect();
    let mut out = Vec::with_capacity(sys.blocks.len());
    for v in per {
        out.extend(v?);
    }
    Some(out)
}

/// A in CSC (exact zeros left out), for the LU.
pub(super) fn to_csc(sys: &System, tpos: &[usize]) -> Result<SparseColMat<usize, f64>, String> {
    let np = sys.ptr.len() - 1;
    // Column 3b + j holds A(3a + i, 3b + j) = block (a, b)[i][j], a over the neighbours of b.
    let per: Vec<[(Vec<usize>, Vec<f64>); 3]> = (0..np)
        .into_par_iter()
        .map(|b| {
            let mut c: [(Vec<usize>, Vec<f64>); 3] = Default::default();
            for k in sys.ptr[b]..sys.ptr[b + 1] {
                let a = sys.cols[k] as usize;
                let m = &sys.blocks[tpos[k]];
                for (j, cj) in c.iter_mut().enumerate() {
                    for i in 0..3 {
                        if m[i][j] != 0.0 {
                            cj.0.push(3 * a + i);
                            cj.1.push(m[i][j]);
                        }
                    }
                }
            }
            c
        })
        .collect();
    Ok(from_columns(sys.n, per))
}

/// The kept upper triangle of S = sym(R A R^-1) in CSC (see the module doc). With `pattern`
/// (the kept pattern of an earlier S on the same block pattern) exactly that pattern is kept.
pub(super) fn build_s(sys: &System, tpos: &[usize], pattern: Option<(&[usize], &[usize])>) -> SparseColMat<usize, f64> {
    let np = sys.ptr.len() - 1;
    let r = &sys.scale;
    let diag: Vec<[f64; 3]> = (0..np)
        .into_par_iter()
        .map(|a| {
            let k = sys.ptr[a] + sys.cols[sys.ptr[a]..sys.ptr[a + 1]].binary_search(&(a as u32)).expect("diagonal block");
            let m = &sys.blocks[k];
            [m[0][0], m[1][1], m[2][2]]
        })
        .collect();
    // Whether entry (p, q) of S, value s, is kept.
    let keep = |p: usize, q: usize, s: f64| -> bool {
        if p == q {
            return true;
        }
        match pattern {
            Some((cp, ri)) => {
                let (lo, hi) = (p.min(q), p.max(q));
                ri[cp[hi]..cp[hi + 1]].binary_search(&lo).is_ok()
            }
            None => s.abs() >= DROP_TOL * (diag[p / 3][p % 3] * diag[q / 3][q % 3]).abs().sqrt(),
        }
    };
    let per: Vec<[(Vec<usize>, Vec<f64>); 3]> = (0..np)
        .into_par_iter()
        .map(|b| {
            let mut c: [(Vec<usize>, Vec<f64>); 3] = Default::default();
            let mut lump = [0.0; 3];
            let mut dpos = [usize::MAX; 3];
            for k in sys.ptr[b]..sys.ptr[b + 1] {
                let a = sys.cols[k] as usize;
                // A(3a + i, 3b + j) = block (a, b)[i][j]; A(3b + j, 3a + i) = block (b, a)[j][i].
                let (mab, mba) = if sys.central { (&iso(&sys.blocks[tpos[k]]), &iso(&sys.blocks[k])) } else { (&sys.blocks[tpos[k]], &sys.blocks[k]) };
                let (ra, rb) = (r[a], r[b]);
                for (j, cj) in c.iter_mut().enumerate() {
                    let q = 3 * b + j;
                    for i in 0..3 {
                        let p = 3 * a + i;
                        let (u, v) = (mab[i][j] * ra / rb, mba[j][i] * rb / ra);
                        // q-q pair entries: geometric mean (the exact ratio is mu_b / mu_a).
                        let s = if i == 2 && j == 2 && a != b && u * v > 0.0 { u.signum() * (u * v).sqrt() } else { 0.5 * (u + v) };
                        let kept = keep(p, q, s);
                        if kept && p <= q {
                            if p == q {
                                dpos[j] = cj.0.len();
                            }
                            cj.0.push(p);
                            cj.1.push(s);
                        } else if !kept && i == j {
                            lump[j] += s;
                        }
                    }
                }
            }
            for j in 0..3 {
                c[j].1[dpos[j]] += lump[j];
            }
            c
        })
        .collect();
    from_columns(sys.n, per)
}

/// A block with its velocity-velocity part replaced by its isotropic part (trace / 2) I, for the
/// central operator's S. Its blocks k e e^T are not diagonally dominant: dropped and lumped
/// entry by entry as the Morris blocks are, S lost its quasi-definiteness (zero pivots of the
/// LDL^T in the soft layer of the weld, 186 of 189 solves fell back to the LU on the 0.5 mm
/// weld: 347 s instead of 271 s). Tried and rejected (0.5 mm weld to 1 s, 2026-12-14): the full
/// blocks, each pair's velocity block kept or dropped whole and not lumped (S positive by
/// construction): 25-40 iterations per solve, as with the isotropic part, but 16 of 24 solves fell
/// back to the LU (not converged within the cap) against none. Scaling the isotropic part by 1/2
/// or 2 (S's velocity blocks against its pressure blocks; same run): 745 / 102 iterations but
/// 11 / 21 of 24 solves to the LU, against 1321 iterations and 1 LU fallback as kept.
fn iso(m: &Block) -> Block {
    let mut o = *m;
    let t = 0.5 * (m[0][0] + m[1][1]);
    o[0][0] = t;
    o[1][1] = t;
    o[0][1] = 0.0;
    o[1][0] = 0.0;
    o
}

/// The n x n CSC matrix of per-particle column triples (row indices, values), in column order.
fn from_columns(n: usize, per: Vec<[(Vec<usize>, Vec<f64>); 3]>) -> SparseColMat<usize, f64> {
    let mut col_ptr = Vec::with_capacity(n + 1);
    col_ptr.push(0);
    let nnz: usize = per.iter().map(|c| c.iter().map(|x| x.0.len()).sum::<usize>()).sum();
    let mut row_idx = Vec::with_capacity(nnz);
    let mut val = Vec::with_capacity(nnz);
    for c in per {
        for (r, v) in c {
            row_idx.extend(r);
            val.extend(v);
            col_ptr.push(row_idx.len());
        }
    }
    let sym = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    SparseColMat::new(sym, val)
}

/// A in CSC: through the transpose positions when the block pattern is symmetric, else from
/// triplets (exact zeros left out either way).
pub(super) fn csc_of(sys: &System, tpos: Option<&[usize]>) -> Result<SparseColMat<usize, f64>, String> {
    if let Some(tp) = tpos {
        return to_csc(sys, tp);
    }
    let mut t = Vec::with_capacity(9 * sys.blocks.len());
    for a in 0..sys.ptr.len() - 1 {
        for k in sys.ptr[a]..sys.ptr[a + 1] {
            let c = 3 * sys.cols[k] as usize;
            for i in 0..3 {
                for j in 0..3 {
                    if sys.blocks[k][i][j] != 0.0 {
                        t.push(faer::sparse::Triplet::new(3 * a + i, c + j, sys.blocks[k][i][j]));
                    }
                }
            }
        }
    }
    SparseColMat::try_new_from_triplets(sys.n, sys.n, &t).map_err(|e| format!("sparse matrix: {e:?}"))
}
