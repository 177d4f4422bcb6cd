//! Heat over one advection step, sub-cycled: explicit Cleary-Monaghan conduction
//! (`physics/conduction_cleary_monaghan.rs`), the plastic heating q_a = beta 2 mu_a D:D of the
//! solved field (held over the step) and the edge/face losses (`physics/losses.rs`), in n equal
//! sub-steps with dt_sub <= cfl_thermal h^2 rho c_p / k. Conduction is a few cheap gather loops per
//! advection step (n = 3 at dx = 0.5 mm, 6-7 at 0.2 mm), far below the cost of a velocity solve, so
//! an implicit conduction solve would not pay; the advection step never depends on it.
//! Returns (heat generated, heat lost) averaged over the step (W/m), exactly as applied, so the
//! energy ledger closes to rounding.
use rayon::prelude::*;

use crate::model::Model;
use crate::neighbors::NeighborList;
use crate::particles::ParticleSet;
use crate::physics::conduction_cleary_monaghan::conduction;
use crate::physics::losses::{edge_loss, face_loss};
use crate::vec2::{dot, sub};

/// Number of sub-steps for a step dt.
pub fn substeps(model: &Model, dt: f64) -> usize {
    let th = model.work_thermal;
    if th.conductivity <= 0.0 {
        return 1;
    }
    let lim = model.cfl_thermal * model.h * model.h * th.density * th.specific_heat / th.conductivity;
    ((dt / lim).ceil() as usize).max(1)
}

/// `q` is the heating per unit volume (W/m3) of every workpiece particle.
pub fn advance_heat(model: &Model, work: &mut ParticleSet, ww: &NeighborList, q: &[f64], dt: f64) -> (f64, f64) {
    let n = substeps(model, dt);
    let ds = dt / n as f64;
    let th = model.work_thermal;
    let k = model.kernel;
    let per = model.periodic;
    let eta2 = model.eta2;
    let heat: f64 = (0..work.len()).map(|a| q[a] * work.mass[a] / work.rho[a]).sum();
    let mut loss_e = 0.0;
    for _ in 0..n {
        let w: &ParticleSet = work;
        let rates: Vec<(f64, f64)> = (0..w.len())
            .into_par_iter()
            .map(|a| {
                let xa = w.x[a];
                let ta = w.temp[a];
                let mut cond = 0.0;
                if th.conductivity > 0.0 {
                    for &b in ww.row(a) {
                        let b = b as usize;
                        let x_ab = per.min_image(sub(xa, w.x[b]));
                        let r2 = dot(x_ab, x_ab);
                        let grad = crate::vec2::scale(x_ab, k.f_over_r(r2.sqrt()));
                        cond += conduction(w.mass[b] / w.rho[b], w.rho[a], th.conductivity, th.conductivity, ta, w.temp[b], x_ab, r2, eta2, grad);
                    }
                }
                let mut loss = 0.0;
                if let Some(shape) = model.walls {
                    let len = shape.edge_length(xa, model.dx);
                    if len > 0.0 && model.h_edge > 0.0 {
                        loss += edge_loss(model.h_edge, ta, model.t0, len, w.mass[a]);
                    }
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
