//! A field on a uniform grid, sampled by bilinear interpolation: the snapshot's velocity and
//! heating (`advection.rs`) are fitted once per solve at the grid's nodes by moving least squares
//! and then read at every advection step in O(1), instead of one moving-least-squares fit per
//! particle and stage (which cost as much as a whole SPH loop).
//!
//! f(p) = sum over the 4 corners c of the cell holding p of w_c f_c, with the bilinear weights
//! w = (1 - t_x or t_x)(1 - t_y or t_y), t = (p - x_corner0) / s. The interpolation is exact for
//! fields linear in x and y (rigid rotation included), its error is at most s^2 / 8 max|f''| per
//! direction, and it is a convex combination (a non-negative heating stays non-negative).
//! Positions outside the grid are clamped onto its edge; a periodic x direction wraps.
use rayon::prelude::*;

use crate::neighbors::Periodicity;
use crate::vec2::V2;

/// Values carried per node.
pub const NV: usize = 4;

pub struct GridField {
    origin: V2,
    spacing: V2,
    inv_spacing: V2,
    nx: usize,
    ny: usize,
    /// x period when the grid wraps in x.
    period_x: Option<f64>,
    vals: Vec<[f64; NV]>,
}

impl GridField {
    /// Nodes at spacing <= `spacing` covering the box [lo, hi] (with periodic x: exactly the
    /// period, `lo[0]` and `hi[0]` ignored), each set to `f(node)`.
    pub fn build(lo: V2, hi: V2, spacing: f64, per: Periodicity, f: impl Fn(V2) -> [f64; NV] + Sync) -> GridField {
        assert!(spacing > 0.0 && spacing.is_finite(), "GridField: spacing must be > 0, got {spacing}");
        let count = |len: f64| ((len / spacing).ceil() as usize).max(1);
        let (ox, sx, nx, period_x) = match per.x {
            Some((x_min, period)) => {
                let n = count(period).max(2);
                (x_min, period / n as f64, n, Some(period))
            }
            None => {
                let n = count(hi[0] - lo[0]);
                (lo[0], (hi[0] - lo[0]).max(spacing) / n as f64, n + 1, None)
            }
        };
        let ny_cells = count(hi[1] - lo[1]);
        let sy = (hi[1] - lo[1]).max(spacing) / ny_cells as f64;
        let ny = ny_cells + 1;
        let origin = [ox, lo[1]];
        let vals: Vec<[f64; NV]> = (0..nx * ny)
            .into_par_iter()
            .map(|k| {
                let (i, j) = (k % nx, k / nx);
                f([origin[0] + i as f64 * sx, origin[1] + j as f64 * sy])
            })
            .collect();
        GridField { origin, spacing: [sx, sy], inv_spacing: [1.0 / sx, 1.0 / sy], nx, ny, period_x, vals }
    }

    /// Whether `p` lies inside the grid's box (always true along a periodic x).
    pub fn contains(&self, p: V2) -> bool {
        let inside = |c: usize, n: usize| {
            let t = (p[c] - self.origin[c]) * self.inv_spacing[c];
            t >= 0.0 && t <= (n - 1) as f64
        };
        (self.period_x.is_some() || inside(0, self.nx)) && inside(1, self.ny)
    }

    pub fn nodes(&self) -> usize {
        self.vals.len()
    }

    pub fn spacing(&self) -> V2 {
        self.spacing
    }

    /// Bilinear interpolation at `p`.
    pub fn sample(&self, p: V2) -> [f64; NV] {
        let (i0, i1, tx) = match self.period_x {
            Some(period) => {
                let u = ((p[0] - self.origin[0]) / period).rem_euclid(1.0) * self.nx as f64;
                let i = (u.floor() as usize).min(self.nx - 1);
                (i, (i + 1) % self.nx, (u - i as f64).clamp(0.0, 1.0))
            }
            None => axis(p[0], self.origin[0], self.inv_spacing[0], self.nx),
        };
        let (j0, j1, ty) = axis(p[1], self.origin[1], self.inv_spacing[1], self.ny);
        let at = |i: usize, j: usize| &self.vals[j * self.nx + i];
        let (a, b, c, d) = (at(i0, j0), at(i1, j0), at(i0, j1), at(i1, j1));
        let mut out = [0.0; NV];
        for k in 0..NV {
            out[k] = (1.0 - ty) * ((1.0 - tx) * a[k] + tx * b[k]) + ty * ((1.0 - tx) * c[k] + tx * d[k]);
        }
        out
    }
}

/// Cell index pair and fraction along one non-periodic axis, clamped onto the grid.
#[inline]
fn axis(x: f64, origin: f64, inv_s: f64, n: usize) -> (usize, usize, f64) {
    if n < 2 {
        return (0, 0, 0.0);
    }
    let u = ((x - origin) * inv_s).clamp(0.0, (n - 1) as f64);
    let u = if u.is_finite() { u } else { 0.0 };
    let i = (u.floor() as usize).min(n - 2);
    (i, i + 1, u - i as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_fields_are_exact_and_quadratics_within_the_bound() {
        let lin = |p: V2| [1.0 + 2.0 * p[0] - 3.0 * p[1], 4.0 * p[0] * p[1], p[0] * p[0], 0.0];
        let g = GridField::build([-1.0, -0.5], [2.0, 1.5], 0.1, Periodicity::none(), lin);
        let mut max_q: f64 = 0.0;
        for k in 0..997 {
            let p = [-1.0 + 3.0 * ((k * 37) % 997) as f64 / 997.0, -0.5 + 2.0 * ((k * 91) % 997) as f64 / 997.0];
            let s = g.sample(p);
            let e = lin(p);
            assert!((s[0] - e[0]).abs() < 1e-12, "linear field: {} vs {}", s[0], e[0]);
            assert!((s[1] - e[1]).abs() < 1e-12, "bilinear x y: {} vs {}", s[1], e[1]);
            max_q = max_q.max((s[2] - e[2]).abs());
        }
        // x^2 has f'' = 2: error <= s^2 / 8 * 2.
        let bound = g.spacing()[0].powi(2) / 8.0 * 2.0;
        assert!(max_q <= bound * (1.0 + 1e-9) && max_q > 0.5 * bound, "x^2 error {max_q:e}, bound {bound:e}");
        assert!(g.contains([0.0, 0.0]) && !g.contains([2.5, 0.0]));
        // Clamped outside.
        assert!((g.sample([5.0, 0.0])[0] - lin([2.0, 0.0])[0]).abs() < 1e-9);
    }

    #[test]
    fn periodic_x_wraps() {
        let per = Periodicity::periodic_x(0.0, 1.0);
        let f = |p: V2| [(2.0 * std::f64::consts::PI * p[0]).sin(), p[1], 0.0, 0.0];
        let g = GridField::build([0.0, 0.0], [1.0, 1.0], 0.01, per, f);
        for &x in &[0.0, 0.3, 0.999, 1.2, -0.4] {
            let s = g.sample([x, 0.25]);
            let e = (2.0 * std::f64::consts::PI * x).sin();
            assert!((s[0] - e).abs() < 2e-4, "x = {x}: {} vs {e}", s[0]);
            assert!((s[1] - 0.25).abs() < 1e-12);
        }
    }
}
