//! Thin PyO3 bindings of stirsph-core: `stirsph._core.Simulation` (docs/interfaces.md).
//! No physics here: every method converts arguments, calls the core and converts results.
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use stirsph_core::case::CELSIUS_TO_KELVIN;
use stirsph_core::particles::ParticleSet;
use stirsph_core::probe::FIELDS;
use stirsph_core::schemes::timestep::LIMITS;
use stirsph_core::checkpoint;
use stirsph_core::schemes::quasi_static::assembly::System;
use stirsph_core::schemes::quasi_static::solver::LinearSolver;
use stirsph_core::schemes::quasi_static::{step_cost, system_export};
use stirsph_core::sim::{RunError, Simulation as CoreSim};

pyo3::create_exception!(_core, UnstableError, PyRuntimeError, "The run became unstable; the message is the diagnosis.");
pyo3::create_exception!(_core, CheckpointError, PyValueError, "A checkpoint this build cannot read exactly (another format version, not a checkpoint, damaged).");

fn to_py_err(e: RunError) -> PyErr {
    match e {
        RunError::Case(c) => PyValueError::new_err(c.to_string()),
        u @ RunError::Unstable { .. } => UnstableError::new_err(u.to_string()),
    }
}

fn vec2_array<'py>(py: Python<'py>, v: &[[f64; 2]]) -> Bound<'py, PyAny> {
    let flat: Vec<f64> = v.iter().flat_map(|p| [p[0], p[1]]).collect();
    Array2::from_shape_vec((v.len(), 2), flat).expect("shape").into_pyarray(py).into_any()
}

/// A serde_json value as plain Python objects (dict, list, float, int, str, bool, None).
/// A benchmark's record: counts and times (or fractions) by name.
fn timing_dict<'py>(py: Python<'py>, counts: &[(&str, usize)], values: &[(&str, f64)]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in counts {
        d.set_item(k, v)?;
    }
    for (k, v) in values {
        d.set_item(k, v)?;
    }
    Ok(d)
}

fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::IntoPyObjectExt;
    Ok(match v {
        serde_json::Value::Null => py.None().into_bound(py),
        serde_json::Value::Bool(b) => b.into_bound_py_any(py)?,
        serde_json::Value::Number(n) => match n.as_i64() {
            Some(i) => i.into_bound_py_any(py)?,
            None => n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)?,
        },
        serde_json::Value::String(s) => s.into_bound_py_any(py)?,
        serde_json::Value::Array(a) => {
            let items: PyResult<Vec<_>> = a.iter().map(|x| json_to_py(py, x)).collect();
            pyo3::types::PyList::new(py, items?)?.into_any()
        }
        serde_json::Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

#[pyclass(module = "stirsph._core", unsendable)]
struct Simulation {
    inner: CoreSim,
}

#[pymethods]
impl Simulation {
    #[new]
    fn new(case_json: &str) -> PyResult<Self> {
        CoreSim::from_json(case_json).map(|inner| Simulation { inner }).map_err(to_py_err)
    }

    #[getter]
    fn time(&self) -> f64 {
        self.inner.state.time
    }

    #[getter]
    fn steps(&self) -> u64 {
        self.inner.state.steps
    }

    #[pyo3(signature = (t_target, max_wall_s = f64::INFINITY))]
    fn advance(&mut self, py: Python<'_>, t_target: f64, max_wall_s: f64) -> PyResult<bool> {
        let sim = &mut self.inner;
        py.detach(|| sim.advance(t_target, max_wall_s)).map_err(to_py_err)
    }

    /// Sets the Verlet skin of the neighbour-list cache (fraction of the support; 0 rebuilds the
    /// lists every step). For benchmarks: results do not depend on it.
    fn set_neighbor_skin(&mut self, fraction: f64) {
        self.inner.neighbors = stirsph_core::schemes::neighbors::NeighborCache::new(fraction);
    }

    fn stages(&self) -> Vec<String> {
        self.inner.stages()
    }

    fn fields<'py>(&self, py: Python<'py>, set: &str) -> PyResult<Bound<'py, PyDict>> {
        let st = &self.inner.state;
        // The explicit scheme's particles are their own tracers: its tracer set is empty. The
        // quasi-static scheme shifts its particles, so passive tracers carry the mixing picture.
        let s: &ParticleSet = match set {
            "workpiece" => &st.work,
            "tool" => &st.tool,
            "wall" => &st.wall,
            "tracer" => &st.tracer,
            other => return Err(PyValueError::new_err(format!("unknown particle set {other:?}; allowed: workpiece, tool, wall, tracer"))),
        };
        let d = PyDict::new(py);
        d.set_item("id", PyArray1::from_slice(py, &s.id))?;
        d.set_item("x", vec2_array(py, &s.x))?;
        d.set_item("x0", vec2_array(py, &s.x0))?;
        d.set_item("v", vec2_array(py, &s.v))?;
        d.set_item("rho", PyArray1::from_slice(py, &s.rho))?;
        d.set_item("p", PyArray1::from_vec(py, self.inner.gauge_pressure(s)))?;
        d.set_item("T_C", PyArray1::from_vec(py, s.temp.iter().map(|t| t - CELSIUS_TO_KELVIN).collect()))?;
        d.set_item("mu", PyArray1::from_slice(py, &s.mu))?;
        d.set_item("mass", PyArray1::from_slice(py, &s.mass))?;
        d.set_item("side", PyArray1::from_slice(py, &s.side))?;
        d.set_item("strain_rate", PyArray1::from_slice(py, &s.strain_rate))?;
        // The material-point histories (`history.rs`), kept for the workpiece.
        if set == "workpiece" && s.t_peak.len() == s.len() && s.time_above.len() == s.len() {
            d.set_item("T_peak_C", PyArray1::from_vec(py, s.t_peak.iter().map(|t| t - CELSIUS_TO_KELVIN).collect()))?;
            for (k, t) in self.inner.case.material.zone_thresholds_c.iter().enumerate() {
                d.set_item(format!("time_above_{t}C_s"), PyArray1::from_vec(py, s.time_above.iter().map(|a| a[k]).collect()))?;
            }
        }
        // The strain histories (`strain_history.rs`), where the scheme computes the strain rate;
        // Z only where an activation energy is known, as log10 (NaN: Z = 0, i.e. not deformed,
        // or for Z_end not stirred), and the grain size (um) of the stirred points where the
        // material has a grain-size fit (`grain_size.rs`; NaN elsewhere).
        let n = s.len();
        if let (Some(h), "workpiece") = (&self.inner.strain_history, set) {
            if [s.plastic_strain.len(), s.strain_rate_peak.len(), s.z_peak.len(), s.z_end.len()].iter().all(|&l| l == n) {
                d.set_item("plastic_strain", PyArray1::from_slice(py, &s.plastic_strain))?;
                d.set_item("strain_rate_peak_1_s", PyArray1::from_slice(py, &s.strain_rate_peak))?;
                if h.q.is_some() {
                    let log10 = |z: &f64| if *z > 0.0 { z.log10() } else { f64::NAN };
                    d.set_item("log10_Z_peak", PyArray1::from_vec(py, s.z_peak.iter().map(log10).collect()))?;
                    d.set_item("log10_Z_end", PyArray1::from_vec(py, s.z_end.iter().map(log10).collect()))?;
                    let g = &self.inner.case.material.grain_size;
                    if g.law != stirsph_core::grain_size::GrainSizeLaw::None {
                        let um = |z: &f64| g.diameter_m(*z).map_or(f64::NAN, |d| d * 1e6);
                        d.set_item("grain_size_um", PyArray1::from_vec(py, s.z_end.iter().map(um).collect()))?;
                    }
                }
            }
        }
        Ok(d)
    }

    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner;
        let l = &s.loads;
        let g = &s.ledger;
        let d = PyDict::new(py);
        d.set_item("t_s", s.state.time)?;
        d.set_item("T_max_C", stirsph_core::sim::max_temp(&s.state.work) - CELSIUS_TO_KELVIN)?;
        d.set_item("heat_W_per_m", l.heat)?;
        d.set_item("loss_W_per_m", l.loss)?;
        d.set_item("stored_J_per_m", g.stored_j - g.stored0_j)?;
        d.set_item("torque_N_m_per_m", l.torque)?;
        d.set_item("force_x_N_per_m", l.force[0])?;
        d.set_item("force_y_N_per_m", l.force[1])?;
        d.set_item("power_W_per_m", l.power)?;
        d.set_item("kinetic_J_per_m", g.kinetic_j)?;
        d.set_item("elastic_J_per_m", g.elastic_j)?;
        d.set_item("heat_J_per_m", g.heat_j)?;
        d.set_item("loss_J_per_m", g.loss_j)?;
        d.set_item("work_J_per_m", g.work_j)?;
        d.set_item("torque_integral_N_m_s_per_m", g.torque_int)?;
        d.set_item("force_x_integral_N_s_per_m", g.force_int[0])?;
        d.set_item("force_y_integral_N_s_per_m", g.force_int[1])?;
        d.set_item("energy_mismatch", g.mismatch())?;
        if let Some(qs) = &s.qs {
            // The pressure forces' part of the energy balance at the last velocity solve
            // (`schemes/quasi_static/pressure_work.rs`).
            let w = &qs.last.stats.last.pressure_work;
            d.set_item("pressure_power_W_per_m", w.pressure_power)?;
            d.set_item("stabilisation_power_W_per_m", w.stabilisation_power)?;
            d.set_item("stabilisation_near_tool_W_per_m", w.stabilisation_power_near_tool)?;
        }
        // The loads of the last solved field, unscaled (between velocity solves the rows' loads
        // are the last solve's scaled by the heating, `schemes/quasi_static/mod.rs`); the
        // explicit scheme's loads are solved at every step.
        let (t_solve, solved) = match &s.qs {
            Some(qs) => (qs.last.time, qs.last.loads),
            None => (s.state.time, s.loads),
        };
        d.set_item("solve_t_s", t_solve)?;
        d.set_item("solve_torque_N_m_per_m", solved.torque)?;
        d.set_item("solve_power_W_per_m", solved.power)?;
        d.set_item("solve_force_x_N_per_m", solved.force[0])?;
        d.set_item("solve_force_y_N_per_m", solved.force[1])?;
        d.set_item("dt_s", s.last_dt)?;
        d.set_item("dt_limit", LIMITS[s.last_limit])?;
        Ok(d)
    }

    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner;
        let st = &s.stats;
        let d = PyDict::new(py);
        d.set_item("particles", s.state.work.len())?;
        d.set_item("tool_particles", s.state.tool.len())?;
        d.set_item("wall_particles", s.state.wall.len())?;
        d.set_item("steps", s.state.steps)?;
        let (mut best, mut k) = (0u64, 0usize);
        let counts = PyDict::new(py);
        for (i, name) in LIMITS.iter().enumerate() {
            counts.set_item(*name, st.limit_counts[i])?;
            if st.limit_counts[i] > best {
                best = st.limit_counts[i];
                k = i;
            }
        }
        d.set_item("dt_limit", LIMITS[k])?;
        d.set_item("dt_limit_counts", counts)?;
        // The median to within 0.58% (`dt_histogram.rs`), the extremes exact.
        d.set_item("dt_median_s", st.dt.median())?;
        d.set_item("dt_min_s", st.dt.min.unwrap_or(0.0))?;
        d.set_item("dt_max_s", st.dt.max.unwrap_or(0.0))?;
        d.set_item("inertia_scaling", s.model.s)?;
        d.set_item("Re_scaled", s.reynolds_max())?;
        d.set_item("Re_scaled_at_T0", if s.qs.is_some() { 0.0 } else { s.model.reynolds(s.model.mu_ref) })?;
        d.set_item("Mach", s.model.mach())?;
        d.set_item("sound_speed_m_s", s.model.eos.c2.sqrt())?;
        d.set_item("wave_speed_m_s", s.model.c_eff)?;
        d.set_item("u_ref_m_s", s.model.u_ref)?;
        d.set_item("l_ref_m", s.model.l_ref)?;
        d.set_item("mu_ref_Pa_s", s.model.mu_ref)?;
        d.set_item("mu_min_Pa_s", st.mu_min)?;
        d.set_item("h_m", s.model.h)?;
        d.set_item("T_max_C", st.t_max - CELSIUS_TO_KELVIN)?;
        d.set_item("energy_mismatch", s.ledger.mismatch())?;
        d.set_item("warnings", st.warnings.clone())?;
        // What the strain histories record (`strain_history.rs`).
        let h = PyDict::new(py);
        h.set_item("recorded", s.strain_history.is_some())?;
        h.set_item("Q_J_per_mol", s.strain_history.and_then(|x| x.q))?;
        h.set_item("stir_strain_rate_1_s", s.case.material.stir_strain_rate)?;
        d.set_item("strain_history", h)?;
        if let Some(q) = &st.quasi_static {
            let value = serde_json::to_value(q).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
            d.set_item("quasi_static", json_to_py(py, &value)?)?;
        }
        let prof = PyDict::new(py);
        let p = &st.profile;
        for (k, v) in [("reorder", p.reorder_s), ("integrate", p.integrate_s), ("neighbors", p.neighbors_s), ("viscosity", p.viscosity_s), ("rates", p.rates_s)] {
            prof.set_item(k, v)?;
        }
        d.set_item("profile_s", prof)?;
        Ok(d)
    }

    fn sample<'py>(&self, py: Python<'py>, points: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyDict>> {
        let a = points.as_array();
        if a.ncols() != 2 {
            return Err(PyValueError::new_err("points must have shape (n, 2)"));
        }
        let pts: Vec<[f64; 2]> = a.rows().into_iter().map(|r| [r[0], r[1]]).collect();
        let inner = &self.inner;
        let vals = py.detach(|| inner.sample(&pts));
        let d = PyDict::new(py);
        for (i, name) in FIELDS.iter().enumerate() {
            d.set_item(*name, PyArray1::from_vec(py, vals.iter().map(|v| v[i]).collect()))?;
        }
        Ok(d)
    }

    /// The quasi-static system at the current state with the viscosity of the last solve (the
    /// system the next solve starts from), for `bench/scaling.py`.
    fn flow_system(&self, py: Python<'_>) -> PyResult<FlowSystem> {
        let s = &self.inner;
        let sys = py.detach(|| system_export::system_of_state(&s.model, &s.case.solver.quasi_static, &s.state, &s.state.work.mu));
        Ok(FlowSystem { sys, x: s.state.work.x.clone(), mu: s.state.work.mu.clone(), tolerance: s.case.solver.quasi_static.linear_tolerance })
    }

    /// The parts of a quasi-static step outside the solves, timed apart on the current state
    /// (`schemes/quasi_static/step_cost.rs`, for `bench/step_cost.py`): a dict of `particles`,
    /// `pairs`, `support_pairs` and the medians over `reps` calls (s) of `lists_s`,
    /// `pair_weights_s`, `heat_substep_s` and `gather_s`, and the heat's sub-step limit
    /// `heat_dt_limit_s` with the conduction's Gershgorin stability bound `heat_dt_gershgorin_s`.
    #[pyo3(signature = (reps = 30))]
    fn step_cost<'py>(&self, py: Python<'py>, reps: usize) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner;
        let c = py.detach(|| step_cost::step_cost(&s.model, &s.state, reps));
        let counts = [("particles", c.particles), ("pairs", c.pairs), ("support_pairs", c.support_pairs)];
        timing_dict(py, &counts, &[("lists_s", c.lists_s), ("pair_weights_s", c.pair_weights_s), ("heat_substep_s", c.heat_substep_s), ("gather_s", c.gather_s), ("heat_dt_limit_s", c.heat_dt_limit_s), ("heat_dt_gershgorin_s", c.heat_dt_gershgorin_s)])
    }

    /// The checkpoint file's bytes (`checkpoint.rs`), holding `driver` (the driver's record,
    /// handed back by `restore`).
    #[pyo3(signature = (driver = ""))]
    fn checkpoint<'py>(&self, py: Python<'py>, driver: &str) -> PyResult<Bound<'py, PyBytes>> {
        let bytes = checkpoint::encode(&self.inner.checkpoint(driver));
        Ok(PyBytes::new(py, &bytes))
    }

    /// (simulation, driver record, build that wrote it) of a checkpoint file's bytes;
    /// CheckpointError for bytes this build cannot read exactly.
    #[staticmethod]
    fn restore(data: &[u8]) -> PyResult<(Self, String, String)> {
        let (c, header) = checkpoint::decode(data).map_err(|e| CheckpointError::new_err(e.to_string()))?;
        let driver = c.driver.clone();
        let sim = CoreSim::restore(c).map_err(to_py_err)?;
        Ok((Simulation { inner: sim }, driver, header.build))
    }
}

