//! One evaluation of the paper's right-hand sides (eqs 48-51): density rate, acceleration,
//! temperature rate and XSPH correction of every particle, and the loads on the tool, in one fused
//! gather loop per destination set (parallel over destinations, no atomics). With
//! `solver.density_diffusion > 0` a pass before it gives the renormalised density gradients and
//! the loop adds the delta-SPH diffusion to the workpiece's density rate
//! (`physics/density_diffusion.rs`; workpiece pairs only).
//!
//! Units: the pair terms give physical accelerations; the momentum equation divides them by the
//! inertia scaling s (a = F / (s m)); the artificial viscosity is written directly in the scaled
//! system (it uses the scaled wave speed c_eff). Heat is never scaled.
//!
//! The tool's loads (torque, force, power) take the viscous part of its pair forces in its rigid
//! frame (`physics/tool_frame_loads.rs`); the momentum equation and the heating keep the lab-frame
//! pair force. Moving walls' power is that of the lab-frame pair forces (a translating wall's
//! frame gives the same relative velocities).
use rayon::prelude::*;

use crate::case::{BoundaryVelocity, LossEdges};
use crate::domain::WallShape;
use crate::model::Model;
use crate::neighbors::NeighborList;
use crate::particles::ParticleSet;
use crate::physics::artificial_viscosity::{artificial_viscosity_acc, pi_ab};
use crate::physics::boundary_velocity::{central_relative_velocity, morris_beta, rotation_about, viscous_relative_velocity};
use crate::physics::central_moment::central_corrections;
use crate::physics::conduction_cleary_monaghan::conduction;
use crate::physics::continuity::continuity;
use crate::physics::density_diffusion::{diffusion_pair, gradient_pair, renormalised_gradient};
use crate::physics::losses::{edge_loss, face_loss};
use crate::physics::plastic_heating::plastic_heating;
use crate::physics::pressure::pressure_acc;
use crate::physics::tool_frame_loads::{tool_frame_relative_velocity, wall_arm};
use crate::physics::velocity_gradient::{equivalent_strain_rate, velocity_gradient};
use crate::physics::viscous_full_stress::{corrected_gradient, correction_term, invert_correction};
use crate::case::ViscousForm;
use crate::material::ViscosityLaw;
use crate::physics::viscous_cleary::{harmonic_mean, viscous_acc};
use crate::physics::laplacian_moment::{laplacian_moments, pair_factor};
use crate::physics::viscous_morris::viscous_acc_morris;
use crate::physics::xsph::xsph;
use crate::schemes::full_stress::{boundary_pair_mu, full_stress_terms};
use crate::schemes::neighbors::SetNeighbors;
use crate::vec2::{add, cross, dot, norm, scale, sub, V2};

pub use crate::state::Loads;

/// Per-destination result of the fused loop.
#[derive(Clone, Copy, Default)]
struct Out {
    drho: f64,
    acc: V2,
    dtemp: f64,
    xsph: V2,
    heat: f64,
    loss: f64,
    force: V2,
    torque: f64,
    power: f64,
}

/// Pair geometry computed once per pair.
pub(crate) struct Pair {
    pub(crate) x_ab: V2,
    pub(crate) r2: f64,
    pub(crate) w: f64,
    pub(crate) grad: V2,
}

#[inline(always)]
pub(crate) fn pair(model: &Model, xa: V2, xb: V2) -> Pair {
    let x_ab = model.periodic.min_image(sub(xa, xb));
    let r2 = dot(x_ab, x_ab);
    let r = r2.sqrt();
    let (w, fr) = model.kernel.w_and_f_over_r(r);
    Pair { x_ab, r2, w, grad: scale(x_ab, fr) }
}

/// A boundary set as the workpiece loop sees it.
pub(crate) struct Boundary<'a> {
    pub(crate) set: &'a ParticleSet,
    pub(crate) list: &'a NeighborList,
    /// Distance of a workpiece point from this boundary's surface, and of a boundary particle behind it.
    pub(crate) geometry: BoundaryGeometry,
    /// Conducts heat with the workpiece (conducting tool).
    thermal: Option<crate::material::Thermal>,
    /// Loads on this boundary are the tool's.
    is_tool: bool,
    /// Wall particles held at a fixed temperature that conduct with the workpiece.
    fixed_temperature: bool,
}

#[derive(Clone, Copy)]
pub(crate) enum BoundaryGeometry {
    Pin { centre: V2, radius: f64, velocity: V2, omega: f64 },
    Walls(WallShape),
}

