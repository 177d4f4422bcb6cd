//! Heat conduction, paper eqs 38 and 50 (Cleary and Monaghan 1999):
//! c_p,a dT_a/dt = sum_b (m_b/(rho_a rho_b)) (4 k_a k_b/(k_a + k_b)) (T_a - T_b) (x_ab . nabla_a W_ab)/(r^2 + eta^2).
//! The harmonic mean keeps the flux continuous across a jump in k; the pair term is antisymmetric
//! (heat leaving a enters b), so energy is conserved exactly.
use crate::vec2::{dot, V2};

/// Heat per unit mass of a (W/kg) conducted from b; `vol_b` = m_b / rho_b is b's volume (area in
/// 2D) and `rho_a` the density of a's material (the tool's own density for tool particles).
#[inline(always)]
pub fn conduction(vol_b: f64, rho_a: f64, k_a: f64, k_b: f64, t_a: f64, t_b: f64, x_ab: V2, r2: f64, eta2: f64, grad: V2) -> f64 {
    let ks = k_a + k_b;
    if ks <= 0.0 {
        return 0.0;
    }
    vol_b / rho_a * (4.0 * k_a * k_b / ks) * (t_a - t_b) * dot(x_ab, grad) / (r2 + eta2)
}
