//! Cubic B-spline (M4) kernel, the seed paper's eq. (47) (Monaghan & Lattanzio 1985).
//!
//! With q = r / h:
//!
//! ```text
//! W(q) = alpha_d * | 1 - 3/2 q^2 + 3/4 q^3    0 <= q < 1
//!                  | 1/4 (2 - q)^3            1 <= q < 2
//!                  | 0                        q >= 2
//! ```
//!
//! alpha_d = 10 / (7 pi h^2) in 2D and 1 / (pi h^3) in 3D (eq. 47). Support 2h.
//! The functions here are dimensionless (`h = 1`); [`super::Kernel`] applies h.

use std::f64::consts::PI;

/// Support radius in units of h.
pub const SUPPORT_Q: f64 = 2.0;

/// Dimensionless normalisation alpha_d * h^d: 10 / (7 pi) in 2D, 1 / pi in 3D (eq. 47).
pub fn sigma(dim: usize) -> f64 {
    match dim {
        2 => 10.0 / (7.0 * PI),
        3 => 1.0 / PI,
        _ => panic!("cubic spline: dimension must be 2 or 3, got {dim}"),
    }
}

/// Dimensionless shape W(q) / alpha_d.
pub fn w(q: f64) -> f64 {
    if q < 1.0 {
        1.0 - 1.5 * q * q + 0.75 * q * q * q
    } else if q < 2.0 {
        let t = 2.0 - q;
        0.25 * t * t * t
    } else {
        0.0
    }
}

/// d(shape)/dq: -3 q + 9/4 q^2 for q < 1, -3/4 (2 - q)^2 for 1 <= q < 2, 0 beyond.
pub fn dw_dq(q: f64) -> f64 {
    if q < 1.0 {
        q * (-3.0 + 2.25 * q)
    } else if q < 2.0 {
        let t = 2.0 - q;
        -0.75 * t * t
    } else {
        0.0
    }
}

/// d(shape)/dq / q, finite at q = 0: -3 + 9/4 q for q < 1, -3/4 (2 - q)^2 / q for 1 <= q < 2.
pub fn dw_dq_over_q(q: f64) -> f64 {
    if q < 1.0 {
        -3.0 + 2.25 * q
    } else if q < 2.0 {
        let t = 2.0 - q;
        -0.75 * t * t / q
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pieces_join_continuously_at_q1() {
        // Value and slope of the two pieces at q = 1: 1/4 and -3/4.
        let below = 1.0 - 1e-12;
        assert!((w(below) - 0.25).abs() < 1e-11);
        assert!((w(1.0) - 0.25).abs() < 1e-15);
        assert!((dw_dq(below) + 0.75).abs() < 1e-11);
        assert!((dw_dq(1.0) + 0.75).abs() < 1e-15);
        assert!((dw_dq_over_q(below) + 0.75).abs() < 1e-11);
        assert!((dw_dq_over_q(1.0) + 0.75).abs() < 1e-15);
    }

    #[test]
    fn known_values() {
        assert_eq!(w(0.0), 1.0);
        assert!((w(0.5) - (1.0 - 0.375 + 0.09375)).abs() < 1e-15);
        assert!((w(1.5) - 0.25 * 0.125).abs() < 1e-15);
        assert_eq!(w(2.0), 0.0);
        assert!((sigma(2) - 0.454_728_408_833_986_7).abs() < 1e-15);
    }
}
