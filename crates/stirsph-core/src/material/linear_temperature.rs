//! The paper's viscosity law, eqs 42 and 52:
//! mu = A (1 - theta^m), theta = (T - T_ref)/(T_melt - T_ref) clipped to [0, 1],
//! floored at mu_min (it reaches zero at T_melt otherwise).
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LinearTemperature {
    /// A (Pa s).
    pub a: f64,
    /// Exponent m.
    pub m: f64,
    /// T_ref (K).
    pub t_ref: f64,
    /// T_melt (K).
    pub t_melt: f64,
    /// Floor (Pa s).
    pub mu_min: f64,
}

impl LinearTemperature {
    #[inline]
    pub fn mu(&self, t: f64) -> f64 {
        let theta = ((t - self.t_ref) / (self.t_melt - self.t_ref)).clamp(0.0, 1.0);
        (self.a * (1.0 - theta.powf(self.m))).max(self.mu_min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> LinearTemperature {
        LinearTemperature { a: 2e8, m: 1.0, t_ref: 298.15, t_melt: 775.15, mu_min: 2e5 }
    }

    #[test]
    fn paper_values() {
        let l = law();
        assert_eq!(l.mu(298.15), 2e8);
        assert_eq!(l.mu(250.0), 2e8); // clipped below T_ref
        // 450 C: 2e8 (1 - 425/477) = 2.18e7 Pa s (materials.md quotes 2.2e7)
        let mu450 = l.mu(723.15);
        assert!((mu450 - 2e8 * (1.0 - 425.0 / 477.0)).abs() < 1e-6 * mu450);
        assert_eq!(l.mu(775.15), 2e5); // floor at T_melt
        assert_eq!(l.mu(900.0), 2e5);
    }

    #[test]
    fn monotone_in_temperature() {
        let l = law();
        let mut prev = f64::INFINITY;
        for k in 0..100 {
            let mu = l.mu(290.0 + 5.0 * k as f64);
            assert!(mu <= prev);
            prev = mu;
        }
    }
}
