//! Heat over one advection step, sub-cycled: explicit Cleary-Monaghan conduction
//! (`physics/conduction_cleary_monaghan.rs`, coefficients from `pair_weights.rs`), the plastic
//! heating of the solved field and the edge/face losses (`physics/losses.rs`), in n equal
//! sub-steps with dt_sub <= cfl_thermal h^2 rho c_p / k.
//!
//! Plastic heating of sub-step k: q_a^k = q_a min(mu(T_a^k, eps_a) / mu_ref,a, 1), where q_a is
//! the solve's beta 2 mu D:D where the particle is (W/m3) and mu_ref,a the viscosity the solve
//! had there (the particle's own right after a solve, the sampled one between solves:
//! `advection::heating_viscosity`): the velocity field is frozen between solves, so the power the
//! frozen field dissipates in a particle that softens falls with its viscosity, within the step
//! too. With the pin's wall layer (`wall_layer.rs`) the part of q_a that a's tool pairs dissipate
//! follows the layer's viscosity mu_w(T_a^k, T_a^k + Delta T_w^k) / mu_w instead, with Delta T_w^k
//! extrapolated from the sub-step's temperatures. The heating is self-limiting in T_a (dq/dT_a < 0:
//! a particle that warms softens, and so does its layer), and the step needs no heating limit
//! for stability: `mod.rs` bounds it by the net temperature rate instead (heating_dT_max), with
//! the layer's heating at the step's end (`HeatStep::q_next`). The pair coefficients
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
use crate::schemes::neighbors::SetNeighbors;

use super::tool_heat::{tool_rates, work_from_tool, ToolHeat};
use super::wall_layer::{self, WallHeat};
use crate::vec2::V2;

/// Number of sub-steps for a step dt (the workpiece's and a conducting tool's diffusion limits).
pub fn substeps(model: &Model, dt: f64) -> usize {
    let lim = [Some(model.work_thermal), model.tool_thermal]
        .into_iter()
        .flatten()
        .filter(|th| th.conductivity > 0.0)
        .map(|th| model.cfl_thermal * model.h * model.h * th.density * th.specific_heat / th.conductivity)
        .fold(f64::INFINITY, f64::min);
    if lim.is_infinite() {
        return 1;
    }
    ((dt / lim).ceil() as usize).max(1)
}

/// A conducting tool in the step: its particles, the step's lists and coefficients
/// (`tool_heat.rs`).
pub struct ToolStep<'a> {
    pub set: &'a mut ParticleSet,
    pub nb: &'a SetNeighbors,
    pub c: &'a ToolHeat,
}

/// What one call applied: heat generated and lost (W/m, averaged over the step, exactly as
/// applied) and, per particle, the rate of the last sub-step without the heating (conduction
/// minus losses, K/s) and the heating the next step starts from (W/m3, `q_next`): in the pin's
/// wall layer the heating at the temperatures the step ends with (its part can rise between
/// solves as the wall cools, `wall_layer.rs`, and the step limit must see the rise before the
/// step that takes it), elsewhere the heating of the last sub-step (there it only falls as the
/// particle softens, so the last sub-step's bounds the next).
pub struct HeatStep {
    pub heat: f64,
    pub loss: f64,
    pub cond_rate: Vec<f64>,
    pub q_next: Vec<f64>,
}

