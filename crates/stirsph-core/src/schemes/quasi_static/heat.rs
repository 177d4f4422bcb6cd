//! Heat over one advection step, sub-cycled: explicit Cleary-Monaghan conduction
//! (`physics/conduction_cleary_monaghan.rs`, coefficients from `pair_weights.rs`), the plastic heating q_a = beta 2 mu_a D:D of the
//! solved field (held over the step) and the edge/face losses (`physics/losses.rs`), in n equal
//! sub-steps with dt_sub <= cfl_thermal h^2 rho c_p / k. The pair coefficients
//! kappa_ab = (dT_a/dt) / (T_a - T_b) of the conduction term are computed once per advection step
//! (the particles do not move during it), so each sub-step is one sparse product over the lists
//! (n = 3 at dx = 0.5 mm, 6-7 at 0.2 mm) without kernel evaluations; the advection step never
//! depends on conduction.
//! Returns (heat generated, heat lost) averaged over the step (W/m), exactly as applied, so the
//! energy ledger closes to rounding.
use rayon::prelude::*;

use crate::model::Model;
use crate::neighbors::NeighborList;
use crate::particles::ParticleSet;
use crate::physics::losses::{edge_loss, face_loss};

/// Number of sub-steps for a step dt.
pub fn substeps(model: &Model, dt: f64) -> usize {
    let th = model.work_thermal;
    if th.conductivity <= 0.0 {
        return 1;
    }
    let lim = model.cfl_thermal * model.h * model.h * th.density * th.specific_heat / th.conductivity;
    ((dt / lim).ceil() as usize).max(1)
}

/// `q` is the heating per unit volume (W/m3) of every workpiece particle; `fv` the step's kernel
/// conduction coefficients kappa_ab over `ww` (`pair_weights.rs`; empty without conduction).
pub fn advance_heat(model: &Model, work: &mut ParticleSet, ww: &NeighborList, kappa: &[f64], q: &[f64], dt: f64) -> (f64, f64) {
    let n = substeps(model, dt);
    let ds = dt / n as f64;
    let th = model.work_thermal;
    let heat: f64 = (0..work.len()).map(|a| q[a] * work.mass[a] / work.rho[a]).sum();
    let edge: Vec<f64> = (0..work.len())
        .map(|a| match model.walls {
            Some(shape) if model.h_edge > 0.0 => shape.edge_length(work.x[a], model.dx),
            _ => 0.0,
        })
        .collect();
    let mut loss_e = 0.0;
    for _ in 0..n {
        let w: &ParticleSet = work;
        let rates: Vec<(f64, f64)> = (0..w.len())
            .into_par_iter()
            .map(|a| {
                let ta = w.temp[a];
                let mut cond = 0.0;
                if !kappa.is_empty() {
                    let (lo, hi) = (ww.offsets[a] as usize, ww.offsets[a + 1] as usize);
                    for (kab, &b) in kappa[lo..hi].iter().zip(&ww.indices[lo..hi]) {
                        cond += kab * (ta - w.temp[b as usize]);
                    }
                }
                let mut loss = 0.0;
                if edge[a] > 0.0 {
                    loss += edge_loss(model.h_edge, ta, model.t0, edge[a], w.mass[a]);
                }
                if model.h_face > 0.0 {
                    loss += face_loss(model.h_face, ta, model.t0, model.thickness, w.rho[a]);
                }
                ((cond + q[a] / w.rho[a] - loss) / th.specific_heat, loss * w.mass[a])
            })
            .collect();
        for (a, (dtemp, l)) in rates.into_iter().enumerate() {
            work.temp[a] += ds * dtemp;
            work.dtemp[a] = dtemp;
            loss_e += ds * l;
        }
    }
    (heat, loss_e / dt)
}
