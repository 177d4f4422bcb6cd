//! Plastic (viscous) heating, paper eqs 39 and 51, in the form consistent with the viscous term.
//!
//! The viscous pair force f_ab = m_a a_ab (see `viscous_cleary`) dissipates the power
//! -f_ab . v_ab >= 0; a fraction beta of it becomes heat (eq 39 with tau : grad v >= 0, the printed
//! minus sign corrected). Between two workpiece particles each gets half; between a workpiece
//! particle and a boundary particle the workpiece particle gets all of it (the boundary is
//! adiabatic or carries its own conduction). Per unit mass of a:
//!
//! q_a = - share beta a_ab . v_ab
//!     = - share beta kappa (m_b/(rho_a rho_b)) mu_bar (v_ab . x_ab)^2 W'(r) / (r (r^2 + eta^2)),
//!
//! which is eq 51 with its power of r corrected ((v.x)^2 / r^4 times x . grad W, not / r^2).
use crate::vec2::{dot, V2};

/// Heat per unit mass of a (W/kg) from the viscous pair acceleration `a_ab` and the relative
/// velocity `v_ab` (the real one, not the extrapolated ghost velocity).
#[inline(always)]
pub fn plastic_heating(beta: f64, share: f64, a_ab: V2, v_ab: V2) -> f64 {
    -share * beta * dot(a_ab, v_ab)
}
