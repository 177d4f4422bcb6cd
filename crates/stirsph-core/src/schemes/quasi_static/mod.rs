//! The production scheme `quasi-static` (issue #4; DESIGN.md section 5): the weld is a creeping
//! flow (Re ~ 1e-9), so the velocity of the workpiece solves the SPH-discretised Stokes problem
//! (viscous + pressure, incompressible with a Brezzi-Pitkaranta pressure stabilisation) with the
//! tool and walls as velocity conditions, by one sparse linear solve (faer) per refresh; particles are
//! advected with that field (RK2, carried with the pin between refreshes) and shifted; heat is
//! sub-cycled. The step is bound by advection only.
//!
//! One step (`step`):
//! 1. every `refresh_every` steps, or (if `refresh_heating_change` > 0) as soon as the heating
//!    of the last step differs from the last solve's by that fraction, or (if `refresh_mu_change`
//!    > 0) as soon as some particle's mu(T) has changed by `refresh_mu_change` since the last
//!    solve: neighbour lists, Picard loop {operators with mu(T, eps_eq),
//!    assemble, solve (BiCGSTAB preconditioned by an LDL^T kept between solves)}, pressure gauge, loads, heating;
//!    the solved cloud becomes the snapshot the particles move with;
//! 2. heat over dt (sub-cycled conduction + plastic heating + losses);
//! 3. advection by the snapshot's field (midpoint rule), shifting, particles that crossed into
//!    the pin put back outside it, tool and walls moved.
//!
//! Files: `geometry` (operator weights), `assembly` (the linear system), `solver` (the policy of
//! the linear solve: LDL^T-preconditioned BiCGSTAB or sparse LU), `linear_ops` (its numerics), `flow` (Picard, gauge, loads, heating), `picard` (the iteration on ln mu), `advection` (snapshot, RK2, shifting),
//! `heat` (sub-cycled conduction), `tool_heat` (a conducting tool), `zone` (the coupled model's
//! flow zone: the solve restricted to the particles around the tool) and `global_thermal` (its
//! global thermal model: the fixed particles' conduction pairs, built once).
//!
//! Environment (a diagnostic; it prints, it changes nothing): `STIRSPH_QS_TRACE=1` prints one line
//! per solve (`qs-trace`: time, steps since the last solve, the frozen field's heating in the last
//! step, the last and this solve's heating, the wall layer's share of it, the torque, and the first
//! ring's mean T, wall excess and layer viscosity); `solver.rs` has the linear solve's.
pub mod advection;
pub mod assembly;
pub mod flow;
pub mod geometry;
pub mod global_thermal;
pub mod grid_field;
pub mod heat;
pub mod ldlt_sweeps;
pub mod linear_ops;
pub mod nd_ordering;
pub mod pair_weights;
pub mod picard;
pub mod pressure_work;
pub mod solver;
pub mod solver_policy;
pub mod step_cost;
pub mod system_export;
pub mod tool_heat;
pub mod wall_layer;
pub mod zone;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_weld;
#[cfg(test)]
mod tests_wall_layer;

use serde::{Deserialize, Serialize};

use crate::case::{HeatingBetweenSolves, QuasiStatic};
use crate::model::Model;
use crate::neighbors::CellGrid;
use crate::schemes::neighbors::{self, NeighborCache, SKIN_FRACTION};
use crate::state::{Loads, State};
use crate::vec2::{add, scale};
use rayon::prelude::*;
use advection::{Snapshot, SnapshotParts};
use flow::{solve_flow, SolveReport};
use geometry::Boundaries;
use solver::{LinearSolver, LinearSolverState};

/// Refreshes between reorderings of the workpiece in cell order (the factorisations are then
/// redone).
pub const REORDER_EVERY_SOLVES: u64 = 20;

