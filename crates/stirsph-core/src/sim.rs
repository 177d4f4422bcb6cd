//! A simulation: a value holding the case, its derived model and the state; Python may run many.
use serde::{Deserialize, Serialize};

use crate::case::{Case, CaseError, SchemeKind, CELSIUS_TO_KELVIN};
use crate::dt_histogram::DtHistogram;
use crate::ledger::Ledger;
use crate::model::Model;
use crate::particles::ParticleSet;
use crate::state::Loads;
use crate::schemes::timestep::{stable_dt, LIMITS};
use crate::schemes::neighbors::{NeighborCache, SKIN_FRACTION};
use crate::schemes::quasi_static::{self, QsCache, QsCheckpoint, QsStats};
use crate::schemes::summation::Offsets;
use crate::schemes::wcsph_verlet;
use crate::setup::build_sets;
use crate::strain_history::StrainHistory;
use crate::vec2::{norm, V2};

pub use crate::state::State;

/// Step statistics for the summary.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Stats {
    pub limit_counts: [u64; 6],
    /// The distribution of the steps (its size does not grow with the run).
    #[serde(default)]
    pub dt: DtHistogram,
    pub t_max: f64,
    pub mu_min: f64,
    pub warnings: Vec<String>,
    pub profile: wcsph_verlet::Profile,
    /// Counters of the quasi-static scheme (solves, Picard iterations, factorisations).
    #[serde(default)]
    pub quasi_static: Option<QsStats>,
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{0}")]
    Case(#[from] CaseError),
    #[error("unstable at t = {time:.6e} s, step {step}: {diagnosis}")]
    Unstable { time: f64, step: u64, diagnosis: String },
}

/// Everything the rest of a run depends on (`checkpoint.rs` writes and reads it): the case,
/// the state, the ledger, the statistics, the loads of the last step, the schemes' caches
/// (the quasi-static scheme's last solve and solver state; the explicit scheme's summation
/// offsets) and the driver's own record (`driver`: text the core keeps and hands back).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Checkpoint {
    pub case: Case,
    pub state: State,
    pub ledger: Ledger,
    pub stats: Stats,
    pub loads: Loads,
    pub last_dt: f64,
    pub last_limit: usize,
    pub qs: Option<QsCheckpoint>,
    pub summation_offsets: Option<Offsets>,
    pub driver: String,
}

pub struct Simulation {
    pub case: Case,
    pub model: Model,
    pub state: State,
    pub ledger: Ledger,
    pub stats: Stats,
    /// Loads of the last evaluation.
    pub loads: Loads,
    pub last_dt: f64,
    pub last_limit: usize,
    /// Neighbour lists reused between steps (not part of the state: rebuilt after a restore).
    pub neighbors: NeighborCache,
    /// Scheme cache of `quasi-static` (None for `wcsph-verlet`).
    pub qs: Option<QsCache>,
    /// `material.zone_thresholds_C` in K (the material-point histories, `history.rs`).
    pub zone_thresholds_k: Vec<f64>,
    /// What the strain histories record (`strain_history.rs`); None when the scheme does not
    /// compute the strain rate.
    pub strain_history: Option<StrainHistory>,
}

/// The strain histories of a case and its model: recorded where the strain rate is computed (the
/// quasi-static scheme always, the explicit one for strain-rate-dependent laws); Q of Z is the
/// Sheppard-Wright law's, else `material.activation_energy` (0: none).
fn strain_history_of(case: &Case, model: &Model) -> Option<StrainHistory> {
    let known = case.solver.scheme == SchemeKind::QuasiStatic || model.law.needs_strain_rate();
    let q = match &model.law {
        crate::material::ViscosityLaw::SheppardWright(l) => l.q,
        _ => case.material.activation_energy,
    };
    StrainHistory::new(known, Some(q), case.material.stir_strain_rate)
}

impl Simulation {
    /// The workpiece's fields at `points` (`probe.rs`).
    pub fn sample(&self, points: &[V2]) -> Vec<[f64; 5]> {
        crate::probe::sample(&self.model, &self.state, self.qs.is_some(), points)
    }

