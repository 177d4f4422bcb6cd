//! The wall layer between the pin and the particles next to it (`solver.quasi_static.wall_layer`).
//!
//! Why. The weld's plastic heating concentrates in a layer at the pin surface whose viscosity
//! sits at the law's floor, far thinner than dx (issue #18: U mu / tau_w = 0.02 mm with the floor
//! against dx = 0.5 mm). A particle's temperature is the mean over its volume, and its centre is
//! d_a >= dx/2 from the wall. The tool pairs' force of the central operator is the stress carried
//! across the layer between the wall and the particle, mu_a gamma S (e . v_rel) with the
//! particle's own mu_a: for that stress to fall to the floor's, the whole first ring must reach
//! T_melt. The hot zone is then a ring dx wide instead of a thin layer at r = R, and since the
//! heat after the first milliseconds is what conduction carries away from that zone, the weld
//! generated 18% too much heat to 0.2 s at dx = 0.5 mm and converged at about half order in dx
//! (bench/RESULTS.md, issue #18 items 3 and 5b).
//!
//! The model (a wall function for the temperature, as RANS codes use for the velocity):
//!
//! ```text
//! T_w,a  = T_a - d_a (grad T)_a . n_a          the wall's temperature, extrapolated linearly
//! mu_w,a = [ (1/d_a) int_0^d_a ds / mu(T(s), eps_a) ]^-1 ,  T(s) = T_w,a + (s/d_a)(T_a - T_w,a)
//! ```
//!
//! with d_a = |x_a - c| - R the distance from the pin surface, n_a the outward normal there and
//! (grad T)_a the corrected gradient over workpiece neighbours (`geometry.rs`, exact for linear
//! fields at one-sided supports). mu_w,a is the effective viscosity of a plane Couette layer whose
//! viscosity follows mu(T) along the linear profile (the layer's stress tau is uniform, its
//! velocity jump int tau / mu ds = tau d_a / mu_w,a): it replaces mu_a in every tool pair of a,
//! in the force (so in the loads) and in the pair's dissipation (so the heat is what the tool
//! supplies: the ledger still closes). The workpiece pairs are unchanged. Where T is uniform
//! mu_w,a = mu_a exactly (V4, V4b and every verification case with a uniform or T-independent
//! law are untouched); as dx -> 0, d_a -> 0 and mu_w,a -> mu_a: the model is consistent.
//!
//! Between solves (`heat.rs`) the frozen field's dissipation in the tool pairs follows the
//! layer's viscosity, mu_w(T_a^k, T_a^k + Delta T_w^k) / mu_w, up or down, where the rest of the
//! particle's heating falls with mu(T_a^k) / mu_a and never rises. Delta T_w^k is extrapolated
//! again at every heat sub-step from the temperatures of then (`wall_excess`, the solve's
//! estimator): the layer sits a few K below T_melt, where mu_w changes by about 10% per K of T_w,
//! and the heat deposited in the first ring moves T_w by about a kelvin between solves. Where
//! conduction flattens the profile the wall cools, the layer stiffens and the frozen field's
//! dissipation in it rises. With Delta T_w held at the solve's and the layer's heating not
//! allowed to rise (the scheme before 2026-12-21), the frozen heating fell short, the heating
//! trigger fired for it (a solve every 10.4 steps on the paper weld at 0.5 mm, against
//! refresh_every = 20), and each solve's heating jumped from the last's by up to 60%
//! (bench/RESULTS.md, issue #19, "Fewer solves").
//!
//! Since the layer's heating can rise from one step to the next, the step limit (`mod.rs`,
//! heating_dT_max) is taken from the heating the next step starts from: `heat.rs` evaluates it
//! at the temperatures each step ends with (`HeatStep::q_next`). From the last sub-step's rates
//! instead, a particle's T changed by up to 27 K in one step of the 1-mm start-up against the
//! limit's 10 K (tests_weld.rs, `heat_limit_bounds_the_temperature_change_of_each_step`).
//!
//! With a strain-rate sensitive law the layer's strain rate is taken as the particle's (the
//! layer's own is larger, so mu_w is then an upper bound). Only the central operator applies the
//! model: its heating is its pair dissipation, so the layer's viscosity enters the heat and the
//! loads alike (the other operators' heating 2 mu_a D:D would not see it).
use serde::{Deserialize, Serialize};

use super::geometry::inv2;
use crate::material::linear_temperature::LinearTemperature;
use crate::material::ViscosityLaw;
use crate::model::Model;
use crate::particles::ParticleSet;
use crate::vec2::{add, norm, scale, sub, V2};

