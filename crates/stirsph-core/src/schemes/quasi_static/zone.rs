//! The flow zone of the coupled model (issue #16; the seed paper's section 2.5: "a local model
//! that will simulate the mixing around the welding tool is coupled to a thermal model that takes
//! into account the entire structure").
//!
//! The velocity is solved only for the workpiece particles within `radius` of the pin centre
//! (the zone, which moves with the tool). The particles of the ring radius <= r < radius + ring
//! (ring = one kernel support) enter the same solve held at rest: their momentum rows become
//! v_a = 0 (the rigid material outside is the zone's outer velocity condition, a no-slip wall of
//! real material), their velocity columns are dropped from every other row (v_a = 0 is known),
//! and their continuity rows stay, so that every zone particle has its whole support of velocity
//! and pressure neighbours:
//!
//! ```text
//! r_a <  R:        the Stokes rows of `assembly.rs`
//! R <= r_a < R + s: v_a = 0,  h [-div v_a + eps (h^2/mu_a) Lap p_a] - delta q_a = 0
//! r_a >= R + s:     v_a = 0, eps_eq,a = 0, q_a = 0 (not in the solve)
//! ```
//!
//! Everything else is the scheme's own: the same operators, Picard iteration, loads and heating
//! (a held ring particle takes its half of the dissipation of its pairs with the zone, as any
//! particle does with the central operator, so heat = beta x tool work still holds), the snapshot
//! the particles move with between solves (made of the solved set, so it ends at the ring), and
//! one conduction operator over the whole workpiece (`heat.rs`): the zone takes its outer thermal
//! condition from the rigid plate through the Cleary-Monaghan pairs that cross its edge and the
//! plate takes the zone's heat through the same pairs, antisymmetric in a and b, so the energy that
//! crosses the interface is the same on both sides and the ledger closes to rounding. The rigid
//! plate's pairs never change: `global_lists.rs` builds them once. Material that leaves the zone
//! stays where the zone left it, with all it carries (id, side of the joint, x0, peak
//! temperature and time above the zone thresholds, strain history).
//!
//! A viscous material is never exactly rigid (the 2D Stokes flow round a turning pin decays only
//! as 1/r), so the zone's size is chosen by convergence (docs/model.md, "The coupled model").
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::assembly::System;
use super::flow::{solve_flow, FlowField};
use super::wall_layer::WallHeat;
use super::geometry::Boundaries;
use super::solver::LinearSolver;
use super::QsProfile;
use crate::case::QuasiStatic;
use crate::model::Model;
use crate::particles::ParticleSet;
use crate::schemes::neighbors;
use crate::state::State;
use crate::vec2::{dot, sub, V2};

#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct FlowZone {
    /// Radius R of the zone about the pin centre (m).
    pub radius: f64,
    /// Width s of the held ring outside it (m): the kernel support.
    pub ring: f64,
}

/// The workpiece particles of one solve: indices into the workpiece (ascending) and whether each
/// is held at rest (ring).
#[derive(Clone, Debug, Default)]
pub struct Members {
    pub index: Vec<u32>,
    pub held: Vec<bool>,
}

impl FlowZone {
    pub fn new(radius: f64, support: f64) -> FlowZone {
        FlowZone { radius, ring: support }
    }

    /// Radius of the solved set, zone and ring.
    pub fn outer(&self) -> f64 {
        self.radius + self.ring
    }

    /// The particles at `x` that the solve at pin centre `centre` includes.
    pub fn members(&self, x: &[V2], centre: V2) -> Members {
        let (r2, o2) = (self.radius * self.radius, self.outer() * self.outer());
        let mut m = Members::default();
        for (a, &p) in x.iter().enumerate() {
            let d = sub(p, centre);
            let d2 = dot(d, d);
            if d2 < o2 {
                m.index.push(a as u32);
                m.held.push(d2 >= r2);
            }
        }
        m
    }

    /// Whether a particle at `p` moves in a step that starts with the pin centre at `centre`
    /// (within the solved set; the snapshot's field is zero at the held ring and undefined
    /// beyond it).
    pub fn moves(&self, p: V2, centre: V2) -> bool {
        let d = sub(p, centre);
        dot(d, d) < self.outer() * self.outer()
    }

