//! Verification of the quasi-static scheme (docs/verification.md V4, V4b; heated
//! Couette; energy balance; checkerboard-free pressure).
use crate::case::{Case, DomainKind, SchemeKind, ViscosityLawKind, ViscousOperator};
use crate::sim::Simulation;
use crate::testing::default_case;
use crate::vec2::{cross, norm};

pub(super) const R1: f64 = 2.5e-3;
pub(super) const R2: f64 = 1e-2;
const W: f64 = 20.0;
pub(super) const MU: f64 = 1e5;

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
    let lab = sim.qs.as_ref().unwrap().last.stats.last.torque_lab;
    ((e2 / n2).sqrt(), sim.loads.torque, lab, ur)
}

fn v4_exact(r: f64) -> f64 {
    let d = R2 * R2 - R1 * R1;
    -W * R1 * R1 / d * r + W * R1 * R1 * R2 * R2 / d / r
}

#[test]
fn v4_taylor_couette_in_one_solve() {
    let t_exact = 4.0 * std::f64::consts::PI * MU * W * R1 * R1 * R2 * R2 / (R2 * R2 - R1 * R1);
    for op in [ViscousOperator::Laplacian, ViscousOperator::FullStress, ViscousOperator::Central] {
        let sim = Simulation::new(annulus(2.5e-4, op)).unwrap();
        let st = sim.qs.as_ref().unwrap().last.stats.clone();
        let (l2, t, t_lab, ur) = couette_errors(&sim, v4_exact);
        eprintln!("V4 {op:?}: n = {}, L2 = {l2:.4e}, torque = {t:.3} (exact {t_exact:.3}, err {:.3e}), lab-frame torque {t_lab:.3}, max u_r/(W R1) = {ur:.2e}, solves {}, residual {:.1e}, {:.3} s", sim.state.work.len(), (t - t_exact) / t_exact, st.solves, st.last.residual, st.solve_wall_s);
        eprintln!("   arms: x_a {:.3}, x_b {:.3}; heat/(beta W) = {:.3}", st.last.torque_arm_a, st.last.torque_arm_wall, sim.loads.heat / (sim.model.beta * W));
        assert_eq!(st.solves, 1);
        assert!(l2 < 0.01, "u_theta L2 {l2}");
        assert!(((t - t_exact) / t_exact).abs() < 0.02, "torque {t} vs {t_exact}");
        if op == ViscousOperator::Central {
            // Measured: L2 0.31%, torque -0.30% (1.23% / -1.21% at 0.5 mm, 0.079% / -0.076% at
            // 0.125 mm: second order). The pair forces are objective: the lab-frame torque is the
            // torque, without the tool-frame evaluation the Morris form needs.
            assert!(l2 < 0.005, "central u_theta L2 {l2}");
            assert!(((t - t_exact) / t_exact).abs() < 0.005, "central torque {t} vs {t_exact}");
            assert!((t_lab - t).abs() < 1e-9 * t.abs(), "central lab-frame torque {t_lab} vs {t}");
        }
    }
}

/// The second-moment renormalisation of the Morris sum (`physics/laplacian_moment.rs`) removes
/// the viscosity bias that did not fall with dx: at dx = 0.125 mm the one-solve V4 torque was
/// +0.40% without it (+0.18% at 0.25 mm), +0.084% with it.
#[test]
fn v4_torque_bias_is_gone_at_fine_dx() {
    let t_exact = 4.0 * std::f64::consts::PI * MU * W * R1 * R1 * R2 * R2 / (R2 * R2 - R1 * R1);
    let sim = Simulation::new(annulus(1.25e-4, ViscousOperator::FullStress)).unwrap();
    let (l2, t, _, _) = couette_errors(&sim, v4_exact);
    let err = t / t_exact - 1.0;
    eprintln!("V4 at dx = 0.125 mm: torque error {err:.3e}, u_theta L2 {l2:.2e}");
    assert!(err.abs() < 0.002, "torque error {err}");
    assert!(l2 < 1e-3, "u_theta L2 {l2}");
}