/// Relative tolerance of the adaptive Simpson quadrature of 1/mu over the layer (laws without a
/// closed form), and its deepest bisection.
pub const LAYER_TOL: f64 = 1e-6;
const LAYER_DEPTH: u32 = 24;

/// The layer's temperature is never extrapolated by more than this from the particle's (K): a
/// bound against a gradient spoiled by a disordered support, far above the weld's (about 30 K
/// at dx = 0.5 mm in the start-up).
pub const WALL_DT_MAX: f64 = 200.0;

/// T_w = T_a - d_a (grad T . n), the difference bounded by `WALL_DT_MAX`.
#[inline]
pub fn wall_temperature(t_a: f64, grad_t: V2, normal: V2, d_a: f64) -> f64 {
    let dt = -d_a * (grad_t[0] * normal[0] + grad_t[1] * normal[1]);
    t_a + dt.clamp(-WALL_DT_MAX, WALL_DT_MAX)
}

/// Delta T_w = T_w - T_a of workpiece particle a with the temperatures of now: the solve's
/// estimator (`geometry.rs`: the corrected gradient over the workpiece neighbours `row`,
/// sum_b (T_b - T_a) B_a^-1 V_b grad W_ab with B_a = -sum_b V_b grad W_ab x_ab^T) at the
/// distance d_a = |x_a - c| - R from the pin of centre c and radius R, along n_a.
pub fn wall_excess(model: &Model, work: &ParticleSet, row: &[u32], a: usize, centre: V2, radius: f64) -> f64 {
    let xa = work.x[a];
    let ta = work.temp[a];
    let mut b_w = [[0.0; 2]; 2];
    let mut s = [0.0; 2];
    for &b in row {
        let b = b as usize;
        let x_ab = model.periodic.min_image(sub(xa, work.x[b]));
        let vgrad = scale(x_ab, model.kernel.f_over_r(norm(x_ab)) * work.mass[b] / work.rho[b]);
        for i in 0..2 {
            for j in 0..2 {
                b_w[i][j] -= vgrad[i] * x_ab[j];
            }
        }
        s = add(s, scale(vgrad, work.temp[b] - ta));
    }
    let iw = inv2(b_w);
    let grad_t = [iw[0][0] * s[0] + iw[0][1] * s[1], iw[1][0] * s[0] + iw[1][1] * s[1]];
    let rel = sub(xa, centre);
    let dist = norm(rel);
    wall_temperature(ta, grad_t, scale(rel, 1.0 / dist), dist - radius) - ta
}

/// mu_w: the harmonic mean of mu(T) over a linear profile from `t_a` to `t_w`, exactly
/// `law.mu_at(t_a, ..)` where t_w = t_a. Closed form for the paper's law with m = 1
/// (`linear_inverse_integral`); adaptive Simpson quadrature (`LAYER_TOL`) otherwise.
pub fn layer_viscosity(law: &ViscosityLaw, t_a: f64, t_w: f64, eps: f64, x: V2) -> f64 {
    if t_w == t_a {
        return law.mu_at(t_a, eps, x);
    }
    if let ViscosityLaw::LinearTemperature(l) = law {
        if l.m == 1.0 && l.mu_min < l.a {
            return (t_w - t_a) / (linear_inverse_integral(l, t_w) - linear_inverse_integral(l, t_a));
        }
    }
    1.0 / mean_inverse(|t| law.mu_at(t, eps, x), t_a, t_w)
}

/// (1 / (t_w - t_a)) int_t_a^t_w dT / mu(T): adaptive Simpson in u = (T - t_a)/(t_w - t_a) on
/// [0, 1] (Lyness' criterion |S2 - S1| <= 15 tol, a fixed bisection order: same input, same output).
fn mean_inverse(mu: impl Fn(f64) -> f64, t_a: f64, t_w: f64) -> f64 {
    let f = |u: f64| 1.0 / mu(t_a + (t_w - t_a) * u);
    let (f0, f1, fm) = (f(0.0), f(1.0), f(0.5));
    let whole = (f0 + 4.0 * fm + f1) / 6.0;
    simpson(&f, 0.0, 1.0, f0, fm, f1, whole, LAYER_TOL * whole.abs(), LAYER_DEPTH)
}