impl BoundaryGeometry {
    /// (d_A, d_B): distances of the workpiece point and the boundary particle from the surface.
    #[inline(always)]
    pub(crate) fn distances(&self, xa: V2, xb: V2) -> (f64, f64) {
        match *self {
            BoundaryGeometry::Pin { centre, radius, .. } => (norm(sub(xa, centre)) - radius, radius - norm(sub(xb, centre))),
            BoundaryGeometry::Walls(w) => (w.inner_distance(xa), w.outer_distance(xb)),
        }
    }
    /// The wall's rigid velocity at a workpiece point (the boundary particle's own for walls).
    #[inline(always)]
    pub(crate) fn wall_velocity_at(&self, xa: V2, v_b: V2) -> V2 {
        match *self {
            BoundaryGeometry::Pin { centre, velocity, omega, .. } => add(velocity, [-omega * (xa[1] - centre[1]), omega * (xa[0] - centre[0])]),
            BoundaryGeometry::Walls(_) => v_b,
        }
    }
}

/// The pin's geometry now (None without a tool): its centre is the mean of its particles (its
/// rings are symmetric about it).
pub(crate) fn pin_geometry_now(model: &Model, tool: &ParticleSet) -> Option<BoundaryGeometry> {
    model.pin.filter(|_| !tool.is_empty()).map(|pin| {
        let n = tool.len() as f64;
        let c = tool.x.iter().fold([0.0, 0.0], |s, x| add(s, *x));
        BoundaryGeometry::Pin { centre: scale(c, 1.0 / n), radius: pin.radius, velocity: pin.motion.velocity, omega: pin.motion.omega }
    })
}

/// v_b - v_a as the velocity gradient sees it: a boundary particle (geometry `geom`) at the
/// velocity the viscous term gives it, with `extrapolate` the Morris ghost velocity through the
/// wall surface (so that the truncated support at a wall does not bias the gradient).
#[allow(clippy::too_many_arguments)]
pub(crate) fn gradient_velocity_difference(geom: Option<BoundaryGeometry>, extrapolate: bool, d_min: f64, xa: V2, xb: V2, va: V2, vb: V2) -> V2 {
    match geom {
        Some(g) if extrapolate => {
            let (d_a, d_b) = g.distances(xa, xb);
            let beta_m = morris_beta(d_a, d_b, d_min);
            scale(viscous_relative_velocity(beta_m, va, vb, g.wall_velocity_at(xa, vb)), -1.0)
        }
        _ => sub(vb, va),
    }
}

/// The renormalised density gradients <grad rho>^L of the workpiece over its workpiece
/// neighbours only (`physics/density_diffusion.rs`: boundary particles take no part).
pub(crate) fn density_gradients(model: &Model, work: &ParticleSet, list: &NeighborList) -> Vec<V2> {
    (0..work.len())
        .into_par_iter()
        .map(|a| {
            let xa = work.x[a];
            let rho_a = work.rho[a];
            let mut g = [0.0; 2];
            let mut b_m = [[0.0; 2]; 2];
            for &b in list.row(a) {
                let b = b as usize;
                let p = pair(model, xa, work.x[b]);
                let vol = work.mass[b] / work.rho[b];
                g = add(g, gradient_pair(vol, rho_a, work.rho[b], p.grad));
                let c = correction_term(vol, p.grad, p.x_ab);
                for i in 0..2 {
                    for j in 0..2 {
                        b_m[i][j] += c[i][j];
                    }
                }
            }
            renormalised_gradient(g, invert_correction(b_m))
        })
        .collect()
}

