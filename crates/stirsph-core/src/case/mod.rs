//! The case schema as the core receives it: the resolved case of `cases/defaults.toml` (every key
//! present, temperatures in degrees Celsius as in the file) without its `[output]` table.
//!
//! The Python loader (`python/stirsph/case.py`) validates every key with a message naming the key,
//! its value, what is allowed and the unit; these serde structs (`deny_unknown_fields`) are the
//! backstop, and [`Case::validate`] repeats the checks the core relies on.
use serde::{Deserialize, Serialize};

mod geometry;
mod material;
mod solver;
mod thermal;
pub use geometry::*;
pub use material::*;
pub use solver::*;
pub use thermal::*;

/// Offset between degrees Celsius and kelvin.
pub const CELSIUS_TO_KELVIN: f64 = 273.15;

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: String,
    pub solver: Solver,
    pub particles: Particles,
    pub domain: Domain,
    pub tool: Tool,
    pub material: Material,
    pub thermal: Thermal,
    /// A moving line heat source (verification V6); none when its power is 0.
    #[serde(default)]
    pub source: Source,
    /// The coupled model (issue #16): the flow solved only in a zone around the tool.
    #[serde(default)]
    pub coupling: Coupling,
}

/// `[coupling]`: the velocity of the workpiece is solved only in a disc of radius `zone_radius`
/// around the pin centre (the local SPH flow zone, moving with the tool); a ring one kernel
/// support wide outside it is held at rest as the zone's outer velocity condition, and the rest
/// of the plate is rigid and only conducts heat (`schemes/quasi_static/zone.rs`).
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Coupling {
    pub enabled: bool,
    /// Radius of the flow zone about the pin centre (m).
    #[serde(default)]
    pub zone_radius: f64,
}

#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Source {
    /// Heat per unit thickness (W/m): q / d for a source q through a plate of thickness d.
    pub power: f64,
    /// Speed along +x (m/s).
    pub speed: f64,
    /// Position at t = 0 (m).
    pub x0: f64,
    pub y0: f64,
    /// Gaussian radius r_s: heat per unit volume power / (pi r_s^2) exp(-r^2 / r_s^2) (m).
    pub radius: f64,
}

/// A case the core cannot run, with the dotted key at fault.
#[derive(Debug, thiserror::Error)]
#[error("{key} = {value}: {message}")]
pub struct CaseError {
    pub key: String,
    pub value: String,
    pub message: String,
}

fn require(ok: bool, key: &str, value: f64, message: &str) -> Result<(), CaseError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(CaseError { key: key.into(), value: format!("{value}"), message: message.into() })
    }
}

impl Case {
    /// Parses the JSON form of a resolved case and validates it.
    pub fn from_json(json: &str) -> Result<Case, CaseError> {
        let case: Case = serde_json::from_str(json).map_err(|e| CaseError {
            key: "case".into(),
            value: "(json)".into(),
            message: e.to_string(),
        })?;
        case.validate()?;
        Ok(case)
    }