/// Counters of the scheme, reported in the summary.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct QsStats {
    pub solves: u64,
    pub picard_iterations: u64,
    pub picard_unconverged: u64,
    /// Most Picard iterations of one solve.
    #[serde(default)]
    pub picard_max_per_solve: u64,
    pub factorisations: u64,
    pub reused_solves: u64,
    pub richardson_iterations: u64,
    /// `linear_solver = "ldlt-bicgstab"` (`solver.rs`): accepted solves, numeric LDL^T
    /// factorisations, solves by the LDL^T of an earlier system, BiCGSTAB iterations, numeric
    /// factorisations that reused the symbolic analysis, solves that fell back to the LU.
    #[serde(default)]
    pub ldlt_solves: u64,
    #[serde(default)]
    pub ldlt_factorisations: u64,
    #[serde(default)]
    pub ldlt_reused: u64,
    #[serde(default)]
    pub krylov_iterations: u64,
    #[serde(default)]
    pub symbolic_reused: u64,
    #[serde(default)]
    pub lu_fallbacks: u64,
    /// Solves that went straight to the LU because the iterative path cost more (`solver.rs`).
    #[serde(default)]
    pub lu_direct: u64,
    pub solve_wall_s: f64,
    /// Workpiece particles and tracers put back out of the pin (`advection::keep_out_of_pin`).
    #[serde(default)]
    pub pin_corrections: u64,
    #[serde(default)]
    pub pin_corrections_tracers: u64,
    pub last: SolveReport,
    /// Wall time per part of the scheme (s), summed over the run.
    pub profile: QsProfile,
    /// Coupled model (`zone.rs`, `global_thermal.rs`); None without a flow zone.
    #[serde(default)]
    pub coupling: Option<CouplingStats>,
}

/// What the coupled model's zone and global thermal model held.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct CouplingStats {
    /// Particles of the last solve: in the zone, and held at rest in its ring.
    pub zone_particles: u64,
    pub ring_particles: u64,
    /// Largest zone + ring of one solve over the run.
    pub solved_particles_max: u64,
    /// Workpiece particles that may move (the zone's reach along the pin's path) and those that
    /// never do (the global thermal model), with the entries of the list of the pairs among the
    /// latter, built once (each pair in both rows).
    pub moving_particles: u64,
    pub fixed_particles: u64,
    pub fixed_pairs: u64,
}

/// Wall time of the parts of the scheme (s). `operators_s` includes the Picard loop's operator
/// weights, assembly and strain rates; `linear_solve_s` the factorisations and Krylov solves.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct QsProfile {
    pub solve_neighbours_s: f64,
    pub operators_s: f64,
    pub linear_solve_s: f64,
    pub loads_s: f64,
    pub snapshot_s: f64,
    pub step_neighbours_s: f64,
    pub sampling_s: f64,
    pub heat_s: f64,
    pub advection_s: f64,
    pub shifting_s: f64,
    pub step_neighbour_builds: u64,
}

/// Scheme state besides the physical state: what the last solve left for the steps until the
/// next one, and the linear solver's kept factorisations. A checkpoint stores all of it that
/// the rest of the run depends on (`QsCheckpoint`); only the step's neighbour lists are rebuilt
/// after a restore (results do not depend on when they were built: `schemes/neighbors.rs`).
#[derive(Default)]
pub struct QsCache {
    pub lin: LinearSolver,
    pub snapshot: Option<Snapshot>,
    /// What the last solve left for the steps until the next one.
    pub last: LastSolve,
    /// Lists of the advection steps (heat, shifting), kept with a Verlet skin.
    pub step_lists: Option<NeighborCache>,
    /// Coupled model: the global thermal model's pairs, built once (rebuilt identically after a
    /// restore: the particles they join never move).
    pub global: Option<global_thermal::GlobalPairs>,
}

/// The last solve's outputs that the steps until the next solve use, and the counters.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct LastSolve {
    /// Time of the last solve (s): the loads below are those of the field solved then.
    pub time: f64,
    pub since_solve: u64,
    pub stats: QsStats,
    /// Loads of the last solve (torque, force, power), heating per volume of each particle.
    pub loads: Loads,
    pub dd: Vec<f64>,
    /// Plastic heating (W/m3: beta 2 mu D:D, or the central operator's pair dissipation, `flow.rs`)
    /// and mu of every workpiece particle at the last solve.
    pub q: Vec<f64>,
    pub mu_solve: Vec<f64>,
    /// The wall layer's part of q and its state (`wall_layer.rs`; empty without it).
    pub wall: wall_layer::WallHeat,
    /// Largest |dT/dt| expected over the next step (K/s): conduction minus losses of the last
    /// sub-step plus the heating (of the new solve right after one).
    pub heat_rate_max: f64,
    /// Per workpiece particle, conduction minus losses of the last sub-step (K/s).
    pub cond_rate: Vec<f64>,
    /// Heat generated in the last step (W/m, as applied; the solve's own right after a solve).
    pub heat_last_step: f64,
    /// Coupled model: ids of the workpiece particles of the last solve, in the order of the
    /// linear solver's last solution (`zone::warm_start`).
    #[serde(default)]
    pub zone_ids: Vec<u64>,
}