/// Updates mu (and the strain rate, for laws that need it) of the workpiece.
pub fn update_viscosity(model: &Model, work: &mut ParticleSet, tool: &ParticleSet, wall: &ParticleSet, nb: &SetNeighbors) {
    if model.law.needs_strain_rate() {
        // Boundary particles enter the gradient with the velocity the viscous term sees: with
        // `boundary_velocity = "extrapolated"` the Morris extrapolation through the wall surface,
        // so that the truncated support near a wall does not underestimate the strain rate (with
        // the raw wall velocity it did, by ~20% within a support of the wall: V3).
        let extrapolate = model.boundary_velocity == BoundaryVelocity::Extrapolated;
        let d_min = 0.5 * model.dx;
        let pin_geometry = pin_geometry_now(model, tool);
        let wall_geometry = model.walls.map(BoundaryGeometry::Walls);
        // Full stress: the corrected gradient (`physics/viscous_full_stress.rs`), the one E uses.
        let corrected = model.viscous_form == ViscousForm::FullStress;
        let rates: Vec<f64> = (0..work.len())
            .into_par_iter()
            .map(|a| {
                let xa = work.x[a];
                let va = work.v[a];
                let mut l = [[0.0; 2]; 2];
                let mut b_m = [[0.0; 2]; 2];
                let mut acc = |set: &ParticleSet, list: &NeighborList, geom: Option<BoundaryGeometry>| {
                    for &b in list.row(a) {
                        let b = b as usize;
                        let xb = set.x[b];
                        let p = pair(model, xa, xb);
                        let v_ba = gradient_velocity_difference(geom, extrapolate, d_min, xa, xb, va, set.v[b]);
                        let g = velocity_gradient(set.mass[b] / set.rho[b], v_ba, p.grad);
                        let c = correction_term(set.mass[b] / set.rho[b], p.grad, p.x_ab);
                        for i in 0..2 {
                            for j in 0..2 {
                                l[i][j] += g[i][j];
                                b_m[i][j] += c[i][j];
                            }
                        }
                    }
                };
                acc(work, &nb.ww, None);
                acc(tool, &nb.wt, pin_geometry);
                acc(wall, &nb.wl, wall_geometry);
                if corrected {
                    l = corrected_gradient(l, invert_correction(b_m));
                }
                equivalent_strain_rate(l)
            })
            .collect();
        work.strain_rate = rates;
    }
    let law = &model.law;
    work.mu.par_iter_mut().zip(work.temp.par_iter().zip(work.strain_rate.par_iter())).zip(work.x.par_iter()).for_each(|((mu, (&t, &e)), &x)| {
        *mu = law.mu_at(t, e, x);
    });
}