/// V4b: mu = mu1 (r/R1)^-2; u = W r ln(R2/r)/ln(R2/R1), T' = 2 pi W mu1 R1^2 / ln(R2/R1).
fn v4b(op: ViscousOperator, dx: f64) -> (f64, f64, f64) {
    let mut c = annulus(dx, op);
    c.material.viscosity_law = ViscosityLawKind::RadialPower;
    c.material.radial_power.mu1 = MU;
    c.material.radial_power.r1 = R1;
    c.material.radial_power.exponent = -2.0;
    let sim = Simulation::new(c).unwrap();
    let l = (R2 / R1).ln();
    let (l2, t, _, _) = couette_errors(&sim, |r| W * r * (R2 / r).ln() / l);
    let t_exact = 2.0 * std::f64::consts::PI * W * MU * R1 * R1 / l;
    let heat = sim.loads.heat / (sim.model.beta * W);
    eprintln!("V4b {op:?} dx = {dx:e}: L2 = {l2:.4e}, torque = {t:.3} (exact {t_exact:.3}, err {:.3e}), heat/(beta W) = {heat:.3}", (t - t_exact) / t_exact);
    (l2, (t - t_exact) / t_exact, t_exact)
}

#[test]
fn v4b_variable_viscosity_needs_the_full_stress() {
    let (l2_lap, et_lap, _) = v4b(ViscousOperator::Laplacian, 2.5e-4);
    let (l2, et, _) = v4b(ViscousOperator::FullStress, 2.5e-4);
    assert!(l2 < 0.02, "full-stress u_theta L2 {l2}");
    assert!(et.abs() < 0.03, "full-stress torque error {et}");
    // The Laplacian form misses grad(mu).(grad v)^T: it is measurably worse.
    assert!(l2_lap > 2.0 * l2 || et_lap.abs() > 2.0 * et.abs(), "laplacian L2 {l2_lap}, torque {et_lap}");
    // The central form is a divergence form: grad mu is in it without an extra term. Measured
    // L2 0.50%, torque -0.54% (1.9% / -2.0% at 0.5 mm, 0.13% / -0.14% at 0.125 mm).
    let (l2_c, et_c, _) = v4b(ViscousOperator::Central, 2.5e-4);
    assert!(l2_c < 0.01, "central u_theta L2 {l2_c}");
    assert!(et_c.abs() < 0.01, "central torque error {et_c}");
}

/// Convergence study (prints; `cargo test --release -- --ignored qs_convergence --nocapture`).
/// QS_CONV_DX=dx1,dx2,... picks the spacings; QS_CONV_PROFILE=1 also prints the mean u_theta
/// error and the largest |u_r| in ten radial bins (where the error sits).
#[test]
#[ignore]
fn qs_convergence() {
    let dxs: Vec<f64> = std::env::var("QS_CONV_DX").map(|v| v.split(',').map(|x| x.parse().unwrap()).collect()).unwrap_or(vec![5e-4, 2.5e-4, 1.25e-4]);
    for dx in dxs {
        for op in [ViscousOperator::Laplacian, ViscousOperator::FullStress, ViscousOperator::Central] {
            let sim = Simulation::new(annulus(dx, op)).unwrap();
            let (l2, t, t_lab, _) = couette_errors(&sim, v4_exact);
            let t_exact = 4.0 * std::f64::consts::PI * MU * W * R1 * R1 * R2 * R2 / (R2 * R2 - R1 * R1);
            eprintln!("V4 {op:?} dx = {dx:e}: n = {}, L2 = {l2:.4e}, torque err {:.3e} (lab {t_lab:.2}), heat/(beta P) - 1 = {:.3e}, solve {:.2} s", sim.state.work.len(), t / t_exact - 1.0, sim.loads.heat / (sim.model.beta * sim.loads.power) - 1.0, sim.qs.as_ref().unwrap().last.stats.solve_wall_s);
            if std::env::var_os("QS_CONV_PROFILE").is_some() {
                let w = &sim.state.work;
                let mut bins = [(0.0f64, 0.0f64, 0usize); 10];
                for i in 0..w.len() {
                    let r = norm(w.x[i]);
                    let k = (((r - R1) / (R2 - R1)) * 10.0).floor().clamp(0.0, 9.0) as usize;
                    let ut = cross(w.x[i], w.v[i]) / r;
                    let ur = (w.x[i][0] * w.v[i][0] + w.x[i][1] * w.v[i][1]) / r;
                    bins[k].0 += (ut - v4_exact(r)) / (W * R1);
                    bins[k].1 = bins[k].1.max(ur.abs() / (W * R1));
                    bins[k].2 += 1;
                }
                let s: Vec<String> = bins.iter().map(|(e, u, n)| format!("{:+.2e}/{:.1e}", e / *n as f64, u)).collect();
                eprintln!("   mean u_theta error / (W R1), max |u_r|, by r: {}", s.join(" "));
            }
            v4b(op, dx);
        }
    }
}

