//! One velocity solve: the Picard iteration on mu(T, eps_eq) around the linear Stokes solve, then
//! pressure gauge, strain rate, the loads the tool supplies and the plastic heating per particle.
//!
//! Nonlinearity: the Picard iteration on mu(T, eps_eq) runs in ln mu with Anderson acceleration
//! by default (`picard.rs`: why, and the iteration counts measured on the Sheppard-Wright
//! Couette and channel flows: plain Picard contracts by 1 - m per iteration for strain-rate
//! sensitivity m, 0.85 measured at m ~ 0.09, the log-mean relaxation by 1 - m/2, 0.92; Anderson
//! 8 iterations where they took 32 and 65). A solve whose change is still above picard_tol at
//! picard_max stops the run (`mod.rs::unconverged`).
//!
//! Loads: the force a boundary particle B exerts on a workpiece particle a is its Morris pair
//! force plus the pressure pair force -2 V_a V_B p_a grad W_aB (the wall part of the gradient
//! that the difference form leaves implicit). For the tool the Morris pair force is evaluated in
//! the tool's rigid frame, f = -V_a c_aB beta (v_a - v_tool(x_a)): the Laplacian form's traction
//! mu dv/dn is not objective, and only in the frame of a rigid no-slip wall does it equal the
//! traction of the full stress mu (grad v + grad v^T) n (there grad v^T n = 0 for div v = 0). In
//! the lab frame the Laplacian-form torque of Taylor-Couette is (R1^2 + R2^2)/(2 R2^2) of the exact
//! one (0.53 for V4); in the tool frame it is within the V4 bounds (tests). The arm of each pair
//! force is the point where it crosses the wall: the projection of the pair midpoint on the pin
//! surface (with the arm at the tool particle, as `schemes/rates.rs` does, V4 comes out 6% low at
//! dx = 0.25 mm, with the arm at the workpiece particle 6% high).
//! With the central operator (`physics/central_moment.rs`) the pair forces are along x_aB: they
//! are objective (the lab and the tool frame give the same force) and have the same moment about
//! the pin centre wherever the arm is taken on their line, so the torque needs no frame or arm
//! choice.
//!
//! Heat: q_a = beta 2 mu_a D_a:D_a (W/m3) with the corrected velocity gradient (Laplacian and
//! full-stress operators). With the central operator q_a is beta times the power its own pair
//! forces dissipate: half of k_ab (e . v_ab)^2 between workpiece particles to each, and
//! k_aB (e . (v_a - v_B,ghost)) (e . (v_a - v_B)) of a boundary pair (its force times the real
//! relative velocity, as the explicit scheme's `physics/plastic_heating.rs`) to a. The sum over
//! the particles is then the work of the viscous forces exactly, and the energy ledger closes up
//! to the work of the pressure forces (measured: `stirsph verify energy-balance-qs`).
use rayon::prelude::*;

use super::assembly::assemble;
use super::geometry::{build_ops, unit, velocity_gradient, BndNb, Boundaries, ParticleOps, Side};
use super::picard::Picard;
use super::pressure_work::{pressure_work, PressureWork};
use super::solver::LinearSolver;
use super::wall_layer::WallHeat;
use crate::case::{QuasiStatic, ViscousOperator};
use crate::model::Model;
use crate::particles::ParticleSet;
use crate::physics::velocity_gradient::d_double_dot;
use crate::schemes::neighbors::SetNeighbors;
use crate::state::Loads;
use crate::vec2::{add, cross, dot, scale, sub, V2};

/// What one solve reports.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct SolveReport {
    pub picard_iterations: u64,
    /// max |mu_new - mu| / mu of the last Picard iteration.
    pub picard_change: f64,
    /// That change after each iteration (contraction rate: the ratio of successive entries).
    #[serde(default)]
    pub picard_changes: Vec<f64>,
    pub converged: bool,
    pub residual: f64,
    /// Torque with the Morris pair forces in the lab frame (for comparison; not the reported one).
    pub torque_lab: f64,
    /// Torque of the same (tool-frame) pair forces with the arm at the workpiece particle and at
    /// the tool particle (for comparison; the reported arm is on the pin surface).
    pub torque_arm_a: f64,
    pub torque_arm_wall: f64,
    pub wall_s: f64,
    /// Parts of wall_s: operator weights, assembly and strain rates; linear solves; loads.
    pub operators_s: f64,
    pub linear_solve_s: f64,
    pub loads_s: f64,
    /// The pressure forces' part of the energy balance (`pressure_work.rs`).
    #[serde(default)]
    pub pressure_work: PressureWork,
}

/// Per-particle results of a solve that the step needs.
pub struct FlowField {
    /// D:D (1/s2) per workpiece particle.
    pub dd: Vec<f64>,
    /// Plastic heating per workpiece particle, beta x dissipation (W/m3).
    pub heating: Vec<f64>,
    /// The wall layer's part of `heating` and its state (`wall_layer.rs`; empty without it).
    pub wall: WallHeat,
    pub loads: Loads,
    pub report: SolveReport,
}

