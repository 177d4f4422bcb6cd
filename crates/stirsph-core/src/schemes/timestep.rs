//! Time-step controller of the explicit scheme: the smallest of the acoustic, viscous, thermal
//! and force limits, with the name of the one that binds (the thermal one alone when
//! `solver.flow = false`).
//!
//! dt_acoustic = C_a h / (c_eff + |v|max)
//! dt_viscous  = C_v h^2 s rho0 / (g mu_max)   (s: inertia scaling; g the stiffness of the
//!               viscous form: 1 for Morris's Laplacian; (1 + 2) kappa / (2 (d + 2)) for Cleary's
//!               form, whose compressional modes see mu (Laplacian + 2 grad div): 3 for the
//!               corrected eq 49, 3/4 for the printed one)
//! dt_thermal  = C_t h^2 (rho c_p / k)_min
//! dt_force    = C_f sqrt(h / |a|max)
use crate::case::ViscousForm;
use crate::model::Model;
use crate::particles::ParticleSet;
use crate::vec2::norm;

/// The last two are the limits of the quasi-static scheme: "advection" (advection_cfl h / |v|max)
/// and "heating" (solver.quasi_static.heating_dT_max over the largest heating rate in K/s).
pub const LIMITS: [&str; 6] = ["acoustic", "viscous", "thermal", "force", "advection", "heating"];

/// Returns (dt, index into LIMITS of the binding limit).
pub fn stable_dt(model: &Model, work: &ParticleSet) -> (f64, usize) {
    let h = model.h;
    let (mut vmax, mut amax, mut mumax) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..work.len() {
        vmax = vmax.max(norm(work.v[i]));
        amax = amax.max(norm(work.acc[i]));
        mumax = mumax.max(work.mu[i]);
    }
    let th = model.work_thermal;
    let mut diff = th.conductivity / (th.density * th.specific_heat);
    if let Some((_, t2)) = model.second {
        diff = diff.max(t2.conductivity / (t2.density * t2.specific_heat));
    }
    if let Some(t) = model.tool_thermal {
        diff = diff.max(t.conductivity / (t.density * t.specific_heat));
    }
    let dts = [
        model.cfl_acoustic * h / (model.c_eff + vmax),
        if mumax > 0.0 { model.cfl_viscous * h * h * model.s * th.density / (viscous_stiffness(model) * mumax) } else { f64::INFINITY },
        if diff > 0.0 { model.cfl_thermal * h * h / diff } else { f64::INFINITY },
        if amax > 0.0 { model.cfl_force * (h / amax).sqrt() } else { f64::INFINITY },
    ];
    if !model.flow {
        // Thermal-only run: only the thermal limit applies (none without conduction: one step
        // to the next output time).
        return (if dts[2].is_finite() { dts[2] } else { f64::MAX }, 2);
    }
    let mut k = 0;
    for i in 1..4 {
        if dts[i] < dts[k] {
            k = i;
        }
    }
    (dts[k], k)
}

/// Stiffness factor g of the viscous form relative to mu Laplacian v (see the module doc).
pub fn viscous_stiffness(model: &Model) -> f64 {
    match model.viscous_form {
        ViscousForm::Morris | ViscousForm::FullStress => 1.0,
        ViscousForm::Cleary | ViscousForm::Printed => 3.0 * model.kappa / (2.0 * (model.dim as f64 + 2.0)),
    }
}
