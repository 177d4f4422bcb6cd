//! Viscous term of the momentum equation, paper eq 49 in Cleary's consistent form
//! (Cleary 1998; Monaghan 2005):
//!
//! a_a = sum_b (m_b / (rho_a rho_b)) kappa mu_bar_ab (v_ab . x_ab) / (r^2 + eta^2) nabla_a W_ab,
//! mu_bar_ab = 2 mu_a mu_b / (mu_a + mu_b) (harmonic mean), kappa = 2 (d + 2).
//!
//! For a smooth field this tends to (mu/rho) (Laplacian v + 2 grad div v), i.e. (mu/rho) Laplacian v
//! in incompressible flow. The paper prints the coefficient 4 mu_a mu_b/(mu_a + mu_b) = 2 mu_bar,
//! i.e. kappa = 2: a factor (d + 2) too small (1/4 of the viscosity in 2D). Both are available
//! ([`kappa`]); docs/model.md records the correction. The pair force is along x_ab, so linear and
//! angular momentum are conserved exactly.
use crate::case::ViscousForm;
use crate::vec2::{dot, scale, V2};

/// The coefficient kappa: 2(d+2) for Cleary's form, 2 for the form printed in eq 49 (0 for the
/// Morris and full-stress forms, which have no kappa).
pub fn kappa(form: ViscousForm, dim: usize) -> f64 {
    match form {
        ViscousForm::Cleary => 2.0 * (dim as f64 + 2.0),
        ViscousForm::Printed => 2.0,
        ViscousForm::Morris | ViscousForm::FullStress => 0.0,
    }
}

/// Harmonic mean 2 mu_a mu_b / (mu_a + mu_b) (0 when both are 0).
#[inline(always)]
pub fn harmonic_mean(a: f64, b: f64) -> f64 {
    let s = a + b;
    if s > 0.0 {
        2.0 * a * b / s
    } else {
        0.0
    }
}

/// Viscous acceleration of a due to b (m/s2), physical (unscaled) units.
#[inline(always)]
pub fn viscous_acc(m_b: f64, rho_a: f64, rho_b: f64, kappa: f64, mu_bar: f64, v_ab: V2, x_ab: V2, r2: f64, eta2: f64, grad: V2) -> V2 {
    let c = m_b / (rho_a * rho_b) * kappa * mu_bar * dot(v_ab, x_ab) / (r2 + eta2);
    scale(grad, c)
}
