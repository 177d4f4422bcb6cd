//! The LDL^T preconditioner's triangular sweeps over independent subtrees of the supernodal
//! elimination tree at once (issue #19: one application of the factor is 80-90% of a BiCGSTAB
//! iteration, and faer 0.24 runs the sweeps supernode after supernode, so two threads did not
//! speed them up; bench/RESULTS.md, "What bounds an iteration").
//!
//! With L D L^T = P S P^T (faer's supernodal factor, supernodes numbered children before
//! parents), the forward sweep L y = b updates, at supernode s, the rows of its pattern, which are
//! all in ancestors of s. So the sweeps of two disjoint subtrees touch disjoint columns except for the
//! rows of their common ancestors.
//!
//! * Plan (`SweepPlan::new`, a function of the symbolic factor only): the heaviest subtrees
//!   (work = the values of their supernodes) are split at their root until none holds more than
//!   1 / (2 TASKS) of the factor's work or a further split would put half the work in the
//!   top; the subtrees are dealt to TASKS tasks, heaviest first to the lightest task. The
//!   supernodes of no subtree (the top) are swept alone.
//! * Forward: the tasks sweep their subtrees at once (faer's per-supernode kernels: the unit
//!   lower triangular solve of the diagonal block and the product with the block below it). A
//!   supernode's updates of rows inside its subtree are applied at once; those of rows outside it
//!   (in the top) are kept. Then supernode s = 0, 1, ... in turn: a subtree's supernode applies
//!   its kept updates, a top supernode does its whole step. Every entry of y therefore receives
//!   the same updates in the same order as in faer's serial sweep: the result is the same to the
//!   bit, whatever the number of threads.
//! * Diagonal: y <- D^-1 y, as faer (times the reciprocal of each pivot).
//! * Backward (L^T x = y): the top's supernodes first, in reverse order (they read only the top),
//!   then the tasks at once, each over its subtrees in reverse order (they read their own columns
//!   and the top's, which are final, and write their own).
//!
//! Tested against faer's own solve, to the bit, on the weld's system (`tests.rs`).
use faer::linalg::matmul::matmul_with_conj;
use faer::linalg::triangular_solve::{solve_unit_lower_triangular_in_place_with_conj, solve_unit_upper_triangular_in_place_with_conj};
use faer::sparse::linalg::cholesky::supernodal::{SupernodalLdltRef, SymbolicSupernodalCholesky};
use faer::{Accum, Conj, Mat, MatMut, Par};
use rayon::prelude::*;

/// Number of tasks the subtrees are dealt to (fixed, so that the plan does not depend on the
/// thread count; the result does not depend on it either way).
pub const TASKS: usize = 4;

/// Which subtrees each task sweeps, and where the kept updates go.
#[derive(Clone, Debug)]
pub struct SweepPlan {
    /// Per task, the supernodes of its subtrees, ascending.
    tasks: Vec<Vec<usize>>,
    /// Per supernode: the task whose subtree holds it (None: the top).
    owner: Vec<Option<usize>>,
    /// Per supernode of a subtree: the position in its pattern of the first row outside the
    /// subtree, and the offset of its kept updates in its task's buffer.
    split: Vec<usize>,
    offset: Vec<usize>,
    /// Per task, the length of its buffer of kept updates.
    buf_len: Vec<usize>,
    /// The longest pattern of a supernode (the length of the sweeps' scratch column).
    max_pattern: usize,
    /// Fraction of the factor's values in the top (swept alone), for the record.
    pub top_fraction: f64,
}

