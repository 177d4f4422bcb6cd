//! Tests of the quasi-static scheme over steps (`tests.rs` has the single solves; docs/verification.md): the heat limit of a
//! step, the conducting tool's energy, the pin's no-penetration and the tangent sampled field,
//! the shift at the pin, the pressure work of the energy residual, and the heating between solves.
use super::tests::{annulus, MU, R1, R2};
use crate::case::{Case, DomainKind, SchemeKind, ViscosityLawKind, ViscousOperator};
use crate::sim::Simulation;
use crate::testing::default_case;
use crate::vec2::norm;

/// The paper weld at dx = 1 mm with the quasi-static scheme, to `end` s.
fn coarse_qs_weld(end: f64) -> Case {
    let mut c = default_case();
    c.solver.scheme = SchemeKind::QuasiStatic;
    c.particles.dx = 1.0e-3;
    c.solver.end_time = end;
    c
}

/// The heat limit bounds the net temperature change of a step (heating, conduction, losses; the
/// plastic heating is self-limiting inside the step, `heat.rs`): on a coarse weld, no step
/// changes a particle's temperature by much more than heating_dT_max (the bound uses the last
/// step's conduction and the heating the step starts from: 13.2 K at worst; 27 K when the wall
/// layer's rising heating was taken from the last sub-step instead), the limit binds in the
/// start-up and lets go once conduction carries the heat.
#[test]
fn heat_limit_bounds_the_temperature_change_of_each_step() {
    let c = coarse_qs_weld(0.4);
    let dt_max = c.solver.quasi_static.heating_dt_max;
    let mut sim = Simulation::new(c).unwrap();
    let (mut worst, mut heat_bound, mut adv_bound) = (0.0f64, 0u64, 0u64);
    while sim.state.time < 0.4 - 1e-12 {
        let before = sim.state.work.temp.clone();
        let ids = sim.state.work.id.clone();
        sim.advance(0.4, 0.0).unwrap();
        // Particles are reordered at some solves: compare by id.
        let mut old = std::collections::HashMap::new();
        for (i, id) in ids.iter().enumerate() {
            old.insert(*id, before[i]);
        }
        let w = &sim.state.work;
        let d = (0..w.len()).map(|i| (w.temp[i] - old[&w.id[i]]).abs()).fold(0.0, f64::max);
        worst = worst.max(d);
        match sim.last_limit {
            5 => heat_bound += 1,
            4 => adv_bound += 1,
            _ => {}
        }
    }
    eprintln!("heat limit: worst |dT| per step {worst:.2} K (heating_dT_max {dt_max} K), {heat_bound} heat-bound and {adv_bound} advection-bound steps");
    assert!(worst < 2.0 * dt_max, "{worst} K in one step");
    assert!(heat_bound > 0 && adv_bound > 0, "{heat_bound} / {adv_bound}");
}