    /// Wall particles within the solved set's reach (its outer radius plus one support).
    pub fn wall_members(&self, x: &[V2], centre: V2) -> Vec<u32> {
        let r = self.outer() + self.ring;
        x.iter().enumerate().filter(|(_, &p)| dot(sub(p, centre), sub(p, centre)) < r * r).map(|(a, _)| a as u32).collect()
    }
}

impl ParticleSet {
    /// The particles `idx`, in that order, with all their fields.
    pub fn subset(&self, idx: &[u32]) -> ParticleSet {
        let mut s = self.clone();
        s.permute(idx);
        s
    }
}

/// One solve of the zone: the field of the whole workpiece (dd and heating of every workpiece
/// particle, zero outside the solved set) and the solved set itself, which the snapshot is made of.
pub struct ZoneSolve {
    pub field: FlowField,
    pub work: ParticleSet,
    pub wall: ParticleSet,
    /// Heating of the solved set (W/m3), in its order.
    pub heating: Vec<f64>,
    /// How many of the solved set were held at rest (the ring).
    pub held: usize,
}

/// Solves the flow of the zone at the pin centre `centre` and time `time`: the solved set's v,
/// p, mu and strain rate are written back to the workpiece, every other particle is at rest
/// (v = 0, p = 0, eps_eq = 0, mu its law's at rest). `last_ids` are the ids of the last solve's
/// set (the order of the linear solver's last solution, the warm start); they become this one's.
#[allow(clippy::too_many_arguments)]
pub fn solve_zone(model: &Model, q: &QuasiStatic, zone: &FlowZone, time: f64, centre: V2, st: &mut State, lin: &mut LinearSolver, last_ids: &mut Vec<u64>, prof: &mut QsProfile) -> Result<ZoneSolve, String> {
    let m = zone.members(&st.work.x, centre);
    let mut work = st.work.subset(&m.index);
    let wall = st.wall.subset(&zone.wall_members(&st.wall.x, centre));
    let t_nb = std::time::Instant::now();
    let nb = neighbors::build(model, &work, &st.tool, &wall, false);
    prof.solve_neighbours_s += t_nb.elapsed().as_secs_f64();
    lin.last_x = warm_start(&lin.last_x, last_ids, &work.id);
    last_ids.clone_from(&work.id);
    let pin = model.pin.map(|p| (p.motion.centre(time), p.radius, p.motion.velocity, p.motion.omega));
    let bd = Boundaries { tool: &st.tool, wall: &wall, pin, walls: model.walls };
    let f = solve_flow(model, q, time, &mut work, &bd, &nb, lin, &m.held)?;
    let w = &mut st.work;
    let n = w.len();
    let law = &model.law;
    let rest: Vec<f64> = (0..n).into_par_iter().map(|a| law.mu_at(w.temp[a], 0.0, w.x[a])).collect();
    let (mut dd, mut heating) = (vec![0.0; n], vec![0.0; n]);
    let mut layer = if f.wall.is_empty() { WallHeat::default() } else { WallHeat { q: vec![0.0; n], dt: vec![0.0; n], mu: vec![0.0; n] } };
    for a in 0..n {
        w.v[a] = [0.0, 0.0];
        w.p[a] = 0.0;
        w.strain_rate[a] = 0.0;
        w.mu[a] = rest[a];
    }
    for (k, &a) in m.index.iter().enumerate() {
        let a = a as usize;
        w.v[a] = work.v[k];
        w.p[a] = work.p[k];
        w.mu[a] = work.mu[k];
        w.strain_rate[a] = work.strain_rate[k];
        dd[a] = f.dd[k];
        heating[a] = f.heating[k];
        if !f.wall.is_empty() {
            layer.q[a] = f.wall.q[k];
            layer.dt[a] = f.wall.dt[k];
            layer.mu[a] = f.wall.mu[k];
        }
    }
    let sub_heating = f.heating;
    let field = FlowField { dd, heating, wall: layer, loads: f.loads, report: f.report };
    let held = m.held.iter().filter(|&&h| h).count();
    Ok(ZoneSolve { field, work, wall, heating: sub_heating, held })
}