/// Checkerboard measure of the pressure: rms over particles of the high-pass part
/// p_a - <p>_a (<p>_a the kernel-weighted mean over a's workpiece neighbours, a included), over
/// the rms of p itself, and rms(p) over the viscous scale mu W.
fn pressure_high_pass(sim: &Simulation) -> (f64, f64) {
    let m = &sim.model;
    let w = &sim.state.work;
    let nb = crate::schemes::neighbors::build(m, w, &sim.state.tool, &sim.state.wall, false);
    let (mut hp2, mut p2) = (0.0, 0.0);
    for a in 0..w.len() {
        let (mut s, mut ws) = (w.p[a] * m.kernel.w(0.0), m.kernel.w(0.0));
        for &b in nb.ww.row(a) {
            let b = b as usize;
            let wk = m.kernel.w(norm(crate::vec2::sub(w.x[a], w.x[b])));
            s += wk * w.p[b];
            ws += wk;
        }
        hp2 += (w.p[a] - s / ws).powi(2);
        p2 += w.p[a].powi(2);
    }
    let n = w.len() as f64;
    ((hp2 / p2).sqrt(), (p2 / n).sqrt())
}

/// A pin translating through a clamped plate at constant mu: a flow with a real pressure field
/// (about +-1e5 Pa ahead of and behind the pin).
fn plate(eps: f64) -> Case {
    let mut c = default_case();
    c.solver.scheme = SchemeKind::QuasiStatic;
    c.solver.quasi_static.pressure_stabilisation = eps;
    c.material.viscosity_law = ViscosityLawKind::Constant;
    c.material.viscosity = MU;
    c.domain.length = 0.02;
    c.domain.width = 0.02;
    c.tool.x0 = 0.01;
    c.tool.y0 = 0.01;
    c.particles.dx = 5e-4;
    c.thermal.h_edge = 0.0;
    c
}

#[test]
fn pressure_is_free_of_checkerboard_modes() {
    let scale = MU * W;
    let mut rows = Vec::new();
    for eps in [0.5, 1e-2, 1e-5] {
        let (hp_v4, rms_v4) = pressure_high_pass(&Simulation::new({
            let mut c = annulus(5e-4, ViscousOperator::FullStress);
            c.solver.quasi_static.pressure_stabilisation = eps;
            c
        }).unwrap());
        let (hp_pl, rms_pl) = pressure_high_pass(&Simulation::new(plate(eps)).unwrap());
        eprintln!("eps = {eps:e}: V4 rms(p)/(mu W) = {:.3e}, high-pass {hp_v4:.3e}; plate rms(p) = {rms_pl:.3e} Pa, high-pass {hp_pl:.3e}", rms_v4 / scale);
        rows.push((hp_v4, rms_v4 / scale, hp_pl));
    }
    // Default stabilisation (0.5): V4's exact pressure is uniform; the solved one is small and smooth.
    assert!(rows[0].1 < 0.02, "V4 rms(p)/(mu W) {}", rows[0].1);
    assert!(rows[0].2 < 0.05, "plate pressure high-pass fraction {}", rows[0].2);
    // Without (almost) any stabilisation the odd-even modes appear.
    assert!(rows[2].2 > 4.0 * rows[0].2, "unstabilised high-pass {} vs stabilised {}", rows[2].2, rows[0].2);
}