    pub fn new(case: Case) -> Result<Simulation, RunError> {
        case.validate()?;
        quasi_static::solver::fix_faer_parallelism();
        let model = Model::from_case(&case);
        let sets = build_sets(&case, &model);
        let mut state = State { time: 0.0, steps: 0, work: sets.work, tool: sets.tool, wall: sets.wall, tracer: ParticleSet::default() };
        let (loads, qs) = if case.solver.scheme == SchemeKind::QuasiStatic {
            state.tracer = state.work.clone();
            let mut cache = QsCache::default();
            let l = quasi_static::initialise(&model, &case.solver.quasi_static, &mut state, &mut cache)
                .map_err(|d| RunError::Unstable { time: 0.0, step: 0, diagnosis: d })?;
            (l, Some(cache))
        } else {
            (wcsph_verlet::initialise(&model, &mut state), None)
        };
        crate::history::init(&mut state.work);
        let strain_history = strain_history_of(&case, &model);
        crate::strain_history::init(&mut state.work, strain_history.as_ref());
        let ledger = Ledger::new(&model, &state);
        let mu_min = state.work.mu.iter().cloned().fold(f64::INFINITY, f64::min);
        let stats = Stats { t_max: max_temp(&state.work), mu_min, ..Default::default() };
        let zone_thresholds_k = case.material.zone_thresholds_c.iter().map(|t| t + CELSIUS_TO_KELVIN).collect();
        let mut sim = Simulation { case, model, state, ledger, stats, loads, last_dt: 0.0, last_limit: 0, neighbors: NeighborCache::new(SKIN_FRACTION), qs, zone_thresholds_k, strain_history };
        sim.sync_qs_stats();
        sim.check_regime();
        Ok(sim)
    }

    pub fn from_json(json: &str) -> Result<Simulation, RunError> {
        Simulation::new(Case::from_json(json)?)
    }

    /// The checkpoint of the current state, with the driver's record `driver`.
    pub fn checkpoint(&self, driver: &str) -> Checkpoint {
        let mut stats = self.stats.clone();
        if let Some(c) = &self.qs {
            stats.quasi_static = Some(c.last.stats.clone());
        }
        Checkpoint {
            case: self.case.clone(),
            state: self.state.clone(),
            ledger: self.ledger.clone(),
            stats,
            loads: self.loads,
            last_dt: self.last_dt,
            last_limit: self.last_limit,
            qs: self.qs.as_ref().map(QsCache::checkpoint),
            summation_offsets: self.neighbors.summation_offsets.clone(),
            driver: driver.to_string(),
        }
    }

    /// The simulation of a checkpoint, continuing exactly as the run that wrote it would have:
    /// no solve or other work is redone at the restore (the neighbour lists are rebuilt when
    /// first needed, which changes no result).
    pub fn restore(c: Checkpoint) -> Result<Simulation, RunError> {
        c.case.validate()?;
        quasi_static::solver::fix_faer_parallelism();
        let model = Model::from_case(&c.case);
        let qs = match (c.case.solver.scheme, c.qs) {
            (SchemeKind::QuasiStatic, Some(q)) => Some(QsCache::restore(&model, q).map_err(|d| RunError::Unstable { time: c.state.time, step: c.state.steps, diagnosis: format!("restoring the checkpoint: {d}") })?),
            (SchemeKind::QuasiStatic, None) => return Err(RunError::Case(CaseError { key: "checkpoint".into(), value: "without the quasi-static cache".into(), message: "a checkpoint of a quasi-static run must hold the scheme's cache".into() })),
            _ => None,
        };
        let mut neighbors = NeighborCache::new(SKIN_FRACTION);
        neighbors.summation_offsets = c.summation_offsets;
        let zone_thresholds_k = c.case.material.zone_thresholds_c.iter().map(|t| t + CELSIUS_TO_KELVIN).collect();
        let strain_history = strain_history_of(&c.case, &model);
        Ok(Simulation { case: c.case, model, state: c.state, ledger: c.ledger, stats: c.stats, loads: c.loads, last_dt: c.last_dt, last_limit: c.last_limit, neighbors, qs, zone_thresholds_k, strain_history })
    }

