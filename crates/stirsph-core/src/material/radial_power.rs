//! A viscosity field imposed in space, for verification case V4b (Taylor-Couette with a radially
//! varying viscosity): mu = mu1 (r / r1)^exponent, r = |x - c| the distance from the pin centre at
//! t = 0. It does not depend on temperature or strain rate.
use serde::{Deserialize, Serialize};

use crate::vec2::{norm, sub, V2};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RadialPower {
    /// mu at r = r1 (Pa s).
    pub mu1: f64,
    /// Reference radius (m).
    pub r1: f64,
    pub exponent: f64,
    /// Centre (m): the pin centre at t = 0.
    pub centre: V2,
}

impl RadialPower {
    #[inline]
    pub fn mu(&self, x: V2) -> f64 {
        let r = norm(sub(x, self.centre)).max(1e-3 * self.r1);
        self.mu1 * (r / self.r1).powf(self.exponent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_square() {
        let l = RadialPower { mu1: 1e5, r1: 2.5e-3, exponent: -2.0, centre: [1.0, 0.0] };
        assert!((l.mu([1.0 + 2.5e-3, 0.0]) - 1e5).abs() < 1e-6);
        assert!((l.mu([1.0, 5e-3]) - 2.5e4).abs() < 1e-6);
    }
}