/// Solves for v and p of the workpiece at time `t` (tool and wall velocities already set); the
/// particles `held` (empty: none) are held at rest (the coupled model's ring, `zone.rs`).
pub fn solve_flow(model: &Model, q: &QuasiStatic, t: f64, work: &mut ParticleSet, bd: &Boundaries, nb: &SetNeighbors, lin: &mut LinearSolver, held: &[bool]) -> Result<FlowField, String> {
    let start = std::time::Instant::now();
    let op = q.viscous_operator;
    let law = &model.law;
    let h = model.h;
    let n = work.len();
    // mu from T and the last strain rate; the iteration runs in x = ln mu (`picard.rs`).
    let mut mu: Vec<f64> = (0..n).map(|a| law.mu_at(work.temp[a], work.strain_rate[a], work.x[a])).collect();
    let mut x: Vec<f64> = mu.iter().map(|m| m.ln()).collect();
    let mut picard = Picard::new(q.picard_method);
    // Body force per volume rho_a f (N/m3), on the momentum rows.
    let body: Vec<V2> = (0..n).map(|a| scale(model.body_force, work.rho[a])).collect();
    let mut report = SolveReport::default();
    let mut ops: Vec<ParticleOps>;
    loop {
        ops = build_ops(model, t, work, bd, nb, &mu, op, q.wall_layer);
        let mut sys = assemble(&ops, h, q.pressure_stabilisation, op, &body);
        if !held.is_empty() {
            super::zone::hold_at_rest(&mut sys, held);
        }
        let reuse = q.reuse_factorisation;
        lin.tolerance = Some(q.linear_tolerance);
        let t1 = std::time::Instant::now();
        let (sol, res) = lin.solve(&sys, q.linear_solver, reuse)?;
        report.linear_solve_s += t1.elapsed().as_secs_f64();
        if std::env::var_os("STIRSPH_QS_TIMING").is_some() {
            eprintln!("ops+assembly {:.3} s, solve {:.3} s, residual {res:.2e}", (t1 - start).as_secs_f64(), t1.elapsed().as_secs_f64());
        }
        report.residual = res;
        report.picard_iterations += 1;
        for a in 0..n {
            work.v[a] = if held.get(a) == Some(&true) { [0.0, 0.0] } else { [sol[3 * a], sol[3 * a + 1]] };
            work.p[a] = sol[3 * a + 2] * mu[a] / h;
        }
        // Strain rate and the viscosity it implies.
        let eps: Vec<f64> = (0..n).into_par_iter().map(|a| (2.0 / 3.0 * d_double_dot(velocity_gradient(&ops[a], a, &work.v))).sqrt()).collect();
        work.strain_rate = eps;
        if !law.needs_strain_rate() {
            report.picard_change = 0.0;
            report.converged = true;
            break;
        }
        let mu_new: Vec<f64> = (0..n).map(|a| law.mu_at(work.temp[a], work.strain_rate[a], work.x[a])).collect();
        let change = mu_new.iter().zip(&mu).map(|(a, b)| ((a - b) / b).abs()).fold(0.0, f64::max);
        report.picard_change = change;
        report.picard_changes.push(change);
        // Converged: the solved v, p and this mu (the one the solve used) are kept together.
        if change < q.picard_tol {
            report.converged = true;
            break;
        }
        if report.picard_iterations >= q.picard_max {
            report.converged = false;
            break;
        }
        let g: Vec<f64> = mu_new.iter().map(|m| m.ln()).collect();
        x = picard.next(&x, &g);
        mu = x.iter().map(|v| v.exp()).collect();
    }
    // Pressure gauge: volume-weighted mean zero.
    let (mut pv, mut vs) = (0.0, 0.0);
    for a in 0..n {
        let vol = work.mass[a] / work.rho[a];
        pv += work.p[a] * vol;
        vs += vol;
    }
    let pm = pv / vs;
    work.p.iter_mut().for_each(|p| *p -= pm);
    work.mu = mu;

    let dd: Vec<f64> = (0..n).into_par_iter().map(|a| d_double_dot(velocity_gradient(&ops[a], a, &work.v))).collect();
    let t_l = std::time::Instant::now();
    let heating: Vec<f64> = if op == ViscousOperator::Central {
        (0..n).into_par_iter().map(|a| model.beta * central_dissipation(&ops[a], a, &work.v)).collect()
    } else {
        (0..n).map(|a| model.beta * 2.0 * work.mu[a] * dd[a]).collect()
    };
    // The wall layer's part of the heating (its tool pairs') and its state, for the heat steps.
    let wall = if ops.iter().any(|o| o.wall.is_some()) {
        let q: Vec<f64> = (0..n).into_par_iter().map(|a| if ops[a].wall.is_some() { model.beta * central_tool_dissipation(&ops[a], a, &work.v) } else { 0.0 }).collect();
        let (dt, mu_w) = ops.iter().map(|o| o.wall.unwrap_or((0.0, 0.0))).unzip();
        WallHeat { q, dt, mu: mu_w }
    } else {
        WallHeat::default()
    };
    let loads = loads(model, work, &ops, bd, &heating, op == ViscousOperator::Central);
    report.pressure_work = pressure_work(work, &ops, bd.pin);
    report.loads_s = t_l.elapsed().as_secs_f64();
    report.torque_lab = loads.1[0];
    report.torque_arm_a = loads.1[1];
    report.torque_arm_wall = loads.1[2];
    report.wall_s = start.elapsed().as_secs_f64();
    report.operators_s = report.wall_s - report.linear_solve_s - report.loads_s;
    Ok(FlowField { dd, heating, wall, loads: loads.0, report })
}