    /// The ordered stages of one step, for `--dry-run`.
    pub fn stages(&self) -> Vec<String> {
        if self.qs.is_some() {
            let q = &self.case.solver.quasi_static;
            return vec![
                format!(
                    "every {} steps{}: neighbour search, Picard loop on mu(T, eps_eq) around the sparse Stokes solve ({}{}), pressure gauge, loads, heating",
                    q.refresh_every,
                    if q.refresh_heating_change > 0.0 { format!(" or when the heating has changed by {} since the solve", q.refresh_heating_change) } else { String::new() },
                    match q.linear_solver {
                        crate::case::LinearSolverKind::LdltBicgstab => "BiCGSTAB preconditioned by faer's LDL^T of the symmetric part, kept between solves; sparse LU fallback",
                        crate::case::LinearSolverKind::Lu => "faer sparse LU, kept as BiCGSTAB preconditioner",
                    },
                    if q.wall_layer == crate::case::WallLayer::Extrapolated && q.viscous_operator == crate::case::ViscousOperator::Central {
                        "; the tool pairs with the viscosity of the wall layer at the extrapolated wall temperature"
                    } else {
                        ""
                    }
                ),
                "time step: min(advection_cfl h / |v|max, advection_angle_max / |omega|, heating_dT_max / max |dT/dt|)".into(),
                format!(
                    "heat: sub-cycled conduction + plastic heating beta 2 mu D:D ({}, falling with mu(T) in each sub-step) + losses",
                    match q.heating_between_solves {
                        crate::case::HeatingBetweenSolves::Carried => "each particle's own of the last solve",
                        crate::case::HeatingBetweenSolves::Sampled => "the last solve's where the particle is",
                    }
                ),
                "advection: midpoint rule in the solved field carried with the pin; particle shifting".into(),
                "move tool particles by the motion program (eq 54); translate walls".into(),
                "energy ledger, loads on the tool, stability checks".into(),
            ];
        }
        let mut s = vec![
            "reorder workpiece in cell order (every 100 steps)".to_string(),
            "time step: min(acoustic, viscous, thermal, force)".into(),
            "drift x (eq 55, XSPH velocity) and predict v, rho, T".into(),
            "move tool particles by the motion program (eq 54); translate walls".into(),
            "neighbour search: cell grid + CSR lists per set pair".into(),
        ];
        if self.model.law.needs_strain_rate() {
            s.push("velocity gradient and equivalent strain rate".into());
        }
        s.extend([
            "viscosity mu(T, eps_eq) (eq 52 / eqs 22-24)".to_string(),
            if self.model.flow && self.model.density_diffusion > 0.0 && self.model.density == crate::case::DensityKind::Continuity {
                "rates: continuity (eq 48) with the delta-SPH density diffusion, momentum (eq 49), energy (eqs 50-51), XSPH".into()
            } else {
                "rates: continuity (eq 48), momentum (eq 49), energy (eqs 50-51), XSPH".into()
            },
            "boundary densities by continuity".into(),
            "correct v, rho, T (eq 55)".into(),
        ]);
        if self.model.flow && self.model.particle_shifting > 0.0 {
            s.push("particle shifting with the Taylor velocity correction".into());
        }
        s.push("energy ledger, loads on the tool, stability checks".into());
        s
    }

