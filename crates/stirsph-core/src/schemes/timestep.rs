//! Time-step controller of the explicit scheme: the smallest of the acoustic, viscous, thermal
//! and force limits, with the name of the one that binds.
//!
//! dt_acoustic = C_a h / (c_eff + |v|max)
//! dt_viscous  = C_v h^2 s rho0 / mu_max       (s: inertia scaling)
//! dt_thermal  = C_t h^2 (rho c_p / k)_min
//! dt_force    = C_f sqrt(h / |a|max)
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
    if let Some(t) = model.tool_thermal {
        diff = diff.max(t.conductivity / (t.density * t.specific_heat));
    }
    let dts = [
        model.cfl_acoustic * h / (model.c_eff + vmax),
        if mumax > 0.0 { model.cfl_viscous * h * h * model.s * th.density / mumax } else { f64::INFINITY },
        if diff > 0.0 { model.cfl_thermal * h * h / diff } else { f64::INFINITY },
        if amax > 0.0 { model.cfl_force * (h / amax).sqrt() } else { f64::INFINITY },
    ];
    let mut k = 0;
    for i in 1..4 {
        if dts[i] < dts[k] {
            k = i;
        }
    }
    (dts[k], k)
}