/// The part of `QsCache` a checkpoint stores: with the physical state it determines the rest
/// of the run bit for bit (the snapshot is rebuilt from its parts, the factorisations from the
/// stored matrices, both deterministically).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct QsCheckpoint {
    pub lin: LinearSolverState,
    pub snapshot: Option<SnapshotParts>,
    pub last: LastSolve,
}

impl QsCache {
    pub fn checkpoint(&self) -> QsCheckpoint {
        QsCheckpoint { lin: self.lin.state(), snapshot: self.snapshot.as_ref().map(Snapshot::parts), last: self.last.clone() }
    }

    pub fn restore(model: &Model, c: QsCheckpoint) -> Result<QsCache, String> {
        Ok(QsCache { lin: LinearSolver::from_state(c.lin)?, snapshot: c.snapshot.map(|p| Snapshot::from_parts(model, p)), last: c.last, step_lists: None, global: None })
    }
}

fn centre(model: &Model, t: f64) -> [f64; 2] {
    model.pin.map(|p| p.motion.centre(t)).unwrap_or([0.0, 0.0])
}

/// Solves the flow at the current state and stores the snapshot.
pub fn refresh(model: &Model, q: &QuasiStatic, st: &mut State, cache: &mut QsCache) -> Result<Loads, String> {
    // Not with a flow zone: the global thermal model's pairs are built once, by index.
    if model.zone.is_none() && cache.last.stats.solves % REORDER_EVERY_SOLVES == 0 && !st.work.is_empty() {
        let grid = CellGrid::build(&st.work.x, model.kernel.support_radius(), model.periodic);
        let perm = grid.sorted_indices().to_vec();
        st.work.permute(&perm);
        let old = std::mem::take(&mut cache.lin.last_x);
        if old.len() == 3 * perm.len() {
            let mut x = vec![0.0; old.len()];
            for (k, &p) in perm.iter().enumerate() {
                x[3 * k..3 * k + 3].copy_from_slice(&old[3 * p as usize..3 * p as usize + 3]);
            }
            cache.lin.last_x = x;
        }
        cache.lin.invalidate();
        if cache.last.cond_rate.len() == perm.len() {
            cache.last.cond_rate = perm.iter().map(|&p| cache.last.cond_rate[p as usize]).collect();
        }
        if let Some(c) = cache.step_lists.as_mut() {
            c.invalidate();
        }
    }
    let time = st.time;
    let c = centre(model, time);
    let (f, zone_set) = match model.zone {
        None => {
            let t_nb = std::time::Instant::now();
            let nb = neighbors::build(model, &st.work, &st.tool, &st.wall, false);
            cache.last.stats.profile.solve_neighbours_s += t_nb.elapsed().as_secs_f64();
            let State { work, tool, wall, .. } = st;
            let pin = model.pin.map(|p| (p.motion.centre(time), p.radius, p.motion.velocity, p.motion.omega));
            let bd = Boundaries { tool, wall, pin, walls: model.walls };
            (solve_flow(model, q, time, work, &bd, &nb, &mut cache.lin, &[])?, None)
        }
        Some(z) => {
            let s = zone::solve_zone(model, q, &z, time, c, st, &mut cache.lin, &mut cache.last.zone_ids, &mut cache.last.stats.profile)?;
            let cs = cache.last.stats.coupling.get_or_insert_with(CouplingStats::default);
            cs.ring_particles = s.held as u64;
            cs.zone_particles = (s.work.len() - s.held) as u64;
            cs.solved_particles_max = cs.solved_particles_max.max(s.work.len() as u64);
            (s.field, Some((s.work, s.wall, s.heating)))
        }
    };
    cache.last.stats.solves += 1;
    cache.last.stats.picard_iterations += f.report.picard_iterations;
    cache.last.stats.picard_max_per_solve = cache.last.stats.picard_max_per_solve.max(f.report.picard_iterations);
    if !f.report.converged {
        // An unconverged solve stops the run (`sim.rs` restores the last good state).
        cache.last.stats.picard_unconverged += 1;
        cache.last.stats.last = f.report.clone();
        return Err(unconverged(q, time, &f.report));
    }
    cache.last.stats.factorisations = cache.lin.factorisations;
    cache.last.stats.reused_solves = cache.lin.reused;
    cache.last.stats.richardson_iterations = cache.lin.iterations;
    cache.last.stats.ldlt_solves = cache.lin.ldlt_solves;
    cache.last.stats.ldlt_factorisations = cache.lin.ldlt_factorisations;
    cache.last.stats.ldlt_reused = cache.lin.ldlt_reused;
    cache.last.stats.krylov_iterations = cache.lin.krylov_iterations;
    cache.last.stats.symbolic_reused = cache.lin.symbolic_reused;
    cache.last.stats.lu_fallbacks = cache.lin.lu_fallbacks;
    cache.last.stats.lu_direct = cache.lin.lu_direct;
    cache.last.stats.solve_wall_s += f.report.wall_s;
    cache.last.stats.profile.operators_s += f.report.operators_s;
    cache.last.stats.profile.linear_solve_s += f.report.linear_solve_s;
    cache.last.stats.profile.loads_s += f.report.loads_s;
    cache.last.stats.last = f.report.clone();
    let t_snap = std::time::Instant::now();
    let q: Vec<f64> = f.heating.clone();
    let prev_heat = cache.last.loads.heat;
    cache.snapshot = Some(match &zone_set {
        None => Snapshot::new(model, c, [&st.work, &st.tool, &st.wall], &q, &st.work.mu),
        Some((work, wall, heating)) => Snapshot::new(model, c, [work, &st.tool, wall], heating, &work.mu),
    });
    cache.last.heat_rate_max = net_rate_max(model, &st.work, &cache.last.cond_rate, &q);
    cache.last.q = q;
    cache.last.mu_solve = st.work.mu.clone();
    cache.last.wall = f.wall;
    cache.last.dd = f.dd;
    cache.last.loads = f.loads;
    cache.last.stats.profile.snapshot_s += t_snap.elapsed().as_secs_f64();
    if model.zone.is_none() && std::env::var_os("STIRSPH_QS_TRACE").is_some() {
        // One line per solve (a diagnostic of the solve interval, not an output): the time, the
        // steps since the last solve, the frozen field's heating in the last step, the last and
        // this solve's heating (W/m), the wall layer's share of this solve's heating, the torque.
        let vol = |a: usize| st.work.mass[a] / st.work.rho[a];
        let q_all: f64 = (0..st.work.len()).map(|a| vol(a) * cache.last.q[a]).sum();
        let q_wall: f64 = cache.last.wall.q.iter().enumerate().map(|(a, q)| vol(a) * q).sum();
        let ring: Vec<usize> = (0..cache.last.wall.q.len()).filter(|&a| cache.last.wall.q[a] > 0.0).collect();
        let nr = ring.len().max(1) as f64;
        let dt_w = ring.iter().map(|&a| cache.last.wall.dt[a]).sum::<f64>() / nr;
        let t_a = ring.iter().map(|&a| st.work.temp[a]).sum::<f64>() / nr - 273.15;
        let mu_w = ring.iter().map(|&a| cache.last.wall.mu[a].ln()).sum::<f64>() / nr;
        eprintln!(
            "qs-trace t {:.6} steps {} heat_frozen {:.1} heat_prev {:.1} heat {:.1} wall_share {:.4} torque {:.1} ring {} T_ring_C {:.2} dT_wall {:.2} mu_wall_geo {:.4e}",
            st.time, cache.last.since_solve, cache.last.heat_last_step, prev_heat, f.loads.heat,
            if q_all > 0.0 { q_wall / q_all } else { 0.0 }, f.loads.torque, ring.len(), t_a, dt_w, mu_w.exp()
        );
    }
    cache.last.since_solve = 0;
    cache.last.time = st.time;
    Ok(f.loads)
}