    /// Advances to `t_target` (landing on it exactly) or until `max_wall_s` of wall time; returns
    /// true when the target was reached. On instability the state is restored to the last good
    /// one (before the step that failed) and the diagnosis returned.
    ///
    /// The steps do not depend on where a call stops: each step's size is a function of the
    /// state and the target alone, and the checks and warnings are made after every step, so
    /// `max_wall_s` (the driver's way to stay responsive) changes no result.
    pub fn advance(&mut self, t_target: f64, max_wall_s: f64) -> Result<bool, RunError> {
        let start = std::time::Instant::now();
        while self.state.time < t_target * (1.0 - 1e-12) {
            let snapshot = (self.state.clone(), self.ledger.clone(), self.stats.clone(), self.loads);
            if self.state.steps >= self.case.solver.max_steps {
                return self.fail(snapshot, format!("solver.max_steps = {} reached before t = {t_target} s", self.case.solver.max_steps));
            }
            if let Some(cache) = self.qs.as_mut() {
                if let Err(d) = quasi_static::prepare(&self.model, &self.case.solver.quasi_static, &mut self.state, cache) {
                    return self.fail(snapshot, format!("velocity solve failed: {d}"));
                }
            }
            let (mut dt, limit) = match &self.qs {
                Some(cache) => quasi_static::time_step(&self.model, &self.case.solver.quasi_static, cache),
                None => stable_dt(&self.model, &self.state.work),
            };
            let remaining = t_target - self.state.time;
            if dt.is_infinite() && self.qs.is_some() {
                dt = remaining;
            }
            if !(dt.is_finite() && dt > 0.0) {
                return self.fail(snapshot, format!("time step {dt} s from the {} limit", LIMITS[limit]));
            }
            if dt >= remaining {
                dt = remaining;
            } else if dt > 0.5 * remaining {
                dt = 0.5 * remaining; // two balanced steps instead of a tiny last one
            }
            let before = self.loads;
            let after = match self.qs.as_mut() {
                Some(cache) => match quasi_static::step(&self.model, &self.case.solver.quasi_static, &mut self.state, cache, dt) {
                    Ok(l) => l,
                    Err(d) => return self.fail(snapshot, format!("velocity solve failed: {d}")),
                },
                None => wcsph_verlet::step(&self.model, &mut self.state, dt, &mut self.stats.profile, &mut self.neighbors),
            };
            // The quasi-static step applies its heat and loss rates as constants over the step.
            let before = if self.qs.is_some() { after } else { before };
            if let Some(diag) = self.diagnose() {
                return self.fail(snapshot, diag);
            }
            self.ledger.record(&self.model, &self.state, &before, &after, dt);
            self.loads = after;
            self.last_dt = dt;
            self.last_limit = limit;
            self.stats.limit_counts[limit] += 1;
            self.stats.dt.add(dt);
            crate::history::record(&mut self.state.work, &self.zone_thresholds_k, dt);
            if let Some(h) = &self.strain_history {
                crate::strain_history::record(&mut self.state.work, h, dt);
            }
            self.stats.t_max = self.stats.t_max.max(max_temp(&self.state.work));
            let mu_min = self.state.work.mu.iter().cloned().fold(f64::INFINITY, f64::min);
            self.stats.mu_min = self.stats.mu_min.min(mu_min);
            self.check_regime();
            self.sync_qs_warnings();
            if start.elapsed().as_secs_f64() > max_wall_s {
                break;
            }
        }
        self.check_regime();
        self.sync_qs_stats();
        Ok(self.state.time >= t_target * (1.0 - 1e-12))
    }

    fn fail(&mut self, snap: (State, Ledger, Stats, Loads), diagnosis: String) -> Result<bool, RunError> {
        let (time, step) = (self.state.time, self.state.steps);
        self.state = snap.0;
        self.neighbors.invalidate();
        self.ledger = snap.1;
        self.stats = snap.2;
        self.loads = snap.3;
        if let Some(c) = self.qs.as_mut() {
            c.snapshot = None; // the next step re-solves at the restored state
        }
        Err(RunError::Unstable { time, step, diagnosis })
    }

    fn sync_qs_stats(&mut self) {
        if let Some(c) = &self.qs {
            self.stats.quasi_static = Some(c.last.stats.clone());
        }
        self.sync_qs_warnings();
    }

