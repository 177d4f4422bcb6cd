//! Fourth-moment correction of the central (Cleary-type) viscous pair operator, the objective
//! viscous operator of the quasi-static scheme (`solver.quasi_static.viscous_operator =
//! "central"`, `schemes/quasi_static/geometry.rs`).
//!
//! The central operator (Cleary 1998, the paper's eq 49 with kappa = 2(d+2)) is a network of
//! dashpots along the pair vectors:
//!
//! ```text
//! f_a = sum_b k_ab (e_ab . (v_b - v_a)) e_ab,   k_ab = mu_ab gamma_ab,   e_ab = x_ab / r_ab
//! ```
//!
//! For a smooth field v_b - v_a = G x_ab + (1/2) H : x_ab x_ab, so f_a tends to (1/2) M_a : H
//! with the fourth moment M_a = sum_b k_ab r_ab^2 e (x) e (x) e (x) e. It is the continuum
//! operator mu (Laplacian v + 2 grad div v) = div(mu (2 D + tr D I)) exactly when
//! M_a = 2 mu Iso, Iso_ijkl = d_ij d_kl + d_ik d_jl + d_il d_jk. Two things follow:
//! * the operator is objective: a rigid rotation has e_ab . v_ab = 0 in every pair, so it neither
//!   feels a force nor dissipates; the Morris form (pair force along v_ab) dissipates mu |grad v|^2
//!   and its wall traction is not the physical one (`flow.rs`);
//! * with mu_ab at the pair its stress is the virial (1/2V) sum f_ab (x) x_ab, a divergence form,
//!   so grad(mu).(grad v)^T is included without an extra term, and the power each pair dissipates,
//!   k_ab (e_ab . v_ab)^2 >= 0, is exactly the work of its forces: the heating built from it closes
//!   the energy balance of the discrete system.
//!
//! Unlike the second moment of the Morris sum (`laplacian_moment.rs`), the fourth moment is not
//! isotropic on a square lattice at h = 1.3 dx: M_xxxx / (3 M_xxyy) = 1.094 with the Gaussian
//! kernel, 1.21 with the cubic spline (1.014 / 1.03 only at h = 2 dx). No scalar factor makes it
//! 2 Iso. The correction is a quartic in the pair direction, one per particle:
//!
//! ```text
//! gamma'_ab = gamma_ab (S_a(e_ab) + S_b(e_ab)) / 2,   S_a(e) = sum_m P_a,m phi_m(e),
//! phi(e) = (e_x^4, e_x^3 e_y, e_x^2 e_y^2, e_x e_y^3, e_y^4)
//! ```
//!
//! (the quartics span 1, cos 2 theta, sin 2 theta, cos 4 theta, sin 4 theta, so S can undo any
//! anisotropy of the moment up to the fourth harmonic). P_a solves the 5 x 5 Gram system
//! sum_b gamma_ab r^2 S_a(e_ab) phi_n(e_ab) = 2 Iso_n, Iso_n = (3, 0, 1, 0, 3), i.e. row a alone
//! is exact for every quadratic field; the mean (S_a + S_b)/2 keeps k symmetric (linear and angular
//! momentum conserved, the quasi-static block symmetric) and is exact wherever S varies little
//! between neighbours. A boundary pair takes S_a alone. S is clamped to [S_MIN, S_MAX] times the
//! scalar factor s_a = 16 / sum_b gamma_ab r^2 (the trace of 2 Iso is 16 in 2D), and a singular
//! Gram matrix (too few directions in the support) falls back to s_a.
//! This is the fourth-order analogue of the corrected second-derivative operators of
//! Fatehi & Manzari (2011), restricted to the central pair form so that it stays objective.
use rayon::prelude::*;

use crate::model::Model;
use crate::particles::ParticleSet;
use crate::schemes::neighbors::{for_each_support_pair, SetNeighbors};
use crate::vec2::{dot, V2};

/// Unknowns of the correction: 5 quartic and 4 cubic coefficients.
pub const N: usize = 9;

/// Bounds of the correction S relative to the scalar factor s_a.
pub const S_MIN: f64 = 0.5;
pub const S_MAX: f64 = 2.0;

