//! Tests of every kernel kind in 2D and 3D against the defining properties.

use super::*;
use std::f64::consts::PI;

const HS: [f64; 3] = [0.37, 1.0, 2.5];

fn all_kernels() -> Vec<Kernel> {
    let mut v = Vec::new();
    for kind in KernelKind::ALL {
        for dim in [2, 3] {
            for h in HS {
                v.push(Kernel::new(kind, dim, h));
            }
        }
    }
    v
}

/// Radii (in units of h) where a kind's shape or its derivatives are not smooth.
fn kinks(kind: KernelKind) -> &'static [f64] {
    match kind {
        KernelKind::CubicSpline => &[1.0, 2.0],
        KernelKind::Gaussian => &[3.0],
        KernelKind::WendlandC2 => &[2.0],
    }
}

/// Composite Simpson on [a, b] with n (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let dx = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for k in 1..n {
        s += if k % 2 == 1 { 4.0 } else { 2.0 } * f(a + k as f64 * dx);
    }
    s * dx / 3.0
}

/// int W dV over the support by radial quadrature, split at every integer q so that each
/// piece is smooth (the kinks of all kinds lie at integer q).
fn integral(k: &Kernel) -> f64 {
    let shell = |r: f64| match k.dim {
        2 => 2.0 * PI * r,
        _ => 4.0 * PI * r * r,
    };
    let pieces = k.kind.support_q() as usize;
    (0..pieces)
        .map(|p| {
            simpson(
                |r| shell(r) * k.w(r),
                p as f64 * k.h,
                (p + 1) as f64 * k.h,
                2000,
            )
        })
        .sum()
}

#[test]
fn normalised_to_one() {
    for k in all_kernels() {
        let m = integral(&k);
        assert!(
            (m - 1.0).abs() < 1e-6,
            "{:?} dim {} h {}: int W = {m}",
            k.kind,
            k.dim,
            k.h
        );
    }
}

#[test]
fn support_radius_per_kind() {
    for k in all_kernels() {
        let expected = match k.kind {
            KernelKind::Gaussian => 3.0 * k.h,
            _ => 2.0 * k.h,
        };
        assert!((k.support_radius() - expected).abs() < 1e-15 * expected);
    }
}

#[test]
fn compact_support() {
    for k in all_kernels() {
        let s = k.support_radius();
        for r in [s, s * (1.0 + 1e-12), 1.5 * s, 10.0 * s] {
            assert_eq!(k.w(r), 0.0, "{:?} w({r})", k.kind);
            assert_eq!(k.dw_dr(r), 0.0, "{:?} dw_dr({r})", k.kind);
            assert_eq!(k.f_over_r(r), 0.0, "{:?} f_over_r({r})", k.kind);
        }
        assert!(k.w(s * (1.0 - 1e-6)) > 0.0);
    }
}

#[test]
fn positive_and_monotone_decreasing_inside_support() {
    for k in all_kernels() {
        let s = k.support_radius();
        let n = 1000;
        let mut prev = k.w(0.0);
        assert!(prev > 0.0);
        for i in 1..n {
            let r = s * i as f64 / n as f64;
            let w = k.w(r);
            assert!(w > 0.0, "{:?} dim {} w({r}) = {w}", k.kind, k.dim);
            assert!(
                w < prev,
                "{:?} dim {} not decreasing at r = {r}",
                k.kind,
                k.dim
            );
            assert!(k.dw_dr(r) < 0.0, "{:?} dw_dr({r}) >= 0", k.kind);
            assert!(k.f_over_r(r) < 0.0, "{:?} f_over_r({r}) >= 0", k.kind);
            prev = w;
        }
    }
}

#[test]
fn dw_dr_matches_central_differences() {
    for k in all_kernels() {
        let s = k.kind.support_q();
        let eps = 1e-5 * k.h;
        let n = 400;
        for i in 1..n {
            let q = s * i as f64 / n as f64;
            if kinks(k.kind).iter().any(|&c| (q - c).abs() < 1e-3) {
                continue;
            }
            let r = q * k.h;
            let fd = (k.w(r + eps) - k.w(r - eps)) / (2.0 * eps);
            let an = k.dw_dr(r);
            // Relative 1e-5, with an absolute floor far below any |dW/dr| tested here.
            let tol = 1e-5 * an.abs() + 1e-9 * k.alpha_dr;
            assert!(
                (fd - an).abs() < tol,
                "{:?} dim {} q {q}: fd {fd} vs {an}",
                k.kind,
                k.dim
            );
        }
        assert_eq!(k.dw_dr(0.0), 0.0);
    }
}

