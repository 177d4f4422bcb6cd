//! Continuity equation, paper eqs 36 and 48: d rho_a/dt = sum_b m_b v_ab . nabla_a W_ab.
use crate::vec2::{dot, V2};

/// Contribution of neighbour b to d rho_a / dt (kg/m3/s).
#[inline(always)]
pub fn continuity(m_b: f64, v_ab: V2, grad: V2) -> f64 {
    m_b * dot(v_ab, grad)
}
