//! `solver.density = "summation"`: the densities of every set from kernel sums
//! (`physics/summation_density.rs`, discrete equations there), set by `wcsph_verlet::step` after
//! the drift (before the rates at n+1, which then use them; continuity's rate is not integrated)
//! and again after a particle shift. The boundary offsets O_B (their own rigid part) are set
//! once, the first time, from the densities the boundary particles have then, and kept in the
//! neighbour cache (after a restore, from the restored densities, which were summation densities).
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::model::Model;
use crate::neighbors::NeighborList;
use crate::particles::ParticleSet;
use crate::physics::summation_density::{lattice_normalisation, summation_pair};
use crate::schemes::neighbors::SetNeighbors;
use crate::schemes::rates::pair;

/// Offsets O_B of the tool's and the walls' particles.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Offsets {
    pub tool: Vec<f64>,
    pub wall: Vec<f64>,
}

/// Sets rho of the workpiece and of the boundary particles from the kernel sums.
pub fn update(model: &Model, work: &mut ParticleSet, tool: &mut ParticleSet, wall: &mut ParticleSet, nb: &SetNeighbors, offsets: &mut Option<Offsets>) {
    let k = lattice_normalisation(&model.kernel, model.dx);
    let w0 = model.kernel.w(0.0);
    let (w_ref, t_ref, l_ref): (&ParticleSet, &ParticleSet, &ParticleSet) = (work, tool, wall);
    let rho: Vec<f64> = (0..w_ref.len())
        .into_par_iter()
        .map(|a| {
            let xa = w_ref.x[a];
            let mut s = summation_pair(w_ref.mass[a], w0);
            for (set, list) in [(w_ref, &nb.ww), (t_ref, &nb.wt), (l_ref, &nb.wl)] {
                for &b in list.row(a) {
                    let b = b as usize;
                    s += summation_pair(set.mass[b], pair(model, xa, set.x[b]).w);
                }
            }
            k * s
        })
        .collect();
    let boundary = |set: &ParticleSet, list: &NeighborList| -> Vec<f64> {
        if set.is_empty() || list.rows() != set.len() {
            return vec![0.0; set.len()];
        }
        (0..set.len())
            .into_par_iter()
            .map(|b| {
                let xb = set.x[b];
                let mut s = 0.0;
                for &a in list.row(b) {
                    let a = a as usize;
                    s += summation_pair(w_ref.mass[a], pair(model, xb, w_ref.x[a]).w);
                }
                k * s
            })
            .collect()
    };
    let f_tool = boundary(t_ref, &nb.tw);
    let f_wall = boundary(l_ref, &nb.lw);
    let off = offsets.get_or_insert_with(|| Offsets {
        tool: tool.rho.iter().zip(&f_tool).map(|(r, f)| r - f).collect(),
        wall: wall.rho.iter().zip(&f_wall).map(|(r, f)| r - f).collect(),
    });
    work.rho = rho;
    for (b, f) in f_tool.into_iter().enumerate() {
        tool.rho[b] = off.tool[b] + f;
    }
    for (b, f) in f_wall.into_iter().enumerate() {
        wall.rho[b] = off.wall[b] + f;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::DomainKind;
    use crate::schemes::neighbors;
    use crate::setup::build_sets;
    use crate::testing::default_case;

    /// The initial lattice of a box is at rho0 exactly, next to the walls too, and the walls keep
    /// their density; moving one particle raises the density of its new neighbours.
    #[test]
    fn lattice_is_at_rho0_and_the_walls_keep_theirs() {
        let mut c = default_case();
        c.domain.kind = DomainKind::Box;
        c.domain.length = 0.01;
        c.domain.width = 0.01;
        c.particles.dx = 1e-3;
        let m = Model::from_case(&c);
        let s = build_sets(&c, &m);
        let (mut work, mut tool, mut wall) = (s.work, s.tool, s.wall);
        let rho0 = m.work_thermal.density;
        let nb = neighbors::build(&m, &work, &tool, &wall, false);
        let mut off = None;
        update(&m, &mut work, &mut tool, &mut wall, &nb, &mut off);
        for (a, r) in work.rho.iter().enumerate() {
            assert!((r / rho0 - 1.0).abs() < 1e-12, "particle {a} at {:?}: rho/rho0 = {}", work.x[a], r / rho0);
        }
        assert!(wall.rho.iter().all(|r| (r / rho0 - 1.0).abs() < 1e-12));
        let before = work.rho[45];
        work.x[44] = [work.x[44][0] + 0.4 * m.dx, work.x[44][1]];
        let nb = neighbors::build(&m, &work, &tool, &wall, false);
        update(&m, &mut work, &mut tool, &mut wall, &nb, &mut off);
        assert!(work.rho[45] > before * (1.0 + 1e-3), "{} vs {before}", work.rho[45]);
    }
}