#[test]
fn f_over_r_is_dw_dr_over_r_with_finite_limit_at_zero() {
    for k in all_kernels() {
        let f0 = k.f_over_r(0.0);
        let expected0 = k.alpha_f
            * match k.kind {
                KernelKind::CubicSpline => -3.0,
                KernelKind::Gaussian => -2.0,
                KernelKind::WendlandC2 => -5.0,
            };
        assert!(f0.is_finite() && f0 < 0.0);
        assert!((f0 - expected0).abs() < 1e-14 * expected0.abs());
        // Continuity at r -> 0: small-r values approach the limit.
        for r in [1e-10 * k.h, 1e-7 * k.h] {
            assert!(
                (k.f_over_r(r) - f0).abs() < 1e-6 * f0.abs(),
                "{:?} r {r}",
                k.kind
            );
        }
        // Away from zero it equals dW/dr / r.
        for i in 1..100 {
            let r = k.support_radius() * i as f64 / 100.0;
            let direct = k.dw_dr(r) / r;
            assert!(
                (k.f_over_r(r) - direct).abs() <= 1e-12 * direct.abs(),
                "{:?} r {r}",
                k.kind
            );
        }
    }
}

fn sample_dirs3() -> Vec<[f64; 3]> {
    vec![
        [1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.3, -0.7, 0.2],
        [-0.5, 0.5, -0.6],
    ]
}

#[test]
fn grad_w2_matches_finite_differences_of_w() {
    for kind in KernelKind::ALL {
        for h in HS {
            let k = Kernel::new(kind, 2, h);
            let eps = 1e-6 * h;
            for d in sample_dirs3() {
                for q in [0.1, 0.55, 1.3, 1.8, 2.6] {
                    if q >= kind.support_q() - 0.05 {
                        continue;
                    }
                    let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
                    if n == 0.0 {
                        continue;
                    }
                    let x = [d[0] / n * q * h, d[1] / n * q * h];
                    let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
                    let g = k.grad_w2(x, r);
                    let gn = (g[0] * g[0] + g[1] * g[1]).sqrt();
                    for c in 0..2 {
                        let (mut xp, mut xm) = (x, x);
                        xp[c] += eps;
                        xm[c] -= eps;
                        let wp = k.w((xp[0] * xp[0] + xp[1] * xp[1]).sqrt());
                        let wm = k.w((xm[0] * xm[0] + xm[1] * xm[1]).sqrt());
                        let fd = (wp - wm) / (2.0 * eps);
                        assert!(
                            (fd - g[c]).abs() < 1e-5 * gn,
                            "{kind:?} h {h} x {x:?} c {c}: {fd} vs {}",
                            g[c]
                        );
                    }
                }
            }
            assert_eq!(k.grad_w2([0.0, 0.0], 0.0), [0.0, 0.0]);
        }
    }
}

#[test]
fn grad_w3_matches_finite_differences_of_w() {
    let norm3 = |x: [f64; 3]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    for kind in KernelKind::ALL {
        for h in HS {
            let k = Kernel::new(kind, 3, h);
            let eps = 1e-6 * h;
            for d in sample_dirs3() {
                for q in [0.1, 0.55, 1.3, 1.8, 2.6] {
                    if q >= kind.support_q() - 0.05 {
                        continue;
                    }
                    let n = norm3(d);
                    let x = [d[0] / n * q * h, d[1] / n * q * h, d[2] / n * q * h];
                    let g = k.grad_w3(x, norm3(x));
                    let gn = norm3(g);
                    for c in 0..3 {
                        let (mut xp, mut xm) = (x, x);
                        xp[c] += eps;
                        xm[c] -= eps;
                        let fd = (k.w(norm3(xp)) - k.w(norm3(xm))) / (2.0 * eps);
                        assert!(
                            (fd - g[c]).abs() < 1e-5 * gn,
                            "{kind:?} h {h} x {x:?} c {c}: {fd} vs {}",
                            g[c]
                        );
                    }
                }
            }
            assert_eq!(k.grad_w3([0.0; 3], 0.0), [0.0; 3]);
        }
    }
}

