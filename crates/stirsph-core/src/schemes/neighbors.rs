//! The neighbour lists a step needs, per (destination set, source set).
use crate::model::Model;
use crate::neighbors::{build_neighbor_list, CellGrid, NeighborList};
use crate::particles::ParticleSet;

#[derive(Default)]
pub struct SetNeighbors {
    /// workpiece <- workpiece
    pub ww: NeighborList,
    /// workpiece <- tool
    pub wt: NeighborList,
    /// workpiece <- wall
    pub wl: NeighborList,
    /// tool <- workpiece
    pub tw: NeighborList,
    /// wall <- workpiece
    pub lw: NeighborList,
    /// tool <- tool (conducting tool only)
    pub tt: NeighborList,
}

fn list(dest: &ParticleSet, src: &ParticleSet, grid: Option<&CellGrid>, radius: f64, same: bool, model: &Model) -> NeighborList {
    match grid {
        Some(g) if !dest.is_empty() && !src.is_empty() => build_neighbor_list(&dest.x, &src.x, g, radius, same, model.periodic),
        _ => NeighborList { offsets: vec![0; dest.len() + 1], indices: Vec::new() },
    }
}

/// Builds every list from cell grids of the support radius.
pub fn build(model: &Model, work: &ParticleSet, tool: &ParticleSet, wall: &ParticleSet, tool_tool: bool) -> SetNeighbors {
    let r = model.kernel.support_radius();
    let grid = |s: &ParticleSet| if s.is_empty() { None } else { Some(CellGrid::build(&s.x, r, model.periodic)) };
    let gw = grid(work);
    let gt = grid(tool);
    let gl = grid(wall);
    SetNeighbors {
        ww: list(work, work, gw.as_ref(), r, true, model),
        wt: list(work, tool, gt.as_ref(), r, false, model),
        wl: list(work, wall, gl.as_ref(), r, false, model),
        tw: list(tool, work, gw.as_ref(), r, false, model),
        lw: list(wall, work, gw.as_ref(), r, false, model),
        tt: if tool_tool { list(tool, tool, gt.as_ref(), r, true, model) } else { NeighborList { offsets: vec![0; tool.len() + 1], indices: Vec::new() } },
    }
}