impl SweepPlan {
    /// The plan of a supernodal factor; None when a supernode's parent is numbered before it
    /// (then faer's serial sweeps are used).
    pub fn new(sym: &SymbolicSupernodalCholesky<usize>) -> Option<SweepPlan> {
        let ns = sym.n_supernodes();
        let (begin, end) = (sym.supernode_begin(), sym.supernode_end());
        let n = sym.nrows();
        let mut sn_of = vec![0usize; n];
        for s in 0..ns {
            sn_of[begin[s]..end[s]].fill(s);
        }
        let pattern = |s: usize| sym.supernode(s).pattern();
        let parent: Vec<Option<usize>> = (0..ns).map(|s| pattern(s).first().map(|&r| sn_of[r])).collect();
        let work: Vec<f64> = (0..ns)
            .map(|s| {
                let w = end[s] - begin[s];
                (w * (w + pattern(s).len())) as f64
            })
            .collect();
        let mut sub = work.clone();
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); ns];
        for s in 0..ns {
            if let Some(p) = parent[s] {
                // A topological order (children before parents) is what the sweeps rely on.
                if p <= s {
                    return None;
                }
                sub[p] += sub[s];
                children[p].push(s);
            }
        }
        let total: f64 = work.iter().sum();
        let mut cand: Vec<usize> = (0..ns).filter(|&s| parent[s].is_none()).collect();
        let mut top_work = 0.0;
        // The heaviest candidate (lowest index on ties), split while it pays.
        while let Some((i, &s)) = cand.iter().enumerate().max_by(|a, b| sub[*a.1].total_cmp(&sub[*b.1]).then(b.1.cmp(a.1))) {
            if sub[s] <= total / (2 * TASKS) as f64 || children[s].is_empty() || top_work + work[s] > 0.5 * total {
                break;
            }
            cand.swap_remove(i);
            top_work += work[s];
            cand.extend_from_slice(&children[s]);
        }
        // Deal the subtrees, heaviest first, to the lightest task (lowest index on ties).
        cand.sort_by(|&a, &b| sub[b].total_cmp(&sub[a]).then(a.cmp(&b)));
        let mut load = [0.0f64; TASKS];
        let mut tasks: Vec<Vec<usize>> = vec![Vec::new(); TASKS];
        for &r in &cand {
            let t = (0..TASKS).min_by(|&a, &b| load[a].total_cmp(&load[b]).then(a.cmp(&b))).expect("tasks");
            load[t] += sub[r];
            let mut stack = vec![r];
            while let Some(s) = stack.pop() {
                tasks[t].push(s);
                stack.extend_from_slice(&children[s]);
            }
        }
        let mut owner = vec![None; ns];
        for (t, nodes) in tasks.iter_mut().enumerate() {
            nodes.sort_unstable();
            for &s in nodes.iter() {
                owner[s] = Some(t);
            }
        }
        // A supernode's pattern lists its ancestors ascending: those in its subtree (numbered
        // up to the subtree's root) come before those in the top (the root's ancestors).
        let (mut split, mut offset, mut buf_len) = (vec![0; ns], vec![0; ns], vec![0; TASKS]);
        for (t, nodes) in tasks.iter().enumerate() {
            for &s in nodes {
                let p = pattern(s);
                split[s] = p.partition_point(|&row| owner[sn_of[row]].is_some());
                debug_assert!(p[split[s]..].iter().all(|&row| owner[sn_of[row]].is_none()));
                offset[s] = buf_len[t];
                buf_len[t] += p.len() - split[s];
            }
        }
        let max_pattern = (0..ns).map(|s| pattern(s).len()).max().unwrap_or(0);
        Some(SweepPlan { tasks, owner, split, offset, buf_len, max_pattern, top_fraction: top_work / total.max(1.0) })
    }
}

/// A pointer to the solution vector shared by the tasks, which write disjoint columns (their own
/// subtrees') and read only their own columns and the top's.
#[derive(Clone, Copy)]
struct Shared(*mut f64, usize);
// SAFETY: see the module doc: the tasks' writes are to disjoint index sets, and no task reads an
// index another task writes during the same parallel phase.
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

impl Shared {
    /// Rows [start, start + len) as a column.
    ///
    /// # Safety
    /// No other live reference may write these rows.
    unsafe fn rows<'a>(self, start: usize, len: usize) -> MatMut<'a, f64> {
        debug_assert!(start + len <= self.1);
        MatMut::from_column_major_slice_mut(std::slice::from_raw_parts_mut(self.0.add(start), len), len, 1)
    }
    /// # Safety
    /// As `rows`.
    unsafe fn at(self, i: usize) -> *mut f64 {
        debug_assert!(i < self.1);
        self.0.add(i)
    }
}

/// Forward step of supernode s: y_s <- L_ss^-1 y_s, then tmp = L_bs y_s.
fn forward_block(f: SupernodalLdltRef<'_, usize, f64>, s: usize, y: Shared, tmp: &mut Mat<f64>, par: Par) {
    let sn = f.supernode(s);
    let l = sn.val();
    let size = l.ncols();
    let (top, bot) = l.split_at_row(size);
    // SAFETY: supernode s's columns are written by its own task (or by the serial phase) only.
    let mut ys = unsafe { y.rows(sn.start(), size) };
    solve_unit_lower_triangular_in_place_with_conj(top, Conj::No, ys.as_mut(), par);
    matmul_with_conj(tmp.as_mut().subrows_mut(0, bot.nrows()), Accum::Replace, bot, Conj::No, ys.as_ref(), Conj::No, 1.0, par);
}

