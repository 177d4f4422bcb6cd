//! The kernel weights an advection step needs, evaluated once per step at the start-of-step
//! positions: fv_ab = V_b F(r_ab) (with grad_a W_ab = F(r_ab) x_ab, `Kernel::f_over_r_sq` of r_ab^2) for every
//! workpiece pair, and the shifting concentration gradient grad C_a = sum_b V_b grad_a W_ab over
//! every set (workpiece, tool, walls). Conduction (`heat.rs`) and the shifting's temperature
//! gradient (`advection.rs`) are then sums over the stored weights without further kernel
//! evaluations (one kernel evaluation per pair and step instead of one per pair and use).
use rayon::prelude::*;

use crate::model::Model;
use crate::particles::ParticleSet;
use crate::schemes::neighbors::SetNeighbors;
use crate::vec2::{add, dot, scale, sub, V2};
#[cfg(test)]
use crate::physics::conduction_cleary_monaghan::conduction;

pub struct PairWeights {
    /// V_b F(r_ab), in the order of the ww list's indices (0 beyond the support).
    pub fv: Vec<f64>,
    /// Conduction coefficient kappa_ab = c_p (dT_a/dt) / (T_a - T_b) of the Cleary-Monaghan term
    /// (`physics/conduction_cleary_monaghan.rs`), same order (empty without conduction).
    pub kappa: Vec<f64>,
    /// grad C_a over every set.
    pub grad_c: Vec<V2>,
}

/// Splits `v` into one mutable slice per row of a CSR list with `offsets`.
fn rows_mut<'a>(mut v: &'a mut [f64], offsets: &[u32]) -> Vec<&'a mut [f64]> {
    let mut out = Vec::with_capacity(offsets.len().saturating_sub(1));
    for w in offsets.windows(2) {
        let (row, rest) = std::mem::take(&mut v).split_at_mut((w[1] - w[0]) as usize);
        out.push(row);
        v = rest;
    }
    out
}

/// Pairs a row is evaluated in at a time (`pair_weights`): stack buffers of this length.
const CHUNK: usize = 64;