/// Power per unit volume (W/m3) that the central pair forces dissipate at a (see the module doc).
pub fn central_dissipation(o: &ParticleOps, a: usize, v: &[V2]) -> f64 {
    let va = v[a];
    let mut p = 0.0;
    for w in &o.work {
        let e = unit(w.x_ab);
        let ev = dot(e, sub(va, v[w.b as usize]));
        p += 0.5 * w.k * ev * ev;
    }
    for w in &o.bnd {
        p += boundary_dissipation(w, va);
    }
    p
}

/// The part of `central_dissipation` in a's tool pairs (W/m3).
pub fn central_tool_dissipation(o: &ParticleOps, a: usize, v: &[V2]) -> f64 {
    o.bnd.iter().filter(|w| w.side == Side::Tool).map(|w| boundary_dissipation(w, v[a])).sum()
}

/// A boundary pair's dissipation: its force times the real relative velocity,
/// k_aB (e . (v_a - v_B,ghost)) (e . (v_a - v_B)).
#[inline]
fn boundary_dissipation(w: &BndNb, va: V2) -> f64 {
    let e = unit(w.x_ab);
    w.k * dot(e, w.rel_central(va)) * dot(e, sub(va, w.v_b))
}

/// (loads, lab-frame torque).
fn loads(model: &Model, work: &ParticleSet, ops: &[ParticleOps], bd: &Boundaries, heating: &[f64], central: bool) -> (Loads, [f64; 3]) {
    let _ = model;
    let per: Vec<(V2, f64, f64, f64, f64, f64, f64)> = (0..work.len())
        .into_par_iter()
        .map(|a| {
            let o = &ops[a];
            let va = work.v[a];
            let pa = work.p[a];
            let (mut force, mut torque, mut torque_lab, mut power, mut ta, mut tw) = ([0.0; 2], 0.0, 0.0, 0.0, 0.0, 0.0);
            for w in &o.bnd {
                let fp = scale(w.vgrad, -2.0 * o.vol * pa);
                if central {
                    // Pair force on a, along x_aB; its moment is the same anywhere on that line.
                    let e = unit(w.x_ab);
                    let f = add(scale(e, -o.vol * w.k * dot(e, w.rel_central(va))), fp);
                    match w.side {
                        Side::Tool => {
                            force = add(force, f);
                            let t = cross(w.x_b, f);
                            torque += t;
                            torque_lab += t;
                            ta += t;
                            tw += t;
                        }
                        Side::Wall => power += dot(f, w.v_b),
                    }
                    continue;
                }
                match w.side {
                    Side::Tool => {
                        let (_, _, vel, om) = bd.pin.unwrap();
                        let f = add(scale(sub(va, w.vw_a), -o.vol * w.c * w.beta), fp);
                        let f_lab = add(scale(sub(scale(va, w.beta), w.known()), -o.vol * w.c), fp);
                        force = add(force, f);
                        let mid = add(w.x_b, scale(w.x_ab, 0.5));
                        let (_, radius, _, _) = bd.pin.unwrap();
                        torque += cross(scale(mid, radius / crate::vec2::norm(mid)), f);
                        torque_lab += cross(w.x_b, f_lab);
                        ta += cross(add(w.x_b, w.x_ab), f);
                        tw += cross(w.x_b, f);
                        let _ = (vel, om);
                    }
                    Side::Wall => {
                        let f = add(scale(sub(scale(va, w.beta), w.known()), -o.vol * w.c), fp);
                        power += dot(f, w.v_b);
                    }
                }
            }
            let heat = heating[a] * o.vol;
            (force, torque, torque_lab, power, heat, ta, tw)
        })
        .collect();
    let mut l = Loads::default();
    let mut tl = 0.0;
    let (mut sta, mut stw) = (0.0, 0.0);
    for (f, t, t_lab, p, q, ta, tw) in per {
        sta += ta;
        stw += tw;
        l.force = add(l.force, f);
        l.torque += t;
        tl += t_lab;
        l.power += p;
        l.heat += q;
    }
    if let Some((_, _, vel, om)) = bd.pin {
        l.power += l.torque * om + dot(l.force, vel);
    }
    (l, [tl, sta, stw])
}
