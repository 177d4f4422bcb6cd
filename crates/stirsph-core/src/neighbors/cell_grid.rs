//! Uniform 2D cell grid over a point cloud, built by a stable counting sort.

use super::Periodicity;

/// Bins are made this much larger than the requested cell size, so that a pair closer than the
/// cell size can never land two bins apart through rounding in (x - origin) / size.
const CELL_MARGIN: f64 = 1.0 + 1e-9;

/// Upper limit on the number of cells (guards against a cell size far too small for the extent).
const MAX_CELLS: usize = 1 << 31;

/// Uniform cell grid over a point cloud, built by a counting sort (two passes: count per cell,
/// prefix sum, scatter). Cells are numbered row-major, `c = iy * nx + ix`; the points of cell c
/// are `sorted_indices()[cell_start[c]..cell_start[c + 1]]`, in ascending index order.
#[derive(Clone, Debug)]
pub struct CellGrid {
    origin: [f64; 2],
    /// Reciprocal bin sizes along x and y.
    inv_size: [f64; 2],
    /// The cell size the grid was asked for (largest search radius it supports).
    cell_size: f64,
    nx: usize,
    ny: usize,
    per: Periodicity,
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
}

impl CellGrid {
    /// `cell_size` >= search radius. Covers the bounding box of `points`; with periodic x it
    /// covers exactly the period with max(3, floor(period / cell_size)) columns, so columns are
    /// at least `cell_size` unless 3 columns are forced (then the 3x3 search spans every column).
    /// Bins are `cell_size * (1 + 1e-9)` (periodic x: period / nx); the floor above uses that
    /// size too, which only matters when period / cell_size is within 1e-9 of an integer.
    ///
    /// Panics if `cell_size` is not finite and > 0, if a position is not finite, if there are
    /// more than u32::MAX points, or if the grid would need more than 2^31 cells.
    pub fn build(points: &[[f64; 2]], cell_size: f64, per: Periodicity) -> Self {
        assert!(
            cell_size > 0.0 && cell_size.is_finite(),
            "CellGrid: cell size must be > 0, got {cell_size}"
        );
        assert!(
            points.len() <= u32::MAX as usize,
            "CellGrid: more than u32::MAX points"
        );
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            assert!(
                p[0].is_finite() && p[1].is_finite(),
                "CellGrid: non-finite position {p:?}"
            );
            for c in 0..2 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        if points.is_empty() {
            (lo, hi) = ([0.0; 2], [0.0; 2]);
        }
        let bin = cell_size * CELL_MARGIN;
        let cells_over = |extent: f64| (extent / bin).floor() as usize + 1;
        let (origin_x, size_x, nx) = match per.x {
            Some((x_min, period)) => {
                let nx = ((period / bin).floor() as usize).max(3);
                (x_min, period / nx as f64, nx)
            }
            None => (lo[0], bin, cells_over(hi[0] - lo[0])),
        };
        let ny = cells_over(hi[1] - lo[1]);
        let ncells = nx.checked_mul(ny).filter(|&n| n <= MAX_CELLS);
        let ncells = ncells.unwrap_or_else(|| {
            panic!("CellGrid: {nx} x {ny} cells is too many; cell size {cell_size} too small")
        });

        let mut grid = CellGrid {
            origin: [origin_x, lo[1]],
            inv_size: [1.0 / size_x, 1.0 / bin],
            cell_size,
            nx,
            ny,
            per,
            cell_start: vec![0; ncells + 1],
            sorted: vec![0; points.len()],
        };
        // Pass 1: cell of every point and count per cell (shifted by one for the prefix sum).
        let cell_of: Vec<u32> = points.iter().map(|&p| grid.cell_index(p) as u32).collect();
        for &c in &cell_of {
            grid.cell_start[c as usize + 1] += 1;
        }
        for c in 0..ncells {
            grid.cell_start[c + 1] += grid.cell_start[c];
        }
        // Pass 2: stable scatter.
        let mut cursor = grid.cell_start[..ncells].to_vec();
        for (i, &c) in cell_of.iter().enumerate() {
            let k = &mut cursor[c as usize];
            grid.sorted[*k as usize] = i as u32;
            *k += 1;
        }
        grid
    }