/// The diagnosis of a Picard iteration stopped at picard_max with its change above picard_tol.
pub fn unconverged(q: &QuasiStatic, t: f64, r: &SolveReport) -> String {
    format!(
        "Picard iteration on mu(T, eps_eq) unconverged in the solve at t = {t:.6e} s: last change max |mu_new - mu| / mu = {:.3e} > solver.quasi_static.picard_tol = {:e} after solver.quasi_static.picard_max = {} iterations (picard_method = \"{}\"); raise solver.quasi_static.picard_max or picard_tol, or use picard_method = \"anderson\"",
        r.picard_change,
        q.picard_tol,
        r.picard_iterations,
        match q.picard_method {
            picard::PicardMethod::Plain => "plain",
            picard::PicardMethod::Relaxed => "relaxed",
            picard::PicardMethod::Anderson => "anderson",
        }
    )
}

/// The first solve (t = 0 or after a restore).
pub fn initialise(model: &Model, q: &QuasiStatic, st: &mut State, cache: &mut QsCache) -> Result<Loads, String> {
    place_boundaries(model, st, st.time);
    refresh(model, q, st, cache)
}

/// Tool particles at time t by the motion program (eq 54).
pub(crate) fn place_boundaries(model: &Model, st: &mut State, t: f64) {
    if let Some(pin) = model.pin {
        let tl = &mut st.tool;
        for i in 0..tl.len() {
            tl.x[i] = pin.motion.place(t, tl.x_body[i]);
            tl.v[i] = pin.motion.velocity_at(t, tl.x[i]);
        }
    }
}