/// Lattice sums on a square lattice of spacing dx, x_a on a lattice point:
/// sum_b dx^2 W_ab = 1 and sum_b dx^2 (x_ab)_x d_x W_ab = -1 (first-moment identity).
/// Bounds: 1% and 2% at h = 1.3 dx (measured: cubic spline 0.99995 / -1.0105, Gaussian
/// 0.99997 / -0.9986). Wendland C2 is intrinsically less accurate at h = 1.3 dx (measured
/// 1.0105 / -0.9739; Wendland kernels need larger h/dx, Dehnen & Aly 2012), so it gets 1.5% and
/// 3% there and must meet 1% and 2% at h = 2 dx (measured 1.0012 / -0.9992).
#[test]
fn lattice_partition_of_unity_and_first_moment_2d() {
    let dx = 0.1;
    let cases = [
        (KernelKind::CubicSpline, 1.3, 0.01, 0.02),
        (KernelKind::Gaussian, 1.3, 0.01, 0.02),
        (KernelKind::WendlandC2, 1.3, 0.015, 0.03),
        (KernelKind::WendlandC2, 2.0, 0.01, 0.02),
    ];
    for (kind, h_over_dx, tol_sum, tol_moment) in cases {
        let k = Kernel::new(kind, 2, h_over_dx * dx);
        let (mut sum_w, mut mxx, mut myy, mut mxy) = (0.0, 0.0, 0.0, 0.0);
        // x_a = origin; lattice points b = (i dx, j dx) out to beyond the support (<= 4 dx).
        let n = (k.support_radius() / dx).ceil() as i32 + 1;
        for i in -n..=n {
            for j in -n..=n {
                let xab = [-(i as f64) * dx, -(j as f64) * dx];
                let r = (xab[0] * xab[0] + xab[1] * xab[1]).sqrt();
                let g = k.grad_w2(xab, r);
                sum_w += dx * dx * k.w(r);
                mxx += dx * dx * xab[0] * g[0];
                myy += dx * dx * xab[1] * g[1];
                mxy += dx * dx * xab[0] * g[1];
            }
        }
        let tag = format!("{kind:?} h = {h_over_dx} dx");
        assert!((sum_w - 1.0).abs() < tol_sum, "{tag}: sum W dx^2 = {sum_w}");
        assert!(
            (mxx + 1.0).abs() < tol_moment,
            "{tag}: sum x_ab d_x W dx^2 = {mxx}"
        );
        assert!(
            (myy + 1.0).abs() < tol_moment,
            "{tag}: sum y_ab d_y W dx^2 = {myy}"
        );
        assert!(mxy.abs() < 1e-12, "{tag}: off-diagonal moment {mxy}");
    }
}

#[test]
fn kind_serialises_kebab_case() {
    let names = ["\"cubic-spline\"", "\"gaussian\"", "\"wendland-c2\""];
    for (kind, name) in KernelKind::ALL.iter().zip(names) {
        assert_eq!(serde_json::to_string(kind).unwrap(), name);
        let back: KernelKind = serde_json::from_str(name).unwrap();
        assert_eq!(back, *kind);
    }
    assert!(serde_json::from_str::<KernelKind>("\"CubicSpline\"").is_err());
}

#[test]
#[should_panic(expected = "dimension")]
fn new_rejects_dim_1() {
    Kernel::new(KernelKind::CubicSpline, 1, 1.0);
}

#[test]
#[should_panic(expected = "dimension")]
fn new_rejects_dim_4() {
    Kernel::new(KernelKind::Gaussian, 4, 1.0);
}

#[test]
#[should_panic(expected = "smoothing length")]
fn new_rejects_zero_h() {
    Kernel::new(KernelKind::WendlandC2, 2, 0.0);
}

#[test]
#[should_panic(expected = "smoothing length")]
fn new_rejects_negative_h() {
    Kernel::new(KernelKind::CubicSpline, 3, -0.5);
}

#[test]
fn w_and_f_over_r_equals_the_separate_evaluations() {
    for kind in KernelKind::ALL {
        for dim in [2, 3] {
            let k = Kernel::new(kind, dim, 0.7);
            for i in 0..=400 {
                let r = k.support_radius() * 1.1 * i as f64 / 400.0;
                let (w, f) = k.w_and_f_over_r(r);
                assert!((w - k.w(r)).abs() <= 1e-15 * k.w(0.0), "{kind:?} {dim} w at {r}");
                assert!((f - k.f_over_r(r)).abs() <= 1e-15 * k.f_over_r(0.0).abs(), "{kind:?} {dim} f at {r}");
            }
        }
    }
}

/// `Kernel::f_over_r_sq(r^2)` equals `f_over_r(sqrt(r^2))` to rounding for every kernel in 2D
/// and 3D (the Gaussian's, without the square root, to 2.7e-16 of f(0) in 2D), 0 beyond the
/// support.
#[test]
fn f_over_r_from_r_squared_equals_f_over_r() {
    for k in all_kernels() {
        let kind = k.kind;
        let s = k.support_radius();
        let f0 = k.f_over_r(0.0).abs();
        let mut worst: f64 = 0.0;
        for i in 0..20_000 {
            let r = 1.05 * s * i as f64 / 20_000.0;
            let (a, b) = (k.f_over_r_sq(r * r), k.f_over_r(r));
            if (r - s).abs() > 1e-12 * s {
                worst = worst.max((a - b).abs() / f0);
            }
            if r > s * (1.0 + 1e-12) {
                assert_eq!(a, 0.0, "{kind:?} at r = {r}");
            }
        }
        eprintln!("{kind:?} {}D h = {}: f_over_r_sq against f_over_r: {worst:.1e} of f(0)", k.dim, k.h);
        assert!(worst < 4e-15, "{kind:?}: worst {worst:e} of f(0)");
    }
}
