//! The quasi-static system (`assembly.rs`) of a state, taken apart from the run: what
//! `bench/scaling.py` times with the production solver and hands, as a scalar sparse matrix, to
//! other solvers (issue #19). Nothing here is on the path of a run.
//!
//! * `system_of_state`: the system at the current state with a given viscosity (a run's last
//!   converged mu: the system its next solve starts from);
//! * `system_of_case`: the system of a case at t = 0 without solving anything, mu from the law at
//!   the initial temperature and strain rate. For a law that depends on position only
//!   (`radial-power`) that is the system of the first solve; it lets a benchmark build systems
//!   whose direct factorisation would not fit in memory. A viscosity may be given instead (one per
//!   workpiece particle, in the order of the case's lattice): a benchmark carries a run's
//!   viscosity field to a finer lattice with it.
//! * `iteration_cost`: the parts of one BiCGSTAB iteration of the production solve timed apart
//!   (the LDL^T application, the product with A, and a plain pass over the factor as the memory
//!   floor of a sweep), for `bench/iteration_cost.py`.
use super::assembly::{assemble, System};
use super::geometry::{build_ops, Boundaries};
use super::place_boundaries;
use crate::case::{Case, QuasiStatic};
use crate::model::Model;
use crate::particles::ParticleSet;
use crate::schemes::neighbors;
use crate::setup::build_sets;
use crate::sim::RunError;
use crate::state::State;
use crate::vec2::scale;

/// The system of the state `st` with the viscosities `mu` (one per workpiece particle).
pub fn system_of_state(model: &Model, q: &QuasiStatic, st: &State, mu: &[f64]) -> System {
    assert_eq!(mu.len(), st.work.len(), "system_of_state: one viscosity per workpiece particle");
    let time = st.time;
    let nb = neighbors::build(model, &st.work, &st.tool, &st.wall, false);
    let pin = model.pin.map(|p| (p.motion.centre(time), p.radius, p.motion.velocity, p.motion.omega));
    let bd = Boundaries { tool: &st.tool, wall: &st.wall, pin, walls: model.walls };
    let ops = build_ops(model, time, &st.work, &bd, &nb, mu, q.viscous_operator, q.wall_layer);
    let body: Vec<_> = (0..st.work.len()).map(|a| scale(model.body_force, st.work.rho[a])).collect();
    assemble(&ops, model.h, q.pressure_stabilisation, q.viscous_operator, &body)
}

/// The system of `case` at t = 0, unsolved, with the viscosity `mu` (None: the law's at the
/// initial state; see the module doc); the state it was built from is returned with it.
pub fn system_of_case(case: &Case, mu: Option<&[f64]>) -> Result<(System, State), RunError> {
    case.validate()?;
    // As `Simulation::new`: faer's task count fixed, so that a solve of this system repeats on any
    // thread count.
    super::solver::fix_faer_parallelism();
    let model = Model::from_case(case);
    let sets = build_sets(case, &model);
    let mut st = State { time: 0.0, steps: 0, work: sets.work, tool: sets.tool, wall: sets.wall, tracer: ParticleSet::default() };
    place_boundaries(&model, &mut st, 0.0);
    let w = &st.work;
    let mu: Vec<f64> = match mu {
        Some(m) if m.len() == w.len() => m.to_vec(),
        Some(m) => {
            let d = format!("{} viscosities for {} workpiece particles", m.len(), w.len());
            return Err(RunError::Unstable { time: 0.0, step: 0, diagnosis: format!("system_of_case: {d}") });
        }
        None => (0..w.len()).map(|a| model.law.mu_at(w.temp[a], w.strain_rate[a], w.x[a])).collect(),
    };
    let sys = system_of_state(&model, &case.solver.quasi_static, &st, &mu);
    st.work.mu = mu;
    Ok((sys, st))
}

/// What one BiCGSTAB iteration of the production solve reads, timed apart (`bench/iteration_cost.py`):
/// an application of the LDL^T preconditioner (two triangular sweeps over the factor, `linear_ops.rs`),
/// a product with A, and, as the memory floor of a sweep, one streaming pass over the factor's
/// values (a sum with eight accumulators). Medians over `reps` calls, in seconds; `nnz_l` values
/// in the factor, `blocks` 3 x 3 blocks in A.
#[derive(Clone, Debug)]
pub struct IterationCost {
    pub nnz_l: usize,
    pub blocks: usize,
    pub precond_s: f64,
    pub matvec_s: f64,
    pub stream_s: f64,
    /// Fraction of the factor's values that the sweeps take alone, outside the subtrees they
    /// sweep at once (`ldlt_sweeps.rs`; 1 when they run serially).
    pub top_fraction: f64,
    /// Fraction of the factor's values on the sweeps' critical path (each level's heaviest task
    /// and the top; 1 when they run serially).
    pub span_fraction: f64,
}