/// The quasi-static system of one state (`schemes/quasi_static/system_export.rs`), for
/// benchmarks of the linear solve (`bench/scaling.py`); not on the path of a run.
#[pyclass(module = "stirsph._core", unsendable)]
struct FlowSystem {
    sys: System,
    x: Vec<[f64; 2]>,
    mu: Vec<f64>,
    tolerance: f64,
}

#[pymethods]
impl FlowSystem {
    /// Number of unknowns (v_x, v_y, q per workpiece particle).
    #[getter]
    fn n(&self) -> usize {
        self.sys.n
    }

    /// The system as arrays: `indptr`, `indices`, `data` (scalar CSR, unknown 3a + i), `rhs`,
    /// `scale` (r_a of `assembly.rs`, per particle), `x` (positions, m), `mu` (Pa s).
    fn arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (ip, ix, v) = system_export::csr_of(&self.sys);
        let d = PyDict::new(py);
        d.set_item("indptr", PyArray1::from_vec(py, ip))?;
        d.set_item("indices", PyArray1::from_vec(py, ix))?;
        d.set_item("data", PyArray1::from_vec(py, v))?;
        d.set_item("rhs", PyArray1::from_vec(py, self.sys.rhs.clone()))?;
        d.set_item("scale", PyArray1::from_vec(py, self.sys.scale.clone()))?;
        d.set_item("x", vec2_array(py, &self.x))?;
        d.set_item("mu", PyArray1::from_vec(py, self.mu.clone()))?;
        Ok(d)
    }

    /// The parts of one BiCGSTAB iteration timed apart (`system_export::iteration_cost`): a dict
    /// of `nnz_l`, `blocks`, and the medians over `reps` calls (s) of `precond_s` (one LDL^T
    /// application), `matvec_s` (one product with A) and `stream_s` (one streaming pass over the
    /// factor's values), `top_fraction` (the factor's share that the sweeps take alone) and
    /// `span_fraction` (its share on the sweeps' critical path).
    #[pyo3(signature = (reps = 50))]
    fn iteration_cost<'py>(&self, py: Python<'py>, reps: usize) -> PyResult<Bound<'py, PyDict>> {
        let sys = &self.sys;
        let c = py.detach(|| system_export::iteration_cost(sys, reps)).map_err(PyRuntimeError::new_err)?;
        let times = [("precond_s", c.precond_s), ("matvec_s", c.matvec_s), ("stream_s", c.stream_s), ("top_fraction", c.top_fraction), ("span_fraction", c.span_fraction)];
        timing_dict(py, &[("nnz_l", c.nnz_l), ("blocks", c.blocks)], &times)
    }

    /// Solves the system once with the production solver, fresh (no kept factorisation, from
    /// x = 0), by `method` ("ldlt-bicgstab" or "lu"): a dict of the wall time (s), the true
    /// relative residual, the solution and the solver's counters.
    #[pyo3(signature = (method = "ldlt-bicgstab"))]
    fn solve<'py>(&self, py: Python<'py>, method: &str) -> PyResult<Bound<'py, PyDict>> {
        let kind = serde_json::from_value(serde_json::Value::String(method.into()))
            .map_err(|_| PyValueError::new_err(format!("method = {method:?}: allowed \"ldlt-bicgstab\" or \"lu\"")))?;
        let mut lin = LinearSolver::default();
        lin.tolerance = Some(self.tolerance);
        let sys = &self.sys;
        let (res, wall) = py.detach(|| {
            let t = std::time::Instant::now();
            let r = lin.solve(sys, kind, false);
            (r, t.elapsed().as_secs_f64())
        });
        let (x, rel) = res.map_err(PyRuntimeError::new_err)?;
        let d = PyDict::new(py);
        d.set_item("wall_s", wall)?;
        d.set_item("residual", rel)?;
        d.set_item("x", PyArray1::from_vec(py, x))?;
        d.set_item("krylov_iterations", lin.krylov_iterations)?;
        d.set_item("ldlt_factorisations", lin.ldlt_factorisations)?;
        d.set_item("lu_factorisations", lin.factorisations)?;
        d.set_item("lu_fallbacks", lin.lu_fallbacks)?;
        Ok(d)
    }
}

