//! Between solves the particles move with the last solved velocity field carried with the pin
//! (the flow is nearly steady in the frame that translates with the tool): a snapshot holds the
//! solved cloud (workpiece, tool and wall particles, positions relative to the pin centre at the
//! solve) and is sampled by first-order moving least squares (exact for linear fields, also at
//! the one-sided support next to the pin), the same fit as `probe.rs`.
//!
//! Advection is the explicit midpoint rule (RK2), x^(n+1) = x^n + dt v(x^n + dt/2 v(x^n), t + dt/2):
//! around the pin a first-order step would spiral particles outwards by O(dtheta^2) per step.
//! Particle shifting (Skillen et al. 2013, Fickian form): dr_a = -C h |v_a| dt grad C_a with
//! grad C_a = sum_b V_b grad_a W_ab over every set (walls and pin included, so particles are kept
//! off them), capped at 0.1 dx per step; the temperature follows, T_a += dr_a . grad T_a.
use crate::probe::solve3;
use rayon::prelude::*;

use crate::model::Model;
use crate::neighbors::{CellGrid, NeighborList};
use crate::particles::ParticleSet;
use crate::vec2::{add, dot, norm, scale, sub, V2};

pub struct Snapshot {
    /// Pin centre at the solve (zero without a pin).
    pub centre: V2,
    pub x: Vec<V2>,
    pub v: Vec<V2>,
    /// Plastic heating beta 2 mu D:D (W/m3) of the workpiece (0 on boundaries).
    pub dd: Vec<f64>,
    pub vol: Vec<f64>,
    pub grid: CellGrid,
    pub vmax: f64,
}

impl Snapshot {
    pub fn new(model: &Model, centre: V2, sets: [&ParticleSet; 3], dd_work: &[f64]) -> Snapshot {
        let (mut x, mut v, mut dd, mut vol) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut vmax: f64 = 0.0;
        for (k, s) in sets.iter().enumerate() {
            for i in 0..s.len() {
                x.push(model.periodic.wrap(sub(s.x[i], centre)));
                v.push(s.v[i]);
                dd.push(if k == 0 { dd_work[i] } else { 0.0 });
                vol.push(s.mass[i] / s.rho[i]);
                if k == 0 {
                    vmax = vmax.max(norm(s.v[i]));
                }
            }
        }
        let grid = CellGrid::build(&x, model.kernel.support_radius(), model.periodic);
        Snapshot { centre, x, v, dd, vol, grid, vmax }
    }

    /// (v, heating W/m3) at a point given relative to the pin centre.
    pub fn sample(&self, model: &Model, p: V2) -> (V2, f64) {
        let k = model.kernel;
        let per = model.periodic;
        let r2max = k.support_radius().powi(2);
        let mut m = [[0.0; 3]; 3];
        let mut rhs = [[0.0; 3]; 3];
        let p = per.wrap(p);
        self.grid.for_each_candidate(p, |b| {
            let b = b as usize;
            let d = per.min_image(sub(self.x[b], p));
            let r2 = dot(d, d);
            if r2 < r2max {
                let w = self.vol[b] * k.w(r2.sqrt());
                let basis = [1.0, d[0], d[1]];
                let vals = [self.v[b][0], self.v[b][1], self.dd[b]];
                for i in 0..3 {
                    for j in 0..3 {
                        m[i][j] += w * basis[i] * basis[j];
                    }
                    for f in 0..3 {
                        rhs[f][i] += w * vals[f] * basis[i];
                    }
                }
            }
        });
        if m[0][0] <= 0.0 {
            return ([0.0; 2], 0.0);
        }
        let mut out = [0.0; 3];
        for f in 0..3 {
            out[f] = solve3(m, rhs[f]).map(|x| x[0]).unwrap_or(rhs[f][0] / m[0][0]);
        }
        ([out[0], out[1]], out[2].max(0.0))
    }
}

/// Moves the workpiece by the midpoint rule; `c0`, `c_mid`, `c1`: pin centre at t, t + dt/2,
/// t + dt. Returns the midpoint velocity of every particle.
pub fn advect(model: &Model, snap: &Snapshot, work: &mut ParticleSet, dt: f64, c0: V2, c_mid: V2) -> Vec<V2> {
    let shift = sub(snap.centre, c0);
    let shift_mid = sub(snap.centre, c_mid);
    let res: Vec<(V2, V2)> = work
        .x
        .par_iter()
        .map(|&x| {
            let (v1, _) = snap.sample(model, add(sub(x, snap.centre), shift));
            let xm = add(x, scale(v1, 0.5 * dt));
            let (v2, _) = snap.sample(model, add(sub(xm, snap.centre), shift_mid));
            (model.periodic.wrap(add(x, scale(v2, dt))), v2)
        })
        .collect();
    let mut vs = Vec::with_capacity(res.len());
    for (i, (x, v)) in res.into_iter().enumerate() {
        work.x[i] = x;
        vs.push(v);
    }
    vs
}

/// Particle shifting with the temperature correction; lists from the start of the step.
pub fn shift(model: &Model, coef: f64, dt: f64, work: &mut ParticleSet, others: [(&ParticleSet, &NeighborList); 2], ww: &NeighborList) {
    if coef <= 0.0 {
        return;
    }
    let k = model.kernel;
    let per = model.periodic;
    let h = model.h;
    let cap = 0.1 * model.dx;
    let w: &ParticleSet = work;
    let res: Vec<(V2, f64)> = (0..w.len())
        .into_par_iter()
        .map(|a| {
            let xa = w.x[a];
            let mut gc = [0.0; 2];
            let mut gt = [0.0; 2];
            for &b in ww.row(a) {
                let b = b as usize;
                let x_ab = per.min_image(sub(xa, w.x[b]));
                let g = scale(x_ab, k.f_over_r(norm(x_ab)) * w.mass[b] / w.rho[b]);
                gc = add(gc, g);
                gt = add(gt, scale(g, w.temp[b] - w.temp[a]));
            }
            for (s, l) in others.iter() {
                for &b in l.row(a) {
                    let b = b as usize;
                    let x_ab = per.min_image(sub(xa, s.x[b]));
                    gc = add(gc, scale(x_ab, k.f_over_r(norm(x_ab)) * s.mass[b] / s.rho[b]));
                }
            }
            let mut dr = scale(gc, -coef * h * norm(w.v[a]) * dt);
            let len = norm(dr);
            if len > cap {
                dr = scale(dr, cap / len);
            }
            (dr, dot(dr, gt))
        })
        .collect();
    for (a, (dr, dt_)) in res.into_iter().enumerate() {
        work.x[a] = per.wrap(add(work.x[a], dr));
        work.temp[a] += dt_;
    }
}
