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
    let kappa_rows: Vec<Option<&mut [f64]>> = if cond > 0.0 { rows_mut(&mut kappa, &ww.offsets).into_iter().map(Some).collect() } else { (0..work.len()).map(|_| None).collect() };
    rows_mut(&mut fv, &ww.offsets)
        .into_par_iter()
        .zip(kappa_rows)
        .zip(grad_c.par_iter_mut())
        .enumerate()
        .for_each(|(a, ((fv_row, mut kappa_row), gc))| {
            let xa = work.x[a];
            let mut g = [0.0; 2];
            for (i, &b) in ww.row(a).iter().enumerate() {
                let b = b as usize;
                let x_ab = per.min_image(sub(xa, work.x[b]));
                let r2 = dot(x_ab, x_ab);
                let fr = k.f_over_r(r2.sqrt());
                let vol_b = work.mass[b] / work.rho[b];
                fv_row[i] = fr * vol_b;
                g = add(g, scale(x_ab, fr * vol_b));
                if let Some(kr) = kappa_row.as_deref_mut() {
                    kr[i] = cscale * conduction(vol_b, work.rho[a], cond, cond, 1.0, 0.0, x_ab, r2, eta2, scale(x_ab, fr));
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
