//! The discrete quasi-static (Stokes) system, unknowns (v_x, v_y, q) per workpiece particle with
//! q = p h / mu_a (a column scaling that makes every block O(1); p is recovered after the solve):
//!
//! ```text
//! momentum  (h^2/mu_a) [ sum_b c_ab (v_a - v_b) + sum_B c_aB (beta v_a - g_aB) + grad p_a - E_a ] = 0
//! continuity      h    [ -div v_a + eps (h^2/mu_a) Lap p_a ] - delta q_a             = 0
//! ```
//!
//! * viscous: Morris's Laplacian form with the harmonic-mean mu (`physics/viscous_morris.rs`);
//!   boundary particles B enter as Dirichlet values by the Morris extrapolation
//!   (`physics/boundary_velocity.rs`), g_aB = v_w(x_B) + (beta - 1) v_w(x_a);
//! * full stress (`viscous_operator = "full-stress"`): E_a,i = sum_j (d_i v_j)(d_j mu), the term
//!   grad(mu).(grad v)^T that the Laplacian form drops (div(mu grad v^T) for div v = 0), with the
//!   corrected velocity gradient and grad mu (boundary particles at the Morris ghost velocity);
//! * pressure: corrected difference gradient over the workpiece, exact for constant and linear p
//!   (a constant p exerts no force, so the gauge is free);
//! * incompressibility: corrected divergence (boundary particles at their rigid velocity) with the
//!   Brezzi-Pitkaranta pressure-Laplacian stabilisation eps (h^2/mu) Lap p (Brookshaw/Morris
//!   Laplacian over workpiece neighbours, i.e. dp/dn = 0 at walls). It suppresses the
//!   checkerboard modes the collocated gradient cannot see;
//! * gauge: delta q_a (delta = 1e-8, far below every other entry) makes the matrix regular; the
//!   constant part of p it fixes is removed after the solve (volume-weighted mean zero).
use faer::sparse::Triplet;
use rayon::prelude::*;

use super::geometry::ParticleOps;

/// Gauge regularisation of the continuity rows (relative to O(1) entries).
pub const GAUGE_DELTA: f64 = 1e-8;

pub struct System {
    pub n: usize,
    pub triplets: Vec<Triplet<usize, usize, f64>>,
    pub rhs: Vec<f64>,
}

/// Assembles the system. `full_stress` adds E_a; `eps` is the stabilisation coefficient.
pub fn assemble(ops: &[ParticleOps], h: f64, eps: f64, full_stress: bool) -> System {
    let n = 3 * ops.len();
    let rows: Vec<(Vec<Triplet<usize, usize, f64>>, [f64; 3])> = ops
        .par_iter()
        .enumerate()
        .map(|(a, o)| {
            let mut t: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(12 * (o.work.len() + 1));
            let mut rhs = [0.0; 3];
            let sm = h * h / o.mu;
            let sc = h;
            let (ua, qa) = (3 * a, 3 * a + 2);
            // colscale_b = mu_b / h: p_b = colscale_b q_b.
            let cs_a = o.mu / h;
            let mut diag = 0.0;
            let mut e_a = [[0.0; 2]; 2]; // coefficients of v_a in E (row i, col j)
            let mut div_a = [0.0; 2];
            let mut gp_a = [0.0; 2];
            let mut lap_a = 0.0;
            let gm = o.grad_mu;
            for w in &o.work {
                let b = w.b as usize;
                let ub = 3 * b;
                let mu_b = ops[b].mu;
                diag += w.c;
                for i in 0..2 {
                    t.push(Triplet::new(ua + i, ub + i, -sm * w.c));
                    // grad p
                    t.push(Triplet::new(ua + i, ub + 2, sm * w.g_w[i] * mu_b / h));
                    gp_a[i] -= w.g_w[i];
                    // -div v: -g_all . (v_b - v_a)
                    t.push(Triplet::new(qa, ub + i, -sc * w.g_all[i]));
                    div_a[i] += w.g_all[i];
                    if full_stress {
                        for j in 0..2 {
                            let e = w.g_all[i] * gm[j];
                            t.push(Triplet::new(ua + i, ub + j, -sm * e));
                            e_a[i][j] += e;
                        }
                    }
                }
                // eps h^2/mu_a Lap p = eps h^2/mu_a sum lap (p_a - p_b)
                let s = sc * eps * h * h / o.mu * w.lap;
                t.push(Triplet::new(qa, ub + 2, -s * mu_b / h));
                lap_a += s;
            }
            for w in &o.bnd {
                diag += w.c * w.beta;
                let g = w.known();
                // Gradient terms see the ghost velocity v_B - v_a = g - beta v_a (geometry.rs).
                for i in 0..2 {
                    rhs[i] += sm * w.c * g[i];
                    div_a[i] += w.beta * w.g_all[i];
                    // -div: known part -g_all . g moves to the right-hand side with + sign.
                    rhs[2] += sc * w.g_all[i] * g[i];
                    if full_stress {
                        for j in 0..2 {
                            let e = w.g_all[i] * gm[j];
                            e_a[i][j] += w.beta * e;
                            rhs[i] += sm * e * g[j];
                        }
                    }
                }
            }
            for i in 0..2 {
                t.push(Triplet::new(ua + i, ua + i, sm * diag));
                t.push(Triplet::new(ua + i, qa, sm * gp_a[i] * cs_a));
                t.push(Triplet::new(qa, ua + i, sc * div_a[i]));
                if full_stress {
                    for j in 0..2 {
                        t.push(Triplet::new(ua + i, ua + j, sm * e_a[i][j]));
                    }
                }
            }
            t.push(Triplet::new(qa, qa, lap_a * cs_a - GAUGE_DELTA));
            (t, rhs)
        })
        .collect();
    let mut triplets = Vec::with_capacity(rows.iter().map(|r| r.0.len()).sum());
    let mut rhs = vec![0.0; n];
    for (a, (t, r)) in rows.into_iter().enumerate() {
        triplets.extend(t);
        rhs[3 * a..3 * a + 3].copy_from_slice(&r);
    }
    System { n, triplets, rhs }
}