/// Evaluates every rate at the current state and stores it in the sets' `drho`, `acc`, `dtemp`
/// and `v_xsph`; returns the loads. `t` is the time of the state (for the pin's pose).
pub fn evaluate(model: &Model, t: f64, work: &mut ParticleSet, tool: &mut ParticleSet, wall: &mut ParticleSet, nb: &SetNeighbors) -> Loads {
    let eos = model.eos;
    let s = model.s;
    let kappa = model.kappa;
    let eta2 = model.eta2;
    let cs = model.conduction_scale;
    let beta = model.beta;
    let h = model.h;
    let wt = model.work_thermal;
    let morris = matches!(model.viscous_form, ViscousForm::Morris | ViscousForm::FullStress);
    // The viscous pair term of the chosen form (physical acceleration of a due to b).
    let visc = |m_b: f64, rho_a: f64, rho_b: f64, mu_bar: f64, v_ab: V2, p: &Pair| -> V2 {
        if morris {
            viscous_acc_morris(m_b, rho_a, rho_b, mu_bar, v_ab, p.x_ab, p.r2, eta2, p.grad)
        } else {
            viscous_acc(m_b, rho_a, rho_b, kappa, mu_bar, v_ab, p.x_ab, p.r2, eta2, p.grad)
        }
    };
    let extrapolate = model.boundary_velocity == BoundaryVelocity::Extrapolated;
    let d_min = 0.5 * model.dx;

    let mut boundaries: Vec<Boundary> = Vec::new();
    if let Some(pin) = model.pin {
        boundaries.push(Boundary {
            set: tool,
            list: &nb.wt,
            geometry: BoundaryGeometry::Pin { centre: pin.motion.centre(t), radius: pin.radius, velocity: pin.motion.velocity, omega: pin.motion.omega },
            thermal: model.tool_thermal,
            is_tool: true,
            fixed_temperature: false,
        });
    }
    if let Some(shape) = model.walls {
        boundaries.push(Boundary { set: wall, list: &nb.wl, geometry: BoundaryGeometry::Walls(shape), thermal: None, is_tool: false, fixed_temperature: model.wall_temp.is_some() });
    }

    let w: &ParticleSet = work;
    // Full stress: E_a / rho_a, added to the Morris acceleration (`schemes/full_stress.rs`).
    let full = if model.viscous_form == ViscousForm::FullStress && model.flow && !matches!(model.law, ViscosityLaw::Constant(_)) { full_stress_terms(model, w, &nb.ww, &boundaries) } else { Vec::new() };
    // Second moments of the Morris Laplacian (`physics/laplacian_moment.rs`).
    let moment = if morris && model.flow { laplacian_moments(model, w, tool, wall, nb) } else { Vec::new() };
    let kappa_ab = |a: usize, b: usize| if moment.is_empty() { 1.0 } else { pair_factor(moment[a], moment[b]) };
    let kappa_a = |a: usize| moment.get(a).map_or(1.0, |m| 1.0 / m);
    // Cleary's central form: the fourth- and third-moment correction S (`physics/central_moment.rs`),
    // as in the quasi-static scheme's central operator: mu_bar (S_a(a -> b) + S_b(b -> a)) / 2,
    // boundary pairs mu_a S_a, and the ghost velocity turned with curved walls.
    let central = model.viscous_form == ViscousForm::Cleary && model.flow;
    let corr = if central { central_corrections(model, w, tool, wall, nb) } else { Vec::new() };
    let s_ab = |a: usize, b: usize, x_ab: V2| {
        if corr.is_empty() {
            return 1.0;
        }
        let r = norm(x_ab);
        let e = [x_ab[0] / r, x_ab[1] / r];
        0.5 * (corr[a].s([-e[0], -e[1]]) + corr[b].s(e))
    };
    let s_a = |a: usize, x_ab: V2| {
        if corr.is_empty() {
            return 1.0;
        }
        let r = norm(x_ab);
        corr[a].s([-x_ab[0] / r, -x_ab[1] / r])
    };
    // delta-SPH density diffusion (`physics/density_diffusion.rs`): continuity density only,
    // workpiece pairs only, with the renormalised gradients of this state.
    let diffusion = model.flow && model.density_diffusion > 0.0 && model.density == crate::case::DensityKind::Continuity;
    let rho_grad = if diffusion { density_gradients(model, w, &nb.ww) } else { Vec::new() };
    let diffusion_coef = model.density_diffusion * h * model.c_eff;
    let outs: Vec<Out> = {
        let boundaries = &boundaries;
        (0..w.len())
        .into_par_iter()
        .map(|a| {
            let xa = w.x[a];
            let va = w.v[a];
            let rho_a = w.rho[a];
            let m_a = w.mass[a];
            let mu_a = w.mu[a];
            let t_a = w.temp[a];
            let th_a = model.thermal_at(w.x0[a]);
            let pr_a = eos.pressure(rho_a) / (rho_a * rho_a);
            let mut o = Out::default();
            let mut acc_phys = [0.0; 2];
            let mut acc_av = [0.0; 2];
            let mut cond = 0.0;

            for &b in nb.ww.row(a) {
                let b = b as usize;
                let p = pair(model, xa, w.x[b]);
                let rho_b = w.rho[b];
                let v_ab = sub(va, w.v[b]);
                o.drho += continuity(w.mass[b], v_ab, p.grad);
                if diffusion {
                    o.drho += diffusion_coef * diffusion_pair(w.mass[b] / rho_b, rho_a, rho_b, rho_grad[a], rho_grad[b], p.x_ab, p.r2, p.grad);
                }
                let pr_b = eos.pressure(rho_b) / (rho_b * rho_b);
                acc_phys = add(acc_phys, pressure_acc(w.mass[b], pr_a, pr_b, p.grad));
                let pi = pi_ab(model.alpha_av, model.c_eff, h, v_ab, p.x_ab, p.r2, eta2, rho_a, rho_b);
                acc_av = add(acc_av, artificial_viscosity_acc(w.mass[b], pi, p.grad));
                let a_v = visc(w.mass[b], rho_a, rho_b, harmonic_mean(mu_a, w.mu[b]) * kappa_ab(a, b) * s_ab(a, b, p.x_ab), v_ab, &p);
                acc_phys = add(acc_phys, a_v);
                o.heat += plastic_heating(beta, 0.5, a_v, v_ab);
                let k_b = if model.second.is_some() { model.thermal_at(w.x0[b]).conductivity } else { th_a.conductivity };
                cond += cs * conduction(w.mass[b] / rho_b, rho_a, th_a.conductivity, k_b, t_a, w.temp[b], p.x_ab, p.r2, eta2, p.grad);
                o.xsph = add(o.xsph, xsph(w.mass[b], rho_a, rho_b, va, w.v[b], p.w));
            }

            for bd in boundaries.iter() {
                let set = bd.set;
                for &b in bd.list.row(a) {
                    let b = b as usize;
                    let xb = set.x[b];
                    let p = pair(model, xa, xb);
                    let rho_b = set.rho[b];
                    let v_b = set.v[b];
                    let v_ab = sub(va, v_b);
                    // Walls that keep their place (all but a periodic channel's) take part in
                    // continuity at rest: a box's lid lends its velocity to the viscous term only
                    // (its tangential velocity would otherwise fake a divergence at its ends).
                    let v_ab_c = if matches!(bd.geometry, BoundaryGeometry::Walls(_)) && model.periodic.x.is_none() { va } else { v_ab };
                    o.drho += continuity(set.mass[b], v_ab_c, p.grad);
                    let pr_b = eos.pressure(rho_b) / (rho_b * rho_b);
                    let a_p = pressure_acc(set.mass[b], pr_a, pr_b, p.grad);
                    let pi = pi_ab(model.alpha_av, model.c_eff, h, v_ab, p.x_ab, p.r2, eta2, rho_a, rho_b);
                    let a_av = artificial_viscosity_acc(set.mass[b], pi, p.grad);
                    let beta_m = if extrapolate {
                        let (d_a, d_b) = bd.geometry.distances(xa, xb);
                        morris_beta(d_a, d_b, d_min)
                    } else {
                        1.0
                    };
                    let v_wall_a = bd.geometry.wall_velocity_at(xa, v_b);
                    let v_visc = match (extrapolate, central, bd.geometry) {
                        (true, true, BoundaryGeometry::Pin { centre, .. }) | (true, true, BoundaryGeometry::Walls(WallShape::Circle { c: centre, .. })) => {
                            central_relative_velocity(beta_m, va, v_b, v_wall_a, rotation_about(centre, xa, xb))
                        }
                        (true, ..) => viscous_relative_velocity(beta_m, va, v_b, v_wall_a),
                        _ => v_ab,
                    };
                    // full stress: mu continued to the pair midpoint (`schemes/full_stress.rs`)
                    let mu_ab = full.get(a).map_or(mu_a, |fs| boundary_pair_mu(mu_a, fs.grad_mu, p.x_ab)) * kappa_a(a) * s_a(a, p.x_ab);
                    let a_v = visc(set.mass[b], rho_a, rho_b, mu_ab, v_visc, &p);
                    o.heat += plastic_heating(beta, 1.0, a_v, v_ab);
                    acc_phys = add(acc_phys, add(a_p, a_v));
                    acc_av = add(acc_av, a_av);
                    if let (true, true, BoundaryGeometry::Pin { centre, .. }) = (central, bd.is_tool, bd.geometry) {
                        // Central pair forces (pressure, artificial viscosity and the viscous
                        // term all along x_aB) are objective: the lab-frame force, and its moment
                        // is the same anywhere on its line.
                        let f = add(scale(add(a_p, a_v), m_a), scale(a_av, m_a * s));
                        o.force = add(o.force, f);
                        o.torque += cross(sub(xb, centre), f);
                    } else if let (true, BoundaryGeometry::Pin { centre, radius, .. }) = (bd.is_tool, bd.geometry) {
                        // The tool's loads from its pair forces in its rigid frame
                        // (`physics/tool_frame_loads.rs`); the power follows from them below.
                        let a_v_tool = visc(set.mass[b], rho_a, rho_b, mu_ab, tool_frame_relative_velocity(beta_m, va, v_wall_a), &p);
                        let f = add(scale(add(a_p, a_v_tool), m_a), scale(a_av, m_a * s));
                        o.force = add(o.force, f);
                        o.torque += cross(wall_arm(sub(xb, centre), p.x_ab, radius), f);
                    } else {
                        // The force this boundary particle applies to a; the drive supplies it.
                        let f = add(scale(add(a_p, a_v), m_a), scale(a_av, m_a * s));
                        o.power += dot(f, v_b);
                    }
                    if let Some(th) = bd.thermal {
                        cond += cs * conduction(set.mass[b] / wt.density, rho_a, wt.conductivity, th.conductivity, t_a, set.temp[b], p.x_ab, p.r2, eta2, p.grad);
                    }
                    if bd.fixed_temperature {
                        // Dirichlet wall: the wall particle's temperature is extrapolated through
                        // the wall surface as Morris et al. (1997) extrapolate the velocity,
                        // T_b = T_w - (d_B / d_A) (T_a - T_w), so that a linear profile ends at
                        // T_w on the surface; the heat it takes from a is a loss of the workpiece.
                        let k_b = model.thermal_at(set.x0[b]).conductivity;
                        let (d_a, d_b) = bd.geometry.distances(xa, xb);
                        let t_w = set.temp[b];
                        let t_b = t_a - morris_beta(d_a, d_b, d_min) * (t_a - t_w);
                        o.loss -= cs * conduction(set.mass[b] / rho_b, rho_a, th_a.conductivity, k_b, t_a, t_b, p.x_ab, p.r2, eta2, p.grad);
                    }
                }
            }

            if let Some(fs) = full.get(a) {
                acc_phys = add(acc_phys, fs.acc);
            }
            if let Some(shape) = model.walls {
                let len = match model.loss_edges {
                    LossEdges::All => shape.edge_length(xa, model.dx),
                    LossEdges::XMax => shape.edge_length_x_max(xa, model.dx),
                };
                if len > 0.0 && model.h_edge > 0.0 {
                    o.loss += edge_loss(model.h_edge, t_a, model.t0, len, m_a);
                }
            }
            if model.h_face > 0.0 {
                o.loss += face_loss(model.h_face, t_a, model.t0, model.thickness, rho_a);
            }
            if model.source.is_some() {
                // Moving line source (V6): counted as heat generated.
                o.heat += model.source_density(xa, t) / rho_a;
            }
            o.acc = add(scale(add(acc_phys, model.body_force), 1.0 / s), acc_av);
            o.dtemp = (cond + o.heat - o.loss) / th_a.specific_heat;
            o.xsph = scale(o.xsph, model.xsph);
            o
        })
        .collect()
    };
    drop(boundaries);

    let mut loads = Loads::default();
    for (a, o) in outs.iter().enumerate() {
        work.drho[a] = o.drho;
        work.acc[a] = o.acc;
        work.dtemp[a] = o.dtemp;
        work.v_xsph[a] = o.xsph;
        loads.heat += o.heat * work.mass[a];
        loads.loss += o.loss * work.mass[a];
        loads.power += o.power;
        loads.force = add(loads.force, o.force);
        loads.torque += o.torque;
    }
    if let Some(pin) = model.pin {
        // P = T omega + F . V: the power of the tool-frame loads.
        loads.power += loads.torque * pin.motion.omega + dot(loads.force, pin.motion.velocity);
    }
    boundary_rates(model, tool, work, &nb.tw, &nb.tt, model.tool_thermal, false);
    boundary_rates(model, wall, work, &nb.lw, &NeighborList::default(), None, model.periodic.x.is_none());
    loads
}