/// Times the parts of an iteration on `sys` (a fresh LDL^T of its S, as the solver builds it).
pub fn iteration_cost(sys: &System, reps: usize) -> Result<IterationCost, String> {
    use super::linear_ops::{build_s, transpose_positions, BlockOp, LdltFactor};
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::matrix_free::LinOp;
    let tpos = transpose_positions(sys).ok_or("the block pattern is not symmetric")?;
    let r: Vec<f64> = (0..sys.n).map(|i| sys.scale[i / 3]).collect();
    let mut f = LdltFactor::analyse(sys.ptr.clone(), sys.cols.clone(), build_s(sys, &tpos, None), r)?;
    f.factorise()?;
    let n = sys.n;
    let par = faer::get_global_parallelism();
    let p = f.precond();
    let mut mem = MemBuffer::new(p.apply_scratch(1, par));
    let x = faer::Mat::from_fn(n, 1, |i, _| 1.0 + ((i * 7919) % 1000) as f64 * 1e-3);
    let mut out = faer::Mat::zeros(n, 1);
    let xs: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
    let mut y = vec![0.0; n];
    let op = BlockOp::new(sys);
    let median = |mut t: Vec<f64>| {
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    };
    let time = |g: &mut dyn FnMut()| {
        let t = std::time::Instant::now();
        g();
        t.elapsed().as_secs_f64()
    };
    let reps = reps.max(1);
    let precond_s = median((0..reps).map(|_| time(&mut || p.apply(out.as_mut(), x.as_ref(), par, MemStack::new(&mut mem)))).collect());
    let matvec_s = median((0..reps).map(|_| time(&mut || op.mul(&xs, &mut y))).collect());
    let mut acc = 0.0;
    let stream_s = median(
        (0..reps)
            .map(|_| {
                time(&mut || {
                    let mut a8 = [0.0f64; 8];
                    for c in f.values.chunks_exact(8) {
                        for k in 0..8 {
                            a8[k] += c[k];
                        }
                    }
                    acc += a8.iter().sum::<f64>();
                })
            })
            .collect(),
    );
    std::hint::black_box(acc);
    let top_fraction = f.plan.as_ref().map_or(1.0, |p| p.top_fraction);
    let span_fraction = f.plan.as_ref().map_or(1.0, |p| p.span_fraction);
    Ok(IterationCost { nnz_l: f.values.len(), blocks: sys.blocks.len(), precond_s, matvec_s, stream_s, top_fraction, span_fraction })
}

/// The system as a scalar CSR matrix (row pointers, column indices, values), unknown 3a + i
/// (i = v_x, v_y, q of particle a), blocks' zero entries left out.
pub fn csr_of(sys: &System) -> (Vec<u64>, Vec<u32>, Vec<f64>) {
    let np = sys.n / 3;
    let mut indptr = Vec::with_capacity(sys.n + 1);
    let mut indices = Vec::new();
    let mut data = Vec::new();
    indptr.push(0u64);
    for a in 0..np {
        for i in 0..3 {
            for k in sys.ptr[a]..sys.ptr[a + 1] {
                let b = sys.cols[k] as usize;
                for j in 0..3 {
                    let v = sys.blocks[k][i][j];
                    if v != 0.0 {
                        indices.push((3 * b + j) as u32);
                        data.push(v);
                    }
                }
            }
            indptr.push(indices.len() as u64);
        }
    }
    (indptr, indices, data)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CSR form holds every nonzero of the block form at its place: A x agrees.
    #[test]
    fn csr_matches_the_block_product() {
        let sys = System {
            n: 6,
            ptr: vec![0, 2, 4],
            cols: vec![0, 1, 0, 1],
            blocks: vec![
                [[1.0, 2.0, 0.0], [0.0, 3.0, 4.0], [5.0, 0.0, 6.0]],
                [[0.5, 0.0, 0.0], [0.0, 0.0, 1.5], [0.0, 2.5, 0.0]],
                [[7.0, 0.0, 0.0], [0.0, 8.0, 0.0], [0.0, 0.0, 9.0]],
                [[1.0, 1.0, 1.0], [0.0, 1.0, 0.0], [2.0, 0.0, 1.0]],
            ],
            rhs: vec![0.0; 6],
            scale: vec![1.0; 2],
            central: false,
        };
        let x = [1.0, -2.0, 3.0, 0.5, 4.0, -1.0];
        let (ip, ix, d) = csr_of(&sys);
        assert_eq!(ip.len(), 7);
        let nnz = sys.blocks.iter().flatten().flatten().filter(|v| **v != 0.0).count();
        assert_eq!(d.len(), nnz);
        for r in 0..6 {
            let (a, i) = (r / 3, r % 3);
            let mut want = 0.0;
            for k in sys.ptr[a]..sys.ptr[a + 1] {
                let b = sys.cols[k] as usize;
                for j in 0..3 {
                    want += sys.blocks[k][i][j] * x[3 * b + j];
                }
            }
            let got: f64 = (ip[r]..ip[r + 1]).map(|k| d[k as usize] * x[ix[k as usize] as usize]).sum();
            assert!((got - want).abs() <= 1e-14 * want.abs().max(1.0), "row {r}: {got} vs {want}");
        }
    }
}