/// The five quartic monomials of a unit vector.
#[inline(always)]
pub fn quartics(e: V2) -> [f64; 5] {
    let (x, y) = (e[0], e[1]);
    let (x2, y2) = (x * x, y * y);
    [x2 * x2, x2 * x * y, x2 * y2, x * y * y2, y2 * y2]
}

/// The per-particle correction: the quartic coefficients P and the clamp bounds.
#[derive(Clone, Copy, Debug, Default)]
pub struct Correction {
    /// Coefficients of the quartics (5) and of the odd cubics (4).
    pub p: [f64; N],
    pub lo: f64,
    pub hi: f64,
}

impl Correction {
    /// S_a(e) for the neighbour in the direction e = (x_b - x_a) / r, clamped.
    #[inline(always)]
    pub fn s(&self, e: V2) -> f64 {
        self.raw(e).clamp(self.lo, self.hi)
    }

    /// S_a(e) before the clamp.
    #[inline(always)]
    pub fn raw(&self, e: V2) -> f64 {
        let q = quartics(e);
        let c = cubics(e);
        (0..5).map(|m| self.p[m] * q[m]).sum::<f64>() + (0..4).map(|m| self.p[5 + m] * c[m]).sum::<f64>()
    }

    /// The scalar fallback s (S(e) = s for every e: (e_x^2 + e_y^2)^2 = 1).
    fn scalar(s: f64) -> Self {
        Correction { p: [s, 0.0, 2.0 * s, 0.0, s, 0.0, 0.0, 0.0, 0.0], lo: S_MIN * s, hi: S_MAX * s }
    }
}

/// Geometric central coefficient gamma_ab = -8 V_b W'(r)/r r^2 / (r^2 + eta^2) > 0 (Cleary's
/// kappa = 2(d+2) = 8 in 2D), from `f_over_r` = W'(r)/r: k_ab = mu_ab gamma_ab.
#[inline(always)]
pub fn gamma(vol_b: f64, f_over_r: f64, r2: f64, eta2: f64) -> f64 {
    -8.0 * vol_b * f_over_r * r2 / (r2 + eta2)
}

/// The odd cubic monomials of a unit vector (they span cos theta, sin theta, cos 3 theta, sin 3 theta).
#[inline(always)]
pub fn cubics(e: V2) -> [f64; 4] {
    let (x, y) = (e[0], e[1]);
    [x * x * x, x * x * y, x * y * y, y * y * y]
}

/// Accumulates the moment system of one particle: 5 rows for the fourth moment (weight r^2),
/// 4 for the third (weight r, scaled by the support's mean r so that both blocks are alike).
#[derive(Default)]
pub struct Gram {
    /// sum gamma r^2 b b^T and sum gamma r b b^T over the pairs (b = quartics, cubics), upper
    /// triangles.
    m2: [[f64; N]; N],
    m1: [[f64; N]; N],
    trace: f64,
    first: f64,
}

impl Gram {
    #[inline(always)]
    pub fn add(&mut self, gamma: f64, x_ab: V2) {
        let r2 = dot(x_ab, x_ab);
        if r2 <= 0.0 {
            return;
        }
        let r = r2.sqrt();
        // The neighbour lies at x_b - x_a = -x_ab.
        let e = [-x_ab[0] / r, -x_ab[1] / r];
        let q = quartics(e);
        let c = cubics(e);
        let basis = [q[0], q[1], q[2], q[3], q[4], c[0], c[1], c[2], c[3]];
        let (w2, w1) = (gamma * r2, gamma * r);
        for n in 0..N {
            let (b2, b1) = (w2 * basis[n], w1 * basis[n]);
            for m in n..N {
                self.m2[n][m] += b2 * basis[m];
                self.m1[n][m] += b1 * basis[m];
            }
        }
        self.trace += w2;
        self.first += w1;
    }

