//! The parts of a quasi-static step outside the solves, timed apart on a given state
//! (`bench/step_cost.py`; issue #19). Not on the path of a run.
//!
//! Each part is the scheme's own code, called `reps` times on the same state, timed as a median:
//! * `lists`: the step's neighbour lists (`schemes/neighbors.rs`, radius (1 + SKIN_FRACTION)
//!   times the support, every set pair), as a rebuild makes them;
//! * `pair_weights`: the kernel weights of the step (`pair_weights.rs`): one kernel evaluation
//!   per listed workpiece pair, the conduction coefficients and the shifting's grad C;
//! * `heat_substep`: one sub-step of `heat::advance_heat` (conduction over the stored
//!   coefficients, losses, the heating held), on a copy of the workpiece;
//! * `gather`: one pass over the listed workpiece pairs that reads the neighbour's position and
//!   sums it, rows in parallel: the memory floor of any loop over the pairs.
//!
//! And two time steps of the heat's explicit conduction: `heat_dt_limit_s`, the sub-step limit
//! the scheme uses (cfl_thermal h^2 rho c_p / k, `heat::substeps`), and `heat_dt_gershgorin_s`,
//! 1 / max_a d_a with d_a = |sum_b kappa_ab| / c_p the rate at which conduction alone relaxes
//! particle a. The conduction operator's eigenvalues are real (it is symmetric in the mass
//! weighting) and lie in the Gershgorin discs [-2 d_a, 0], so forward Euler is stable for every
//! sub-step up to `heat_dt_gershgorin_s`.
//!
//! Per pair and per particle figures follow from `pairs` (listed workpiece pairs, skin included),
//! `support_pairs` (those inside the support) and `particles`.
use rayon::prelude::*;

use crate::model::Model;
use crate::schemes::neighbors::{build_with_radius, SKIN_FRACTION};
use crate::state::State;

use super::heat::advance_heat;
use super::pair_weights::pair_weights;
use super::wall_layer::WallHeat;

pub struct StepCost {
    pub particles: usize,
    pub pairs: usize,
    pub support_pairs: usize,
    pub lists_s: f64,
    pub pair_weights_s: f64,
    pub heat_substep_s: f64,
    pub gather_s: f64,
    pub heat_dt_limit_s: f64,
    pub heat_dt_gershgorin_s: f64,
}

fn median(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn timed(mut f: impl FnMut()) -> f64 {
    let t = std::time::Instant::now();
    f();
    t.elapsed().as_secs_f64()
}

/// Times the parts on `st` (`reps` calls each, at least one).
pub fn step_cost(model: &Model, st: &State, reps: usize) -> StepCost {
    let reps = reps.max(1);
    let support = model.kernel.support_radius();
    let radius = (1.0 + SKIN_FRACTION) * support;
    let tool_thermal = model.tool_thermal.is_some();
    let build = || build_with_radius(model, &st.work, &st.tool, &st.wall, tool_thermal, radius, None);
    let lists_s = median((0..reps).map(|_| timed(|| drop(std::hint::black_box(build())))).collect());
    let nb = build();
    let ww = &nb.ww;
    let support2 = support * support;
    let support_pairs = (0..st.work.len())
        .map(|a| {
            ww.row(a)
                .iter()
                .filter(|&&b| {
                    let d = model.periodic.min_image(crate::vec2::sub(st.work.x[a], st.work.x[b as usize]));
                    crate::vec2::dot(d, d) < support2
                })
                .count()
        })
        .sum();
    let others = [&st.tool, &st.wall];
    let pair_weights_s = median((0..reps).map(|_| timed(|| drop(std::hint::black_box(pair_weights(model, &st.work, others, &nb))))).collect());
    let w = pair_weights(model, &st.work, others, &nb);
    // One sub-step: dt at the diffusion limit (`heat::substeps` gives 1), the heating held.
    let dt = model.cfl_thermal * model.h * model.h * model.work_thermal.density * model.work_thermal.specific_heat / model.work_thermal.conductivity.max(f64::MIN_POSITIVE);
    let q = vec![0.0; st.work.len()];
    let heat_substep_s = median(
        (0..reps)
            .map(|_| {
                let mut work = st.work.clone();
                timed(|| drop(std::hint::black_box(advance_heat(model, &mut work, ww, &w.kappa, None, &q, &[], &WallHeat::default(), None, None, dt))))
            })
            .collect(),
    );
    let gather_s = median(
        (0..reps)
            .map(|_| {
                timed(|| {
                    let s: f64 = (0..st.work.len())
                        .into_par_iter()
                        .map(|a| ww.row(a).iter().map(|&b| st.work.x[b as usize][0] + st.work.x[b as usize][1]).sum::<f64>())
                        .sum();
                    std::hint::black_box(s);
                })
            })
            .collect(),
    );
    let cp = model.work_thermal.specific_heat;
    let rate_max = (0..st.work.len())
        .map(|a| {
            let (lo, hi) = (ww.offsets[a] as usize, ww.offsets[a + 1] as usize);
            w.kappa.get(lo..hi).map_or(0.0, |k| k.iter().sum::<f64>().abs() / cp)
        })
        .fold(0.0f64, f64::max);
    let heat_dt_gershgorin_s = if rate_max > 0.0 { 1.0 / rate_max } else { f64::INFINITY };
    StepCost { particles: st.work.len(), pairs: ww.total(), support_pairs, lists_s, pair_weights_s, heat_substep_s, gather_s, heat_dt_limit_s: dt, heat_dt_gershgorin_s }
}