/// Backward step of supernode s: y_s <- L_ss^-T (y_s - L_bs^T y_pattern).
fn backward_block(f: SupernodalLdltRef<'_, usize, f64>, s: usize, y: Shared, tmp: &mut Mat<f64>, par: Par) {
    let sn = f.supernode(s);
    let l = sn.val();
    let size = l.ncols();
    let (top, bot) = l.split_at_row(size);
    for (k, &i) in sn.pattern().iter().enumerate() {
        // SAFETY: the pattern's rows are final (the top's, or this subtree's, already swept).
        tmp[(k, 0)] = unsafe { *y.at(i) };
    }
    let mut ys = unsafe { y.rows(sn.start(), size) };
    matmul_with_conj(ys.as_mut(), Accum::Add, bot.transpose(), Conj::No, tmp.as_ref().subrows(0, bot.nrows()), Conj::No, -1.0, par);
    solve_unit_upper_triangular_in_place_with_conj(top.transpose(), Conj::No, ys.as_mut(), par);
}

/// y <- (L D L^T)^-1 y for the supernodal factor `f` (y in the factor's permuted order), by the
/// plan: the same bits as faer's `SupernodalLdltRef::solve_in_place_with_conj`.
pub fn solve_in_place(plan: &SweepPlan, f: SupernodalLdltRef<'_, usize, f64>, y: &mut Mat<f64>, par: Par) {
    let sym = f.symbolic();
    let ns = sym.n_supernodes();
    let n = sym.nrows();
    assert_eq!(y.nrows(), n);
    let max_pattern = plan.max_pattern;
    // Every access to y below goes through this pointer.
    let shared = Shared(y.as_ptr_mut(), n);
    // Forward, the subtrees at once.
    let kept: Vec<Vec<f64>> = plan
        .tasks
        .par_iter()
        .enumerate()
        .map(|(t, nodes)| {
            let mut buf = vec![0.0; plan.buf_len[t]];
            let mut tmp = Mat::<f64>::zeros(max_pattern, 1);
            for &s in nodes {
                forward_block(f, s, shared, &mut tmp, par);
                let p = f.supernode(s).pattern();
                let k = plan.split[s];
                for (idx, &i) in p[..k].iter().enumerate() {
                    // SAFETY: rows of this subtree, written by this task only.
                    unsafe { *shared.at(i) -= tmp[(idx, 0)] };
                }
                for j in 0..p.len() - k {
                    buf[plan.offset[s] + j] = tmp[(k + j, 0)];
                }
            }
            buf
        })
        .collect();
    // Forward, in supernode order: the subtrees' kept updates and the top's steps.
    let mut tmp = Mat::<f64>::zeros(max_pattern, 1);
    for s in 0..ns {
        let p = f.supernode(s).pattern();
        match plan.owner[s] {
            Some(t) => {
                let (k, o) = (plan.split[s], plan.offset[s]);
                for (j, &i) in p[k..].iter().enumerate() {
                    // SAFETY: the serial phase; no task runs.
                    unsafe { *shared.at(i) -= kept[t][o + j] };
                }
            }
            None => {
                forward_block(f, s, shared, &mut tmp, par);
                for (idx, &i) in p.iter().enumerate() {
                    // SAFETY: the serial phase.
                    unsafe { *shared.at(i) -= tmp[(idx, 0)] };
                }
            }
        }
    }
    // Diagonal.
    for s in 0..ns {
        let sn = f.supernode(s);
        let d = sn.val().diagonal().column_vector();
        for idx in 0..sn.val().ncols() {
            let d_inv = d[idx].recip();
            // SAFETY: the serial phase.
            unsafe { *shared.at(idx + sn.start()) *= d_inv };
        }
    }
    // Backward: the top, then the subtrees at once.
    for s in (0..ns).rev() {
        if plan.owner[s].is_none() {
            backward_block(f, s, shared, &mut tmp, par);
        }
    }
    plan.tasks.par_iter().for_each(|nodes| {
        let mut tmp = Mat::<f64>::zeros(max_pattern, 1);
        for &s in nodes.iter().rev() {
            backward_block(f, s, shared, &mut tmp, par);
        }
    });
}
