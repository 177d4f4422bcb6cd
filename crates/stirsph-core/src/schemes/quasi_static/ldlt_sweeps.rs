//! The LDL^T preconditioner's triangular sweeps over independent subtrees of the supernodal
//! elimination tree at once, level by level (issue #19: one application of the factor is 80-90% of
//! a BiCGSTAB iteration, and faer 0.24 runs the sweeps supernode after supernode, so two threads
//! did not speed them up; bench/RESULTS.md, "What bounds an iteration").
//!
//! With L D L^T = P S P^T (faer's supernodal factor, supernodes numbered children before
//! parents), the forward sweep L y = b updates, at supernode s, the rows of its pattern, which are
//! all in ancestors of s. So the sweeps of two disjoint subtrees touch disjoint columns except for
//! the rows of their common ancestors.
//!
//! * Plan (`SweepPlan::new`, a function of the symbolic factor only). Level 0: the heaviest
//!   subtrees of the elimination tree (work = the values of their supernodes) are split at their
//!   root until none holds more than 1 / (2 TASKS) of the work or a further split would put half
//!   the work above them; the subtrees are dealt to TASKS tasks, heaviest first to the lightest
//!   task. The supernodes of no subtree (the top) form a smaller forest, which level 1 splits and
//!   deals in the same way, and so on for LEVELS levels; what is left after the last level is
//!   swept alone.
//! * The levels nest: a supernode's ancestors are of its level or higher, so the rows of its
//!   pattern (ascending) fall into consecutive segments by level, and the rows of one level lie in
//!   one subtree of that level.
//! * Forward, level k = 0, 1, ... in turn, the tasks of the level at once. A task goes through,
//!   ascending, its own supernodes and the lower levels' supernodes with rows in its subtrees. Its
//!   own supernode s makes its step (faer's per-supernode kernels: the unit lower triangular solve
//!   of the diagonal block and the product with the block below it), applies the updates of the
//!   rows of its level at once and keeps those of higher levels; a lower supernode applies the
//!   updates it kept for this level's rows. Then the top alone, s = 0, 1, ...: a top supernode does
//!   its whole step, another applies what it kept for the top. Every entry of y therefore receives
//!   the same updates in the same order as in faer's serial sweep: the result is the same to the
//!   bit, whatever the number of threads.
//! * Diagonal: y <- D^-1 y, as faer (times the reciprocal of each pivot).
//! * Backward (L^T x = y): the top's supernodes first, in reverse order (they read only the top),
//!   then the levels from the highest down, the tasks of a level at once, each over its own
//!   supernodes in reverse order (they read their own columns and those of higher levels, which
//!   are final, and write their own).
//!
//! Tested against faer's own solve, to the bit, on the weld's system (`tests.rs`).
use faer::linalg::matmul::matmul_with_conj;
use faer::linalg::triangular_solve::{solve_unit_lower_triangular_in_place_with_conj, solve_unit_upper_triangular_in_place_with_conj};
use faer::sparse::linalg::cholesky::supernodal::{SupernodalLdltRef, SymbolicSupernodalCholesky};
use faer::{Accum, Conj, Mat, MatMut, Par};
use rayon::prelude::*;

/// Number of tasks the subtrees of a level are dealt to (fixed, so that the plan does not depend
/// on the thread count; the result does not depend on it either way).
pub const TASKS: usize = 4;
/// Number of levels of subtrees swept in parallel before the top is swept alone.
pub const LEVELS: usize = 3;

/// Which supernodes each task of each level goes through, and where the kept updates go.
#[derive(Clone, Debug)]
pub struct SweepPlan {
    /// Per level, per task: the supernodes it goes through (its own and the lower levels' with
    /// rows in its subtrees), ascending.
    tasks: Vec<Vec<Vec<usize>>>,
    /// Per level, per task: its own supernodes, ascending (the backward sweep's).
    own: Vec<Vec<Vec<usize>>>,
    /// Per supernode: its level (LEVELS for the top) and its task in that level.
    level: Vec<usize>,
    task: Vec<usize>,
    /// Per supernode s and level k >= level[s]: the position in s's pattern of its first row of
    /// level k + 1 or higher (`cut[s * (LEVELS + 1) + k]`; the pattern's length at the top).
    cut: Vec<usize>,
    /// Per supernode below the top: the offset of its kept updates (the rows of its pattern from
    /// `cut` of its own level on) in its task's buffer.
    offset: Vec<usize>,
    /// Per level, per task: the length of its buffer of kept updates.
    buf_len: Vec<Vec<usize>>,
    /// The longest pattern of a supernode (the length of the sweeps' scratch column).
    max_pattern: usize,
    /// Fraction of the factor's values in the top (swept alone), for the record.
    pub top_fraction: f64,
    /// Fraction of the factor's values in each level's subtrees (then the top's).
    pub level_fraction: Vec<f64>,
    /// Fraction of the factor's values on the critical path with TASKS threads: each level's
    /// heaviest task, and the top.
    pub span_fraction: f64,
}