/// The central operator's heating is its own pair dissipation: with the tool power from the same
/// pair forces the balance is an identity of the discrete system, up to the work of the pressure
/// forces and the solver tolerance (measured -2.8e-6 on V4 and -1.5e-6 on V4b at dx = 0.25 mm).
#[test]
fn central_heat_equals_beta_times_tool_power() {
    let sim = Simulation::new(annulus(2.5e-4, ViscousOperator::Central)).unwrap();
    let r = sim.loads.heat / (sim.model.beta * sim.loads.power) - 1.0;
    let mut c = annulus(2.5e-4, ViscousOperator::Central);
    c.material.viscosity_law = ViscosityLawKind::RadialPower;
    c.material.radial_power.mu1 = MU;
    c.material.radial_power.r1 = R1;
    c.material.radial_power.exponent = -2.0;
    let sim_b = Simulation::new(c).unwrap();
    let rb = sim_b.loads.heat / (sim_b.model.beta * sim_b.loads.power) - 1.0;
    eprintln!("central: V4 heat/(beta P) - 1 = {r:.3e}, V4b {rb:.3e}");
    assert!(r.abs() < 1e-4 && rb.abs() < 1e-4, "V4 {r}, V4b {rb}");
}

#[test]
fn energy_balance_heat_equals_beta_times_tool_power() {
    // V4 at dx = 0.25 mm (steady at once: quasi-static): measured -1.70% (first order in dx:
    // -4.96% at 0.5 mm, -0.80% at 0.125 mm); V4b full-stress -2.1%.
    let sim = Simulation::new(annulus(2.5e-4, ViscousOperator::FullStress)).unwrap();
    let r = sim.loads.heat / (sim.model.beta * sim.loads.power) - 1.0;
    eprintln!("V4 heat/(beta P) - 1 = {r:.4e}");
    assert!(r.abs() < 0.02, "{r}");
    // No inertia: the particles' solved velocities store no kinetic energy in the ledger.
    assert_eq!(sim.ledger.kinetic_j, 0.0);
}

/// Heated plane Couette: plates at y = 0 (fixed) and y = L (moving at V), adiabatic walls,
/// linear-temperature law, an initial linear temperature profile. Quasi-static momentum gives a
/// uniform shear stress tau = V / int dy/mu(T); rho c_p T_t = k T_yy + beta tau^2 / mu(T).
/// Reference: cell-centred finite differences on 100 cells (5x finer than the particles), explicit in time, computed here.
#[test]
fn heated_couette_against_finite_differences() {
    let (l, v0, a, t_end, dt_rise) = (1e-3, 1e-2, 1e7, 0.2, 200.0);
    let mut c = default_case();
    c.solver.scheme = SchemeKind::QuasiStatic;
    c.solver.quasi_static.refresh_every = 1;
    c.domain.kind = DomainKind::Channel;
    c.domain.width = l;
    c.domain.length = 6e-4;
    c.domain.top_wall_velocity = v0;
    c.particles.dx = 5e-5;
    c.material.viscosity_law = ViscosityLawKind::LinearTemperature;
    c.material.linear_temperature.a = a;
    c.thermal.h_edge = 0.0;
    let mut sim = Simulation::new(c.clone()).unwrap();
    let t0 = sim.model.t0;
    for i in 0..sim.state.work.len() {
        sim.state.work.temp[i] = t0 + dt_rise * sim.state.work.x[i][1] / l;
    }
    {
        let Simulation { model, case, state, qs, .. } = &mut sim;
        super::refresh(model, &case.solver.quasi_static, state, qs.as_mut().unwrap()).unwrap();
    }
    sim.ledger = crate::ledger::Ledger::new(&sim.model, &sim.state);
    sim.advance(t_end, f64::INFINITY).unwrap();

    // Finite differences.
    let law = sim.model.law.clone();
    let th = sim.model.work_thermal;
    let n = 100;
    let dy = l / n as f64;
    let mut temp: Vec<f64> = (0..n).map(|i| t0 + dt_rise * (i as f64 + 0.5) / n as f64).collect();
    let diff = th.conductivity / (th.density * th.specific_heat);
    let steps = (t_end / (0.2 * dy * dy / diff)).ceil() as usize;
    let dt = t_end / steps as f64;
    for _ in 0..steps {
        let mu: Vec<f64> = temp.iter().map(|&t| law.mu(t, 0.0)).collect();
        let tau = v0 / mu.iter().map(|m| dy / m).sum::<f64>();
        let old = temp.clone();
        for i in 0..n {
            let lo = if i == 0 { old[i] } else { old[i - 1] };
            let hi = if i == n - 1 { old[i] } else { old[i + 1] };
            let cond = th.conductivity * (lo - 2.0 * old[i] + hi) / (dy * dy);
            temp[i] = old[i] + dt * (cond + sim.model.beta * tau * tau / mu[i]) / (th.density * th.specific_heat);
        }
    }
    let w = &sim.state.work;
    let (mut e2, mut n2) = (0.0, 0.0);
    for i in 0..w.len() {
        let y = w.x[i][1];
        let k = ((y / dy - 0.5).round() as usize).min(n - 1);
        let rise_fd = temp[k] - t0;
        e2 += (w.temp[i] - t0 - rise_fd).powi(2);
        n2 += rise_fd.powi(2);
    }
    let err = (e2 / n2).sqrt();
    let mean_fd = temp.iter().sum::<f64>() / n as f64 - t0;
    let mean_sph = w.temp.iter().sum::<f64>() / w.len() as f64 - t0;
    let r = sim.loads.heat / (sim.model.beta * sim.loads.power) - 1.0;
    eprintln!("heated Couette: {} particles, {} steps, L2 of T - T0 vs FD {err:.3e}; mean rise SPH {mean_sph:.3} K, FD {mean_fd:.3} K; heat/(beta P) - 1 = {r:.3e}; ledger mismatch {:.3e}", w.len(), sim.state.steps, sim.ledger.mismatch());
    assert!(err < 0.01, "T rise L2 error {err}");
    assert!(r.abs() < 0.01, "energy balance {r}");
    // Shifting's temperature correction is conservative (`advection::apply_shift`): the ledger
    // closes to rounding (1.0e-6 before the fixer).
    assert!(sim.ledger.mismatch().abs() < 1e-9, "ledger {}", sim.ledger.mismatch());
}

