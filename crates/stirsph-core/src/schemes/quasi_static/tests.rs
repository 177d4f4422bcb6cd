//! Verification of the quasi-static scheme (../shared/cases/verification.md V4, V4b; heated
//! Couette; energy balance; checkerboard-free pressure).
use crate::case::{Case, DomainKind, SchemeKind, ViscosityLawKind, ViscousOperator};
use crate::sim::Simulation;
use crate::testing::default_case;
use crate::vec2::{cross, norm};

const R1: f64 = 2.5e-3;
const R2: f64 = 1e-2;
const W: f64 = 20.0;
const MU: f64 = 1e5;

pub fn annulus(dx: f64, op: ViscousOperator) -> Case {
    let mut c = default_case();
    c.solver.scheme = SchemeKind::QuasiStatic;
    c.solver.quasi_static.viscous_operator = op;
    c.domain.kind = DomainKind::Annulus;
    c.domain.outer_radius = R2;
    c.tool.radius = R1;
    c.tool.x0 = 0.0;
    c.tool.y0 = 0.0;
    c.tool.travel_speed = 0.0;
    c.tool.angular_velocity = W;
    c.material.viscosity_law = ViscosityLawKind::Constant;
    c.material.viscosity = MU;
    c.thermal.h_edge = 0.0;
    c.particles.dx = dx;
    c
}

/// (relative L2 error of u_theta, torque, torque_lab, max |u_r| / (W R1)).
pub fn couette_errors(sim: &Simulation, exact: impl Fn(f64) -> f64) -> (f64, f64, f64, f64) {
    let w = &sim.state.work;
    let (mut e2, mut n2, mut ur) = (0.0, 0.0, 0.0f64);
    for i in 0..w.len() {
        let x = w.x[i];
        let r = norm(x);
        let ut = cross(x, w.v[i]) / r;
        let ue = exact(r);
        let vol = w.mass[i] / w.rho[i];
        e2 += vol * (ut - ue).powi(2);
        n2 += vol * ue * ue;
        ur = ur.max((x[0] * w.v[i][0] + x[1] * w.v[i][1]).abs() / r / (W * R1));
    }
    let lab = sim.qs.as_ref().unwrap().stats.last.torque_lab;
    ((e2 / n2).sqrt(), sim.loads.torque, lab, ur)
}

fn v4_exact(r: f64) -> f64 {
    let d = R2 * R2 - R1 * R1;
    -W * R1 * R1 / d * r + W * R1 * R1 * R2 * R2 / d / r
}

#[test]
fn v4_taylor_couette_in_one_solve() {
    let t_exact = 4.0 * std::f64::consts::PI * MU * W * R1 * R1 * R2 * R2 / (R2 * R2 - R1 * R1);
    for op in [ViscousOperator::Laplacian, ViscousOperator::FullStress] {
        let sim = Simulation::new(annulus(2.5e-4, op)).unwrap();
        let st = sim.qs.as_ref().unwrap().stats.clone();
        let (l2, t, t_lab, ur) = couette_errors(&sim, v4_exact);
        eprintln!("V4 {op:?}: n = {}, L2 = {l2:.4e}, torque = {t:.3} (exact {t_exact:.3}, err {:.3e}), lab-frame torque {t_lab:.3}, max u_r/(W R1) = {ur:.2e}, solves {}, residual {:.1e}, {:.3} s", sim.state.work.len(), (t - t_exact) / t_exact, st.solves, st.last.residual, st.solve_wall_s);
        eprintln!("   arms: x_a {:.3}, x_b {:.3}; heat/(beta W) = {:.3}", st.last.torque_arm_a, st.last.torque_arm_wall, sim.loads.heat / (sim.model.beta * W));
        assert_eq!(st.solves, 1);
        assert!(l2 < 0.01, "u_theta L2 {l2}");
        assert!(((t - t_exact) / t_exact).abs() < 0.02, "torque {t} vs {t_exact}");
    }
}