/// Splits a forest (`roots`, `children`, subtree work `sub`, own work `work`) into subtrees dealt
/// to TASKS tasks; returns the tasks' subtree roots (the supernodes split off above them are left
/// to the next level).
fn split_forest(mut cand: Vec<usize>, children: &[Vec<usize>], sub: &[f64], work: &[f64]) -> Vec<Vec<usize>> {
    let total = cand.iter().fold(0.0, |acc, &s| acc + sub[s]);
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
    let mut roots: Vec<Vec<usize>> = vec![Vec::new(); TASKS];
    for &r in &cand {
        let t = (0..TASKS).min_by(|&a, &b| load[a].total_cmp(&load[b]).then(a.cmp(&b))).expect("tasks");
        load[t] += sub[r];
        roots[t].push(r);
    }
    roots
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
        let total: f64 = work.iter().sum();
        // A topological order (children before parents) is what the sweeps rely on.
        if parent.iter().enumerate().any(|(s, p)| p.is_some_and(|p| p <= s)) {
            return None;
        }
        // Level by level: the forest of the supernodes not yet dealt, split and dealt.
        let mut level = vec![LEVELS; ns];
        let mut task = vec![0usize; ns];
        let mut remaining: Vec<bool> = vec![true; ns];
        for k in 0..LEVELS {
            let mut children: Vec<Vec<usize>> = vec![Vec::new(); ns];
            let mut sub: Vec<f64> = (0..ns).map(|s| if remaining[s] { work[s] } else { 0.0 }).collect();
            let mut roots = Vec::new();
            for s in 0..ns {
                if !remaining[s] {
                    continue;
                }
                match parent[s] {
                    Some(p) => {
                        // The remaining supernodes are the top of the last level: closed under
                        // taking the parent.
                        debug_assert!(remaining[p]);
                        sub[p] += sub[s];
                        children[p].push(s);
                    }
                    None => roots.push(s),
                }
            }
            if roots.is_empty() {
                break;
            }
            let task_roots = split_forest(roots, &children, &sub, &work);
            for (t, rs) in task_roots.iter().enumerate() {
                let mut stack = rs.clone();
                while let Some(s) = stack.pop() {
                    level[s] = k;
                    task[s] = t;
                    remaining[s] = false;
                    stack.extend_from_slice(&children[s]);
                }
            }
        }
        // The cuts of each pattern by level, the tasks' lists and the buffers.
        let stride = LEVELS + 1;
        let mut cut = vec![0usize; ns * stride];
        for s in 0..ns {
            let p = pattern(s);
            for k in level[s]..=LEVELS {
                cut[s * stride + k] = p.partition_point(|&row| level[sn_of[row]] <= k);
            }
        }
        let mut tasks: Vec<Vec<Vec<usize>>> = vec![vec![Vec::new(); TASKS]; LEVELS];
        let mut own: Vec<Vec<Vec<usize>>> = vec![vec![Vec::new(); TASKS]; LEVELS];
        let mut offset = vec![0usize; ns];
        let mut buf_len = vec![vec![0usize; TASKS]; LEVELS];
        for s in 0..ns {
            let l = level[s];
            if l == LEVELS {
                continue;
            }
            own[l][task[s]].push(s);
            tasks[l][task[s]].push(s);
            offset[s] = buf_len[l][task[s]];
            buf_len[l][task[s]] += pattern(s).len() - cut[s * stride + l];
            let p = pattern(s);
            for k in l + 1..LEVELS {
                let (lo, hi) = (cut[s * stride + k - 1], cut[s * stride + k]);
                if lo < hi {
                    // The rows of level k lie in one subtree, hence one task.
                    let t = task[sn_of[p[lo]]];
                    debug_assert!(p[lo..hi].iter().all(|&row| level[sn_of[row]] == k && task[sn_of[row]] == t));
                    tasks[k][t].push(s);
                }
            }
        }
        let mut level_work = [0.0; LEVELS + 1];
        let mut task_work = vec![[0.0f64; TASKS]; LEVELS + 1];
        for s in 0..ns {
            level_work[level[s]] += work[s];
            task_work[level[s]][task[s]] += work[s];
        }
        let level_fraction: Vec<f64> = level_work.iter().map(|w| w / total.max(1.0)).collect();
        let span = task_work[..LEVELS].iter().map(|t| t.iter().fold(0.0f64, |m, &w| m.max(w))).fold(level_work[LEVELS], |acc, w| acc + w);
        let max_pattern = (0..ns).map(|s| pattern(s).len()).max().unwrap_or(0);
        Some(SweepPlan { tasks, own, level, task, cut, offset, buf_len, max_pattern, top_fraction: level_fraction[LEVELS], level_fraction, span_fraction: span / total.max(1.0) })
    }

    fn cut(&self, s: usize, k: usize) -> usize {
        self.cut[s * (LEVELS + 1) + k]
    }
}