    /// The Picard warning, with the count of unconverged solves so far (kept current after
    /// every step, so its text does not depend on where `advance` calls end).
    fn sync_qs_warnings(&mut self) {
        if let Some(c) = &self.qs {
            if c.last.stats.picard_unconverged > 0 {
                self.set_warning("Picard", format!("Picard iteration stopped unconverged in {} solves (solver.quasi_static.picard_max)", c.last.stats.picard_unconverged));
            }
        }
    }

    /// A diagnosis when the state is no longer physical: NaN, escaped particles, density blown up.
    pub(crate) fn diagnose(&self) -> Option<String> {
        let w = &self.state.work;
        let rho0 = self.model.work_thermal.density;
        let [lo, hi] = self.model.bounds;
        for i in 0..w.len() {
            let x = w.x[i];
            let finite = x[0].is_finite() && x[1].is_finite() && w.v[i][0].is_finite() && w.v[i][1].is_finite() && w.rho[i].is_finite() && w.temp[i].is_finite();
            if !finite {
                return Some(format!("particle id {} has a non-finite state (x = {:?}, v = {:?}, rho = {}, T = {} K)", w.id[i], x, w.v[i], w.rho[i], w.temp[i]));
            }
            if x[0] < lo[0] || x[0] > hi[0] || x[1] < lo[1] || x[1] > hi[1] {
                return Some(format!("particle id {} escaped the domain to x = {:?} m (|v| = {:.3e} m/s); the binding time-step limit was {}", w.id[i], x, norm(w.v[i]), LIMITS[self.last_limit]));
            }
            let ratio = if self.model.second.is_some() { w.rho[i] / self.model.thermal_at(w.x0[i]).density } else { w.rho[i] / rho0 };
            if !(0.5..=2.0).contains(&ratio) {
                return Some(format!("particle id {} at x = {:?} m has rho/rho0 = {ratio:.3} (allowed 0.5..2): raise the sound speed (solver.density_variation) or lower the time step", w.id[i], x));
            }
        }
        None
    }

    /// Keeps one warning per kind, with the worst value of the run so far: when the scaled flow
    /// leaves the quasi-static regime, when the Mach number is high, when T exceeds melting.
    fn check_regime(&mut self) {
        let re = self.reynolds_max();
        let warn_re = self.case.solver.warn_reynolds;
        if re > warn_re {
            self.set_warning("scaled Reynolds", format!("scaled Reynolds number {re:.3e} (s rho U L / mu_min) exceeds solver.warn_reynolds = {warn_re}: inertia is no longer negligible (lower solver.inertia_scaling)"));
        }
        let mach = self.model.mach();
        if self.qs.is_none() && mach > self.case.solver.warn_mach {
            self.set_warning("Mach", format!("Mach number {mach:.3} exceeds solver.warn_mach = {}", self.case.solver.warn_mach));
        }
        let tmax_c = self.stats.t_max - CELSIUS_TO_KELVIN;
        if self.stats.t_max > self.model.t_melt {
            self.set_warning("T_max", format!("T_max = {tmax_c:.1} C exceeds the melting temperature material.T_melt_C = {} C", self.case.material.t_melt_c));
        }
    }

    fn set_warning(&mut self, prefix: &str, message: String) {
        match self.stats.warnings.iter_mut().find(|w| w.starts_with(prefix)) {
            Some(w) => *w = message,
            None => self.stats.warnings.push(message),
        }
    }

    /// Largest scaled Reynolds number of the run so far, s rho U L / mu_min.
    /// 0 for the quasi-static scheme, which has no inertia.
    pub fn reynolds_max(&self) -> f64 {
        if self.qs.is_some() {
            return 0.0;
        }
        self.model.reynolds(self.stats.mu_min.min(self.model.mu_ref))
    }

    /// Gauge pressure c^2 (rho - rho0) of the workpiece (Pa).
    pub fn gauge_pressure(&self, set: &ParticleSet) -> Vec<f64> {
        if self.qs.is_some() {
            return set.p.clone();
        }
        set.rho.iter().map(|&r| self.model.eos.gauge(r)).collect()
    }
}

pub fn max_temp(s: &ParticleSet) -> f64 {
    s.temp.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
}
