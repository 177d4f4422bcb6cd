//! XSPH (Monaghan 1989), used by the paper's scheme (section 2.3.1): particles move with
//! V_a = v_a + eps sum_b (m_b / rho_bar_ab) (v_b - v_a) W_ab, rho_bar_ab = (rho_a + rho_b)/2.
//! Boundary particles do not move by XSPH.
use crate::vec2::{scale, sub, V2};

/// Contribution of b to the XSPH correction of a (m/s), to be multiplied by eps.
#[inline(always)]
pub fn xsph(m_b: f64, rho_a: f64, rho_b: f64, v_a: V2, v_b: V2, w: f64) -> V2 {
    scale(sub(v_b, v_a), m_b / (0.5 * (rho_a + rho_b)) * w)
}
