//! Equation of state (paper eqs 43 and 53) and the pressure part of the momentum equation (eq 49):
//! a_a = - sum_b m_b (P_a/rho_a^2 + P_b/rho_b^2) nabla_a W_ab.
use serde::{Deserialize, Serialize};

use crate::case::EquationOfState;
use crate::vec2::{scale, V2};

/// P = c^2 rho (paper) or P = c^2 (rho - rho0) (gauge). `c2` is c^2 of eq 53 (m2/s2).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Eos {
    pub kind: EquationOfState,
    pub c2: f64,
    pub rho0: f64,
}

impl Eos {
    /// Absolute pressure used in the momentum equation (Pa).
    #[inline(always)]
    pub fn pressure(&self, rho: f64) -> f64 {
        match self.kind {
            EquationOfState::Paper => self.c2 * rho,
            EquationOfState::Gauge => self.c2 * (rho - self.rho0),
        }
    }
    /// Gauge pressure c^2 (rho - rho0) (Pa), the one reported in outputs for either form.
    #[inline(always)]
    pub fn gauge(&self, rho: f64) -> f64 {
        self.c2 * (rho - self.rho0)
    }
}

/// Pressure acceleration of a due to b: - m_b (P_a/rho_a^2 + P_b/rho_b^2) grad (m/s2).
#[inline(always)]
pub fn pressure_acc(m_b: f64, p_over_rho2_a: f64, p_over_rho2_b: f64, grad: V2) -> V2 {
    scale(grad, -m_b * (p_over_rho2_a + p_over_rho2_b))
}
