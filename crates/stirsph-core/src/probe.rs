//! Sampling the workpiece at arbitrary points (sections A-A and B-B, probes) by a kernel-weighted
//! linear least-squares fit (first-order moving least squares): f(x) = a, where (a, g) minimise
//! sum_b V_b W(x - x_b) (f_b - a - g . (x_b - x))^2, V_b = m_b / rho_b. It reproduces linear fields
//! exactly, also next to walls and the pin where the support is one-sided (where plain Shepard
//! interpolation, sum V f W / sum V W, is biased towards the interior); it falls back to Shepard
//! when the moment matrix is near singular. A point inside the pin, beyond the walls, or with too
//! little material in its support (sum_b V_b W < 0.5, e.g. in a gap) gives NaN.
use rayon::prelude::*;

use crate::case::CELSIUS_TO_KELVIN;
use crate::neighbors::CellGrid;
use crate::sim::Simulation;
use crate::vec2::{dot, sub, V2};

/// Sampled fields at the points, in the order of [`FIELDS`].
pub const FIELDS: [&str; 5] = ["T_C", "vx_m_s", "vy_m_s", "p_Pa", "mu_Pa_s"];

pub fn sample(sim: &Simulation, points: &[V2]) -> Vec<[f64; 5]> {
    let w = &sim.state.work;
    let k = sim.model.kernel;
    let per = sim.model.periodic;
    let qs = sim.qs.is_some();
    if w.is_empty() {
        return vec![[f64::NAN; 5]; points.len()];
    }
    let grid = CellGrid::build(&w.x, k.support_radius(), per);
    let radius2 = k.support_radius().powi(2);
    points
        .par_iter()
        .map(|&p| {
            if !sim.in_material(p) {
                return [f64::NAN; 5];
            }
            let mut m = [[0.0; 3]; 3];
            let mut rhs = [[0.0; 3]; 5];
            grid.for_each_candidate(p, |b| {
                let b = b as usize;
                let d = per.min_image(sub(w.x[b], p));
                let r2 = dot(d, d);
                if r2 < radius2 {
                    let vw = w.mass[b] / w.rho[b] * k.w(r2.sqrt());
                    let basis = [1.0, d[0], d[1]];
                    let vals = [w.temp[b] - CELSIUS_TO_KELVIN, w.v[b][0], w.v[b][1], if qs { w.p[b] } else { sim.model.eos.gauge(w.rho[b]) }, w.mu[b]];
                    for i in 0..3 {
                        for j in 0..3 {
                            m[i][j] += vw * basis[i] * basis[j];
                        }
                        for f in 0..5 {
                            rhs[f][i] += vw * vals[f] * basis[i];
                        }
                    }
                }
            });
            if m[0][0] < 0.5 {
                return [f64::NAN; 5];
            }
            let mut out = [0.0; 5];
            for f in 0..5 {
                out[f] = solve3(m, rhs[f]).map(|x| x[0]).unwrap_or(rhs[f][0] / m[0][0]);
            }
            out
        })
        .collect()
}

/// Solves the symmetric 3x3 system m x = b by Cramer's rule; None when it is near singular
/// (relative to the scale of its diagonal).
pub fn solve3(m: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    let scale = m[0][0] * m[1][1] * m[2][2];
    if !(d.abs() > 1e-6 * scale.abs()) {
        return None;
    }
    let mut x = [0.0; 3];
    for c in 0..3 {
        let mut a = m;
        for r in 0..3 {
            a[r][c] = b[r];
        }
        x[c] = det(a) / d;
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::solve3;

    #[test]
    fn solve3_solves_and_rejects_singular() {
        let m = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let x = [1.0, -2.0, 3.0];
        let b = [0, 1, 2].map(|i| m[i][0] * x[0] + m[i][1] * x[1] + m[i][2] * x[2]);
        let s = solve3(m, b).unwrap();
        for i in 0..3 {
            assert!((s[i] - x[i]).abs() < 1e-12);
        }
        assert!(solve3([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]], b).is_none());
    }
}
