//! `[thermal]` of the case: the initial field, the losses, the walls and the conduction operator.
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Thermal {
    #[serde(rename = "T0_C")]
    pub t0_c: f64,
    pub h_edge: f64,
    pub h_face: f64,
    pub thickness: f64,
    /// Thermal condition of the wall particles.
    #[serde(default)]
    pub walls: ThermalWalls,
    /// Temperature of fixed walls (C).
    #[serde(rename = "wall_T_C", default)]
    pub wall_t_c: f64,
    /// Which edges carry the edge losses h_edge.
    #[serde(default)]
    pub edges: LossEdges,
    /// Initial temperature field.
    #[serde(default)]
    pub initial: InitialTemperature,
    /// Temperature of the initial field (C): uniform value, Gaussian peak, or the x < interface_x side of a step.
    #[serde(rename = "T_init_C", default)]
    pub t_init_c: f64,
    /// Centre of the Gaussian initial field (m).
    #[serde(default)]
    pub initial_centre: [f64; 2],
    /// Radius s0 of the Gaussian initial field, T - T0 = (T_init - T0) exp(-r^2 / s0^2) (m).
    #[serde(default = "default_radius")]
    pub initial_radius: f64,
    /// The conduction operator's scale (`physics/laplacian_moment.rs`, `lattice_moment`).
    #[serde(default)]
    pub conduction: ConductionForm,
}

/// Scale of the Cleary-Monaghan conduction sum (paper eqs 38 and 50).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ConductionForm {
    /// Every pair coefficient divided by the sum's second moment on the lattice of the case's
    /// kernel, h/dx and eta (`physics/laplacian_moment.rs`, `lattice_moment`): the operator's
    /// conductivity is k in the interior of a lattice, where the printed sum gives m_L k.
    #[default]
    LatticeNormalised,
    /// Eqs 38 and 50 as printed.
    ClearyMonaghan,
}

fn default_radius() -> f64 {
    1.0e-3
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ThermalWalls {
    /// No heat crosses the walls.
    #[default]
    Adiabatic,
    /// Wall particles stay at thermal.wall_T_C and conduct with the workpiece (Dirichlet).
    Fixed,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum LossEdges {
    #[default]
    All,
    /// Only the edge x = domain.length (box, fsw-plate).
    #[serde(rename = "x_max")]
    XMax,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum InitialTemperature {
    /// T = T0 everywhere.
    #[default]
    Ambient,
    /// T = T_init everywhere.
    Uniform,
    /// T = T0 + (T_init - T0) exp(-|x - initial_centre|^2 / initial_radius^2).
    Gaussian,
    /// T = T_init for x < domain.interface_x, T0 elsewhere.
    Step,
}
