//! Conservation properties of the fused pair loop on random clouds: linear and angular momentum
//! (all pair forces are central and antisymmetric), energy (conduction only moves heat; plastic
//! heating equals beta times the viscous dissipation) and independence from particle order.
use crate::case::{DomainKind, EquationOfState, ViscousForm};
use crate::model::Model;
use crate::particles::ParticleSet;
use crate::schemes::neighbors;
use crate::schemes::rates::{evaluate, update_viscosity};
use crate::testing::default_case;
use crate::vec2::{cross, dot};

/// Deterministic pseudo-random numbers in [0, 1) (xorshift), so the tests need no extra crate.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn model(eos: EquationOfState, alpha: f64) -> Model {
    model_with(eos, alpha, ViscousForm::Morris)
}

fn model_with(eos: EquationOfState, alpha: f64, form: ViscousForm) -> Model {
    let mut c = default_case();
    c.solver.viscous_form = form;
    c.domain.kind = DomainKind::FswPlate;
    c.thermal.h_edge = 0.0;
    c.solver.equation_of_state = eos;
    c.solver.artificial_viscosity = alpha;
    c.solver.inertia_scaling = 1e6;
    Model::from_case(&c)
}

fn cloud(m: &Model, n: usize, seed: u64) -> ParticleSet {
    let mut rng = Rng(seed);
    let mut s = ParticleSet::default();
    let side = (n as f64).sqrt() * m.dx;
    let rho0 = m.work_thermal.density;
    for i in 0..n {
        let x = [5e-3 + side * rng.next(), 3e-3 + side * rng.next()];
        s.push(i as u64, x, rho0 * m.dx * m.dx * (0.8 + 0.4 * rng.next()), rho0 * (0.99 + 0.02 * rng.next()), 300.0 + 400.0 * rng.next(), 0);
        s.v[i] = [0.05 * (rng.next() - 0.5), 0.05 * (rng.next() - 0.5)];
    }
    s
}

fn eval(m: &Model, work: &mut ParticleSet) {
    let mut tool = ParticleSet::default();
    let mut wall = ParticleSet::default();
    let nb = neighbors::build(m, work, &tool, &wall, false);
    update_viscosity(m, work, &tool, &wall, &nb);
    evaluate(m, 0.0, work, &mut tool, &mut wall, &nb);
}

/// (|sum f| / sum |f|, |sum x x f| / sum |x x f|) of the workpiece after one evaluation.
fn momentum_imbalance(form: ViscousForm) -> (f64, f64) {
    let m = model_with(EquationOfState::Paper, 0.5, form);
    let mut w = cloud(&m, 900, 7);
    eval(&m, &mut w);
    let (mut p, mut l, mut scale_p, mut scale_l) = ([0.0f64; 2], 0.0f64, 0.0f64, 0.0f64);
    for i in 0..w.len() {
        let f = [w.mass[i] * w.acc[i][0], w.mass[i] * w.acc[i][1]];
        p[0] += f[0];
        p[1] += f[1];
        l += cross(w.x[i], f);
        scale_p += f[0].abs() + f[1].abs();
        scale_l += cross(w.x[i], f).abs();
    }
    ((p[0].abs() + p[1].abs()) / scale_p, l.abs() / scale_l)
}

#[test]
fn pair_forces_conserve_linear_momentum_for_every_viscous_form() {
    for form in [ViscousForm::Morris, ViscousForm::Cleary, ViscousForm::Printed] {
        let (p, _) = momentum_imbalance(form);
        assert!(p < 1e-12, "{form:?}: linear momentum imbalance {p:e}");
    }
}

#[test]
fn angular_momentum_exact_for_cleary_and_measured_for_morris() {
    // Cleary's form (and the printed eq 49) acts along x_ab: exact to rounding.
    for form in [ViscousForm::Cleary, ViscousForm::Printed] {
        let (_, l) = momentum_imbalance(form);
        assert!(l < 1e-12, "{form:?}: angular momentum imbalance {l:e}");
    }
    // Morris's form acts along v_ab: on this disordered cloud with random velocities the net torque
    // is a small but non-zero fraction of the gross torque of all pair forces, pressure included
    // (measured 1.28e-5 at seed 7).
    let (_, l) = momentum_imbalance(ViscousForm::Morris);
    eprintln!("Morris angular momentum imbalance: {l:.4e}");
    assert!(l > 1e-8 && l < 1e-3, "Morris angular momentum imbalance {l:e}");
}

#[test]
fn conduction_conserves_heat_and_heating_equals_beta_times_dissipation() {
    // Gauge EoS at rho = rho0 and no artificial viscosity: the acceleration is purely viscous.
    let m = model(EquationOfState::Gauge, 0.0);
    let mut w = cloud(&m, 900, 11);
    for r in w.rho.iter_mut() {
        *r = m.work_thermal.density;
    }
    eval(&m, &mut w);
    let cp = m.work_thermal.specific_heat;
    let stored_rate: f64 = (0..w.len()).map(|i| w.mass[i] * cp * w.dtemp[i]).sum();
    let dissipation: f64 = -(0..w.len()).map(|i| m.s * w.mass[i] * dot(w.acc[i], w.v[i])).sum::<f64>();
    assert!(dissipation > 0.0, "viscous dissipation must be positive: {dissipation}");
    let heat = m.beta * dissipation;
    assert!((stored_rate - heat).abs() < 1e-9 * heat, "stored {stored_rate} vs beta x dissipation {heat}");
}

#[test]
fn results_do_not_depend_on_particle_order() {
    let m = model(EquationOfState::Paper, 0.3);
    let mut a = cloud(&m, 700, 3);
    let mut b = a.clone();
    let perm: Vec<u32> = (0..b.len() as u32).rev().collect();
    b.permute(&perm);
    eval(&m, &mut a);
    eval(&m, &mut b);
    let amax = a.acc.iter().map(|v| v[0].abs().max(v[1].abs())).fold(0.0, f64::max);
    let dmax = a.dtemp.iter().map(|v| v.abs()).fold(0.0, f64::max);
    for k in 0..b.len() {
        let i = b.id[k] as usize;
        for c in 0..2 {
            assert!((a.acc[i][c] - b.acc[k][c]).abs() <= 1e-10 * amax);
        }
        assert!((a.dtemp[i] - b.dtemp[k]).abs() <= 1e-10 * dmax);
        assert!((a.drho[i] - b.drho[k]).abs() <= 1e-10 * a.drho.iter().map(|v| v.abs()).fold(0.0, f64::max));
    }
}
