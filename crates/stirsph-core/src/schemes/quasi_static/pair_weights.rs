//! The kernel weights an advection step needs, evaluated once per step at the start-of-step
//! positions: fv_ab = V_b F(r_ab) (with grad_a W_ab = F(r_ab) x_ab, `Kernel::f_over_r`) for every
//! workpiece pair, and the shifting concentration gradient grad C_a = sum_b V_b grad_a W_ab over
//! every set (workpiece, tool, walls). Conduction (`heat.rs`) and the shifting's temperature
//! gradient (`advection.rs`) are then sums over the stored weights without further kernel
//! evaluations (one kernel evaluation per pair and step instead of one per pair and use).
use rayon::prelude::*;

use crate::model::Model;
use crate::physics::conduction_cleary_monaghan::conduction;
use crate::particles::ParticleSet;
use crate::schemes::neighbors::SetNeighbors;
use crate::vec2::{add, dot, scale, sub, V2};

pub struct PairWeights {
    /// V_b F(r_ab), in the order of the ww list's indices (0 beyond the support).
    pub fv: Vec<f64>,
    /// Conduction coefficient kappa_ab = c_p (dT_a/dt) / (T_a - T_b) of the Cleary-Monaghan term
    /// (`physics/conduction_cleary_monaghan.rs`), same order (empty without conduction).
    pub kappa: Vec<f64>,
    /// grad C_a over every set.
    pub grad_c: Vec<V2>,
}

/// Splits `v` into one mutable slice per row of a CSR list with `offsets`.
fn rows_mut<'a>(mut v: &'a mut [f64], offsets: &[u32]) -> Vec<&'a mut [f64]> {
    let mut out = Vec::with_capacity(offsets.len().saturating_sub(1));
    for w in offsets.windows(2) {
        let (row, rest) = std::mem::take(&mut v).split_at_mut((w[1] - w[0]) as usize);
        out.push(row);
        v = rest;
    }
    out
}

/// Pairs a row is evaluated in at a time (`pair_weights`): stack buffers of this length.
const CHUNK: usize = 64;

pub fn pair_weights(model: &Model, work: &ParticleSet, others: [&ParticleSet; 2], nb: &SetNeighbors) -> PairWeights {
    let k = model.kernel;
    let per = model.periodic;
    let ww = &nb.ww;
    let cond = model.work_thermal.conductivity;
    let eta2 = model.eta2;
    let cscale = model.conduction_scale;
    let nnz = ww.indices.len();
    let mut fv = vec![0.0; nnz];
    let mut kappa = vec![0.0; if cond > 0.0 { nnz } else { 0 }];
    let mut grad_c = vec![[0.0; 2]; work.len()];
    // V_b = m_b / rho_b, the same quotient the pair term would form.
    let vol: Vec<f64> = work.mass.par_iter().zip(&work.rho).map(|(m, r)| m / r).collect();
    let kappa_rows: Vec<Option<&mut [f64]>> = if cond > 0.0 { rows_mut(&mut kappa, &ww.offsets).into_iter().map(Some).collect() } else { (0..work.len()).map(|_| None).collect() };
    rows_mut(&mut fv, &ww.offsets)
        .into_par_iter()
        .zip(kappa_rows)
        .zip(grad_c.par_iter_mut())
        .enumerate()
        .for_each(|(a, ((fv_row, mut kappa_row), gc))| {
            let xa = work.x[a];
            let rho_a = work.rho[a];
            let mut g = [0.0; 2];
            // A row in chunks, each in stages over the chunk's pairs (separations, kernel
            // gradients, then the weights): the pairs' long chains of dependent operations
            // (square root, exponential, two divisions) then overlap instead of following one
            // another. Every pair's arithmetic is that of the pair term, in the same order.
            let row = ww.row(a);
            let (mut xs, mut fr) = ([[0.0; 2]; CHUNK], [0.0; CHUNK]);
            for (c, bs) in row.chunks(CHUNK).enumerate() {
                let m = bs.len();
                for (x_ab, &b) in xs.iter_mut().zip(bs) {
                    *x_ab = per.min_image(sub(xa, work.x[b as usize]));
                }
                for (f, x_ab) in fr[..m].iter_mut().zip(&xs[..m]) {
                    *f = k.f_over_r(dot(*x_ab, *x_ab).sqrt());
                }
                let o = c * CHUNK;
                for i in 0..m {
                    let (x_ab, f, vol_b) = (xs[i], fr[i], vol[bs[i] as usize]);
                    fv_row[o + i] = f * vol_b;
                    g = add(g, scale(x_ab, f * vol_b));
                }
                if let Some(kr) = kappa_row.as_deref_mut() {
                    for i in 0..m {
                        let x_ab = xs[i];
                        kr[o + i] = cscale * conduction(vol[bs[i] as usize], rho_a, cond, cond, 1.0, 0.0, x_ab, dot(x_ab, x_ab), eta2, scale(x_ab, fr[i]));
                    }
                }
            }
            for (s, l) in others.iter().zip([&nb.wt, &nb.wl]) {
                for &b in l.row(a) {
                    let b = b as usize;
                    let x_ab = per.min_image(sub(xa, s.x[b]));
                    g = add(g, scale(x_ab, k.f_over_r(dot(x_ab, x_ab).sqrt()) * s.mass[b] / s.rho[b]));
                }
            }
            *gc = g;
        });
    PairWeights { fv, kappa, grad_c }
}