/// A pointer to the solution vector shared by the tasks, which write disjoint rows (their own
/// subtrees') and read only rows no other task writes in the same phase.
#[derive(Clone, Copy)]
struct Shared(*mut f64, usize);
// SAFETY: see the module doc: in a parallel phase the tasks' writes are to disjoint index sets,
// and no task reads an index another task writes during that phase.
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
        // SAFETY: the pattern's rows are final (higher levels', or this subtree's, already swept).
        tmp[(k, 0)] = unsafe { *y.at(i) };
    }
    let mut ys = unsafe { y.rows(sn.start(), size) };
    matmul_with_conj(ys.as_mut(), Accum::Add, bot.transpose(), Conj::No, tmp.as_ref().subrows(0, bot.nrows()), Conj::No, -1.0, par);
    solve_unit_upper_triangular_in_place_with_conj(top.transpose(), Conj::No, ys.as_mut(), par);
}

/// y_i -= v_j for the rows `rows` and the kept values `vals` (same length).
///
/// # Safety
/// The rows must be written by no other task during the call.
unsafe fn subtract(y: Shared, rows: &[usize], vals: &[f64]) {
    for (&i, &v) in rows.iter().zip(vals) {
        *y.at(i) -= v;
    }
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
    // Where supernode s's kept updates of its pattern's rows lo..hi lie in its task's buffer
    // (it keeps the rows from the cut of its own level on).
    let kept_at = |s: usize, lo: usize, hi: usize| -> (usize, usize) {
        let base = plan.offset[s] + lo - plan.cut(s, plan.level[s]);
        (base, base + hi - lo)
    };
    // Forward, level by level, the tasks of a level at once.
    let mut kept: Vec<Vec<Vec<f64>>> = Vec::with_capacity(LEVELS);
    for k in 0..LEVELS {
        let done: &[Vec<Vec<f64>>] = &kept;
        let level: Vec<Vec<f64>> = plan.tasks[k]
            .par_iter()
            .enumerate()
            .map(|(t, nodes)| {
                let mut buf = vec![0.0; plan.buf_len[k][t]];
                let mut tmp = Mat::<f64>::zeros(max_pattern, 1);
                for &s in nodes {
                    let p = f.supernode(s).pattern();
                    let l = plan.level[s];
                    if l == k {
                        forward_block(f, s, shared, &mut tmp, par);
                        let c = plan.cut(s, k);
                        for (idx, &i) in p[..c].iter().enumerate() {
                            // SAFETY: rows of this task's subtrees.
                            unsafe { *shared.at(i) -= tmp[(idx, 0)] };
                        }
                        for j in 0..p.len() - c {
                            buf[plan.offset[s] + j] = tmp[(c + j, 0)];
                        }
                    } else {
                        let (lo, hi) = (plan.cut(s, k - 1), plan.cut(s, k));
                        let (a, b) = kept_at(s, lo, hi);
                        // SAFETY: the rows of level k of s's pattern are in this task's subtrees.
                        unsafe { subtract(shared, &p[lo..hi], &done[l][plan.task[s]][a..b]) };
                    }
                }
                buf
            })
            .collect();
        kept.push(level);
    }
    // Forward, the top alone in supernode order.
    let mut tmp = Mat::<f64>::zeros(max_pattern, 1);
    for s in 0..ns {
        let p = f.supernode(s).pattern();
        let l = plan.level[s];
        if l == LEVELS {
            forward_block(f, s, shared, &mut tmp, par);
            for (idx, &i) in p.iter().enumerate() {
                // SAFETY: the serial phase.
                unsafe { *shared.at(i) -= tmp[(idx, 0)] };
            }
        } else {
            let (lo, hi) = (plan.cut(s, LEVELS - 1), p.len());
            let (a, b) = kept_at(s, lo, hi);
            // SAFETY: the serial phase.
            unsafe { subtract(shared, &p[lo..hi], &kept[l][plan.task[s]][a..b]) };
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
    // Backward: the top, then the levels from the highest down, the tasks of a level at once.
    for s in (0..ns).rev() {
        if plan.level[s] == LEVELS {
            backward_block(f, s, shared, &mut tmp, par);
        }
    }
    for k in (0..LEVELS).rev() {
        plan.own[k].par_iter().for_each(|nodes| {
            let mut tmp = Mat::<f64>::zeros(max_pattern, 1);
            for &s in nodes.iter().rev() {
                backward_block(f, s, shared, &mut tmp, par);
            }
        });
    }
}
