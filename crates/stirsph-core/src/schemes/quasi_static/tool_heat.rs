//! A conducting tool in the quasi-static scheme's sub-cycled heat (`heat.rs`): conduction
//! between workpiece and tool particles and among the tool's own particles, by the
//! Cleary-Monaghan pair term (paper eqs 38 and 50, `physics/conduction_cleary_monaghan.rs`)
//! with the harmonic mean of the two conductivities, exactly as the explicit scheme applies it
//! (`schemes/rates.rs`):
//!
//! ```text
//! c_p,a dT_a/dt  += sum_B (V_B / rho_a) 4 k_a k_t/(k_a + k_t) (T_a - T_B) x_aB . grad_a W_aB / (r^2 + eta^2)
//! c_t   dT_B/dt   = sum_a (V_a / rho_t) 4 k_t k_a/(k_t + k_a) (T_B - T_a) x_Ba . grad_B W_Ba / (r^2 + eta^2)
//!                 + sum_C (V_C / rho_t) 2 k_t (T_B - T_C) x_BC . grad_B W_BC / (r^2 + eta^2)
//! ```
//!
//! with V_B = m_B / rho_0 the volume of a tool particle. The pair terms are antisymmetric in
//! energy (m_a c_p dT_a = -V_B rho_t c_t dT_B per pair), so the ledger's stored heat, which counts
//! the tool as V_B rho_t c_t (T_B - T_0) (`ledger.rs`), closes. The tool particles only rotate and
//! translate within a step, so the coefficients of a step are computed once, like the
//! workpiece's (`pair_weights.rs`).
use rayon::prelude::*;

use crate::model::Model;
use crate::particles::ParticleSet;
use crate::physics::conduction_cleary_monaghan::conduction;
use crate::schemes::neighbors::SetNeighbors;
use crate::vec2::{dot, scale, sub};

/// Per-pair coefficients kappa (W/(kg K)) of one step: the rate of the row's particle is
/// sum kappa (T_row - T_col) / c_p over the lists `wt` (workpiece rows), `tw` and `tt` (tool
/// rows) of the step's `SetNeighbors`.
pub struct ToolHeat {
    pub wt: Vec<f64>,
    pub tw: Vec<f64>,
    pub tt: Vec<f64>,
}

/// The coefficients of a step, or None for an adiabatic tool.
pub fn tool_heat(model: &Model, work: &ParticleSet, tool: &ParticleSet, nb: &SetNeighbors) -> Option<ToolHeat> {
    let th = model.tool_thermal?;
    let wt_th = model.work_thermal;
    let (k, per, eta2) = (model.kernel, model.periodic, model.eta2);
    let coef = |xa, xb, vol_b: f64, rho_a: f64, k_a: f64, k_b: f64| {
        let x_ab = per.min_image(sub(xa, xb));
        let r2 = dot(x_ab, x_ab);
        let fr = k.f_over_r(r2.sqrt());
        model.conduction_scale * conduction(vol_b, rho_a, k_a, k_b, 1.0, 0.0, x_ab, r2, eta2, scale(x_ab, fr))
    };
    let rows = |n: usize, list: &crate::neighbors::NeighborList, f: &(dyn Fn(usize, usize) -> f64 + Sync)| -> Vec<f64> {
        (0..n).into_par_iter().flat_map_iter(|a| list.row(a).iter().map(move |&b| f(a, b as usize)).collect::<Vec<_>>()).collect()
    };
    let rho0 = wt_th.density;
    let wt = rows(work.len(), &nb.wt, &|a, b| coef(work.x[a], tool.x[b], tool.mass[b] / rho0, work.rho[a], wt_th.conductivity, th.conductivity));
    let tw = rows(tool.len(), &nb.tw, &|b, a| coef(tool.x[b], work.x[a], work.mass[a] / work.rho[a], th.density, th.conductivity, wt_th.conductivity));
    let tt = if nb.tt.rows() == tool.len() { rows(tool.len(), &nb.tt, &|b, c| coef(tool.x[b], tool.x[c], tool.mass[c] / rho0, th.density, th.conductivity, th.conductivity)) } else { Vec::new() };
    Some(ToolHeat { wt, tw, tt })
}

/// The tool's temperature rates (K/s) at the current temperatures.
pub fn tool_rates(model: &Model, work: &ParticleSet, tool: &ParticleSet, nb: &SetNeighbors, c: &ToolHeat) -> Vec<f64> {
    let cp = model.tool_thermal.map(|t| t.specific_heat).unwrap_or(1.0);
    (0..tool.len())
        .into_par_iter()
        .map(|b| {
            let tb = tool.temp[b];
            let (lo, hi) = (nb.tw.offsets[b] as usize, nb.tw.offsets[b + 1] as usize);
            let mut s: f64 = c.tw[lo..hi].iter().zip(&nb.tw.indices[lo..hi]).map(|(k, &a)| k * (tb - work.temp[a as usize])).sum();
            if !c.tt.is_empty() {
                let (lo, hi) = (nb.tt.offsets[b] as usize, nb.tt.offsets[b + 1] as usize);
                s += c.tt[lo..hi].iter().zip(&nb.tt.indices[lo..hi]).map(|(k, &d)| k * (tb - tool.temp[d as usize])).sum::<f64>();
            }
            s / cp
        })
        .collect()
}

/// The conduction from the tool into workpiece particle a (W/kg) at the current temperatures.
#[inline]
pub fn work_from_tool(nb: &SetNeighbors, c: &ToolHeat, work: &ParticleSet, tool: &ParticleSet, a: usize) -> f64 {
    let (lo, hi) = (nb.wt.offsets[a] as usize, nb.wt.offsets[a + 1] as usize);
    let ta = work.temp[a];
    c.wt[lo..hi].iter().zip(&nb.wt.indices[lo..hi]).map(|(k, &b)| k * (ta - tool.temp[b as usize])).sum()
}