/// The time step and the index into `timestep::LIMITS` of the limit that binds: advection
/// (advection_cfl h / |v|max of the last solve, and advection_angle_max / |omega| with a rotating
/// pin) or heat (heating_dT_max / max |dT/dt|, the net rate of heating, conduction and losses:
/// no particle's temperature, hence viscosity, changes by more than heating_dT_max over a step;
/// the heating alone is self-limiting within the step, `heat.rs`).
pub fn time_step(model: &Model, q: &QuasiStatic, cache: &QsCache) -> (f64, usize) {
    let vmax = cache.snapshot.as_ref().map(|s| s.p.vmax).unwrap_or(0.0);
    let mut adv = if vmax > 0.0 { q.advection_cfl * model.h / vmax } else { f64::INFINITY };
    if let Some(pin) = model.pin {
        if pin.motion.omega != 0.0 {
            adv = adv.min(q.advection_angle_max / pin.motion.omega.abs());
        }
    }
    let heat = if cache.last.heat_rate_max > 0.0 { q.heating_dt_max / cache.last.heat_rate_max } else { f64::INFINITY };
    if heat < adv {
        (heat, 5)
    } else {
        (adv, 4)
    }
}

/// max_a |cond_a + q_a / (rho_a c_p)| (K/s): the net temperature rate with the heating `q`
/// (W/m3) and the conduction minus losses `cond` of the last sub-step (zero before the first).
fn net_rate_max(model: &Model, work: &crate::particles::ParticleSet, cond: &[f64], q: &[f64]) -> f64 {
    let c = model.work_thermal.specific_heat;
    (0..work.len()).map(|a| (cond.get(a).copied().unwrap_or(0.0) + q[a] / (work.rho[a] * c)).abs()).fold(0.0, f64::max)
}

/// Re-solves the flow when it is due (called before the time step is chosen, so that the
/// heating limit sees the heating of the new solve).
pub fn prepare(model: &Model, q: &QuasiStatic, st: &mut State, cache: &mut QsCache) -> Result<(), String> {
    let heating_changed = q.refresh_heating_change > 0.0 && cache.last.since_solve > 0 && cache.last.loads.heat > 0.0 && (cache.last.heat_last_step / cache.last.loads.heat - 1.0).abs() > q.refresh_heating_change;
    if cache.snapshot.is_none() || cache.last.since_solve >= q.refresh_every || heating_changed || (q.refresh_mu_change > 0.0 && mu_changed(model, st, cache) > q.refresh_mu_change) {
        refresh(model, q, st, cache)?;
    }
    Ok(())
}