#[allow(clippy::too_many_arguments)]
fn simpson(f: &impl Fn(f64) -> f64, a: f64, b: f64, fa: f64, fm: f64, fb: f64, whole: f64, tol: f64, depth: u32) -> f64 {
    let m = 0.5 * (a + b);
    let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
    let (flm, frm) = (f(lm), f(rm));
    let left = (m - a) * (fa + 4.0 * flm + fm) / 6.0;
    let right = (b - m) * (fm + 4.0 * frm + fb) / 6.0;
    let delta = left + right - whole;
    if depth == 0 || delta.abs() <= 15.0 * tol {
        return left + right + delta / 15.0;
    }
    simpson(f, a, m, fa, flm, fm, left, 0.5 * tol, depth - 1) + simpson(f, m, b, fm, frm, fb, right, 0.5 * tol, depth - 1)
}

/// F(T) = int^T dT' / mu(T') for mu = max(mu_min, A (1 - theta)), theta = (T - T_ref)/(T_melt - T_ref)
/// clipped to [0, 1] (paper eq 42 with m = 1): (T - T_ref)/A below T_ref, -(T_melt - T_ref)/A
/// ln(1 - theta) up to the floor's temperature T_f (A (1 - theta_f) = mu_min), and linear in
/// T / mu_min above it.
fn linear_inverse_integral(l: &LinearTemperature, t: f64) -> f64 {
    let span = l.t_melt - l.t_ref;
    let theta_f = 1.0 - l.mu_min / l.a;
    let t_f = l.t_ref + theta_f * span;
    if t <= l.t_ref {
        (t - l.t_ref) / l.a
    } else if t <= t_f {
        -(span / l.a) * (1.0 - (t - l.t_ref) / span).ln()
    } else {
        -(span / l.a) * (1.0 - theta_f).ln() + (t - t_f) / l.mu_min
    }
}

/// What the heat steps need of the wall layer, per workpiece particle, from the last solve: the
/// part of the heating its tool pairs dissipate (W/m3), Delta T_w = T_w - T_a (K) and mu_w (Pa s);
/// empty without the model.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct WallHeat {
    pub q: Vec<f64>,
    pub dt: Vec<f64>,
    pub mu: Vec<f64>,
}

