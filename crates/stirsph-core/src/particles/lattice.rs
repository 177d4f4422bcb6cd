//! Initial particle arrangements: regular lattices, concentric rings and filled discs.
//!
//! Every generator returns positions with the area each particle represents, so that masses are
//! rho * area and the particles tile their region exactly.
use std::f64::consts::PI;

use crate::vec2::V2;

/// Points of the square lattice of spacing `dx` cell-centred in [x0, x0 + nx dx] x [y0, y0 + ny dx],
/// i.e. at (x0 + (i + 1/2) dx, y0 + (j + 1/2) dy) for i in `i_range`, j in `j_range` (indices may be
/// negative or beyond the box: that is how wall layers continue the lattice).
pub fn lattice_points(
    origin: V2,
    dx: f64,
    dy: f64,
    i_range: std::ops::Range<i64>,
    j_range: std::ops::Range<i64>,
) -> Vec<V2> {
    let mut out = Vec::with_capacity((i_range.end - i_range.start).max(0) as usize * (j_range.end - j_range.start).max(0) as usize);
    for j in j_range {
        for i in i_range.clone() {
            out.push([origin[0] + (i as f64 + 0.5) * dx, origin[1] + (j as f64 + 0.5) * dy]);
        }
    }
    out
}

/// Concentric rings about `centre` filling the annulus r_in < r < r_out with rings of radial
/// spacing dr = (r_out - r_in)/n (n = round((r_out - r_in)/dx), at least 1) at the ring mid-radii,
/// each ring holding round(2 pi r / dr) particles (at least 3) with a phase offset by `phase`.
/// Returns (positions, area per particle).
pub fn rings(centre: V2, r_in: f64, r_out: f64, dx: f64, phase: f64) -> (Vec<V2>, Vec<f64>) {
    let n = (((r_out - r_in) / dx).round() as usize).max(1);
    let dr = (r_out - r_in) / n as f64;
    let mut pos = Vec::new();
    let mut area = Vec::new();
    for k in 0..n {
        let r = r_in + (k as f64 + 0.5) * dr;
        let m = ((2.0 * PI * r / dr).round() as usize).max(3);
        let a = 2.0 * PI * r * dr / m as f64;
        let shift = if k % 2 == 0 { 0.0 } else { 0.5 };
        for l in 0..m {
            let th = phase + 2.0 * PI * (l as f64 + shift) / m as f64;
            pos.push([centre[0] + r * th.cos(), centre[1] + r * th.sin()]);
            area.push(a);
        }
    }
    (pos, area)
}

/// Number of boundary layers needed to fill a kernel support of radius `support`.
pub fn layers_for_support(support: f64, dx: f64) -> usize {
    (support / dx - 1e-9).ceil().max(1.0) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rings_tile_the_annulus_area() {
        let (pos, area) = rings([0.0, 0.0], 0.0, 2.5e-3, 2.0e-4, 0.0);
        let total: f64 = area.iter().sum();
        let exact = PI * 2.5e-3f64.powi(2);
        assert!((total - exact).abs() < 1e-12 * exact.max(1.0) + 1e-9 * exact, "{total} vs {exact}");
        for p in &pos {
            assert!((p[0].hypot(p[1])) < 2.5e-3);
        }
    }

    #[test]
    fn lattice_is_cell_centred() {
        let p = lattice_points([0.0, 0.0], 1.0, 1.0, 0..3, -1..1);
        assert_eq!(p.len(), 6);
        assert_eq!(p[0], [0.5, -0.5]);
        assert_eq!(p[5], [2.5, 0.5]);
    }

    #[test]
    fn layers_cover_support() {
        assert_eq!(layers_for_support(2.6, 1.0), 3);
        assert_eq!(layers_for_support(3.0, 1.0), 3);
    }
}
