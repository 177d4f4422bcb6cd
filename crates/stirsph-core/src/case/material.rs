//! `[material]` of the case: the workpiece's properties and its viscosity law's parameters.
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ViscosityLawKind {
    Constant,
    LinearTemperature,
    SheppardWright,
    PowerLaw,
    RadialPower,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    pub library: String,
    pub density: f64,
    pub specific_heat: f64,
    pub conductivity: f64,
    pub beta: f64,
    #[serde(rename = "T_melt_C")]
    pub t_melt_c: f64,
    /// Zone thresholds of the material-point histories (C; `history.rs`): the time each
    /// material point spends at or above each is recorded.
    #[serde(rename = "zone_thresholds_C", default)]
    pub zone_thresholds_c: Vec<f64>,
    /// Activation energy Q of the Zener-Hollomon parameter of the strain histories (J/mol) when
    /// the law is not sheppard-wright (which uses its own Q); 0: none known, Z not recorded.
    #[serde(default)]
    pub activation_energy: f64,
    /// Strain rate at or above which a material point is being stirred (1/s): its Z_end is the
    /// Z of the last step it was (`strain_history.rs`).
    #[serde(default = "default_stir_strain_rate")]
    pub stir_strain_rate: f64,
    /// The stir-zone grain size fit (`grain_size.rs`).
    #[serde(default)]
    pub grain_size: crate::grain_size::GrainSizeParams,
    pub viscosity_law: ViscosityLawKind,
    pub viscosity: f64,
    pub linear_temperature: LinearTemperatureParams,
    pub sheppard_wright: SheppardWrightParams,
    pub power_law: PowerLawParams,
    /// Thermal properties of the second material of a box (x < domain.interface_x).
    #[serde(default)]
    pub second: SecondMaterial,
    pub radial_power: RadialPowerParams,
}

/// mu = mu1 (r / r1)^exponent, r the distance from the pin centre at t = 0 (verification V4b).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RadialPowerParams {
    pub mu1: f64,
    pub r1: f64,
    pub exponent: f64,
}

#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SecondMaterial {
    pub density: f64,
    pub specific_heat: f64,
    pub conductivity: f64,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LinearTemperatureParams {
    #[serde(rename = "A")]
    pub a: f64,
    pub m: f64,
    #[serde(rename = "T_ref_C")]
    pub t_ref_c: f64,
    pub mu_min_fraction: f64,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SheppardWrightParams {
    pub alpha: f64,
    pub n: f64,
    #[serde(rename = "Q")]
    pub q: f64,
    #[serde(rename = "A")]
    pub a: f64,
    pub strain_rate_min: f64,
    pub mu_max: f64,
    pub mu_min: f64,
    pub softening_range: f64,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PowerLawParams {
    #[serde(rename = "K")]
    pub k: f64,
    pub n: f64,
    pub gamma_dot_min: f64,
    pub mu_max: f64,
}


fn default_stir_strain_rate() -> f64 {
    1.0
}
