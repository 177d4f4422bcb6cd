//! The path of the particles through the frozen field over a step (`advection::advect`): midpoint
//! sub-steps at most `advection_angle_max` of the pin's turn each.
use super::advection::{advect, path_substeps, sample_all, Snapshot};
use super::tests::{annulus, R1, R2};
use crate::case::ViscousOperator;
use crate::sim::Simulation;
use crate::vec2::norm;

/// The sub-step count: one where the step is the angle limit itself (rounding kept out), and
/// without a rotating pin; otherwise the next integer above the angle turned over the limit.
#[test]
fn path_substeps_count_the_angle_turned() {
    assert_eq!(path_substeps(20.0, 0.05 / 20.0, 0.05), 1);
    assert_eq!(path_substeps(-20.0, 0.05 / 20.0, 0.05), 1);
    assert_eq!(path_substeps(20.0, 0.1 / 20.0, 0.05), 2);
    assert_eq!(path_substeps(20.0, 0.101 / 20.0, 0.05), 3);
    assert_eq!(path_substeps(0.0, 1.0, 0.05), 1);
}

/// Rigid rotation v = omega e_z x x frozen in a snapshot of V4's annulus (the grid fit reproduces
/// linear fields): over a step of angle theta the midpoint rule moves a particle off its circle by
/// r theta^4 / 8 (|x1|^2 = r^2 (1 + theta^4 / 4)), and in m sub-steps by r theta^4 / (8 m^3). At
/// theta = 0.2 rad, 16 points at mid-radius: the radial drift is that of the formula within 1%
/// for m = 1 and 4 (64 times smaller), the angle turned is the rule's m atan(phi / (1 - phi^2 / 2)),
/// phi = theta / m (ahead of theta by theta^3 / (6 m^2)), and the mean velocity returned is the
/// chord over dt.
#[test]
fn sub_stepped_path_follows_a_rigid_rotation_at_third_order_in_the_sub_steps() {
    let sim = Simulation::new(annulus(5e-4, ViscousOperator::Central)).unwrap();
    let omega = 20.0;
    let mut sets = [sim.state.work.clone(), sim.state.tool.clone(), sim.state.wall.clone()];
    for s in sets.iter_mut() {
        for i in 0..s.len() {
            s.v[i] = [-omega * s.x[i][1], omega * s.x[i][0]];
        }
    }
    let w = &sets[0];
    let zero = vec![0.0; w.len()];
    let snap = Snapshot::new(&sim.model, [0.0, 0.0], [&sets[0], &sets[1], &sets[2]], &zero, &zero);
    let r = 0.5 * (R1 + R2);
    let mut pts = w.clone();
    pts.x = (0..16).map(|k| 2.0 * std::f64::consts::PI * (k as f64 + 0.5) / 16.0).map(|t| [r * t.cos(), r * t.sin()]).collect();
    pts.v = vec![[0.0; 2]; 16];
    let theta: f64 = 0.2;
    let dt = theta / omega;
    for m in [1usize, 4] {
        let mut p = pts.clone();
        let first = sample_all(&sim.model, &snap, &p.x, [0.0, 0.0]);
        let v = advect(&sim.model, &snap, &mut p, 0.0, dt, m, &first, |_| [0.0, 0.0]);
        let expected = r * theta.powi(4) / (8.0 * (m as f64).powi(3));
        for k in 0..16 {
            let drift = norm(p.x[k]) - r;
            assert!((drift / expected - 1.0).abs() < 1e-2, "m = {m}, point {k}: drift {drift:e}, formula {expected:e}");
            let (a0, a1) = (pts.x[k][1].atan2(pts.x[k][0]), p.x[k][1].atan2(p.x[k][0]));
            let turned = (a1 - a0).rem_euclid(2.0 * std::f64::consts::PI);
            let phi = theta / m as f64;
            let exact_turn = m as f64 * (phi / (1.0 - 0.5 * phi * phi)).atan();
            assert!((turned - exact_turn).abs() < 1e-3 * (exact_turn - theta), "m = {m}: turned {turned}, the rule's {exact_turn}");
            let chord = [(p.x[k][0] - pts.x[k][0]) / dt, (p.x[k][1] - pts.x[k][1]) / dt];
            assert!(norm([v[k][0] - chord[0], v[k][1] - chord[1]]) < 1e-9 * omega * r, "m = {m}: mean velocity {:?} against the chord {chord:?}", v[k]);
        }
    }
}
