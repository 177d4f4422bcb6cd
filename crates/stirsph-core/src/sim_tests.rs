//! Whole-simulation tests on a coarse weld: the energy ledger with an adiabatic and a conducting
//! tool, checkpoint-restore equal to an uninterrupted run, and the instability diagnosis.
use crate::case::{Case, ToolThermal};
use crate::sim::Simulation;
use crate::testing::default_case;

fn coarse_weld(thermal: ToolThermal) -> Case {
    let mut c = default_case();
    c.particles.dx = 1.0e-3;
    c.solver.inertia_scaling = 1e9;
    c.solver.equation_of_state = crate::case::EquationOfState::Gauge;
    c.tool.radius = 2.5e-3;
    c.tool.thermal = thermal;
    c.solver.end_time = 1.0;
    c
}

#[test]
fn energy_ledger_closes_with_an_adiabatic_pin() {
    let mut sim = Simulation::new(coarse_weld(ToolThermal::Adiabatic)).unwrap();
    sim.advance(2e-3, f64::INFINITY).unwrap();
    assert!(sim.ledger.heat_j > 0.0);
    let m = sim.ledger.mismatch();
    assert!(m.abs() < 1e-9, "energy mismatch {m:e}");
    let t0 = sim.model.t0;
    assert!(sim.state.tool.temp.iter().all(|&t| t == t0), "an adiabatic pin stays at T0");
}

#[test]
fn conducting_tool_takes_heat_and_the_ledger_still_closes() {
    let mut sim = Simulation::new(coarse_weld(ToolThermal::Conducting)).unwrap();
    sim.advance(2e-3, f64::INFINITY).unwrap();
    let m = sim.ledger.mismatch();
    assert!(m.abs() < 1e-9, "energy mismatch {m:e}");
    let t0 = sim.model.t0;
    let hottest = sim.state.tool.temp.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert!(hottest > t0 + 1e-6, "the conducting pin must warm up: {hottest} K vs T0 {t0} K");
}

#[test]
fn checkpoint_restore_equals_an_uninterrupted_run() {
    let case = coarse_weld(ToolThermal::Adiabatic);
    let mut a = Simulation::new(case.clone()).unwrap();
    a.advance(1e-3, f64::INFINITY).unwrap();
    let json = serde_json::to_string(&a.checkpoint()).unwrap();
    let mut b = Simulation::restore(serde_json::from_str(&json).unwrap()).unwrap();
    a.advance(2e-3, f64::INFINITY).unwrap();
    b.advance(2e-3, f64::INFINITY).unwrap();
    assert_eq!(a.state.steps, b.state.steps);
    assert_eq!(a.state.work.x, b.state.work.x);
    assert_eq!(a.state.work.temp, b.state.work.temp);
    assert_eq!(a.ledger.heat_j, b.ledger.heat_j);
}

#[test]
fn a_blown_up_state_is_diagnosed_and_the_last_good_state_kept() {
    // Time steps 8 times the viscous stability limit: the explicit scheme blows up.
    let mut case = coarse_weld(ToolThermal::Adiabatic);
    case.solver.cfl_viscous = 1.0;
    case.solver.cfl_acoustic = 1.0;
    case.solver.cfl_force = 1.0;
    let mut sim = Simulation::new(case).unwrap();
    let before = sim.state.clone();
    match sim.advance(0.5, 30.0) {
        Err(crate::sim::RunError::Unstable { diagnosis, .. }) => {
            assert!(diagnosis.contains("particle id"), "diagnosis names the particle: {diagnosis}");
            assert_eq!(sim.state.steps, before.steps, "state restored to the start of the call");
        }
        other => panic!("expected an instability, got {:?}", other.map(|_| sim.state.time)),
    }
}

#[test]
fn cached_neighbour_lists_give_the_same_run_as_lists_rebuilt_every_step() {
    let case = coarse_weld(ToolThermal::Adiabatic);
    let mut a = Simulation::new(case.clone()).unwrap();
    let mut b = Simulation::new(case).unwrap();
    b.neighbors = crate::schemes::neighbors::NeighborCache::new(0.0);
    a.advance(2e-3, f64::INFINITY).unwrap();
    b.advance(2e-3, f64::INFINITY).unwrap();
    assert!(a.neighbors.builds < b.neighbors.builds, "the cache must save builds: {} vs {}", a.neighbors.builds, b.neighbors.builds);
    assert_eq!(a.state.steps, b.state.steps);
    let scale = b.state.work.v.iter().map(|v| v[0].abs().max(v[1].abs())).fold(0.0, f64::max);
    for i in 0..a.state.work.len() {
        for c in 0..2 {
            assert!((a.state.work.v[i][c] - b.state.work.v[i][c]).abs() <= 1e-12 * scale);
            assert!((a.state.work.x[i][c] - b.state.work.x[i][c]).abs() <= 1e-15);
        }
        assert!((a.state.work.temp[i] - b.state.work.temp[i]).abs() <= 1e-12 * b.state.work.temp[i]);
    }
}
