//! Full-stress correction of the Laplacian (Morris) viscous form, `solver.viscous_form =
//! "full-stress"`: the term the Laplacian form drops where mu varies.
//!
//! Continuum: div(mu (grad v + grad v^T)) = div(mu grad v) + E, with
//! E_i = sum_j (d_i v_j)(d_j mu) + mu d_i (div v), i.e. E = grad(mu).(grad v)^T for div v = 0
//! (the mu grad(div v) part is left out, as in the quasi-static scheme's operator). The Morris sum
//! (`viscous_morris.rs`) carries div(mu grad v); this file adds E_a / rho_a to the acceleration.
//!
//! Discrete (the corrected gradients of `schemes/quasi_static/geometry.rs`):
//!
//! ```text
//! B_a        = sum_b V_b nabla_a W_ab (x) x_ba                      (b over all neighbours)
//! L_a,ij     = sum_b (v_b - v_a)_i (B_a^-1 V_b nabla_a W_ab)_j       (= dv_i/dx_j, exact if linear)
//! B^w_a      = the same sum over workpiece neighbours only
//! (grad mu)_a = (B^w_a)^-1 sum_b V_b (mu_b - mu_a) nabla_a W_ab,  capped at |grad mu| h <= mu_a
//! E_a,i      = sum_j L_a,ji (grad mu)_a,j
//! a_a       += E_a / rho_a
//! ```
//!
//! Boundary particles enter L at the Morris ghost velocity (the fluid's relative velocity
//! extrapolated through the wall, `boundary_velocity.rs`), and not grad mu (mu lives on the
//! workpiece). The cap keeps E from dominating the Laplacian on the soft side of a front where mu
//! jumps by orders of magnitude within one spacing (the weld's layer at the melting point); V4b
//! has |grad mu| h / mu = 2 h / r <= 0.52 and is untouched. E is not a pair force: linear momentum
//! is conserved only to discretisation error where mu varies (exactly where it is uniform, since
//! then grad mu = 0 to rounding).
use crate::vec2::{dot, norm, scale, V2};

/// 2x2 matrix, row-major: m[i][j].
pub type M2 = [[f64; 2]; 2];

/// Bound of |grad mu| h / mu_a (as `schemes/quasi_static/geometry.rs`).
pub const GRAD_MU_CAP: f64 = 1.0;

/// Contribution V_b nabla_a W_ab (x) x_ba of b to the correction matrix B_a.
#[inline(always)]
pub fn correction_term(vol_b: f64, grad: V2, x_ab: V2) -> M2 {
    [[-vol_b * grad[0] * x_ab[0], -vol_b * grad[0] * x_ab[1]], [-vol_b * grad[1] * x_ab[0], -vol_b * grad[1] * x_ab[1]]]
}

/// B^-1, or the identity where B is near singular (a support too sparse to correct).
pub fn invert_correction(m: M2) -> M2 {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let size = 0.25 * (m[0][0].abs() + m[1][1].abs()).powi(2);
    if !(det.abs() > 1e-3 * size) {
        return [[1.0, 0.0], [0.0, 1.0]];
    }
    [[m[1][1] / det, -m[0][1] / det], [-m[1][0] / det, m[0][0] / det]]
}

/// The corrected velocity gradient L = L_raw B^-T from L_raw,ij = sum_b (v_b - v_a)_i V_b (nabla_a W_ab)_j.
#[inline(always)]
pub fn corrected_gradient(l_raw: M2, b_inv: M2) -> M2 {
    let mut l = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            l[i][j] = l_raw[i][0] * b_inv[j][0] + l_raw[i][1] * b_inv[j][1];
        }
    }
    l
}

/// The corrected grad mu = B^w^-1 g_raw, g_raw = sum_b V_b (mu_b - mu_a) nabla_a W_ab, capped at
/// |grad mu| <= GRAD_MU_CAP mu_a / h.
#[inline(always)]
pub fn corrected_grad_mu(g_raw: V2, bw_inv: M2, mu_a: f64, h: f64) -> V2 {
    let g = [bw_inv[0][0] * g_raw[0] + bw_inv[0][1] * g_raw[1], bw_inv[1][0] * g_raw[0] + bw_inv[1][1] * g_raw[1]];
    let n = norm(g);
    let cap = GRAD_MU_CAP * mu_a / h;
    if n > cap {
        scale(g, cap / n)
    } else {
        g
    }
}

/// E_i = sum_j L_ji (grad mu)_j (Pa/m): grad(mu).(grad v)^T with L_ij = dv_i/dx_j.
#[inline(always)]
pub fn full_stress_term(l: M2, grad_mu: V2) -> V2 {
    [dot([l[0][0], l[1][0]], grad_mu), dot([l[0][1], l[1][1]], grad_mu)]
}