    /// Solves for P (Gaussian elimination with partial pivoting; 9 x 9).
    pub fn solve(&self) -> Correction {
        if !(self.trace > 0.0) {
            return Correction::scalar(1.0);
        }
        let s = 16.0 / self.trace;
        let rbar = self.trace / self.first;
        let mut a = [[0.0; N]; N];
        for n in 0..N {
            for m in 0..N {
                let (i, j) = (n.min(m), n.max(m));
                a[n][m] = if n < 5 { self.m2[i][j] } else { rbar * self.m1[i][j] };
            }
        }
        let mut b = [6.0, 0.0, 2.0, 0.0, 6.0, 0.0, 0.0, 0.0, 0.0];
        let scale = self.trace;
        for c in 0..N {
            let piv = (c..N).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs())).unwrap();
            if !(a[piv][c].abs() > 1e-9 * scale) {
                return Correction::scalar(s);
            }
            a.swap(c, piv);
            b.swap(c, piv);
            for r in c + 1..N {
                let f = a[r][c] / a[c][c];
                for k in c..N {
                    a[r][k] -= f * a[c][k];
                }
                b[r] -= f * b[c];
            }
        }
        let mut p = [0.0; N];
        for c in (0..N).rev() {
            let mut v = b[c];
            for k in c + 1..N {
                v -= a[c][k] * p[k];
            }
            p[c] = v / a[c][c];
        }
        if p.iter().any(|v| !v.is_finite()) {
            return Correction::scalar(s);
        }
        Correction { p, lo: S_MIN * s, hi: S_MAX * s }
    }
}

