//! Power-law fluid (verification case V3): mu = K gamma_dot^(n-1), gamma_dot = sqrt(2 D:D)
//! = sqrt(3) eps_eq, with gamma_dot floored and mu capped.
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PowerLaw {
    pub k: f64,
    pub n: f64,
    pub gamma_min: f64,
    pub mu_max: f64,
}

impl PowerLaw {
    #[inline]
    pub fn mu(&self, eps_eq: f64) -> f64 {
        let g = (3f64.sqrt() * eps_eq).max(self.gamma_min);
        (self.k * g.powf(self.n - 1.0)).min(self.mu_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newtonian_when_n_is_one_and_shear_thinning_below() {
        let l = PowerLaw { k: 3.0, n: 1.0, gamma_min: 1e-9, mu_max: 1e9 };
        assert_eq!(l.mu(10.0), 3.0);
        let t = PowerLaw { k: 3.0, n: 0.5, gamma_min: 1e-9, mu_max: 1e9 };
        // gamma = sqrt(3) * eps: mu = K gamma^-1/2
        let eps = 4.0;
        let g: f64 = 3f64.sqrt() * eps;
        assert!((t.mu(eps) - 3.0 / g.sqrt()).abs() < 1e-12);
        assert!(t.mu(1.0) > t.mu(2.0));
        assert_eq!(t.mu(0.0), (3.0 * 1e-9f64.powf(-0.5)).min(1e9));
    }
}