/// Density rate of boundary particles by continuity with the workpiece (paper section 2.3.1:
/// boundary particles follow the continuity equation), and, for a conducting tool, its
/// temperature rate (conduction with the workpiece and within the tool). A tool particle's volume
/// for conduction is its fixed area mass / rho0 (so heat leaving the workpiece enters the tool
/// exactly).
fn boundary_rates(model: &Model, set: &mut ParticleSet, work: &ParticleSet, list: &NeighborList, self_list: &NeighborList, thermal: Option<crate::material::Thermal>, at_rest: bool) {
    if set.is_empty() {
        return;
    }
    let wt = model.work_thermal;
    let eta2 = model.eta2;
    let cs = model.conduction_scale;
    let s: &ParticleSet = set;
    let res: Vec<(f64, f64)> = (0..s.len())
        .into_par_iter()
        .map(|b| {
            let xb = s.x[b];
            // a boundary that keeps its place is at rest for continuity (see `evaluate`)
            let vb = if at_rest { [0.0, 0.0] } else { s.v[b] };
            let mut drho = 0.0;
            let mut cond = 0.0;
            for &a in list.row(b) {
                let a = a as usize;
                let p = pair(model, xb, work.x[a]);
                drho += continuity(work.mass[a], sub(vb, work.v[a]), p.grad);
                if let Some(th) = thermal {
                    cond += cs * conduction(work.mass[a] / work.rho[a], th.density, th.conductivity, wt.conductivity, s.temp[b], work.temp[a], p.x_ab, p.r2, eta2, p.grad);
                }
            }
            if let Some(th) = thermal {
                if self_list.rows() == s.len() {
                    for &c in self_list.row(b) {
                        let c = c as usize;
                        let p = pair(model, xb, s.x[c]);
                        cond += cs * conduction(s.mass[c] / wt.density, th.density, th.conductivity, th.conductivity, s.temp[b], s.temp[c], p.x_ab, p.r2, eta2, p.grad);
                    }
                }
                (drho, cond / th.specific_heat)
            } else {
                (drho, 0.0)
            }
        })
        .collect();
    for (b, (d, e)) in res.into_iter().enumerate() {
        set.drho[b] = d;
        set.dtemp[b] = e;
    }
}