/// A conducting tool (`tool_heat.rs`): on a coarse weld the pin warms up and heat flows into it;
/// the exchange alone (one heat step with no heating and no losses, from a hot workpiece)
/// conserves the energy the ledger stores, workpiece plus tool, to rounding.
#[test]
fn conducting_tool_takes_heat_and_conserves_energy() {
    let mut c = coarse_qs_weld(0.3);
    c.tool.thermal = crate::case::ToolThermal::Conducting;
    let mut sim = Simulation::new(c.clone()).unwrap();
    sim.advance(0.3, f64::INFINITY).unwrap();
    let t0 = sim.model.t0;
    let hottest = sim.state.tool.temp.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let stored = crate::ledger::stored_heat(&sim.model, &sim.state);
    let tool_only = stored - {
        let mut s = sim.state.clone();
        s.tool.temp.iter_mut().for_each(|t| *t = t0);
        crate::ledger::stored_heat(&sim.model, &s)
    };
    eprintln!("conducting tool: hottest tool particle {:.1} C, heat in the tool {tool_only:.1} J/m of {:.1} J/m generated; ledger mismatch {:.2e}", hottest - 273.15, sim.ledger.heat_j, sim.ledger.mismatch());
    assert!(hottest > t0 + 10.0, "the pin must warm up: {hottest} K");
    assert!(tool_only > 0.01 * sim.ledger.heat_j, "{tool_only} J/m");
    // With the tool's heat stored and shifting conservative, the weld's ledger closes to rounding
    // (-3.0e-3 before the shifting fixer, all of it from the shifting correction).
    assert!(sim.ledger.mismatch().abs() < 1e-9, "ledger {}", sim.ledger.mismatch());

    // The exchange alone: hot workpiece, cold tool, no heating, no losses.
    c.thermal.h_edge = 0.0;
    let mut sim = Simulation::new(c).unwrap();
    let st = &mut sim.state;
    st.work.temp.iter_mut().for_each(|t| *t = t0 + 300.0);
    let before = crate::ledger::stored_heat(&sim.model, st);
    let nb = crate::schemes::neighbors::build(&sim.model, &st.work, &st.tool, &st.wall, true);
    let w = super::pair_weights::pair_weights(&sim.model, &st.work, [&st.tool, &st.wall], &nb);
    let th = super::tool_heat::tool_heat(&sim.model, &st.work, &st.tool, &nb).unwrap();
    let zero = vec![0.0; st.work.len()];
    let tool = Some(super::heat::ToolStep { set: &mut st.tool, nb: &nb, c: &th });
    let hs = super::heat::advance_heat(&sim.model, &mut st.work, &nb.ww, &w.kappa, None, &zero, &[], &Default::default(), None, tool, 0.05);
    let after = crate::ledger::stored_heat(&sim.model, &sim.state);
    let moved = crate::ledger::stored_heat(&sim.model, &sim.state) - {
        let mut s = sim.state.clone();
        s.tool.temp.iter_mut().for_each(|t| *t = t0);
        crate::ledger::stored_heat(&sim.model, &s)
    };
    eprintln!("exchange: {moved:.3} J/m into the tool, stored before {before:.6e} after {after:.6e} J/m");
    assert_eq!((hs.heat, hs.loss), (0.0, 0.0));
    assert!(moved > 1.0, "{moved} J/m");
    assert!(((after - before) / moved).abs() < 1e-10, "{} of the exchange", (after - before) / moved);
}

/// Non-penetration: after every step of a coarse weld no workpiece particle or tracer lies inside
/// the pin's radius, and `advection::keep_out_of_pin` had none to put back.
#[test]
fn no_particle_ends_a_step_inside_the_pin() {
    let c = coarse_qs_weld(1.0);
    let mut sim = Simulation::new(c).unwrap();
    let mut worst = f64::INFINITY;
    while sim.state.time < 1.0 - 1e-12 {
        sim.advance(1.0, 0.0).unwrap();
        let pin = sim.model.pin.unwrap();
        let cen = pin.motion.centre(sim.state.time);
        for x in sim.state.work.x.iter().chain(&sim.state.tracer.x) {
            worst = worst.min(norm([x[0] - cen[0], x[1] - cen[1]]) - pin.radius);
        }
    }
    let q = sim.stats.quasi_static.as_ref().unwrap();
    eprintln!("closest approach to the pin {:.3} dx; {} particles and {} tracers put back", worst / 1e-3, q.pin_corrections, q.pin_corrections_tracers);
    assert!(worst >= 0.0, "{worst}");
    // With the sampled field tangent at the pin and the shift limited there (`advection.rs`) none
    // needs putting back (before: 8 particles and 7 tracers).
    assert_eq!((q.pin_corrections, q.pin_corrections_tracers), (0, 0));
}

