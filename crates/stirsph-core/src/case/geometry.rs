//! `[particles]`, `[domain]` and `[tool]` of the case: resolution, plate and pin.
use crate::kernel::KernelKind;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Particles {
    pub dx: f64,
    pub h_over_dx: f64,
    pub kernel: KernelKind,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum DomainKind {
    FswPlate,
    Channel,
    Annulus,
    /// Rectangle [0, length] x [0, width] with wall particles around it and no tool.
    Box,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    pub kind: DomainKind,
    pub length: f64,
    pub width: f64,
    pub joint_y: f64,
    pub outer_radius: f64,
    pub top_wall_velocity: f64,
    pub body_force_x: f64,
    /// box: particles that start at x < interface_x are of `material.second` (none when <= 0).
    #[serde(default)]
    pub interface_x: f64,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ToolThermal {
    Adiabatic,
    Conducting,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Tool {
    pub radius: f64,
    pub x0: f64,
    pub y0: f64,
    pub travel_speed: f64,
    pub angular_velocity: f64,
    pub thermal: ToolThermal,
    pub density: f64,
    pub specific_heat: f64,
    pub conductivity: f64,
}
