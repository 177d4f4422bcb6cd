//! `solver.viscous_form = "full-stress"`: the term E_a = grad(mu).(grad v)^T of every workpiece
//! particle (`physics/viscous_full_stress.rs`, discrete equation there), in one gather pass over
//! its neighbours before the fused rates loop, which adds E_a / rho_a to the Morris acceleration.
//!
//! Boundary particles enter the velocity gradient at the velocity the viscous term gives them
//! (with `boundary_velocity = "extrapolated"` the Morris ghost velocity
//! v_B = v_w(x_B) - (beta - 1)(v_a - v_w(x_a))), and the correction matrix B_a; grad mu takes
//! workpiece neighbours only.
//!
//! The viscosity of a boundary pair (workpiece a, boundary particle B) is mu continued linearly to
//! the pair midpoint, mu_aB = mu_a - grad(mu)_a . x_aB / 2 (clamped to [mu_a / 2, 2 mu_a]), the
//! quasi-static operator's rule, as the Morris ghost velocity continues v linearly through the
//! wall ([`boundary_pair_mu`]). Where mu varies across the first layer (V4b: 9% over dx/2) mu_a
//! misstates the wall traction. Measured on V4b at dx = 0.5 mm (torque error): mu_a -17.6%; this
//! rule +2.4%; the law itself at the midpoint +12.5%. That the linear continuation fits best,
//! as the ghost velocity is a linear continuation too, is measured here, not derived.
//!
//! Where the law is uniform (`viscosity_law = "constant"`) E = 0 exactly and the pass is skipped.
//! With this form the strain rate of strain-rate laws (`rates::update_viscosity`) also takes the
//! corrected gradient (V3 n = 0.5 with full stress: 2.9% with the plain one, 1.8% with it).
//! E is not a pair force and the heating stays the Morris pair dissipation (`plastic_heating.rs`):
//! E's work is not counted as heat.
use rayon::prelude::*;

use crate::case::BoundaryVelocity;
use crate::model::Model;
use crate::particles::ParticleSet;
use crate::physics::boundary_velocity::{morris_beta, viscous_relative_velocity};
use crate::physics::velocity_gradient::velocity_gradient;
use crate::physics::viscous_full_stress::{corrected_grad_mu, corrected_gradient, correction_term, full_stress_term, invert_correction, M2};
use crate::schemes::rates::{pair, Boundary};
use crate::neighbors::NeighborList;
use crate::vec2::{add, scale, sub, V2};

fn add_m(a: &mut M2, b: M2) {
    for i in 0..2 {
        for j in 0..2 {
            a[i][j] += b[i][j];
        }
    }
}

/// Per workpiece particle: E_a / rho_a (m/s2, physical units) and the corrected (capped) grad mu_a.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct FullStress {
    pub(crate) acc: V2,
    pub(crate) grad_mu: V2,
}

/// [`FullStress`] of every workpiece particle, with the workpiece's current mu.
pub(crate) fn full_stress_terms(model: &Model, work: &ParticleSet, ww: &NeighborList, boundaries: &[Boundary]) -> Vec<FullStress> {
    let extrapolate = model.boundary_velocity == BoundaryVelocity::Extrapolated;
    let d_min = 0.5 * model.dx;
    (0..work.len())
        .into_par_iter()
        .map(|a| {
            let xa = work.x[a];
            let va = work.v[a];
            let mu_a = work.mu[a];
            let (mut b_w, mut b_bnd, mut l_raw, mut g_raw) = ([[0.0; 2]; 2], [[0.0; 2]; 2], [[0.0; 2]; 2], [0.0; 2]);
            for &b in ww.row(a) {
                let b = b as usize;
                let p = pair(model, xa, work.x[b]);
                let vol_b = work.mass[b] / work.rho[b];
                add_m(&mut b_w, correction_term(vol_b, p.grad, p.x_ab));
                add_m(&mut l_raw, velocity_gradient(vol_b, sub(work.v[b], va), p.grad));
                g_raw = add(g_raw, scale(p.grad, vol_b * (work.mu[b] - mu_a)));
            }
            for bd in boundaries {
                let set = bd.set;
                for &b in bd.list.row(a) {
                    let b = b as usize;
                    let xb = set.x[b];
                    let p = pair(model, xa, xb);
                    let vol_b = set.mass[b] / set.rho[b];
                    let v_ba = if extrapolate {
                        let (d_a, d_b) = bd.geometry.distances(xa, xb);
                        let beta_m = morris_beta(d_a, d_b, d_min);
                        scale(viscous_relative_velocity(beta_m, va, set.v[b], bd.geometry.wall_velocity_at(xa, set.v[b])), -1.0)
                    } else {
                        sub(set.v[b], va)
                    };
                    add_m(&mut b_bnd, correction_term(vol_b, p.grad, p.x_ab));
                    add_m(&mut l_raw, velocity_gradient(vol_b, v_ba, p.grad));
                }
            }
            let mut b_all = b_w;
            add_m(&mut b_all, b_bnd);
            let l = corrected_gradient(l_raw, invert_correction(b_all));
            let gmu = corrected_grad_mu(g_raw, invert_correction(b_w), mu_a, model.h);
            FullStress { acc: scale(full_stress_term(l, gmu), 1.0 / work.rho[a]), grad_mu: gmu }
        })
        .collect()
}

/// Viscosity of the boundary pair (a, B): mu_a - grad(mu)_a . x_aB / 2, clamped to [mu_a / 2, 2 mu_a].
#[inline(always)]
pub(crate) fn boundary_pair_mu(mu_a: f64, grad_mu: V2, x_ab: V2) -> f64 {
    (mu_a - 0.5 * crate::vec2::dot(grad_mu, x_ab)).clamp(0.5 * mu_a, 2.0 * mu_a)
}
