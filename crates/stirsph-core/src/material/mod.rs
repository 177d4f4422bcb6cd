//! Viscosity laws mu(T, eps_eq) and thermal properties of the workpiece.
//!
//! `eps_eq` is the equivalent (von Mises) strain rate sqrt(2/3 D:D) throughout; the power law of
//! verification case V3 is written in gamma_dot = sqrt(2 D:D) = sqrt(3) eps_eq and converts.
pub mod linear_temperature;
pub mod power_law;
pub mod radial_power;
pub mod sheppard_wright;

use serde::{Deserialize, Serialize};

use crate::case::{Material, ViscosityLawKind, CELSIUS_TO_KELVIN};
pub use linear_temperature::LinearTemperature;
pub use power_law::PowerLaw;
pub use radial_power::RadialPower;
pub use sheppard_wright::SheppardWright;

/// A viscosity law, evaluated per particle.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum ViscosityLaw {
    Constant(f64),
    LinearTemperature(LinearTemperature),
    SheppardWright(SheppardWright),
    PowerLaw(PowerLaw),
    RadialPower(RadialPower),
}

impl ViscosityLaw {
    pub fn from_case(m: &Material) -> Self {
        let t_melt = m.t_melt_c + CELSIUS_TO_KELVIN;
        match m.viscosity_law {
            ViscosityLawKind::Constant => ViscosityLaw::Constant(m.viscosity),
            ViscosityLawKind::LinearTemperature => {
                let p = &m.linear_temperature;
                ViscosityLaw::LinearTemperature(LinearTemperature {
                    a: p.a,
                    m: p.m,
                    t_ref: p.t_ref_c + CELSIUS_TO_KELVIN,
                    t_melt,
                    mu_min: p.mu_min_fraction * p.a,
                })
            }
            ViscosityLawKind::SheppardWright => {
                let p = &m.sheppard_wright;
                ViscosityLaw::SheppardWright(SheppardWright {
                    alpha: p.alpha,
                    n: p.n,
                    q: p.q,
                    a: p.a,
                    eps_min: p.strain_rate_min,
                    mu_max: p.mu_max,
                    mu_min: p.mu_min,
                    t_solidus: t_melt,
                    softening_range: p.softening_range,
                })
            }
            ViscosityLawKind::PowerLaw => {
                let p = &m.power_law;
                ViscosityLaw::PowerLaw(PowerLaw { k: p.k, n: p.n, gamma_min: p.gamma_dot_min, mu_max: p.mu_max })
            }
            ViscosityLawKind::RadialPower => {
                let p = &m.radial_power;
                // The centre is set by `Model::from_case` (the pin centre at t = 0).
                ViscosityLaw::RadialPower(RadialPower { mu1: p.mu1, r1: p.r1, exponent: p.exponent, centre: [0.0, 0.0] })
            }
        }
    }

    /// Viscosity (Pa s) at temperature `t` (K) and equivalent strain rate `eps_eq` (1/s).
    #[inline]
    pub fn mu(&self, t: f64, eps_eq: f64) -> f64 {
        match self {
            ViscosityLaw::Constant(mu) => *mu,
            ViscosityLaw::LinearTemperature(l) => l.mu(t),
            ViscosityLaw::SheppardWright(l) => l.mu(t, eps_eq),
            ViscosityLaw::PowerLaw(l) => l.mu(eps_eq),
            ViscosityLaw::RadialPower(l) => l.mu1,
        }
    }

    /// Viscosity (Pa s) of a particle at position `x` (m): as [`ViscosityLaw::mu`], except for the
    /// spatial `radial-power` field.
    #[inline]
    pub fn mu_at(&self, t: f64, eps_eq: f64, x: crate::vec2::V2) -> f64 {
        match self {
            ViscosityLaw::RadialPower(l) => l.mu(x),
            _ => self.mu(t, eps_eq),
        }
    }

    /// True when the law depends on the strain rate (the schemes then compute it each step).
    pub fn needs_strain_rate(&self) -> bool {
        matches!(self, ViscosityLaw::SheppardWright(_) | ViscosityLaw::PowerLaw(_))
    }

    /// The largest viscosity the law can give: bounds the sound speed and the viscous time step.
    pub fn mu_upper_bound(&self, t0: f64, eps_ref: f64) -> f64 {
        match self {
            ViscosityLaw::Constant(mu) => *mu,
            ViscosityLaw::LinearTemperature(l) => l.mu(t0.min(l.t_ref)),
            ViscosityLaw::SheppardWright(l) => l.mu(t0, eps_ref),
            ViscosityLaw::PowerLaw(l) => l.mu(eps_ref),
            ViscosityLaw::RadialPower(l) => l.mu1,
        }
    }
}

/// Thermal properties of one material (constant in this version).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Thermal {
    pub density: f64,
    pub specific_heat: f64,
    pub conductivity: f64,
}
