//! Monaghan's artificial viscosity Pi_ab (paper eq 49; Monaghan 1992):
//! Pi_ab = -alpha c mu_ab / rho_bar_ab when v_ab . x_ab < 0, else 0,
//! mu_ab = h v_ab . x_ab / (r^2 + eta^2), rho_bar_ab = (rho_a + rho_b)/2;
//! the acceleration is a_a = - sum_b m_b Pi_ab nabla_a W_ab. It acts along x_ab (conserves linear
//! and angular momentum). `c` is the wave speed of the scaled system.
use crate::vec2::{dot, scale, V2};

#[inline(always)]
pub fn pi_ab(alpha: f64, c: f64, h: f64, v_ab: V2, x_ab: V2, r2: f64, eta2: f64, rho_a: f64, rho_b: f64) -> f64 {
    let vr = dot(v_ab, x_ab);
    if vr >= 0.0 || alpha == 0.0 {
        return 0.0;
    }
    let mu_ab = h * vr / (r2 + eta2);
    -alpha * c * mu_ab / (0.5 * (rho_a + rho_b))
}

#[inline(always)]
pub fn artificial_viscosity_acc(m_b: f64, pi: f64, grad: V2) -> V2 {
    scale(grad, -m_b * pi)
}