    /// Point indices in cell order (row-major over cells; stable within a cell): the permutation
    /// that reorders a particle set so that neighbours are near in memory (see [`super::permute`]).
    pub fn sorted_indices(&self) -> &[u32] {
        &self.sorted
    }

    /// CSR start of each cell in [`Self::sorted_indices`] (len = number of cells + 1).
    pub fn cell_start(&self) -> &[u32] {
        &self.cell_start
    }

    /// Number of cells along x and y.
    pub fn dims(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// The cell size the grid was built with: the largest search radius it supports.
    pub fn cell_size(&self) -> f64 {
        self.cell_size
    }

    /// The periodicity the grid was built with.
    pub fn periodicity(&self) -> Periodicity {
        self.per
    }

    /// Number of points the grid was built over.
    pub fn len(&self) -> usize {
        self.sorted.len()
    }

    /// True if the grid was built over no points.
    pub fn is_empty(&self) -> bool {
        self.sorted.is_empty()
    }

    /// Row-major index of the cell holding `p` (clamped into the grid; x wrapped if periodic).
    pub fn cell_index(&self, p: [f64; 2]) -> usize {
        let (ix, iy) = self.coords(p);
        let ix = ix.clamp(0, self.nx as i64 - 1) as usize;
        let iy = iy.clamp(0, self.ny as i64 - 1) as usize;
        iy * self.nx + ix
    }

    /// Calls f(j) for every point j in the 3x3 cells around `p` (wrapping in periodic x).
    /// `p` may lie outside the grid (cells outside are skipped) or be non-finite; never panics.
    pub fn for_each_candidate(&self, p: [f64; 2], mut f: impl FnMut(u32)) {
        let (runs, n) = self.candidate_runs(p);
        for &(a, b) in &runs[..n] {
            self.sorted[a as usize..b as usize]
                .iter()
                .for_each(|&j| f(j));
        }
    }

    /// The 3x3 cells around `p` as runs `(start, end)` of positions in [`Self::sorted_indices`]:
    /// consecutive cells of a cell row are contiguous there, so there is one run per cell row
    /// (two where the row wraps in periodic x), at most 6. Returns the runs and their number.
    #[inline]
    pub(crate) fn candidate_runs(&self, p: [f64; 2]) -> ([(u32, u32); 6], usize) {
        let (ix, iy) = self.coords(p);
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        let mut runs = [(0u32, 0u32); 6];
        let mut n = 0;
        let mut push = |row: i64, x0: i64, x1: i64| {
            runs[n] = (
                self.cell_start[(row * nx + x0) as usize],
                self.cell_start[(row * nx + x1) as usize + 1],
            );
            n += 1;
        };
        for row in (iy - 1).max(0)..=(iy + 1).min(ny - 1) {
            if self.per.x.is_some() {
                // In range after wrapping; the clamp only catches rounding and NaN.
                let ix = ix.clamp(0, nx - 1);
                if ix == 0 {
                    push(row, nx - 1, nx - 1);
                    push(row, 0, 1);
                } else if ix == nx - 1 {
                    push(row, nx - 2, nx - 1);
                    push(row, 0, 0);
                } else {
                    push(row, ix - 1, ix + 1);
                }
            } else {
                let (x0, x1) = ((ix - 1).max(0), (ix + 1).min(nx - 1));
                if x0 <= x1 {
                    push(row, x0, x1);
                }
            }
        }
        (runs, n)
    }

    /// Unclamped cell coordinates of `p`, bounded to [-2, n + 1] so that neighbour offsets cannot
    /// overflow (NaN maps to 0).
    #[inline]
    fn coords(&self, p: [f64; 2]) -> (i64, i64) {
        let p = self.per.wrap(p);
        let t = |c: usize, n: usize| {
            let t = ((p[c] - self.origin[c]) * self.inv_size[c]).floor();
            t.clamp(-2.0, n as f64 + 1.0) as i64
        };
        (t(0, self.nx), t(1, self.ny))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize, dx: f64) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| [i as f64 * dx, 0.5 * (i % 3) as f64 * dx])
            .collect()
    }

    #[test]
    fn dims_cover_bounding_box() {
        // x extent 9.9, y extent 0.2; bins 1 (+1e-9).
        let g = CellGrid::build(&line(100, 0.1), 1.0, Periodicity::none());
        assert_eq!(g.dims(), (10, 1));
        assert_eq!(g.cell_start().len(), 11);
        assert_eq!(*g.cell_start().last().unwrap(), 100);
        // Exactly 10 cells along x: the 1e-9 margin keeps 10.0 / 1.0 in cell 9.
        let g = CellGrid::build(&[[0.0, 0.0], [10.0, 3.0]], 1.0, Periodicity::none());
        assert_eq!(g.dims(), (10, 3));
    }

    #[test]
    fn periodic_columns_span_the_period() {
        let pts = line(50, 0.1);
        let g = CellGrid::build(&pts, 0.7, Periodicity::periodic_x(-1.0, 7.2));
        assert_eq!(g.dims().0, 10); // floor(7.2 / 0.7) = 10, columns 0.72 >= 0.7
        let g = CellGrid::build(&pts, 1.0, Periodicity::periodic_x(0.0, 2.0));
        assert_eq!(g.dims().0, 3); // floor(2) = 2 raised to 3
                                   // A point one period to the right bins like its image.
        let g = CellGrid::build(&pts, 0.7, Periodicity::periodic_x(-1.0, 7.2));
        assert_eq!(g.cell_index([0.35, 0.05]), g.cell_index([0.35 + 7.2, 0.05]));
        assert_eq!(
            g.cell_index([0.35, 0.05]),
            g.cell_index([0.35 - 14.4, 0.05])
        );
    }

    #[test]
    fn counting_sort_is_stable_and_cell_ordered() {
        let pts: Vec<[f64; 2]> = (0..500)
            .map(|i| {
                [
                    ((i * 37) % 101) as f64 * 0.05,
                    ((i * 11) % 53) as f64 * 0.05,
                ]
            })
            .collect();
        let g = CellGrid::build(&pts, 0.3, Periodicity::none());
        let s = g.sorted_indices();
        let mut seen = vec![false; pts.len()];
        for &j in s {
            assert!(!seen[j as usize]);
            seen[j as usize] = true;
        }
        for w in s.windows(2) {
            let (ca, cb) = (
                g.cell_index(pts[w[0] as usize]),
                g.cell_index(pts[w[1] as usize]),
            );
            assert!(
                ca < cb || (ca == cb && w[0] < w[1]),
                "order broken at {w:?}"
            );
        }
        for c in 0..g.cell_start().len() - 1 {
            for &j in &s[g.cell_start()[c] as usize..g.cell_start()[c + 1] as usize] {
                assert_eq!(g.cell_index(pts[j as usize]), c);
            }
        }
    }

    #[test]
    fn candidates_outside_the_grid_never_panic() {
        let pts = line(30, 0.1);
        for per in [Periodicity::none(), Periodicity::periodic_x(0.0, 3.0)] {
            let g = CellGrid::build(&pts, 0.25, per);
            for p in [
                [f64::NAN, 0.0],
                [0.0, f64::NAN],
                [f64::INFINITY, f64::NEG_INFINITY],
                [1e300, -1e300],
                [-1e300, 0.0],
            ] {
                g.for_each_candidate(p, |j| assert!((j as usize) < pts.len()));
            }
            // Far below the grid: nothing. Far along x at a y inside: only if x is periodic.
            let mut n = 0;
            g.for_each_candidate([1.0, -50.0], |_| n += 1);
            assert_eq!(n, 0);
            let mut n = 0;
            g.for_each_candidate([1.0 + 3.0e3, 0.05], |_| n += 1);
            assert_eq!(n > 0, per.x.is_some());
        }
    }

    #[test]
    fn empty_grid() {
        let g = CellGrid::build(&[], 1.0, Periodicity::none());
        assert!(g.is_empty());
        assert_eq!(g.dims(), (1, 1));
        g.for_each_candidate([0.0, 0.0], |_| panic!("no candidates in an empty grid"));
    }

    #[test]
    #[should_panic(expected = "non-finite")]
    fn rejects_nan_positions() {
        CellGrid::build(&[[0.0, f64::NAN]], 1.0, Periodicity::none());
    }
}
