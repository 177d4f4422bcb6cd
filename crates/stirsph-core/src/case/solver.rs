//! `[solver]` and `[solver.quasi_static]` of the case: the scheme and its numerical keys.
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum SchemeKind {
    WcsphVerlet,
    QuasiStatic,
}

/// The flow regime whose defaults the case loader applied (python/stirsph/case.py,
/// `REGIME_DEFAULTS`): the core reads the resolved keys, this only records the choice.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Regime {
    /// The paper's scheme: no density diffusion, no shifting.
    #[default]
    Viscous,
    /// delta+-SPH with its published constants: density_diffusion 0.1, particle_shifting 1.
    Inertial,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum DensityKind {
    /// d rho/dt = sum_b m_b v_ab . nabla_a W_ab (paper eq 48).
    #[default]
    Continuity,
    /// rho_a = k sum_b m_b W_ab (`physics/summation_density.rs`).
    Summation,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum EquationOfState {
    /// P = c^2 rho (paper eq 53).
    Paper,
    /// P = c^2 (rho - rho0).
    Gauge,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ViscousForm {
    /// Morris et al. (1997) with the harmonic-mean viscosity: (mu/rho) Laplacian v, second-moment accurate.
    Morris,
    /// Morris plus grad(mu).(grad v)^T (`physics/viscous_full_stress.rs`): div(mu (grad v + grad v^T)) / rho for div v = 0.
    FullStress,
    /// Eq 49 with Cleary's 2(d+2) normalisation (consistent with mu Laplacian v).
    Cleary,
    /// Eq 49 exactly as printed (coefficient 4 mu_a mu_b/(mu_a+mu_b)).
    Printed,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum BoundaryVelocity {
    Extrapolated,
    Prescribed,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    pub scheme: SchemeKind,
    pub end_time: f64,
    pub max_steps: u64,
    pub inertia_scaling: f64,
    pub density_variation: f64,
    pub mach_max: f64,
    pub equation_of_state: EquationOfState,
    pub artificial_viscosity: f64,
    pub xsph: f64,
    /// Flow regime whose defaults the loader applied (informational in the core).
    #[serde(default)]
    pub regime: Regime,
    /// delta+-SPH particle shifting coefficient C with the Taylor correction (wcsph-verlet;
    /// `physics/particle_shifting.rs`); 0 switches it off.
    #[serde(default)]
    pub particle_shifting: f64,
    /// delta of the delta-SPH density diffusion in the continuity equation (wcsph-verlet with
    /// continuity density; `physics/density_diffusion.rs`, Antuono et al. 2010); 0 switches it off.
    #[serde(default)]
    pub density_diffusion: f64,
    /// How the explicit scheme gets the density: continuity (eq 48) or kernel summation
    /// (`physics/summation_density.rs`).
    #[serde(default)]
    pub density: DensityKind,
    pub viscous_form: ViscousForm,
    pub boundary_velocity: BoundaryVelocity,
    pub cfl_acoustic: f64,
    pub cfl_viscous: f64,
    pub cfl_thermal: f64,
    pub cfl_force: f64,
    pub warn_reynolds: f64,
    pub warn_mach: f64,
    /// false: particles do not move, only the energy equation is integrated (thermal-only cases).
    #[serde(default = "default_true")]
    pub flow: bool,
    pub quasi_static: QuasiStatic,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ViscousOperator {
    /// Morris's Laplacian form div(mu grad v) with the harmonic-mean mu (drops grad(mu).(grad v)^T).
    Laplacian,
    /// The Laplacian form plus grad(mu).(grad v)^T: div(mu (grad v + grad v^T)) for div v = 0.
    FullStress,
    /// Cleary's central pair form with the fourth-moment correction (`physics/central_moment.rs`):
    /// div(mu (2 D + tr D I)), objective, divergence form; its pair dissipation is the heating.
    Central,
}

/// The linear solver of the quasi-static scheme (`schemes/quasi_static/solver.rs`).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum LinearSolverKind {
    /// BiCGSTAB preconditioned by the LDL^T of the symmetric part of the scaled system (LU fallback).
    #[default]
    LdltBicgstab,
    /// Sparse LU per solve (with `reuse_factorisation`, the stale LU as preconditioner).
    Lu,
}

/// The plastic heating of a particle between two velocity solves (`schemes/quasi_static/mod.rs`).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum HeatingBetweenSolves {
    /// The particle's own heating and viscosity at the last solve, carried with it:
    /// q_a min(1, mu(T_a) / mu_a,solve).
    #[default]
    Carried,
    /// The solve's heating where the particle now is (the snapshot's moving-least-squares fit),
    /// with the viscosity the solve had there: q_loc min(1, mu(T_a) / mu_loc).
    Sampled,
}

/// The layer between the pin and its neighbouring particles (`schemes/quasi_static/wall_layer.rs`).
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum WallLayer {
    /// The tool pairs of a particle see the harmonic-mean viscosity of a layer whose temperature
    /// runs linearly from the particle's to the wall's, extrapolated with the particle's gradient.
    #[default]
    Extrapolated,
    /// The tool pairs see the particle's own viscosity (the scheme before 2026-12-21).
    None,
}

/// Parameters of the `quasi-static` scheme (`schemes/quasi_static`).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct QuasiStatic {
    pub refresh_every: u64,
    pub refresh_mu_change: f64,
    /// Re-solve as soon as the heating of the last step differs from the last solve's by this
    /// fraction (0: off).
    pub refresh_heating_change: f64,
    pub picard_tol: f64,
    pub picard_max: u64,
    /// The nonlinear iteration on ln mu (`schemes/quasi_static/picard.rs`).
    #[serde(default)]
    pub picard_method: crate::schemes::quasi_static::picard::PicardMethod,
    pub advection_cfl: f64,
    pub advection_angle_max: f64,
    #[serde(rename = "heating_dT_max")]
    pub heating_dt_max: f64,
    pub shifting: f64,
    pub viscous_operator: ViscousOperator,
    pub pressure_stabilisation: f64,
    /// Defaulted for checkpoints written before the key existed.
    #[serde(default)]
    pub linear_solver: LinearSolverKind,
    pub reuse_factorisation: bool,
    /// Defaulted for checkpoints written before the key existed.
    #[serde(default = "default_linear_tolerance")]
    pub linear_tolerance: f64,
    pub heating_between_solves: HeatingBetweenSolves,
    /// The pin's wall layer (central operator only).
    pub wall_layer: WallLayer,
}

fn default_linear_tolerance() -> f64 {
    crate::schemes::quasi_static::solver::TOL
}

fn default_true() -> bool {
    true
}