/// Holds the particles `held` at rest in `sys`: their momentum rows become the identity with a
/// zero right-hand side, and their velocity columns are zeroed in every row (v = 0 is known, so
/// nothing moves to the right-hand side). The block pattern is unchanged and the system stays
/// symmetric where it was, so the solver's preconditioner (`solver.rs`) applies as it is.
pub fn hold_at_rest(sys: &mut System, held: &[bool]) {
    let System { ptr, cols, blocks, rhs, .. } = sys;
    let n = ptr.len() - 1;
    let rows: Vec<(usize, usize)> = (0..n).map(|a| (ptr[a], ptr[a + 1])).collect();
    let mut slices: Vec<&mut [[[f64; 3]; 3]]> = Vec::with_capacity(n);
    let mut rest: &mut [[[f64; 3]; 3]] = blocks.as_mut_slice();
    for &(lo, hi) in &rows {
        let (row, tail) = std::mem::take(&mut rest).split_at_mut(hi - lo);
        slices.push(row);
        rest = tail;
    }
    slices.into_par_iter().enumerate().for_each(|(a, row)| {
        let (lo, _) = rows[a];
        for (k, m) in row.iter_mut().enumerate() {
            let c = cols[lo + k] as usize;
            if held[a] {
                for j in 0..3 {
                    m[0][j] = 0.0;
                    m[1][j] = 0.0;
                }
                if c == a {
                    m[0][0] = 1.0;
                    m[1][1] = 1.0;
                }
            }
            if held[c] && c != a {
                for r in m.iter_mut() {
                    r[0] = 0.0;
                    r[1] = 0.0;
                }
            } else if held[c] {
                // The held particle's own continuity row: its velocity is zero.
                m[2][0] = 0.0;
                m[2][1] = 0.0;
            }
        }
    });
    for (a, &h) in held.iter().enumerate() {
        if h {
            rhs[3 * a] = 0.0;
            rhs[3 * a + 1] = 0.0;
        }
    }
}

/// The initial guess of a solve from the last one's solution `last_x` over the particles
/// `last_ids` (3 unknowns each), for the particles `ids` (0 for those that were not in it).
pub fn warm_start(last_x: &[f64], last_ids: &[u64], ids: &[u64]) -> Vec<f64> {
    let mut out = vec![0.0; 3 * ids.len()];
    if last_x.len() != 3 * last_ids.len() {
        return out;
    }
    let mut order: Vec<(u64, usize)> = last_ids.iter().enumerate().map(|(k, &id)| (id, k)).collect();
    order.sort_unstable();
    for (k, id) in ids.iter().enumerate() {
        if let Ok(pos) = order.binary_search_by_key(id, |e| e.0) {
            let j = order[pos].1;
            out[3 * k..3 * k + 3].copy_from_slice(&last_x[3 * j..3 * j + 3]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn members_split_zone_and_ring() {
        let z = FlowZone::new(1.0, 0.5);
        let x = vec![[0.0, 0.0], [0.99, 0.0], [1.0, 0.0], [0.0, 1.49], [1.5, 0.0], [3.0, 3.0]];
        let m = z.members(&x, [0.0, 0.0]);
        assert_eq!(m.index, vec![0, 1, 2, 3]);
        assert_eq!(m.held, vec![false, false, true, true]);
        assert!(z.moves([1.4, 0.0], [0.0, 0.0]) && !z.moves([1.5, 0.0], [0.0, 0.0]));
    }

    #[test]
    fn warm_start_maps_by_id() {
        let last = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let out = warm_start(&last, &[7, 3], &[3, 9, 7]);
        assert_eq!(out, vec![4.0, 5.0, 6.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0]);
    }

    #[test]
    fn held_rows_are_identity_and_held_columns_vanish() {
        // Two particles, both coupled to each other; particle 1 held.
        let full = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]];
        let mut sys = System { n: 6, ptr: vec![0, 2, 4], cols: vec![0, 1, 0, 1], blocks: vec![full; 4], rhs: vec![1.0; 6], scale: vec![1.0; 2], central: true };
        hold_at_rest(&mut sys, &[false, true]);
        // Row block 0, column 1 (held): velocity columns zero, pressure column kept.
        assert_eq!(sys.blocks[1], [[0.0, 0.0, 3.0], [0.0, 0.0, 6.0], [0.0, 0.0, 9.0]]);
        // Row block 0, column 0: untouched.
        assert_eq!(sys.blocks[0], full);
        // Row block 1: momentum rows identity on its own velocity, zero elsewhere.
        assert_eq!(sys.blocks[2], [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [7.0, 8.0, 9.0]]);
        assert_eq!(sys.blocks[3], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 9.0]]);
        assert_eq!(sys.rhs, vec![1.0, 1.0, 1.0, 0.0, 0.0, 1.0]);
    }
}