/// `Snapshot::pin_no_penetration`: after the first solve of a coarse weld the sampled field is
/// tangent to the pin at its surface (relative to the pin's translation) to round-off, while the
/// grids' field it corrects is not; beyond R + h it is the grids' field unchanged.
#[test]
fn sampled_field_is_tangent_to_the_pin() {
    let c = coarse_qs_weld(1e-3);
    let mut sim = Simulation::new(c).unwrap();
    sim.advance(1e-3, 0.0).unwrap();
    let snap = sim.qs.as_ref().unwrap().snapshot.as_ref().unwrap();
    let pin = sim.model.pin.unwrap();
    let (r0, vp, h) = (pin.radius, pin.motion.velocity, sim.model.h);
    let wr = pin.motion.omega.abs() * r0;
    let (mut raw, mut corrected, mut beyond) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..360 {
        let th = k as f64 * std::f64::consts::PI / 180.0;
        let e = [th.cos(), th.sin()];
        let at = |r: f64| [r * e[0], r * e[1]];
        let vr = |v: [f64; 2]| ((v[0] - vp[0]) * e[0] + (v[1] - vp[1]) * e[1]) / wr;
        raw = raw.max(vr(snap.sample_grid(&sim.model, at(r0)).0).abs());
        corrected = corrected.max(vr(snap.sample(&sim.model, at(r0)).0).abs());
        let (a, b) = (snap.sample(&sim.model, at(r0 + 1.01 * h)).0, snap.sample_grid(&sim.model, at(r0 + 1.01 * h)).0);
        beyond = beyond.max(norm([a[0] - b[0], a[1] - b[1]]) / wr);
    }
    eprintln!("|v_r| / (omega R) at the pin's surface: grids {raw:.3e}, sampled {corrected:.3e}; change beyond R + h {beyond:.1e}");
    assert!(raw > 1e-4, "the grids' field is already tangent ({raw}): the test no longer sees the correction");
    assert!(corrected < 1e-12, "{corrected}");
    assert_eq!(beyond, 0.0);
}

/// `advection::limit_shift_at_pin`: the radial part of a shift towards the pin is clipped so that
/// the particle stays SHIFT_PIN_GAP_MIN dx from the surface; the tangential part and outward
/// shifts are kept.
#[test]
fn shift_towards_the_pin_is_limited() {
    use super::advection::{limit_shift_at_pin, SHIFT_PIN_GAP_MIN};
    let sim = Simulation::new(coarse_qs_weld(1.0)).unwrap();
    let (m, dx) = (&sim.model, sim.model.dx);
    let r0 = m.pin.unwrap().radius;
    let c = [0.01, -0.02];
    let x = [c[0], c[1] + r0 + 0.3 * dx];
    let dr = limit_shift_at_pin(m, x, [0.07 * dx, -0.1 * dx], c);
    assert!((dr[0] - 0.07 * dx).abs() < 1e-15 && (dr[1] + (0.3 - SHIFT_PIN_GAP_MIN) * dx).abs() < 1e-12 * dx, "{dr:?}");
    assert_eq!(limit_shift_at_pin(m, x, [0.0, 0.04 * dx], c), [0.0, 0.04 * dx]);
    assert_eq!(limit_shift_at_pin(m, x, [0.0, -0.04 * dx], c), [0.0, -0.04 * dx]);
    let y = [c[0] + r0 + 0.1 * dx, c[1]];
    assert_eq!(limit_shift_at_pin(m, y, [-0.05 * dx, 0.02 * dx], c), [0.0, 0.02 * dx]);
}

/// `pressure_work.rs`: at a solve, heat / beta - tool power is exactly the pressure forces' part
/// -(Pi + P_p) (the central pairs dissipate exactly their work): on the coarse weld at its first
/// solve and after 0.3 s with the soft layer formed, and on a plane Couette flow whose power
/// enters through a moving wall.
#[test]
fn pressure_work_is_the_whole_energy_residual() {
    fn gap_of(sim: &Simulation, what: &str) -> f64 {
        let cache = sim.qs.as_ref().unwrap();
        let (l, w) = (&cache.last.loads, cache.last.stats.last.pressure_work);
        let gap = l.heat / sim.model.beta - l.power - w.pressure_power;
        eprintln!(
            "{what}: heat/(beta P) - 1 = {:.3e}, pressure part {:.3e}, stabilisation {:.3e} ({:.3e} near the tool), gap {:.1e} of P",
            l.heat / (sim.model.beta * l.power) - 1.0,
            w.pressure_power / l.power,
            w.stabilisation_power / l.power,
            w.stabilisation_power_near_tool / l.power,
            gap / l.power
        );
        assert!(gap.abs() < 1e-9 * l.power.abs(), "{what}: gap {gap} W/m of {} W/m", l.power);
        w.pressure_power / l.power
    }
    let mut sim = Simulation::new(coarse_qs_weld(0.3)).unwrap();
    gap_of(&sim, "weld, first solve");
    sim.advance(0.3, f64::INFINITY).unwrap();
    {
        let Simulation { model, case, state, qs, .. } = &mut sim;
        super::refresh(model, &case.solver.quasi_static, state, qs.as_mut().unwrap()).unwrap();
    }
    let share = gap_of(&sim, "weld, t = 0.3 s");
    // The residual V8-qs measures: a few 1e-3 of the tool power, not zero.
    assert!(share.abs() > 1e-5 && share.abs() < 1e-2, "{share}");

    let mut c = default_case();
    c.solver.scheme = SchemeKind::QuasiStatic;
    c.domain.kind = DomainKind::Channel;
    c.domain.width = 1e-3;
    c.domain.length = 2e-3;
    c.domain.top_wall_velocity = 1e-2;
    c.particles.dx = 1e-4;
    c.material.viscosity_law = ViscosityLawKind::Constant;
    c.material.viscosity = MU;
    c.thermal.h_edge = 0.0;
    let sim = Simulation::new(c).unwrap();
    assert!(sim.qs.as_ref().unwrap().last.loads.power > 0.0);
    gap_of(&sim, "plane Couette");
}