/// Largest relative change of mu(T, eps_eq) of a workpiece particle since the last solve.
fn mu_changed(model: &Model, st: &State, cache: &QsCache) -> f64 {
    use rayon::prelude::*;
    let w = &st.work;
    if cache.last.mu_solve.len() != w.len() {
        return f64::INFINITY;
    }
    (0..w.len())
        .into_par_iter()
        .map(|a| {
            let mu = model.law.mu_at(w.temp[a], w.strain_rate[a], w.x[a]);
            ((mu - cache.last.mu_solve[a]) / cache.last.mu_solve[a]).abs()
        })
        .reduce(|| 0.0, f64::max)
}

/// Advances the state by dt; returns the loads of the step (heat and loss as applied over it).
pub fn step(model: &Model, q: &QuasiStatic, st: &mut State, cache: &mut QsCache, dt: f64) -> Result<Loads, String> {
    prepare(model, q, st, cache)?;
    let t0 = st.time;
    let t1 = t0 + dt;
    let snap = cache.snapshot.take().expect("snapshot");
    let clock = std::time::Instant::now;
    let t_nb = clock();
    let mut lists = cache.step_lists.take().unwrap_or_else(|| NeighborCache::new(SKIN_FRACTION));
    if let (Some(z), None) = (model.zone, cache.global.as_ref()) {
        let moving = global_thermal::may_move(model, &z, &st.work.x0);
        let g = global_thermal::GlobalPairs::build(model, &st.work, &moving, lists.radius(model));
        let cs = cache.last.stats.coupling.get_or_insert_with(CouplingStats::default);
        cs.moving_particles = moving.iter().filter(|&&m| m).count() as u64;
        cs.fixed_particles = moving.len() as u64 - cs.moving_particles;
        cs.fixed_pairs = g.list.total() as u64;
        cache.global = Some(g);
        lists.moving = Some(moving);
        lists.invalidate();
    }
    let before = lists.builds;
    let tool_thermal = model.tool_thermal.is_some();
    lists.get(model, &st.work, &st.tool, &st.wall, tool_thermal);
    cache.last.stats.profile.step_neighbour_builds += lists.builds - before;
    let nb = lists.get(model, &st.work, &st.tool, &st.wall, tool_thermal);
    cache.last.stats.profile.step_neighbours_s += t_nb.elapsed().as_secs_f64();
    // First stage of the midpoint rule and the heating of each particle, sampled together at the
    // start of the step in the pin's frame.
    let t_s = clock();
    let c0 = centre(model, t0);
    let first = advection::sample_all(model, &snap, &st.work.x, c0);
    let first_tracer = if st.tracer.is_empty() { Vec::new() } else { advection::sample_all(model, &snap, &st.tracer.x, c0) };
    cache.last.stats.profile.sampling_s += t_s.elapsed().as_secs_f64();
    // Heating of each particle (`advection::heating_viscosity`): right after the solve its own
    // beta 2 mu D:D and mu; else the power density q_loc the solve had where the particle now is
    // (sampled in the pin's frame) with the viscosity mu_loc the solve had there. `heat.rs`
    // applies q_loc min(1, mu(T_a) / mu_loc) in every sub-step, i.e. min(q_loc, mu(T_a) beta 2
    // D:D_loc): the particle's own viscosity at the location's strain rate, never above the
    // location's power density (a cold particle next to the soft layer would otherwise take the
    // layer's strain rate at its own, 100x larger, viscosity).
    let t_h = clock();
    let law = &model.law;
    let fresh = cache.last.since_solve == 0;
    let carried = q.heating_between_solves == HeatingBetweenSolves::Carried;
    let (heat_q, heat_mu): (Vec<f64>, Vec<f64>) = if fresh || carried {
        (cache.last.q.clone(), cache.last.mu_solve.clone())
    } else {
        first.iter().zip(&cache.last.mu_solve).map(|(f, &mu_own)| (f.1[0], advection::heating_viscosity(f.1, mu_own))).unzip()
    };
    {
        let w = &mut st.work;
        w.mu.par_iter_mut().zip(&w.temp).zip(&w.strain_rate).zip(&w.x).for_each(|(((mu, &t), &e), &x)| *mu = law.mu_at(t, e, x));
    }
    let weights = pair_weights::pair_weights(model, &st.work, [&st.tool, &st.wall], nb);
    let th = tool_heat::tool_heat(model, &st.work, &st.tool, nb);
    let tool = th.as_ref().map(|c| heat::ToolStep { set: &mut st.tool, nb, c });
    let fixed = cache.global.as_ref().map(|g| (&g.list, g.weights.kappa.as_slice()));
    // The wall layer's split of the heating holds for the particle's own (carried) heating only.
    let empty = wall_layer::WallHeat::default();
    let wall = if fresh || carried { &cache.last.wall } else { &empty };
    let pin = model.pin.map(|p| (p.motion.centre(st.time), p.radius));
    let hs = heat::advance_heat(model, &mut st.work, &nb.ww, &weights.kappa, fixed, &heat_q, &heat_mu, wall, pin, tool, dt);
    let (heat, loss) = (hs.heat, hs.loss);
    cache.last.heat_last_step = heat;
    cache.last.heat_rate_max = net_rate_max(model, &st.work, &hs.cond_rate, &hs.q_next);
    cache.last.cond_rate = hs.cond_rate;
    cache.last.stats.profile.heat_s += t_h.elapsed().as_secs_f64();
    let t_sh = clock();
    let shift = advection::plan_shift(model, q.shifting, dt, &st.work, &weights, &nb.ww, &first);
    cache.last.stats.profile.shifting_s += t_sh.elapsed().as_secs_f64();
    // Advection, shifting.
    let t_a = clock();
    let c_mid = centre(model, t0 + 0.5 * dt);
    let v = advection::advect(model, &snap, &mut st.work, dt, &first, c0, c_mid);
    st.work.v = v;
    if !st.tracer.is_empty() {
        let v = advection::advect(model, &snap, &mut st.tracer, dt, &first_tracer, c0, c_mid);
        st.tracer.v = v;
    }
    cache.last.stats.profile.advection_s += t_a.elapsed().as_secs_f64();
    let c1 = centre(model, t1);
    advection::apply_shift(model, &mut st.work, &shift, c1);
    cache.last.stats.pin_corrections += advection::keep_out_of_pin(model, &mut st.work, c1);
    cache.last.stats.pin_corrections_tracers += advection::keep_out_of_pin(model, &mut st.tracer, c1);
    cache.step_lists = Some(lists);
    place_boundaries(model, st, t1);
    {
        let l = &mut st.wall;
        for i in 0..l.len() {
            l.x[i] = model.periodic.wrap(add(l.x[i], scale(l.v[i], dt)));
        }
    }
    cache.snapshot = Some(snap);
    cache.last.since_solve += 1;
    st.time = t1;
    st.steps += 1;
    // Between solves the field is frozen and the material softens: its dissipation is the
    // solve's with each particle's mu(T) (the heating above), and so is the power the tool
    // supplies to it (for the frozen field, power = dissipation). Torque, force and power are
    // scaled by the same ratio, so that the ledger's work stays consistent with the heat. The
    // step right after a solve too: its heating also falls with mu(T) in the sub-steps where a
    // particle softens (with its loads left at the solve's, V8-qs at dx = 0.8 mm gave heat /
    // (beta work) - 1 = -3.8e-3 instead of -1.8e-3, the same with a solve every step).
    // The layer's heating may rise above the solve's where its wall cools (`wall_layer.rs`);
    // the rest never rises, and there the ratio is clipped at 1 against rounding.
    let mut loads = cache.last.loads;
    if cache.last.loads.heat > 0.0 {
        let r = heat / cache.last.loads.heat;
        let r = if cache.last.wall.is_empty() { r.min(1.0) } else { r };
        loads.power *= r;
        loads.torque *= r;
        loads.force = scale(loads.force, r);
    }
    loads.heat = heat;
    loads.loss = loss;
    Ok(loads)
}