/// Largest |grid-sampled - fitted| velocity over the workpiece particles (each moved by a
/// fraction of dx, so that the points are not the lattice's), relative to the largest speed.
fn sampling_error(sim: &Simulation) -> f64 {
    let cache = sim.qs.as_ref().unwrap();
    let snap = cache.snapshot.as_ref().unwrap();
    let c = snap.p.centre;
    let dx = sim.model.dx;
    let mut e: f64 = 0.0;
    for (i, x) in sim.state.work.x.iter().enumerate() {
        let p = [x[0] - c[0] + 0.37 * dx * ((i % 7) as f64 / 7.0), x[1] - c[1] + 0.29 * dx * ((i % 5) as f64 / 5.0)];
        let (vg, _) = snap.sample_grid(&sim.model, p);
        let (vm, _) = snap.sample_mls(&sim.model, p);
        e = e.max(norm([vg[0] - vm[0], vg[1] - vm[1]]));
    }
    e / snap.p.vmax
}

#[test]
fn grid_sampling_matches_the_fit() {
    // V4 (smooth shear flow) and the weld's first solve (mu from 2e8 Pa s at 25 C, a sharp layer
    // at the pin): measured 1.6e-3 and 2.0e-3 with the fine grid at dx/4 (4.7e-4 and 5.8e-4 at
    // dx/8: the error is the bilinear interpolation's, second order in the spacing).
    let v4 = sampling_error(&Simulation::new(annulus(5e-4, ViscousOperator::FullStress)).unwrap());
    let mut c = default_case();
    c.solver.scheme = SchemeKind::QuasiStatic;
    c.particles.dx = 5e-4;
    let weld = sampling_error(&Simulation::new(c).unwrap());
    eprintln!("grid sampling vs fit: V4 {v4:.3e}, weld {weld:.3e} of max |v|");
    assert!(v4 < 3e-3, "V4 {v4}");
    assert!(weld < 3e-3, "weld {weld}");
}

/// The system of the state of `sim` (built as `flow.rs` builds it, with the solved mu), and per
/// particle (mu, volume).
fn system_of(sim: &Simulation) -> (super::assembly::System, Vec<(f64, f64)>) {
    let (m, st) = (&sim.model, &sim.state);
    let q = &sim.case.solver.quasi_static;
    let nb = crate::schemes::neighbors::build(m, &st.work, &st.tool, &st.wall, false);
    let pin = m.pin.map(|p| (p.motion.centre(st.time), p.radius, p.motion.velocity, p.motion.omega));
    let bd = super::geometry::Boundaries { tool: &st.tool, wall: &st.wall, pin, walls: m.walls };
    let ops = super::geometry::build_ops(m, st.time, &st.work, &bd, &nb, &st.work.mu, q.viscous_operator, q.wall_layer);
    let w = &st.work;
    let mv = (0..w.len()).map(|a| (w.mu[a], w.mass[a] / w.rho[a])).collect();
    (super::assembly::assemble(&ops, m.h, q.pressure_stabilisation, q.viscous_operator, &[]), mv)
}

