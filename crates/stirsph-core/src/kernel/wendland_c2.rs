//! Wendland C2 kernel (Wendland 1995; Dehnen & Aly 2012), support 2h.
//!
//! With q = r / h:
//!
//! ```text
//! W(q) = alpha_d (1 - q/2)^4 (2 q + 1)    0 <= q < 2,   0 beyond
//! ```
//!
//! alpha_d = 7 / (4 pi h^2) in 2D and 21 / (16 pi h^3) in 3D.
//! dW/dq = -5 q (1 - q/2)^3 alpha_d.
//! The functions here are dimensionless (`h = 1`); [`super::Kernel`] applies h.

use std::f64::consts::PI;

/// Support radius in units of h.
pub const SUPPORT_Q: f64 = 2.0;

/// Dimensionless normalisation alpha_d * h^d: 7 / (4 pi) in 2D, 21 / (16 pi) in 3D.
pub fn sigma(dim: usize) -> f64 {
    match dim {
        2 => 7.0 / (4.0 * PI),
        3 => 21.0 / (16.0 * PI),
        _ => panic!("Wendland C2: dimension must be 2 or 3, got {dim}"),
    }
}

/// Dimensionless shape (1 - q/2)^4 (2 q + 1) for q < 2, 0 beyond.
pub fn w(q: f64) -> f64 {
    if q < 2.0 {
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        t2 * t2 * (2.0 * q + 1.0)
    } else {
        0.0
    }
}

/// d(shape)/dq = -5 q (1 - q/2)^3 for q < 2, 0 beyond.
pub fn dw_dq(q: f64) -> f64 {
    q * dw_dq_over_q(q)
}

/// d(shape)/dq / q = -5 (1 - q/2)^3, finite at q = 0 (-5).
pub fn dw_dq_over_q(q: f64) -> f64 {
    if q < 2.0 {
        let t = 1.0 - 0.5 * q;
        -5.0 * t * t * t
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values() {
        assert_eq!(w(0.0), 1.0);
        // q = 1: (1/2)^4 * 3 = 3/16.
        assert!((w(1.0) - 3.0 / 16.0).abs() < 1e-15);
        // q = 1: -5 (1/2)^3 = -5/8.
        assert!((dw_dq(1.0) + 0.625).abs() < 1e-15);
        assert_eq!(w(2.0), 0.0);
        assert_eq!(dw_dq(2.0), 0.0);
    }
}
