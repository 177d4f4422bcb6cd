//! Second-moment renormalisation of the Morris Laplacian (the viscous operator of
//! `viscous_morris.rs` and of the quasi-static scheme, `schemes/quasi_static/geometry.rs`).
//!
//! The Morris Laplacian sum_b L_ab (f_a - f_b), L_ab = -2 V_b (x_ab . grad_a W_ab)/(r_ab^2 + eta^2),
//! is exact for the quadratic |x - x_a|^2 (Laplacian 2d) only where its second moment
//!
//! ```text
//! m_a = (1 / 2d) sum_b L_ab r_ab^2          (b over every neighbour, boundary particles included)
//! ```
//!
//! is 1. It is not 1 at h = 1.3 dx even on a regular lattice: the eta^2 = 0.01 h^2 of the
//! denominator takes 1.7% off the nearest pairs, so m = 0.990 on a square lattice with the
//! Gaussian kernel and 0.9998 with the cubic spline; on the concentric rings of the
//! Taylor-Couette annulus m = 1.0032 on average (0.994-1.012) at every dx. The bias does not
//! fall with dx (h / dx is fixed), and the operator acts as a viscosity m mu: the V4 torque error
//! tended to +0.4% (+0.18%, +0.35%, +0.40% at dx = 0.25, 0.167, 0.125 mm) instead of zero.
//!
//! Renormalised pair coefficient (symmetric in a and b, so the operator stays conservative and
//! the quasi-static Morris block symmetric):
//!
//! ```text
//! L'_ab = kappa_ab L_ab,   kappa_ab = 2 / (m_a + m_b),   m clamped to [1 - M_CLAMP, 1 + M_CLAMP]
//! ```
//!
//! with kappa_aB = 1 / m_a for a boundary particle B (it has no support of its own). The clamp
//! leaves truncated supports (a free surface, m about 0.5) almost as they were: there the sum is
//! not a Laplacian whatever its scale. This is the scalar form of the corrected second-derivative
//! operators of Chen, Beraun & Jih (1999) and Fatehi & Manzari (2011), who correct the full
//! moment tensor.
//!
//! Cost: the moments need every pair once more before the pair loop. The quasi-static scheme
//! computes them with each solve's operator weights (negligible); the explicit scheme every step
//! (`schemes/rates.rs`), measured at +45% of its rates loop and +35% of the wall time on the paper
//! weld (dx = 0.5 mm, Gaussian kernel, 1000 steps, one thread: 12.3 s against 9.0 s without).
//! Tried and rejected (2026-12-14): moments refreshed every 10 steps and kept in the state (+4%
//! instead of +35%), but stale by up to 0.3 dx in fast flows: V7 at 16 particles across gave 0.210
//! against 0.128 with moments every step (0.117 without the renormalisation).
use rayon::prelude::*;

use crate::kernel::Kernel;
use crate::model::Model;
use crate::particles::ParticleSet;
use crate::schemes::neighbors::{for_each_support_pair, SetNeighbors};
use crate::vec2::{dot, V2};

/// Largest correction |m - 1| applied.
pub const M_CLAMP: f64 = 0.05;

/// Contribution of one pair to m_a: L_ab r^2 / (2 d), with `lap` = 2 V_b (x_ab . grad W)/(r^2 + eta^2) (< 0).
#[inline(always)]
pub fn moment_term(lap: f64, x_ab: V2, dim: usize) -> f64 {
    -lap * (x_ab[0] * x_ab[0] + x_ab[1] * x_ab[1]) / (2.0 * dim as f64)
}

/// The clamped moment.
#[inline(always)]
pub fn clamp_moment(m: f64) -> f64 {
    if m.is_finite() {
        m.clamp(1.0 - M_CLAMP, 1.0 + M_CLAMP)
    } else {
        1.0
    }
}

/// kappa_ab of two clamped moments.
#[inline(always)]
pub fn pair_factor(m_a: f64, m_b: f64) -> f64 {
    2.0 / (m_a + m_b)
}

