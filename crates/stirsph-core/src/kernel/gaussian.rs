//! Gaussian kernel truncated at q = 3 and renormalised (Monaghan 1992 form), support 3h.
//!
//! With q = r / h:
//!
//! ```text
//! W(q) = C_d exp(-q^2) / (pi^{d/2} h^d)    0 <= q < 3,   0 beyond
//! ```
//!
//! The untruncated Gaussian integrates to 1. The mass it has inside q < 3 is
//! * 2D: int_0^3 2 pi q e^{-q^2} dq / pi = 1 - e^{-9},
//! * 3D: int_0^3 4 pi q^2 e^{-q^2} dq / pi^{3/2} = erf(3) - (6 / sqrt(pi)) e^{-9},
//!
//! so the renormalisation factor C_d that makes the truncated kernel integrate exactly to 1 is
//! C_2 = 1 / (1 - e^{-9}) (= 1.000123425...) and C_3 = 1 / (erf(3) - 6 e^{-9} / sqrt(pi))
//! (= 1.000440043...). The truncated kernel jumps by W(3^-) ~ 1.2e-4 W(0) at q = 3.
//! The functions here are dimensionless (`h = 1`); [`super::Kernel`] applies h.

use std::f64::consts::PI;

/// Support radius in units of h.
pub const SUPPORT_Q: f64 = 3.0;

/// erf(3) to double precision (= 1 - erfc(3), erfc(3) = 2.2090496998585438e-5;
/// Abramowitz & Stegun table 7.1). Checked against quadrature in the tests below.
pub const ERF_3: f64 = 0.999_977_909_503_001_4;

/// Fraction of the untruncated Gaussian's mass inside q < 3 (see the module doc).
pub fn mass_inside_support(dim: usize) -> f64 {
    let e9 = (-9.0f64).exp();
    match dim {
        2 => 1.0 - e9,
        3 => ERF_3 - 6.0 / PI.sqrt() * e9,
        _ => panic!("Gaussian: dimension must be 2 or 3, got {dim}"),
    }
}

/// Dimensionless normalisation alpha_d * h^d = C_d / pi^{d/2}:
/// 1 / (pi (1 - e^{-9})) in 2D, 1 / (pi^{3/2} (erf(3) - 6 e^{-9} / sqrt(pi))) in 3D.
pub fn sigma(dim: usize) -> f64 {
    let pi_d2 = match dim {
        2 => PI,
        3 => PI * PI.sqrt(),
        _ => panic!("Gaussian: dimension must be 2 or 3, got {dim}"),
    };
    1.0 / (pi_d2 * mass_inside_support(dim))
}

/// Dimensionless shape exp(-q^2) for q < 3, 0 beyond.
pub fn w(q: f64) -> f64 {
    if q < SUPPORT_Q {
        exp_neg(q * q)
    } else {
        0.0
    }
}

/// d(shape)/dq = -2 q exp(-q^2) for q < 3, 0 beyond.
pub fn dw_dq(q: f64) -> f64 {
    q * dw_dq_over_q(q)
}

/// d(shape)/dq / q = -2 exp(-q^2), finite at q = 0 (-2).
pub fn dw_dq_over_q(q: f64) -> f64 {
    if q < SUPPORT_Q {
        -2.0 * exp_neg(q * q)
    } else {
        0.0
    }
}

/// Table step of [`exp_neg`]: exp(-x) is tabulated at x = k / TABLE_PER_UNIT.
const TABLE_PER_UNIT: f64 = 64.0;
const TABLE_LEN: usize = (SUPPORT_Q * SUPPORT_Q * TABLE_PER_UNIT) as usize + 2;

static EXP_TABLE: std::sync::LazyLock<Vec<f64>> =
    std::sync::LazyLock::new(|| (0..TABLE_LEN).map(|k| (-(k as f64) / TABLE_PER_UNIT).exp()).collect());

/// exp(-x) for 0 <= x < SUPPORT_Q^2 (the kernel's q^2), as exp(-k/64) exp(-d) with k = floor(64 x)
/// from a table and d = x - k/64 in [0, 1/64) by its Taylor polynomial to d^6 (truncation
/// below 5e-17 relative): equal to `f64::exp` to rounding (tested: 3e-16 relative), a few times
/// cheaper. Falls back to `f64::exp` outside the table.
#[inline]
pub fn exp_neg(x: f64) -> f64 {
    let u = x * TABLE_PER_UNIT;
    if !(u >= 0.0 && u < (TABLE_LEN - 1) as f64) {
        return (-x).exp();
    }
    let k = u as usize;
    let d = x - k as f64 / TABLE_PER_UNIT;
    let p = 1.0 - d * (1.0 - d * (0.5 - d * (1.0 / 6.0 - d * (1.0 / 24.0 - d * (1.0 / 120.0 - d * (1.0 / 720.0))))));
    EXP_TABLE[k] * p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf3_constant_matches_quadrature() {
        // erf(3) = 2/sqrt(pi) int_0^3 exp(-t^2) dt, composite Simpson with 20000 intervals
        // (error ~ 1e-17 for this smooth integrand).
        let n = 20_000;
        let dt = 3.0 / n as f64;
        let mut s = 1.0 + (-9.0f64).exp();
        for k in 1..n {
            let t = k as f64 * dt;
            s += if k % 2 == 1 { 4.0 } else { 2.0 } * (-t * t).exp();
        }
        let erf3 = 2.0 / PI.sqrt() * s * dt / 3.0;
        assert!(
            (erf3 - ERF_3).abs() < 1e-14,
            "quadrature {erf3} vs constant {ERF_3}"
        );
    }

    #[test]
    fn exp_neg_equals_exp_to_rounding() {
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = 9.2 * i as f64 / 200_000.0;
            let e = (-x).exp();
            worst = worst.max(((exp_neg(x) - e) / e).abs());
        }
        assert!(worst < 1e-15, "worst relative error {worst:e}");
        assert_eq!(exp_neg(20.0), (-20.0f64).exp());
    }

    #[test]
    fn renormalisation_factors() {
        assert!((1.0 / mass_inside_support(2) - 1.000_123_425_0).abs() < 1e-9);
        assert!((1.0 / mass_inside_support(3) - 1.000_440_043_2).abs() < 1e-9);
    }
}
