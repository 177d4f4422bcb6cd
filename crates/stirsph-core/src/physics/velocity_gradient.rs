//! SPH velocity gradient and the equivalent strain rate.
//! (grad v)_a,ij = dv_i/dx_j = sum_b (m_b/rho_b) (v_b - v_a)_i (nabla_a W_ab)_j, exact for linear
//! fields on a full support; eps_eq = sqrt(2/3 D:D) with D = (L + L^T)/2.
use crate::vec2::V2;

/// Contribution of b to L_a = grad v_a, as [[L_xx, L_xy], [L_yx, L_yy]].
#[inline(always)]
pub fn velocity_gradient(vol_b: f64, v_ba: V2, grad: V2) -> [[f64; 2]; 2] {
    [
        [vol_b * v_ba[0] * grad[0], vol_b * v_ba[0] * grad[1]],
        [vol_b * v_ba[1] * grad[0], vol_b * v_ba[1] * grad[1]],
    ]
}

/// D:D of the symmetric part of L (2D plane flow).
#[inline(always)]
pub fn d_double_dot(l: [[f64; 2]; 2]) -> f64 {
    let dxy = 0.5 * (l[0][1] + l[1][0]);
    l[0][0] * l[0][0] + l[1][1] * l[1][1] + 2.0 * dxy * dxy
}

/// Equivalent strain rate sqrt(2/3 D:D) (1/s).
#[inline(always)]
pub fn equivalent_strain_rate(l: [[f64; 2]; 2]) -> f64 {
    (2.0 / 3.0 * d_double_dot(l)).sqrt()
}