/// Between solves a particle's heating is referred to the viscosity the solve had where the
/// particle now is (`advection::heating_viscosity`), not to its own viscosity at the solve. A
/// snapshot with the same strain rate everywhere (q / mu = s0) and mu 100 times larger for
/// x < 0 than for x > 0: the sampled viscosity is each half's to round-off away from the
/// interface (the fit is linear in the values, and q = mu s holds pair by pair), so a particle
/// that was soft at the solve and now sits in the stiff half heats at its own viscosity times the
/// location's strain rate, 1/100 of the stiff material's power density there; referred to its
/// own mu at the solve (the rule before the eighth session) it would take all of it.
#[test]
fn heating_between_solves_is_referred_to_the_viscosity_where_the_particle_is() {
    use super::advection::{heating_viscosity, Snapshot};
    let sim = Simulation::new(annulus(5e-4, ViscousOperator::Central)).unwrap();
    let (mu_soft, mu_stiff, s0) = (2.0e5, 2.0e7, 3.0e3);
    let w = &sim.state.work;
    let mu: Vec<f64> = w.x.iter().map(|x| if x[0] > 0.0 { mu_soft } else { mu_stiff }).collect();
    let q: Vec<f64> = mu.iter().map(|m| m * s0).collect();
    let snap = Snapshot::new(&sim.model, [0.0, 0.0], [w, &sim.state.tool, &sim.state.wall], &q, &mu);
    let r = 0.5 * (R1 + R2);
    let mut checked = 0;
    for k in 0..16 {
        let th = 2.0 * std::f64::consts::PI * (k as f64 + 0.5) / 16.0;
        let p = [r * th.cos(), r * th.sin()];
        if p[0].abs() < 3e-3 {
            continue;
        }
        let (_, sampled) = snap.sample(&sim.model, p);
        let (mu_here, q_here) = if p[0] > 0.0 { (mu_soft, mu_soft * s0) } else { (mu_stiff, mu_stiff * s0) };
        let mu_loc = heating_viscosity(sampled, mu_soft);
        assert!((mu_loc / mu_here - 1.0).abs() < 1e-9, "at {p:?}: mu_loc {mu_loc:e}, expected {mu_here:e}");
        assert!((sampled[0] / q_here - 1.0).abs() < 1e-9, "at {p:?}: q {:e}, expected {q_here:e}", sampled[0]);
        // The soft particle's heating there (heat.rs: q_loc min(1, mu(T_a) / mu_loc)).
        let heating = sampled[0] * (mu_soft / mu_loc).min(1.0);
        assert!((heating / (mu_soft * s0) - 1.0).abs() < 1e-9, "at {p:?}: heating {heating:e}");
        checked += 1;
    }
    assert!(checked >= 8, "{checked} points checked");
    // No heating sampled: the particle's own viscosity.
    assert_eq!(heating_viscosity([0.0, 0.0], 7.0), 7.0);
}