/// The weights of every listed pair. Per pair, with x_ab = x_a - x_b, r^2 = |x_ab|^2 and
/// F = `Kernel::f_over_r_sq(r^2)` (no square root for the Gaussian):
///
/// ```text
/// fv_ab    = V_b F
/// kappa_ab = s (4 k k / 2k) V_b (1 / rho_a) F r^2 / (r^2 + eta^2)
/// ```
///
/// the Cleary-Monaghan coefficient of `physics/conduction_cleary_monaghan.rs` (paper eq. 14,
/// x_ab . grad_a W_ab = F r^2) with the lattice factor s, rearranged so that a pair costs one
/// division (r^2 + eta^2) and no square root; equal to the pair term to rounding (tested).
pub fn pair_weights(model: &Model, work: &ParticleSet, others: [&ParticleSet; 2], nb: &SetNeighbors) -> PairWeights {
    let k = model.kernel;
    let per = model.periodic;
    let ww = &nb.ww;
    let cond = model.work_thermal.conductivity;
    let eta2 = model.eta2;
    // s 4 k_a k_b / (k_a + k_b) with one conductivity for the workpiece.
    let kscale = if cond > 0.0 { model.conduction_scale * (4.0 * cond * cond / (cond + cond)) } else { 0.0 };
    let nnz = ww.indices.len();
    let mut fv = vec![0.0; nnz];
    let mut kappa = vec![0.0; if cond > 0.0 { nnz } else { 0 }];
    let mut grad_c = vec![[0.0; 2]; work.len()];
    let vol: Vec<f64> = work.mass.par_iter().zip(&work.rho).map(|(m, r)| m / r).collect();
    let kappa_rows: Vec<Option<&mut [f64]>> = if cond > 0.0 { rows_mut(&mut kappa, &ww.offsets).into_iter().map(Some).collect() } else { (0..work.len()).map(|_| None).collect() };
    rows_mut(&mut fv, &ww.offsets)
        .into_par_iter()
        .zip(kappa_rows)
        .zip(grad_c.par_iter_mut())
        .enumerate()
        .for_each(|(a, ((fv_row, mut kappa_row), gc))| {
            let xa = work.x[a];
            let kpref = kscale / work.rho[a];
            let mut g = [0.0; 2];
            // A row in chunks, each in stages over the chunk's pairs (separations, kernel
            // factors, then the weights), so that the pairs' chains of dependent operations
            // overlap instead of following one another.
            let row = ww.row(a);
            let (mut xs, mut r2s, mut fr) = ([[0.0; 2]; CHUNK], [0.0; CHUNK], [0.0; CHUNK]);
            for (c, bs) in row.chunks(CHUNK).enumerate() {
                let m = bs.len();
                for ((x_ab, r2), &b) in xs.iter_mut().zip(r2s.iter_mut()).zip(bs) {
                    *x_ab = per.min_image(sub(xa, work.x[b as usize]));
                    *r2 = dot(*x_ab, *x_ab);
                }
                for (f, &r2) in fr[..m].iter_mut().zip(&r2s[..m]) {
                    *f = k.f_over_r_sq(r2);
                }
                let o = c * CHUNK;
                for i in 0..m {
                    let w = fr[i] * vol[bs[i] as usize];
                    fv_row[o + i] = w;
                    g = add(g, scale(xs[i], w));
                }
                if let Some(kr) = kappa_row.as_deref_mut() {
                    for i in 0..m {
                        let r2 = r2s[i];
                        kr[o + i] = kpref * fv_row[o + i] * r2 / (r2 + eta2);
                    }
                }
            }
            for (s, l) in others.iter().zip([&nb.wt, &nb.wl]) {
                for &b in l.row(a) {
                    let b = b as usize;
                    let x_ab = per.min_image(sub(xa, s.x[b]));
                    g = add(g, scale(x_ab, k.f_over_r_sq(dot(x_ab, x_ab)) * s.mass[b] / s.rho[b]));
                }
            }
            *gc = g;
        });
    PairWeights { fv, kappa, grad_c }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::SchemeKind;
    use crate::schemes::neighbors::build_with_radius;
    use crate::sim::Simulation;
    use crate::testing::default_case;

    /// The stored weights equal the pair terms they stand for, evaluated directly with
    /// `Kernel::f_over_r` and `conduction` (paper eq. 14), to 1e-13 of each row's largest: on the
    /// default weld's particles at t = 0 (Gaussian, h = 1.3 dx, dx = 1 mm), every listed pair
    /// and grad C.
    #[test]
    fn pair_weights_equal_the_pair_terms() {
        let mut c = default_case();
        c.solver.scheme = SchemeKind::QuasiStatic;
        c.particles.dx = 1.0e-3;
        c.particles.kernel = crate::kernel::KernelKind::Gaussian;
        let sim = Simulation::new(c).unwrap();
        let (model, st) = (&sim.model, &sim.state);
        let radius = 1.1 * model.kernel.support_radius();
        let nb = build_with_radius(model, &st.work, &st.tool, &st.wall, false, radius, None);
        let w = pair_weights(model, &st.work, [&st.tool, &st.wall], &nb);
        let (k, cond, per) = (model.kernel, model.work_thermal.conductivity, model.periodic);
        assert!(cond > 0.0 && w.kappa.len() == nb.ww.indices.len());
        let (mut worst_fv, mut worst_k, mut worst_g, mut inside) = (0.0f64, 0.0f64, 0.0f64, 0usize);
        for a in 0..st.work.len() {
            let lo = nb.ww.offsets[a] as usize;
            let row = nb.ww.row(a);
            let (mut fv_max, mut k_max) = (0.0f64, 0.0f64);
            let mut exact = Vec::new();
            let mut g = [0.0; 2];
            for &b in row {
                let b = b as usize;
                let x_ab = per.min_image(sub(st.work.x[a], st.work.x[b]));
                let r2 = dot(x_ab, x_ab);
                let f = k.f_over_r(r2.sqrt());
                let vol_b = st.work.mass[b] / st.work.rho[b];
                let kap = model.conduction_scale * conduction(vol_b, st.work.rho[a], cond, cond, 1.0, 0.0, x_ab, r2, model.eta2, scale(x_ab, f));
                inside += (f != 0.0) as usize;
                fv_max = fv_max.max((f * vol_b).abs());
                k_max = k_max.max(kap.abs());
                g = add(g, scale(x_ab, f * vol_b));
                exact.push((f * vol_b, kap));
            }
            for (s, l) in [&st.tool, &st.wall].iter().zip([&nb.wt, &nb.wl]) {
                for &b in l.row(a) {
                    let b = b as usize;
                    let x_ab = per.min_image(sub(st.work.x[a], s.x[b]));
                    g = add(g, scale(x_ab, k.f_over_r(dot(x_ab, x_ab).sqrt()) * s.mass[b] / s.rho[b]));
                }
            }
            for (i, (f, kap)) in exact.iter().enumerate() {
                worst_fv = worst_fv.max((w.fv[lo + i] - f).abs() / fv_max);
                worst_k = worst_k.max((w.kappa[lo + i] - kap).abs() / k_max);
            }
            let gn = dot(g, g).sqrt().max(fv_max * model.dx);
            worst_g = worst_g.max(dot(sub(w.grad_c[a], g), sub(w.grad_c[a], g)).sqrt() / gn);
        }
        assert!(inside > 10 * st.work.len(), "only {inside} pairs inside the support");
        eprintln!("pair weights against the pair terms: fv {worst_fv:.1e}, kappa {worst_k:.1e}, grad C {worst_g:.1e} ({inside} pairs inside the support)");
        assert!(worst_fv < 1e-13 && worst_k < 1e-13 && worst_g < 1e-12, "fv {worst_fv:e}, kappa {worst_k:e}, grad C {worst_g:e}");
    }
}