/// The moment m_L = (1 / 2d) sum_b L_ab r_ab^2 of a particle of a complete square (2D) or cubic
/// (3D) lattice of spacing `dx`, every particle of volume dx^d, with the kernel's dimension, h and
/// `eta2`: the factor by which the printed Morris / Cleary-Monaghan sum scales the Laplacian in
/// the interior of the initial lattice (Gaussian at h = 1.3 dx 0.9906, Wendland C2 0.9627, cubic
/// spline 0.9998 in 2D). The conduction operator divides by it (`thermal.conduction =
/// "lattice-normalised"`, `model.rs`): one constant of the case, so the sum stays antisymmetric
/// (conservative) and truncated supports at the walls keep their printed weights.
pub fn lattice_moment(kernel: &Kernel, dx: f64, eta2: f64) -> f64 {
    let dim = kernel.dim;
    let n = (kernel.support_radius() / dx).ceil() as i64;
    let (r3, mut m) = (if dim == 3 { n } else { 0 }, 0.0);
    for i in -n..=n {
        for j in -n..=n {
            for l in -r3..=r3 {
                if i == 0 && j == 0 && l == 0 {
                    continue;
                }
                let x_ab = [i as f64 * dx, j as f64 * dx, l as f64 * dx];
                let r2 = x_ab.iter().map(|c| c * c).sum::<f64>();
                let lap = 2.0 * dx.powi(dim as i32) * kernel.f_over_r(r2.sqrt()) * r2 / (r2 + eta2);
                m += -lap * r2 / (2.0 * dim as f64);
            }
        }
    }
    m
}

/// Clamped m_a of every workpiece particle over its whole support (workpiece, tool and wall
/// neighbours of `nb`; the tool's and the walls' only where the model has them).
pub fn laplacian_moments(model: &Model, work: &ParticleSet, tool: &ParticleSet, wall: &ParticleSet, nb: &SetNeighbors) -> Vec<f64> {
    let k = model.kernel;
    let eta2 = model.eta2;
    (0..work.len())
        .into_par_iter()
        .map(|a| {
            let mut m = 0.0;
            for_each_support_pair(model, work, tool, wall, nb, a, |vol_b, x_ab| {
                let r2 = dot(x_ab, x_ab);
                let lap = 2.0 * vol_b * k.f_over_r(r2.sqrt()) * r2 / (r2 + eta2);
                m += moment_term(lap, x_ab, model.dim);
            });
            clamp_moment(m)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::KernelKind;

    /// On a square lattice the moment is that of the kernel sum (cubic spline 0.9998, Gaussian
    /// 0.990 at h = 1.3 dx, eta^2 = 0.01 h^2), and the renormalised operator applied to
    /// f = |x|^2 gives its Laplacian 4 to rounding where the clamp does not act.
    #[test]
    fn lattice_moment_and_exact_quadratic() {
        for (k, expect) in [(KernelKind::CubicSpline, 0.9998), (KernelKind::Gaussian, 0.9904)] {
            let dx = 1e-3;
            let h = 1.3 * dx;
            let kern = crate::kernel::Kernel::new(k, 2, h);
            let eta2 = 0.01 * h * h;
            let mut m = 0.0;
            let mut pairs = Vec::new();
            for i in -12i32..=12 {
                for j in -12i32..=12 {
                    if i == 0 && j == 0 {
                        continue;
                    }
                    let x_ab = [-(i as f64) * dx, -(j as f64) * dx];
                    let r2 = x_ab[0] * x_ab[0] + x_ab[1] * x_ab[1];
                    let fr = kern.f_over_r(r2.sqrt());
                    let lap = 2.0 * dx * dx * fr * r2 / (r2 + eta2);
                    m += moment_term(lap, x_ab, 2);
                    pairs.push((lap, r2));
                }
            }
            assert!((m - expect).abs() < 2e-4, "{k:?}: m = {m}");
            let mc = clamp_moment(m);
            // sum_b kappa (-lap) (f_b - f_a) with f = |x|^2, f_a = 0 at the origin.
            let lapf: f64 = pairs.iter().map(|(lap, r2)| -pair_factor(mc, mc) * lap * r2).sum();
            assert!((lapf - 4.0).abs() < 1e-12, "{k:?}: renormalised Laplacian of |x|^2 = {lapf}");
        }
        assert_eq!(clamp_moment(0.5), 1.0 - M_CLAMP);
        // lattice_moment is the same sum.
        for (k, expect) in [(KernelKind::CubicSpline, 0.9998), (KernelKind::Gaussian, 0.9904)] {
            let kern = crate::kernel::Kernel::new(k, 2, 1.3e-3);
            let m = lattice_moment(&kern, 1e-3, 0.01 * 1.3e-3 * 1.3e-3);
            assert!((m - expect).abs() < 2e-4, "{k:?}: lattice_moment = {m}");
        }
        assert_eq!(clamp_moment(f64::NAN), 1.0);
    }
}