/// The correction of every workpiece particle over its whole support (workpiece, tool and wall
/// neighbours of `nb`; the tool's and the walls' only where the model has them).
pub fn central_corrections(model: &Model, work: &ParticleSet, tool: &ParticleSet, wall: &ParticleSet, nb: &SetNeighbors) -> Vec<Correction> {
    let k = model.kernel;
    let eta2 = model.eta2;
    (0..work.len())
        .into_par_iter()
        .map(|a| {
            let mut g = Gram::default();
            for_each_support_pair(model, work, tool, wall, nb, a, |vol_b, x_ab| {
                let r2 = dot(x_ab, x_ab);
                g.add(gamma(vol_b, k.f_over_r(r2.sqrt()), r2, eta2), x_ab);
            });
            g.solve()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::KernelKind;

    /// Pairs of a square lattice around the origin: (gamma, x_ab).
    fn lattice(k: KernelKind, dx: f64, jitter: f64) -> Vec<(f64, V2)> {
        let h = 1.3 * dx;
        let kern = crate::kernel::Kernel::new(k, 2, h);
        let eta2 = 0.01 * h * h;
        let mut out = Vec::new();
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for i in -8i32..=8 {
            for j in -8i32..=8 {
                if i == 0 && j == 0 {
                    continue;
                }
                let x_ab = [-(i as f64 + jitter * rnd()) * dx, -(j as f64 + jitter * rnd()) * dx];
                let r2 = dot(x_ab, x_ab);
                if r2.sqrt() < kern.support_radius() {
                    out.push((gamma(dx * dx, kern.f_over_r(r2.sqrt()), r2, eta2), x_ab));
                }
            }
        }
        out
    }

    /// The uncorrected fourth moment is anisotropic on a square lattice (the numbers of the module
    /// doc); the corrected row reproduces (1/2) 2 Iso : H, i.e. Laplacian v + 2 grad div v, for
    /// every quadratic field and no force for every linear field, to rounding, on the lattice and on a
    /// jittered (disordered) cloud.
    #[test]
    fn corrected_row_is_exact_for_quadratics() {
        for (k, aniso) in [(KernelKind::Gaussian, 1.094), (KernelKind::CubicSpline, 1.211)] {
            let pairs = lattice(k, 1e-3, 0.0);
            let (mut mxxxx, mut mxxyy) = (0.0, 0.0);
            for (g, x) in &pairs {
                let r2 = dot(*x, *x);
                let q = quartics([x[0] / r2.sqrt(), x[1] / r2.sqrt()]);
                mxxxx += g * r2 * q[0];
                mxxyy += g * r2 * q[2];
            }
            let ratio = mxxxx / (3.0 * mxxyy);
            assert!((ratio - aniso).abs() < 2e-3, "{k:?}: M_xxxx / 3 M_xxyy = {ratio}");
            for jitter in [0.0, 0.1] {
                let pairs = lattice(k, 1e-3, jitter);
                let mut gram = Gram::default();
                pairs.iter().for_each(|(g, x)| gram.add(*g, *x));
                let c = gram.solve();
                let (smin, smax) = pairs.iter().fold((f64::MAX, f64::MIN), |(lo, hi), (_, x)| {
                    let r = dot(*x, *x).sqrt();
                    let v = c.raw([-x[0] / r, -x[1] / r]) / c.lo * S_MIN;
                    (lo.min(v), hi.max(v))
                });
                eprintln!("{k:?} jitter {jitter}: S / s in [{smin:.3}, {smax:.3}]");
                assert!(smin > S_MIN && smax < S_MAX, "{k:?} jitter {jitter}: the clamp acts");
                // Linear fields: no force (the odd moments vanish).
                for g_lin in [[[1.0, 0.0], [0.0, 0.0]], [[0.0, 1.0], [0.0, 0.0]], [[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]]] {
                    let mut out = [0.0; 2];
                    for (g, x) in &pairs {
                        let xb = [-x[0], -x[1]];
                        let r = dot(xb, xb).sqrt();
                        let e = [xb[0] / r, xb[1] / r];
                        let dv = [g_lin[0][0] * xb[0] + g_lin[0][1] * xb[1], g_lin[1][0] * xb[0] + g_lin[1][1] * xb[1]];
                        let ev = g * c.s(e) * dot(e, dv);
                        out[0] += ev * e[0];
                        out[1] += ev * e[1];
                    }
                    // Relative to the quadratic response scale 1 / dx (the field's gradient is 1).
                    let err = (out[0].abs() + out[1].abs()) * 1e-3;
                    assert!(err < 1e-9, "{k:?} jitter {jitter}: linear field {g_lin:?} gives {out:?}");
                }
                // v = (1/2) H x x with H_jkl = d_k d_l v_j; the three independent quadratics per
                // component, and their operator: Lap v + 2 grad div v.
                let fields: [([[f64; 2]; 2], [[f64; 2]; 2]); 3] = [
                    ([[2.0, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]]), // v = (x^2, 0): (6, 0)
                    ([[0.0, 1.0], [1.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]]), // v = (x y, 0): (0, 2)
                    ([[0.0, 0.0], [0.0, 2.0]], [[0.0, 0.0], [0.0, 0.0]]), // v = (y^2, 0): (2, 0)
                ];
                let expect = [[6.0, 0.0], [0.0, 2.0], [2.0, 0.0]];
                for (f, ((hx, hy), ex)) in fields.iter().zip(expect).enumerate() {
                    let mut out = [0.0; 2];
                    for (g, x) in &pairs {
                        // x_ab = x_a - x_b with x_a = 0: the neighbour sits at -x_ab.
                        let xb = [-x[0], -x[1]];
                        let r = dot(xb, xb).sqrt();
                        let e = [xb[0] / r, xb[1] / r];
                        let quad = |m: &[[f64; 2]; 2]| 0.5 * (m[0][0] * xb[0] * xb[0] + 2.0 * m[0][1] * xb[0] * xb[1] + m[1][1] * xb[1] * xb[1]);
                        let dv = [quad(hx), quad(hy)];
                        let kk = g * c.s(e);
                        let ev = dot(e, dv);
                        out[0] += kk * ev * e[0];
                        out[1] += kk * ev * e[1];
                    }
                    let err = ((out[0] - ex[0]).powi(2) + (out[1] - ex[1]).powi(2)).sqrt();
                    assert!(err < 1e-9, "{k:?} jitter {jitter} field {f}: {out:?} against {ex:?}");
                }
            }
        }
    }

    /// A support with too few directions (a single line of neighbours) falls back to the scalar.
    #[test]
    fn degenerate_support_falls_back_to_the_scalar() {
        let mut g = Gram::default();
        for i in 1..4 {
            g.add(1.0, [i as f64, 0.0]);
            g.add(1.0, [-(i as f64), 0.0]);
        }
        let c = g.solve();
        let s = c.s([0.6, 0.8]);
        assert!((s - c.s([1.0, 0.0])).abs() < 1e-12 && s > 0.0, "fallback is not a scalar: {c:?}");
    }
}