/// `q` is the solve's heating per unit volume (W/m3) of every workpiece particle and `mu_ref`
/// the viscosity it was computed with (empty: q is held over the step), `wall` the pin's wall
/// layer's part of q (`wall_layer.rs`; empty: none), which falls with the layer's viscosity; `kappa` the step's
/// conduction coefficients kappa_ab over `ww` (`pair_weights.rs`; empty without conduction);
/// `fixed` more pairs and their coefficients (the coupled model's global thermal model's,
/// `global_thermal.rs`), summed after those of `ww`.
#[allow(clippy::too_many_arguments)]
pub fn advance_heat(model: &Model, work: &mut ParticleSet, ww: &NeighborList, kappa: &[f64], fixed: Option<(&NeighborList, &[f64])>, q: &[f64], mu_ref: &[f64], wall: &WallHeat, pin: Option<(V2, f64)>, mut tool: Option<ToolStep>, dt: f64) -> HeatStep {
    let n = substeps(model, dt);
    let ds = dt / n as f64;
    let th = model.work_thermal;
    let law = &model.law;
    let edge: Vec<f64> = (0..work.len())
        .into_par_iter()
        .map(|a| match model.walls {
            Some(shape) if model.h_edge > 0.0 => shape.edge_length(work.x[a], model.dx),
            _ => 0.0,
        })
        .collect();
    let (mut loss_e, mut heat_e) = (0.0, 0.0);
    let mut cond_rate = vec![0.0; work.len()];
    // The heating each sub-step applied; after the loop the layer's is replaced by that of the
    // step's end (`HeatStep::q_next`).
    let mut q_next = vec![0.0; work.len()];
    // The heating of particle a at the temperatures of `w`.
    let heating = |w: &ParticleSet, a: usize| -> f64 {
        if mu_ref.is_empty() {
            return q[a];
        }
        // The wall's excess from the temperatures of this sub-step (the layer's feedback on its
        // own heating is stiff: about 20% of it per K of T_w).
        let dt_w = match pin {
            Some((c, r)) if wall.in_layer(a) => wall_layer::wall_excess(model, w, ww.row(a), a, c, r),
            _ => 0.0,
        };
        wall.heating(law, a, w.temp[a], dt_w, w.strain_rate[a], w.x[a], q[a], mu_ref[a])
    };
    for _ in 0..n {
        let w: &ParticleSet = work;
        let tool_rates = tool.as_ref().map(|t| tool_rates(model, w, t.set, t.nb, t.c));
        let rates: Vec<(f64, f64, f64)> = (0..w.len())
            .into_par_iter()
            .map(|a| {
                let ta = w.temp[a];
                let mut cond = 0.0;
                if !kappa.is_empty() {
                    let (lo, hi) = (ww.offsets[a] as usize, ww.offsets[a + 1] as usize);
                    for (kab, &b) in kappa[lo..hi].iter().zip(&ww.indices[lo..hi]) {
                        cond += kab * (ta - w.temp[b as usize]);
                    }
                    if let Some((l, k)) = fixed {
                        let (lo, hi) = (l.offsets[a] as usize, l.offsets[a + 1] as usize);
                        for (kab, &b) in k[lo..hi].iter().zip(&l.indices[lo..hi]) {
                            cond += kab * (ta - w.temp[b as usize]);
                        }
                    }
                }
                if let Some(t) = tool.as_ref() {
                    cond += work_from_tool(t.nb, t.c, w, t.set, a);
                }
                let mut loss = 0.0;
                if edge[a] > 0.0 {
                    loss += edge_loss(model.h_edge, ta, model.t0, edge[a], w.mass[a]);
                }
                if model.h_face > 0.0 {
                    loss += face_loss(model.h_face, ta, model.t0, model.thickness, w.rho[a]);
                }
                let qa = heating(w, a);
                ((cond - loss) / th.specific_heat, qa, loss * w.mass[a])
            })
            .collect();
        for (a, (rate, qa, l)) in rates.into_iter().enumerate() {
            let dtemp = rate + qa / (work.rho[a] * th.specific_heat);
            heat_e += ds * qa * work.mass[a] / work.rho[a];
            work.temp[a] += ds * dtemp;
            work.dtemp[a] = dtemp;
            cond_rate[a] = rate;
            q_next[a] = qa;
            loss_e += ds * l;
        }
        if let (Some(t), Some(r)) = (tool.as_mut(), tool_rates) {
            for (b, rb) in r.into_iter().enumerate() {
                t.set.temp[b] += ds * rb;
                t.set.dtemp[b] = rb;
            }
        }
    }
    // The layer's heating at the temperatures of the step's end: what the next step starts from.
    if !mu_ref.is_empty() && pin.is_some() && !wall.is_empty() {
        let w: &ParticleSet = work;
        let next: Vec<(usize, f64)> = (0..w.len()).into_par_iter().filter(|&a| wall.in_layer(a)).map(|a| (a, heating(w, a))).collect();
        for (a, qa) in next {
            q_next[a] = qa;
        }
    }
    HeatStep { heat: heat_e / dt, loss: loss_e / dt, cond_rate, q_next }
}