impl WallHeat {
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }

    /// Whether particle a has a part of its heating in the layer.
    #[inline]
    pub fn in_layer(&self, a: usize) -> bool {
        !self.is_empty() && self.q[a] != 0.0
    }

    /// The heating (W/m3) of particle a at temperature `t_a` in a step of the frozen field: the
    /// solve's `q` (of which `self.q[a]` in the tool pairs) with the bulk part falling with
    /// mu(T_a) / `mu_ref` (never rising: a particle the field carries out of the shear zone keeps
    /// its heating, and cooling must not raise it) and the layer's following
    /// mu_w(T_a, T_a + `dt_w`) / mu_w both ways (its particles stay at the pin; where conduction
    /// flattens the profile and the wall cools, the layer stiffens and the frozen field's
    /// dissipation in it rises); `dt_w` is the wall's excess of now (`wall_excess`), ignored
    /// where a has no layer part.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn heating(&self, law: &ViscosityLaw, a: usize, t_a: f64, dt_w: f64, eps: f64, x: V2, q: f64, mu_ref: f64) -> f64 {
        let bulk = law.mu_at(t_a, eps, x) / mu_ref;
        if !self.in_layer(a) {
            return q * bulk.min(1.0);
        }
        let qw = self.q[a];
        let layer = layer_viscosity(law, t_a, t_a + dt_w, eps, x) / self.mu[a];
        (q - qw) * bulk.min(1.0) + qw * layer
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> ViscosityLaw {
        ViscosityLaw::LinearTemperature(LinearTemperature { a: 2e8, m: 1.0, t_ref: 298.15, t_melt: 775.15, mu_min: 2e5 })
    }

    /// For mu = A (1 - theta) above its floor the harmonic mean over a linear profile is
    /// (mu_a - mu_w) / ln(mu_a / mu_w) exactly, for a ratio of 100 (2e7 against 2e5 Pa s: the
    /// weld's first layer at the floor's edge); the adaptive quadrature of the other laws,
    /// applied to this one, within 1e-5 of it.
    #[test]
    fn layer_viscosity_is_the_harmonic_mean_of_the_profile() {
        let l = law();
        let (t_a, t_w) = (775.15 - 47.7, 775.15 - 0.477);
        let (mu_a, mu_w) = (l.mu(t_a, 0.0), l.mu(t_w, 0.0));
        assert!((mu_a / mu_w - 100.0).abs() < 1e-6);
        let exact = (mu_a - mu_w) / (mu_a / mu_w).ln();
        let got = layer_viscosity(&l, t_a, t_w, 0.0, [0.0; 2]);
        assert!((got / exact - 1.0).abs() < 1e-12, "{got} {exact}");
        let rule = 1.0 / mean_inverse(|t| l.mu(t, 0.0), t_a, t_w);
        eprintln!("adaptive Simpson against the closed form: {:.3e}", rule / exact - 1.0);
        assert!((rule / exact - 1.0).abs() < 1e-5, "adaptive Simpson {rule} against {exact}");
        // The weld's own first ring: 30 K below the floor's temperature, the wall 20 K above it.
        let (t1, t2) = (t_w - 30.0, t_w + 20.0);
        let closed = layer_viscosity(&l, t1, t2, 0.0, [0.0; 2]);
        let rule = 1.0 / mean_inverse(|t| l.mu(t, 0.0), t1, t2);
        eprintln!("across the floor: {:.3e}", rule / closed - 1.0);
        assert!((rule / closed - 1.0).abs() < 1e-5, "adaptive Simpson across the floor {rule} against {closed}");
        // Across the floor's temperature: the two parts of the integral add up.
        let across = layer_viscosity(&l, t_a, t_w + 10.0, 0.0, [0.0; 2]);
        let parts = (t_w + 10.0 - t_a) / ((t_w - t_a) / exact + 10.0 / 2e5);
        assert!((across / parts - 1.0).abs() < 1e-9, "{across} {parts}");
        // Uniform temperature: the particle's own viscosity, bit for bit.
        assert_eq!(layer_viscosity(&l, t_a, t_a, 0.0, [0.0; 2]), mu_a);
        // Past the floor the layer is the floor's viscosity to within its share of the profile.
        let past = layer_viscosity(&l, t_w, t_w + 30.0, 0.0, [0.0; 2]);
        assert!((past / 2e5 - 1.0).abs() < 1e-12);
    }

    /// A particle 0.25 mm from the wall in a field falling 100 K/mm outward: T_w is 25 K above.
    #[test]
    fn wall_temperature_extrapolates_the_gradient_and_is_bounded() {
        let tw = wall_temperature(700.0, [-1e5, 0.0], [1.0, 0.0], 2.5e-4);
        assert!((tw - 725.0).abs() < 1e-9);
        assert_eq!(wall_temperature(700.0, [-1e9, 0.0], [1.0, 0.0], 2.5e-4), 700.0 + WALL_DT_MAX);
    }

    /// Between solves: without a wall part the heating is q min(1, mu(T)/mu_ref); the layer's part
    /// falls with the layer's viscosity, which stays at the floor while the particle softens.
    #[test]
    fn heating_between_solves_splits_the_layer_from_the_bulk() {
        let l = law();
        let t_a = 760.0;
        let mu_a = l.mu(t_a, 0.0);
        let none = WallHeat::default();
        let warmer = t_a + 5.0;
        let ratio = l.mu(warmer, 0.0) / mu_a;
        assert_eq!(none.heating(&l, 0, warmer, 20.0, 0.0, [0.0; 2], 1e9, mu_a), 1e9 * ratio);
        let mu_w = layer_viscosity(&l, t_a, t_a + 20.0, 0.0, [0.0; 2]);
        let w = WallHeat { q: vec![6e8], dt: vec![20.0], mu: vec![mu_w] };
        let got = w.heating(&l, 0, warmer, 20.0, 0.0, [0.0; 2], 1e9, mu_a);
        let layer = layer_viscosity(&l, warmer, warmer + 20.0, 0.0, [0.0; 2]) / mu_w;
        assert!((got - (4e8 * ratio + 6e8 * layer)).abs() < 1e-6 * got);
        assert!(layer < 1.0 && layer != ratio, "{layer} {ratio}");
        // A wall 10 K cooler than at the solve: the layer stiffens and its heating rises, while
        // the bulk part of a cooler particle stays at the solve's.
        let cooler = w.heating(&l, 0, t_a - 2.0, 10.0, 0.0, [0.0; 2], 1e9, mu_a);
        let stiffer = layer_viscosity(&l, t_a - 2.0, t_a + 8.0, 0.0, [0.0; 2]) / mu_w;
        assert!(stiffer > 1.2, "{stiffer}");
        assert!((cooler - (4e8 + 6e8 * stiffer)).abs() < 1e-6 * cooler, "{cooler}");
    }
}