/// (max |v - v_ref| / max |v_ref|, max |p - p_ref| with both gauged to volume-weighted mean zero
/// over max(max |p_ref|, the viscous stress scale mu_max max |v_ref| / h)). V4b's exact pressure
/// is uniform: its solved p is a discretisation error far below the viscous scale.
fn solution_difference(x: &[f64], x_ref: &[f64], mv: &[(f64, f64)], h: f64) -> (f64, f64) {
    let np = mv.len();
    let gauged = |x: &[f64]| {
        let p: Vec<f64> = (0..np).map(|a| x[3 * a + 2] * mv[a].0 / h).collect();
        let mean = (0..np).map(|a| p[a] * mv[a].1).sum::<f64>() / mv.iter().map(|m| m.1).sum::<f64>();
        p.into_iter().map(|p| p - mean).collect::<Vec<f64>>()
    };
    let (p, p_ref) = (gauged(x), gauged(x_ref));
    let vmax = (0..np).map(|a| x_ref[3 * a].hypot(x_ref[3 * a + 1])).fold(0.0, f64::max);
    let dv = (0..np).map(|a| (x[3 * a] - x_ref[3 * a]).hypot(x[3 * a + 1] - x_ref[3 * a + 1])).fold(0.0, f64::max);
    let mu_max = mv.iter().fold(0.0f64, |m, v| m.max(v.0));
    let pmax = p_ref.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(mu_max * vmax / h);
    let dp = p.iter().zip(&p_ref).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    (dv / vmax, dp / pmax)
}

/// V4b at dx = 0.5 mm with mu ~ r^-2 (variable mu: the full-stress term E is active).
fn v4b_radial_power() -> Case {
    let mut v4b = annulus(5e-4, ViscousOperator::FullStress);
    v4b.material.viscosity_law = ViscosityLawKind::RadialPower;
    v4b.material.radial_power.mu1 = MU;
    v4b.material.radial_power.r1 = R1;
    v4b.material.radial_power.exponent = -2.0;
    v4b
}

#[test]
fn ldlt_bicgstab_solution_equals_the_lu_one() {
    use super::solver::LinearSolver;
    use crate::case::LinearSolverKind::{LdltBicgstab, Lu};
    // V4b (variable mu: the full-stress term E is active) and the translating pin (a real
    // pressure field), both at dx = 0.5 mm.
    let v4b = v4b_radial_power();
    for case in [v4b, plate(0.5)] {
        let sim = Simulation::new(case).unwrap();
        let (sys, mv) = system_of(&sim);
        let h = sim.model.h;
        let mut lu = LinearSolver::default();
        let (x_lu, r_lu) = lu.solve(&sys, Lu, false).unwrap();
        let mut ld = LinearSolver::default();
        let (x, r) = ld.solve(&sys, LdltBicgstab, true).unwrap();
        let (dv, dp) = solution_difference(&x, &x_lu, &mv, h);
        eprintln!("n = {}: LU residual {r_lu:.1e}; ldlt-bicgstab residual {r:.1e}, {} iterations; max|dv|/max|v| = {dv:.2e}, max|dp|/p scale = {dp:.2e}", sys.n, ld.krylov_iterations);
        assert!(r < 1e-9 && dv < 1e-8 && dp < 1e-8, "residual {r}, dv {dv}, dp {dp}");
        assert_eq!((ld.ldlt_solves, ld.ldlt_factorisations, ld.ldlt_reused, ld.lu_fallbacks, ld.factorisations), (1, 1, 0, 0, 0));
        // A second right-hand side: the kept LDL^T preconditions it (no new factorisation).
        let mut sys2 = sys;
        sys2.rhs.iter_mut().for_each(|b| *b *= 1.5);
        let (x2, _) = ld.solve(&sys2, LdltBicgstab, true).unwrap();
        let x_lu2: Vec<f64> = x_lu.iter().map(|v| 1.5 * v).collect();
        let (dv2, dp2) = solution_difference(&x2, &x_lu2, &mv, h);
        assert!(dv2 < 1e-8 && dp2 < 1e-8, "dv {dv2}, dp {dp2}");
        assert_eq!((ld.ldlt_solves, ld.ldlt_factorisations, ld.ldlt_reused), (2, 1, 1));
    }
}

