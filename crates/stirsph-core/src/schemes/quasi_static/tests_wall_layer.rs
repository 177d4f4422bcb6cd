//! Verification of the pin's wall layer (`wall_layer.rs`): Taylor-Couette flow (V4's annulus)
//! with a temperature that falls steeply from the inner wall, so that the paper's linear law puts
//! the viscosity at its floor at the wall and 100 times higher within the first spacing, as at
//! the weld's pin.
use super::tests::{annulus, R1, R2};
use crate::case::{ViscosityLawKind, ViscousOperator, WallLayer};
use crate::sim::Simulation;

const W: f64 = 20.0;
/// The temperature falls linearly from T_melt at R1 to T_ref at R1 + L.
const L: f64 = 3e-3;

/// mu(r) of the case's law for T(r).
fn mu_exact(sim: &Simulation, r: f64) -> f64 {
    sim.model.law.mu_at(temperature(sim, r), 0.0, [r, 0.0])
}

fn temperature(sim: &Simulation, r: f64) -> f64 {
    let crate::material::ViscosityLaw::LinearTemperature(l) = &sim.model.law else { unreachable!() };
    l.t_melt - (l.t_melt - l.t_ref) * ((r - R1) / L).clamp(0.0, 1.0)
}

/// V4's annulus at `dx` with the paper's law (A = 2e8 Pa s), the steep profile `temperature` and
/// the wall layer `wall`, after one solve.
fn solved_on_steep_profile(dx: f64, wall: WallLayer) -> Simulation {
    let mut c = annulus(dx, ViscousOperator::Central);
    c.material.viscosity_law = ViscosityLawKind::LinearTemperature;
    c.material.linear_temperature.a = 2e8;
    c.solver.quasi_static.wall_layer = wall;
    let mut sim = Simulation::new(c.clone()).unwrap();
    for i in 0..sim.state.work.len() {
        let x = sim.state.work.x[i];
        sim.state.work.temp[i] = temperature(&sim, (x[0] * x[0] + x[1] * x[1]).sqrt());
    }
    {
        let Simulation { model, case, state, qs, .. } = &mut sim;
        super::refresh(model, &case.solver.quasi_static, state, qs.as_mut().unwrap()).unwrap();
    }
    sim
}

/// (torque error of the solve, heat / (beta power) - 1, exact torque): M = 2 pi W / int_R1^R2 dr /
/// (mu(r) r^3) for the azimuthal Couette flow with mu(r) (the shear stress M / (2 pi r^2) =
/// mu r d(u/r)/dr).
fn couette(dx: f64, wall: WallLayer) -> (f64, f64, f64) {
    let sim = solved_on_steep_profile(dx, wall);
    let n = 200_000;
    let dr = (R2 - R1) / n as f64;
    let integral: f64 = (0..n).map(|k| R1 + (k as f64 + 0.5) * dr).map(|r| dr / (mu_exact(&sim, r) * r * r * r)).sum();
    let exact = 2.0 * std::f64::consts::PI * W / integral;
    let loads = sim.qs.as_ref().unwrap().last.loads;
    (loads.torque / exact - 1.0, loads.heat / (sim.model.beta * loads.power) - 1.0, exact)
}

/// Measured (2026-12-21, exact torque 2.098e4 N m/m): without the layer the torque is +203% at
/// dx = 0.5 mm and +131% at 0.25 mm (the wall pairs carry the first particle's viscosity, 125
/// and 63 times the wall's), with it -20.0% and -10.0% (first order in dx). Asserted: with the
/// layer within 25% and 13%, at most a fifth of the error without it, converging at an order of
/// at least 0.7, and the heat its pair dissipation (heat = beta x power to 1e-3).
#[test]
fn wall_layer_gives_the_couette_torque_of_a_steep_viscosity_at_the_wall() {
    let mut errs = Vec::new();
    for (dx, bound) in [(5e-4, 0.25), (2.5e-4, 0.13)] {
        let (e_none, _, exact) = couette(dx, WallLayer::None);
        let (e_layer, heat, _) = couette(dx, WallLayer::Extrapolated);
        eprintln!("dx = {dx:e}: exact torque {exact:.4e} N m/m, error without the layer {e_none:+.4}, with it {e_layer:+.4}; heat / (beta power) - 1 = {heat:.2e}");
        assert!(e_layer.abs() < bound, "dx = {dx:e}: torque error with the wall layer {e_layer}");
        assert!(5.0 * e_layer.abs() < e_none.abs(), "dx = {dx:e}: {e_layer} against {e_none} without the layer");
        assert!(heat.abs() < 1e-3, "dx = {dx:e}: heat / (beta power) - 1 = {heat}");
        errs.push(e_layer.abs());
    }
    assert!(errs[1] < 0.62 * errs[0], "order below 0.7: {errs:?}");
}

