//! 2D neighbour search: uniform cell grid, CSR neighbour lists, brute-force oracle.
//!
//! Design:
//! * [`CellGrid`] bins the *source* points into square-ish cells of at least the search radius
//!   with a stable counting sort (count per cell, prefix sum, scatter), so that all neighbours of
//!   a point lie in the 3x3 cells around it. Its [`CellGrid::sorted_indices`] is the permutation
//!   that puts a particle set in cell order; [`permute`] applies it to any field.
//! * [`build_neighbor_list`] gathers, for every *destination* point, the source indices within
//!   the radius into a [`NeighborList`] (CSR, rows ascending). It runs in parallel over
//!   blocks of 512 destinations with rayon, in one pass and without locks: every block scans
//!   each row's candidates once into its own index array (a candidate is written at the row's
//!   end and kept by advancing the end, so that the unpredictable accept test is arithmetic, not
//!   a branch), sorts the row in place, and the blocks are joined in order. The 3 cells of a
//!   cell row are contiguous in cell order, so each destination scans 3 runs of candidates (up
//!   to 6 when x wraps). Reordering particles with the grid's permutation first makes candidate
//!   reads nearly sequential: 100k points with ~20 neighbours take ~20 ms on 2 cores sorted
//!   (~45 ms unsorted).
//! * Optional periodicity along x ([`Periodicity`]) uses the minimum image; the grid then spans
//!   exactly the period, with at least 3 columns so that the wrapped 3-column stencil never
//!   visits a column twice.
//! * [`brute_force_neighbor_list`] is the O(N M) oracle. Both searches decide a pair with the
//!   same expression |min_image(x_i - x_j)|^2 < radius^2, so their lists are identical, not
//!   merely close.
//!
//! Dest and source sets may differ (pairs between particle sets); `same_set` leaves out j == i.

mod brute_force;
mod cell_grid;
mod neighbor_list;
mod periodicity;

#[cfg(test)]
mod tests;

pub use brute_force::brute_force_neighbor_list;
pub use cell_grid::CellGrid;
pub use neighbor_list::NeighborList;
pub use periodicity::Periodicity;

use rayon::prelude::*;

/// Destinations per parallel task in [`build_neighbor_list`].
const ROWS_PER_TASK: usize = 512;

/// Cell-grid search, parallel over blocks of destinations with rayon (one pass, no locks).
/// `grid` was built over `src` with the same `per`, and `radius <= grid.cell_size()`.
/// `same_set`: dest and src are the same array, and j == i is left out.
/// Row i lists, ascending, every j with |min_image(x_i - x_j)| < radius (strict).
///
/// Panics if `radius` exceeds the grid's cell size, if `per` differs from the grid's, if
/// `src.len()` differs from the number of points in the grid, or (with `same_set`) if
/// `dest.len() != src.len()`.
pub fn build_neighbor_list(
    dest: &[[f64; 2]],
    src: &[[f64; 2]],
    grid: &CellGrid,
    radius: f64,
    same_set: bool,
    per: Periodicity,
) -> NeighborList {
    assert!(
        radius <= grid.cell_size(),
        "search radius {radius} exceeds the grid's cell size {}",
        grid.cell_size()
    );
    assert_eq!(
        per,
        grid.periodicity(),
        "periodicity differs from the grid's"
    );
    assert_eq!(
        src.len(),
        grid.len(),
        "grid was built over {} points, src has {}",
        grid.len(),
        src.len()
    );
    if same_set {
        assert_eq!(
            dest.len(),
            src.len(),
            "same_set: dest and src must be the same array"
        );
    }
    let r2 = radius * radius;
    let search = Search {
        grid,
        src,
        per,
        r2,
        same_set,
    };
    // One pass: every block of rows scans its candidates once into its own index array (each
    // candidate is written at the row's end and kept by advancing the end when accepted, so
    // that the unpredictable accept test is arithmetic, not a branch), sorts each row in place
    // and keeps the row lengths; the blocks are then joined in order.
    let starts: Vec<usize> = (0..dest.len()).step_by(ROWS_PER_TASK).collect();
    let blocks: Vec<(Vec<u32>, Vec<u32>)> = starts
        .into_par_iter()
        .map(|start| {
            let end = (start + ROWS_PER_TASK).min(dest.len());
            let mut counts = Vec::with_capacity(end - start);
            let mut idx: Vec<u32> = Vec::new();
            for (i, &p) in dest.iter().enumerate().take(end).skip(start) {
                let base = idx.len();
                idx.resize(base + search.candidates(p), 0);
                let mut k = base;
                search.scan(i, p, |j, accepted| {
                    idx[k] = j;
                    k += accepted as usize;
                });
                idx.truncate(k);
                idx[base..].sort_unstable();
                counts.push((k - base) as u32);
            }
            (counts, idx)
        })
        .collect();
    let counts: Vec<u32> = blocks.iter().flat_map(|(c, _)| c.iter().copied()).collect();
    let offsets = NeighborList::offsets_from_counts(&counts);
    let mut indices = Vec::with_capacity(*offsets.last().unwrap() as usize);
    for (_, idx) in &blocks {
        indices.extend_from_slice(idx);
    }
    NeighborList { offsets, indices }
}

/// The search of [`build_neighbor_list`].
struct Search<'a> {
    grid: &'a CellGrid,
    src: &'a [[f64; 2]],
    per: Periodicity,
    r2: f64,
    same_set: bool,
}

impl Search<'_> {
    /// Calls `f(j, accepted)` for every candidate j of destination i at p, in candidate order;
    /// `accepted` is |min_image(p - src_j)|^2 < r^2 and not (same_set and j == i). Handing the
    /// test over as a value lets callers use it without a branch (it is unpredictable).
    #[inline(always)]
    fn scan(&self, i: usize, p: [f64; 2], f: impl FnMut(u32, bool)) {
        // One loop per periodicity so the inner loop does not branch on it; with `None`,
        // `min_image` is the identity, so both give exactly `Periodicity::dist2`.
        match self.per.x {
            None => self.scan_with(i, p, f, |d| d),
            Some(_) => self.scan_with(i, p, f, |d| self.per.min_image(d)),
        }
    }

    #[inline(always)]
    fn scan_with(
        &self,
        i: usize,
        p: [f64; 2],
        mut f: impl FnMut(u32, bool),
        fold: impl Fn([f64; 2]) -> [f64; 2],
    ) {
        let (runs, n) = self.grid.candidate_runs(p);
        let sorted = self.grid.sorted_indices();
        for &(a, b) in &runs[..n] {
            for &j in &sorted[a as usize..b as usize] {
                let q = self.src[j as usize];
                let d = fold([p[0] - q[0], p[1] - q[1]]);
                f(
                    j,
                    (d[0] * d[0] + d[1] * d[1] < self.r2) & !(self.same_set & (j as usize == i)),
                );
            }
        }
    }

    /// Number of candidates of a destination at p (an upper bound on its neighbours).
    #[inline]
    fn candidates(&self, p: [f64; 2]) -> usize {
        let (runs, n) = self.grid.candidate_runs(p);
        runs[..n].iter().map(|&(a, b)| (b - a) as usize).sum()
    }
}

/// Applies a permutation: `out[k] = v[perm[k]]` (out has `perm.len()` entries).
/// With perm = [`CellGrid::sorted_indices`] this puts a field in cell order.
pub fn permute<T: Copy + Send + Sync>(v: &[T], perm: &[u32]) -> Vec<T> {
    perm.par_iter().map(|&k| v[k as usize]).collect()
}