    /// The checks the core relies on (the Python loader makes them first, with the same keys).
    pub fn validate(&self) -> Result<(), CaseError> {
        let s = &self.solver;
        require(s.end_time > 0.0, "solver.end_time", s.end_time, "allowed > 0 (unit s)")?;
        let z = &self.material.zone_thresholds_c;
        if z.len() > crate::particles::MAX_ZONE_THRESHOLDS || z.iter().any(|t| !(t.is_finite() && *t > -273.15)) {
            return Err(CaseError { key: "material.zone_thresholds_C".into(), value: format!("{z:?}"), message: format!("allowed at most {} temperatures above absolute zero (unit C)", crate::particles::MAX_ZONE_THRESHOLDS) });
        }
        require(s.inertia_scaling >= 1.0, "solver.inertia_scaling", s.inertia_scaling, "allowed >= 1 (unit -)")?;
        require(s.xsph >= 0.0 && s.xsph <= 1.0, "solver.xsph", s.xsph, "allowed in [0, 1] (unit -)")?;
        require(s.particle_shifting >= 0.0 && s.particle_shifting <= 10.0, "solver.particle_shifting", s.particle_shifting, "allowed in [0, 10], 0 switches shifting off (unit -)")?;
        require(s.density_diffusion >= 0.0 && s.density_diffusion <= 1.0, "solver.density_diffusion", s.density_diffusion, "allowed in [0, 1], 0 switches the density diffusion off (unit -)")?;
        let q = &s.quasi_static;
        require(q.refresh_every >= 1, "solver.quasi_static.refresh_every", q.refresh_every as f64, "allowed integer >= 1 (unit -)")?;
        require(q.refresh_mu_change >= 0.0, "solver.quasi_static.refresh_mu_change", q.refresh_mu_change, "allowed >= 0, 0 switches the trigger off (unit -)")?;
        require(q.refresh_heating_change >= 0.0 && q.refresh_heating_change < 1.0, "solver.quasi_static.refresh_heating_change", q.refresh_heating_change, "allowed in [0, 1), 0 switches the trigger off (unit -)")?;
        require(q.picard_max >= 1, "solver.quasi_static.picard_max", q.picard_max as f64, "allowed integer >= 1 (unit -)")?;
        require(q.picard_tol > 0.0, "solver.quasi_static.picard_tol", q.picard_tol, "allowed > 0 (unit -)")?;
        require(q.advection_cfl > 0.0 && q.advection_cfl <= 1.0, "solver.quasi_static.advection_cfl", q.advection_cfl, "allowed in (0, 1] (unit -)")?;
        require(q.advection_angle_max > 0.0 && q.advection_angle_max <= 0.5, "solver.quasi_static.advection_angle_max", q.advection_angle_max, "allowed in (0, 0.5] (unit rad)")?;
        require(q.heating_dt_max > 0.0, "solver.quasi_static.heating_dT_max", q.heating_dt_max, "allowed > 0 (unit K)")?;
        require(q.shifting >= 0.0, "solver.quasi_static.shifting", q.shifting, "allowed >= 0 (unit -)")?;
        require(q.linear_tolerance > 0.0 && q.linear_tolerance <= 1e-3, "solver.quasi_static.linear_tolerance", q.linear_tolerance, "allowed in (0, 1e-3] (unit -)")?;
        require(q.pressure_stabilisation > 0.0, "solver.quasi_static.pressure_stabilisation", q.pressure_stabilisation, "allowed > 0 (unit -)")?;
        let c = &self.coupling;
        if c.enabled {
            if s.scheme != SchemeKind::QuasiStatic || self.domain.kind != DomainKind::FswPlate {
                return Err(CaseError { key: "coupling.enabled".into(), value: "true".into(), message: "allowed only with solver.scheme = \"quasi-static\" and domain.kind = \"fsw-plate\" (unit -)".into() });
            }
            let min = self.tool.radius + self.particles.kernel.support_q() * self.particles.h_over_dx * self.particles.dx;
            require(c.zone_radius >= min, "coupling.zone_radius", c.zone_radius, &format!("allowed >= tool.radius + one kernel support = {min:e} (unit m)"))?;
        }
        let p = &self.particles;
        require(p.dx > 0.0, "particles.dx", p.dx, "allowed > 0 (unit m)")?;
        require((1.0..=2.5).contains(&p.h_over_dx), "particles.h_over_dx", p.h_over_dx, "allowed in [1, 2.5] (unit -)")?;
        let m = &self.material;
        require(m.density > 0.0, "material.density", m.density, "allowed > 0 (unit kg/m3)")?;
        require(m.specific_heat > 0.0, "material.specific_heat", m.specific_heat, "allowed > 0 (unit J/(kg K))")?;
        require(m.conductivity >= 0.0, "material.conductivity", m.conductivity, "allowed >= 0 (unit W/(m K))")?;
        require(m.activation_energy >= 0.0, "material.activation_energy", m.activation_energy, "allowed >= 0 (unit J/mol)")?;
        require(m.stir_strain_rate > 0.0, "material.stir_strain_rate", m.stir_strain_rate, "allowed > 0 (unit 1/s)")?;
        let g = &m.grain_size;
        if g.law == crate::grain_size::GrainSizeLaw::Power {
            require(g.a > 0.0, "material.grain_size.a", g.a, "allowed > 0 for law \"power\" (unit um)")?;
            require(g.b > 0.0, "material.grain_size.b", g.b, "allowed > 0 for law \"power\" (unit -)")?;
        }
        if g.law == crate::grain_size::GrainSizeLaw::LogLinear {
            require(g.a.is_finite(), "material.grain_size.a", g.a, "allowed finite for law \"log-linear\" (unit 1/um)")?;
            require(g.b > 0.0, "material.grain_size.b", g.b, "allowed > 0 for law \"log-linear\" (unit 1/um)")?;
        }
        if self.source.power != 0.0 {
            require(self.source.radius > 0.0, "source.radius", self.source.radius, "allowed > 0 (unit m)")?;
        }
        let t = &self.tool;
        require(t.radius > 0.0, "tool.radius", t.radius, "allowed > 0 (unit m)")?;
        let d = &self.domain;
        match d.kind {
            DomainKind::FswPlate => {
                require(d.length > 0.0, "domain.length", d.length, "allowed > 0 (unit m)")?;
                require(d.width > 0.0, "domain.width", d.width, "allowed > 0 (unit m)")?;
                let inside = t.x0 - t.radius >= 0.0
                    && t.x0 + t.radius <= d.length
                    && t.y0 - t.radius >= 0.0
                    && t.y0 + t.radius <= d.width;
                require(inside, "tool.radius", t.radius, "the pin must lie inside the plate (unit m)")?;
                let per = 2.0 * std::f64::consts::PI * t.radius / p.dx;
                require(per >= 10.0, "particles.dx", p.dx, "must leave at least 10 particles around the pin (unit m)")?;
            }
            DomainKind::Channel => {
                require(d.width >= 4.0 * p.dx, "domain.width", d.width, "allowed >= 4 dx (unit m)")?;
                require(d.length >= 3.0 * p.dx * p.h_over_dx * self.particles.kernel.support_q(), "domain.length", d.length, "allowed >= 3 kernel supports (unit m)")?;
            }
            DomainKind::Box => {
                require(d.length >= 4.0 * p.dx, "domain.length", d.length, "allowed >= 4 dx (unit m)")?;
                require(d.width >= 4.0 * p.dx, "domain.width", d.width, "allowed >= 4 dx (unit m)")?;
                if d.interface_x > 0.0 {
                    let m2 = &self.material.second;
                    require(m2.density > 0.0, "material.second.density", m2.density, "allowed > 0 (unit kg/m3)")?;
                    require(m2.specific_heat > 0.0, "material.second.specific_heat", m2.specific_heat, "allowed > 0 (unit J/(kg K))")?;
                    require(m2.conductivity >= 0.0, "material.second.conductivity", m2.conductivity, "allowed >= 0 (unit W/(m K))")?;
                }
            }
            DomainKind::Annulus => {
                require(d.outer_radius > t.radius + 4.0 * p.dx, "domain.outer_radius", d.outer_radius, "allowed > tool.radius + 4 dx (unit m)")?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::testing::default_case;

    /// A negative or too large shifting coefficient is refused with the key, the value, what is
    /// allowed and the unit.
    #[test]
    fn particle_shifting_out_of_range_names_the_key() {
        for bad in [-0.5, 11.0] {
            let mut c = default_case();
            c.solver.particle_shifting = bad;
            let e = c.validate().unwrap_err();
            assert_eq!(e.key, "solver.particle_shifting");
            assert_eq!(e.value, format!("{bad}"));
            assert!(e.message.contains("allowed in [0, 10]") && e.message.contains("(unit -)"), "{}", e.message);
        }
        let mut c = default_case();
        c.solver.particle_shifting = 1.0;
        assert!(c.validate().is_ok());
    }

    /// A negative or too large density diffusion delta (or NaN) is refused with the key, the
    /// value, what is allowed and the unit; the published 0.1 and the bounds 0 and 1 pass.
    #[test]
    fn density_diffusion_out_of_range_names_the_key() {
        for bad in [-0.1, 1.5, f64::NAN] {
            let mut c = default_case();
            c.solver.density_diffusion = bad;
            let e = c.validate().unwrap_err();
            assert_eq!(e.key, "solver.density_diffusion");
            assert_eq!(e.value, format!("{bad}"));
            assert!(e.message.contains("allowed in [0, 1]") && e.message.contains("(unit -)"), "{}", e.message);
        }
        for good in [0.0, 0.1, 1.0] {
            let mut c = default_case();
            c.solver.density_diffusion = good;
            assert!(c.validate().is_ok());
        }
    }
}