/// The wall's excess that the heat steps re-extrapolate between solves (`wall_layer::wall_excess`)
/// is the solve's: after a solve on the steep profile above, the two agree at every particle of the
/// first ring to rounding; and on a linear field it is exactly -d_a grad(T) . n_a (the corrected
/// gradient reproduces linear fields, also on the one-sided support next to the pin).
#[test]
fn wall_excess_between_solves_is_the_solves_and_exact_for_linear_fields() {
    let sim = solved_on_steep_profile(5e-4, WallLayer::Extrapolated);
    let (model, st) = (&sim.model, &sim.state);
    let wall = &sim.qs.as_ref().unwrap().last.wall;
    let nb = crate::schemes::neighbors::build(model, &st.work, &st.tool, &st.wall, false);
    let pin = model.pin.unwrap();
    let centre = pin.motion.centre(st.time);
    let ring: Vec<usize> = (0..st.work.len()).filter(|&a| wall.in_layer(a)).collect();
    assert!(ring.len() > 20, "{} particles in the layer", ring.len());
    let mut worst: f64 = 0.0;
    for &a in &ring {
        let got = super::wall_layer::wall_excess(model, &st.work, nb.ww.row(a), a, centre, pin.radius);
        assert!(wall.dt[a] > 1.0, "particle {a}: the solve's excess {}", wall.dt[a]);
        worst = worst.max((got / wall.dt[a] - 1.0).abs());
    }
    assert!(worst < 1e-9, "between solves against the solve's excess: {worst:e}");
    // A linear field T = T0 + G . x.
    let g = [-4.0e4, 1.5e4];
    let mut work = st.work.clone();
    for i in 0..work.len() {
        work.temp[i] = 600.0 + g[0] * work.x[i][0] + g[1] * work.x[i][1];
    }
    let mut worst: f64 = 0.0;
    for &a in &ring {
        let x = work.x[a];
        let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
        let exact = -(r - pin.radius) * (g[0] * x[0] + g[1] * x[1]) / r;
        let got = super::wall_layer::wall_excess(model, &work, nb.ww.row(a), a, centre, pin.radius);
        worst = worst.max((got - exact).abs());
    }
    assert!(worst < 1e-9, "linear field: largest |Delta T_w - exact| {worst:e} K");
}

/// The heating a heat step reports for the next (`HeatStep::q_next`, the step limit's input) is
/// what the next step applies: on the steep profile above, after a solve, two heat steps of one
/// sub-step each with the particles held; at every particle of the first ring the second step's
/// heating equals the first's `q_next` to rounding, and it differs from the heating the first
/// step applied (the layer's part follows its wall's excess, re-extrapolated from the
/// temperatures of then), so the last sub-step's heating would not have told it.
#[test]
fn heat_step_reports_the_layers_heating_the_next_step_applies() {
    let mut sim = solved_on_steep_profile(5e-4, WallLayer::Extrapolated);
    let model = &sim.model;
    let cache = sim.qs.as_ref().unwrap();
    let st = &mut sim.state;
    let th = model.work_thermal;
    let dt = 0.5 * model.cfl_thermal * model.h * model.h * th.density * th.specific_heat / th.conductivity;
    assert_eq!(super::heat::substeps(model, dt), 1);
    let nb = crate::schemes::neighbors::build(model, &st.work, &st.tool, &st.wall, false);
    let weights = super::pair_weights::pair_weights(model, &st.work, [&st.tool, &st.wall], &nb);
    let pin = model.pin.map(|p| (p.motion.centre(st.time), p.radius));
    let wall = &cache.last.wall;
    let step = |work: &mut crate::particles::ParticleSet| {
        let hs = super::heat::advance_heat(model, work, &nb.ww, &weights.kappa, None, &cache.last.q, &cache.last.mu_solve, wall, pin, None, dt);
        // The heating each particle took in the step's one sub-step.
        let applied: Vec<f64> = (0..work.len()).map(|a| (work.dtemp[a] - hs.cond_rate[a]) * work.rho[a] * th.specific_heat).collect();
        (hs.q_next, applied)
    };
    let (next, first) = step(&mut st.work);
    let (_, second) = step(&mut st.work);
    let ring: Vec<usize> = (0..st.work.len()).filter(|&a| wall.in_layer(a)).collect();
    assert!(ring.len() > 20, "{} particles in the layer", ring.len());
    let (mut worst, mut moved): (f64, f64) = (0.0, 0.0);
    for &a in &ring {
        worst = worst.max((second[a] / next[a] - 1.0).abs());
        moved = moved.max((next[a] / first[a] - 1.0).abs());
    }
    eprintln!("layer heating: next step against q_next {worst:.2e}, q_next against the step's own {moved:.2e}");
    assert!(worst < 1e-9, "the next step's heating against q_next: {worst:e}");
    assert!(moved > 1e-4, "the layer's heating did not move between the steps: {moved:e}");
}
