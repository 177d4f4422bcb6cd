//! The full-stress term E = grad(mu).(grad v)^T (`viscous_full_stress.rs`) against exact fields on
//! a jittered lattice, with a linear viscosity mu = mu0 (1 + (x + 2 y) / L): for a linear velocity
//! field the corrected gradients are exact, so E is exact to rounding at every particle, also
//! where the support is cut by an edge; for a quadratic (divergence-free) field the error is the
//! corrected gradient's O(h^2) one (measured in the interior at h = 1.3 dx: 0.24% relative L2,
//! 0.35% of max |E| at worst; the test allows twice and three times that).
use crate::kernel::{Kernel, KernelKind};
use crate::physics::velocity_gradient::velocity_gradient;
use crate::physics::viscous_full_stress::*;
use crate::vec2::{dot, norm, sub, V2};

const DX: f64 = 1e-4;
const N: usize = 24;
const L: f64 = 2e-3;
const MU0: f64 = 1e5;

fn lattice() -> Vec<V2> {
    // xorshift jitter of 0.1 dx, deterministic
    let mut s = 0x9e3779b97f4a7c15u64;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut x = Vec::new();
    for i in 0..N {
        for j in 0..N {
            x.push([(i as f64 + 0.2 * rnd()) * DX, (j as f64 + 0.2 * rnd()) * DX]);
        }
    }
    x
}

fn mu(x: V2) -> f64 {
    MU0 * (1.0 + (x[0] + 2.0 * x[1]) / L)
}

/// E at every particle by the discrete sums of `viscous_full_stress.rs` (brute-force neighbours,
/// every particle a workpiece particle of unit density and volume dx^2).
fn discrete_e(x: &[V2], v: &dyn Fn(V2) -> V2) -> Vec<V2> {
    let h = 1.3 * DX;
    let k = Kernel::new(KernelKind::CubicSpline, 2, h);
    let vol = DX * DX;
    (0..x.len())
        .map(|a| {
            let (mut b_m, mut l_raw, mut g_raw) = ([[0.0; 2]; 2], [[0.0; 2]; 2], [0.0; 2]);
            for b in 0..x.len() {
                let x_ab = sub(x[a], x[b]);
                let r = norm(x_ab);
                if b == a || r >= k.support_radius() {
                    continue;
                }
                let grad = [k.f_over_r(r) * x_ab[0], k.f_over_r(r) * x_ab[1]];
                let c = correction_term(vol, grad, x_ab);
                let g = velocity_gradient(vol, sub(v(x[b]), v(x[a])), grad);
                for i in 0..2 {
                    g_raw[i] += vol * (mu(x[b]) - mu(x[a])) * grad[i];
                    for j in 0..2 {
                        b_m[i][j] += c[i][j];
                        l_raw[i][j] += g[i][j];
                    }
                }
            }
            let b_inv = invert_correction(b_m);
            let l = corrected_gradient(l_raw, b_inv);
            full_stress_term(l, corrected_grad_mu(g_raw, b_inv, mu(x[a]), h))
        })
        .collect()
}

/// Exact E_i = sum_j (d_i v_j)(d_j mu) from the exact gradient of v.
fn exact_e(l: [[f64; 2]; 2]) -> V2 {
    let gm = [MU0 / L, 2.0 * MU0 / L];
    [l[0][0] * gm[0] + l[1][0] * gm[1], l[0][1] * gm[0] + l[1][1] * gm[1]]
}

#[test]
fn full_stress_term_is_exact_for_a_linear_field_and_linear_mu() {
    let x = lattice();
    let g = [[0.3, 1.1], [-0.7, -0.3]]; // dv_i/dx_j, traceless (s^-1)
    let v = move |p: V2| [g[0][0] * p[0] + g[0][1] * p[1], g[1][0] * p[0] + g[1][1] * p[1]];
    let e = discrete_e(&x, &v);
    let ex = exact_e(g);
    let worst = e.iter().map(|e| norm(sub(*e, ex)) / norm(ex)).fold(0.0, f64::max);
    eprintln!("linear field: worst relative error {worst:.3e}");
    // every particle, edges and corners included (one-sided supports)
    assert!(worst < 1e-9, "worst relative error {worst:e}");
    // the term is not trivially zero: a transposed gradient would be off by O(1)
    let wrong = [g[0][0] * 1.0 + g[0][1] * 2.0, g[1][0] * 1.0 + g[1][1] * 2.0];
    assert!(norm(sub(ex, [wrong[0] * MU0 / L, wrong[1] * MU0 / L])) > 0.5 * norm(ex));
}

#[test]
fn full_stress_term_is_accurate_for_a_quadratic_field() {
    // v = (x^2 / L, -2 x y / L) (stream function x^2 y / L) is divergence-free;
    // grad v = [[2x/L, 0], [-2y/L, -2x/L]].
    let x = lattice();
    let v = |p: V2| [p[0] * p[0] / L, -2.0 * p[0] * p[1] / L];
    let e = discrete_e(&x, &v);
    let support = 2.0 * 1.3 * DX;
    let (mut err2, mut ref2, mut worst, mut emax) = (0.0, 0.0, 0.0_f64, 0.0_f64);
    for (a, p) in x.iter().enumerate() {
        let ex = exact_e([[2.0 * p[0] / L, 0.0], [-2.0 * p[1] / L, -2.0 * p[0] / L]]);
        emax = emax.max(norm(ex));
        let lo = support;
        let hi = (N as f64 - 1.0) * DX - support;
        if p[0] < lo || p[1] < lo || p[0] > hi || p[1] > hi {
            continue;
        }
        let d = sub(e[a], ex);
        err2 += dot(d, d);
        ref2 += dot(ex, ex);
        worst = worst.max(norm(d));
    }
    let l2 = (err2 / ref2).sqrt();
    eprintln!("quadratic field: interior L2 {l2:.3e}, max {:.3e} of max |E|", worst / emax);
    assert!(l2 < 5e-3, "interior L2 relative error {l2:e}");
    assert!(worst < 1e-2 * emax, "interior max error {:e} of max |E| {emax:e}", worst);
}