#[test]
fn ldlt_bicgstab_falls_back_to_the_lu_and_counts_it() {
    use super::solver::LinearSolver;
    use crate::case::LinearSolverKind::{LdltBicgstab, Lu};
    let sim = Simulation::new(plate(0.5)).unwrap();
    let (sys, _) = system_of(&sim);
    let (x_lu, _) = LinearSolver::default().solve(&sys, Lu, false).unwrap();
    let mut ld = LinearSolver::default();
    ld.max_krylov_iterations = Some(1);
    let (x, _) = ld.solve(&sys, LdltBicgstab, true).unwrap();
    assert_eq!((ld.ldlt_solves, ld.lu_fallbacks, ld.factorisations), (0, 1, 1));
    // The fallback is the same LU solve.
    let d = x.iter().zip(&x_lu).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / x_lu.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(d < 1e-12, "{d}");
    // The next solve takes the LDL^T path again.
    ld.max_krylov_iterations = None;
    ld.solve(&sys, LdltBicgstab, true).unwrap();
    assert_eq!((ld.ldlt_solves, ld.lu_fallbacks, ld.factorisations), (1, 1, 1));
}

#[test]
fn ldlt_sweeps_over_subtrees_equal_faers_serial_sweeps_to_the_bit() {
    use super::ldlt_sweeps::{solve_in_place, SweepPlan};
    use super::linear_ops::{build_s, transpose_positions, LdltFactor};
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::sparse::linalg::cholesky::supernodal::SupernodalLdltRef;
    use faer::sparse::linalg::cholesky::SymbolicCholeskyRaw;
    let v4b = v4b_radial_power();
    for case in [v4b, plate(0.5)] {
        let sim = Simulation::new(case).unwrap();
        let (sys, _) = system_of(&sim);
        let tpos = transpose_positions(&sys).unwrap();
        let r: Vec<f64> = (0..sys.n).map(|i| sys.scale[i / 3]).collect();
        let mut f = LdltFactor::analyse(sys.ptr.clone(), sys.cols.clone(), build_s(&sys, &tpos, None), r).unwrap();
        f.factorise().unwrap();
        let SymbolicCholeskyRaw::Supernodal(sn) = f.symbolic.raw() else { panic!("a simplicial factor") };
        let plan = SweepPlan::new(sn).expect("supernodes in postorder");
        let b = faer::Mat::<f64>::from_fn(sys.n, 1, |i, _| ((i * 7919) % 1013) as f64 / 1013.0 - 0.5);
        let par = faer::get_global_parallelism();
        let ldlt = SupernodalLdltRef::new(sn, &f.values);
        let mut want = b.clone();
        let mut mem = MemBuffer::new(sn.solve_in_place_scratch::<f64>(1, par));
        ldlt.solve_in_place_with_conj(faer::Conj::No, want.as_mut(), par, MemStack::new(&mut mem));
        let mut got = b.clone();
        solve_in_place(&plan, ldlt, &mut got, par);
        let differ = (0..sys.n).filter(|&i| got[(i, 0)].to_bits() != want[(i, 0)].to_bits()).count();
        eprintln!("n = {}: {} supernodes, shares of the factor by level {:.3?}, critical path {:.3}, {differ} entries differ", sys.n, sn.n_supernodes(), plan.level_fraction, plan.span_fraction);
        assert_eq!(differ, 0);
        // The second level's tasks apply the first level's kept updates: the comparison sees them.
        assert!(plan.level_fraction[1] > 0.0, "{:?}", plan.level_fraction);
        // Three levels of subtrees leave little to sweep alone (one level left 28% at 1e4 unknowns).
        assert!(plan.top_fraction < 0.1, "top {}", plan.top_fraction);
    }
}