/// The quasi-static system of a case (JSON) at t = 0, unsolved: mu from the law at the initial
/// state, or `mu` (Pa s, one per workpiece particle in the lattice's order;
/// `system_export::system_of_case`).
#[pyfunction]
#[pyo3(signature = (case_json, mu = None))]
fn flow_system_of_case(py: Python<'_>, case_json: &str, mu: Option<Vec<f64>>) -> PyResult<FlowSystem> {
    let case = stirsph_core::case::Case::from_json(case_json).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let tolerance = case.solver.quasi_static.linear_tolerance;
    let (sys, st) = py.detach(|| system_export::system_of_case(&case, mu.as_deref())).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(FlowSystem { sys, x: st.work.x.clone(), mu: st.work.mu.clone(), tolerance })
}

/// The number of threads the core runs on (RAYON_NUM_THREADS, else the machine's cores).
#[pyfunction]
fn threads() -> usize {
    stirsph_core::thread_count()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Simulation>()?;
    m.add("UnstableError", m.py().get_type::<UnstableError>())?;
    m.add("CheckpointError", m.py().get_type::<CheckpointError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("BUILD", checkpoint::build_id())?;
    m.add("CHECKPOINT_FORMAT", checkpoint::FORMAT_VERSION)?;
    m.add_function(wrap_pyfunction!(threads, m)?)?;
    m.add_class::<FlowSystem>()?;
    m.add_function(wrap_pyfunction!(flow_system_of_case, m)?)?;
    Ok(())
}
