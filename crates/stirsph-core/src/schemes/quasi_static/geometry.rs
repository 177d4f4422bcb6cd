//! Per-particle operator weights of the quasi-static scheme, computed once per solve from the
//! neighbour lists: the Morris viscous coefficients, the corrected (renormalised) gradient weights
//! and the boundary data (Morris extrapolation factor, rigid wall velocity); with the central
//! operator also the fourth-moment-corrected central coefficients k_ab (`physics/central_moment.rs`).
//!
//! Corrected gradient (first-order consistent also where the support is one-sided):
//! grad f_a = sum_b g_ab (f_b - f_a),  g_ab = B_a^-1 V_b grad_a W_ab,
//! B_a = sum_b V_b grad_a W_ab (x) x_ba. Two matrices: B over every neighbour (velocity, whose
//! boundary values are known) and B over workpiece neighbours only (pressure and viscosity, which
//! live on the workpiece only).
use rayon::prelude::*;

use super::wall_layer::{layer_viscosity, wall_temperature};
use crate::case::{BoundaryVelocity, ViscousOperator, WallLayer};
use crate::domain::WallShape;
use crate::model::Model;
use crate::neighbors::NeighborList;
use crate::particles::ParticleSet;
use crate::physics::boundary_velocity::{morris_beta, rotate, rotation_about};
use crate::physics::central_moment::{central_corrections, gamma};
use crate::physics::laplacian_moment::{laplacian_moments, pair_factor};
use crate::physics::viscous_cleary::harmonic_mean;
use crate::schemes::neighbors::SetNeighbors;
use crate::vec2::{add, dot, norm, omega_cross, scale, sub, V2};

/// Which boundary a neighbour belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Tool,
    Wall,
}

/// A workpiece neighbour b of a.
#[derive(Clone, Copy, Debug)]
pub struct WorkNb {
    pub b: u32,
    /// Morris coefficient c_ab = -2 kappa_ab V_b mu_ab (x_ab . grad W)/(r^2 + eta^2) > 0:
    /// -div(mu grad v)_a ~ sum_b c_ab (v_a - v_b); kappa_ab = 2 / (m_a + m_b) renormalises the
    /// second moment (`physics/laplacian_moment.rs`).
    pub c: f64,
    /// Central coefficient k_ab = mu_ab gamma_ab (S_a + S_b)/2 >= 0 (`physics/central_moment.rs`;
    /// 0 unless the operator is central): -div(mu (2D + tr D I))_a ~ sum_b k_ab e (e . (v_a - v_b)).
    pub k: f64,
    /// 2 V_b (x_ab . grad W)/(r^2 + eta^2) < 0: Lap f_a ~ sum_b lap (f_a - f_b).
    pub lap: f64,
    /// Corrected gradient weight over all neighbours.
    pub g_all: V2,
    /// Corrected gradient weight over workpiece neighbours.
    pub g_w: V2,
    /// V_b grad_a W_ab (uncorrected).
    pub vgrad: V2,
    pub x_ab: V2,
}

/// A boundary neighbour b of a (tool or wall particle).
#[derive(Clone, Copy, Debug)]
pub struct BndNb {
    pub side: Side,
    pub b: u32,
    /// c_ab with mu_a (full-stress: mu extrapolated to the pair midpoint) and kappa = 1 / m_a, as
    /// for workpiece pairs.
    pub c: f64,
    /// Central coefficient mu_a gamma_aB S_a(e_aB) (0 unless the operator is central).
    pub k: f64,
    /// (cos, sin) of the angle from x_a to x_B about the pin centre or a circular wall's centre
    /// (central operator; (1, 0) otherwise and for straight walls): the central pair extrapolates
    /// a's relative velocity to B turned with the wall, see [`BndNb::rel_central`].
    pub rot: V2,
    /// Morris factor beta = 1 + d_B / max(d_A, dx/2) (1 for prescribed boundary velocity).
    pub beta: f64,
    /// Rigid velocity of this boundary at x_a and the boundary particle's own velocity.
    pub vw_a: V2,
    pub v_b: V2,
    pub g_all: V2,
    pub vgrad: V2,
    pub x_ab: V2,
    /// Position of b relative to the pin centre (tool) or absolute (wall).
    pub x_b: V2,
}

impl BndNb {
    /// Known part g of the Morris boundary term c (beta v_a - g) in the lab frame:
    /// g = v_w(x_b) + (beta - 1) v_w(x_a) (`physics/boundary_velocity.rs`).
    #[inline]
    pub fn known(&self) -> V2 {
        add(self.v_b, scale(self.vw_a, self.beta - 1.0))
    }

    /// Velocity of the boundary particle as the gradient sees it: the fluid's relative velocity
    /// extrapolated linearly through the wall in the wall's rigid frame (the same extrapolation
    /// as the viscous term), v_B = v_w(x_B) - (beta - 1)(v_a - v_w(x_a)) = known - (beta - 1) v_a.
    /// With the rigid velocity itself the support of a particle next to the wall would straddle a
    /// kink, and D:D there (hence the heating) would be about half its value.
    #[inline]
    pub fn ghost(&self, v_a: V2) -> V2 {
        sub(self.known(), scale(v_a, self.beta - 1.0))
    }

    /// Relative velocity v_a - v_B of the central pair with B's turned ghost velocity
    /// (`physics/boundary_velocity.rs`, `central_relative_velocity`; without the turn the fluid
    /// slipped at V4's inner cylinder, u_theta 0.8% low there at dx = 0.25 mm):
    /// M v_a - known_central with M = I + (beta - 1) Q.
    #[inline]
    pub fn rel_central(&self, v_a: V2) -> V2 {
        sub(add(v_a, scale(self.turn(v_a), self.beta - 1.0)), self.known_central())
    }

    /// v_w(x_B) + (beta - 1) Q v_w(x_a).
    #[inline]
    pub fn known_central(&self) -> V2 {
        add(self.v_b, scale(self.turn(self.vw_a), self.beta - 1.0))
    }

    /// Q u.
    #[inline]
    pub fn turn(&self, u: V2) -> V2 {
        rotate(self.rot, u)
    }
}

#[derive(Clone, Debug, Default)]
pub struct ParticleOps {
    pub work: Vec<WorkNb>,
    pub bnd: Vec<BndNb>,
    pub vol: f64,
    pub mu: f64,
    /// grad mu (corrected, workpiece neighbours).
    pub grad_mu: V2,
    /// With the pin's wall layer, for a particle with tool pairs: (T_w - T_a, mu_w)
    /// (`wall_layer.rs`); the tool pairs' c and k carry mu_w instead of mu_a.
    pub wall: Option<(f64, f64)>,
}

/// Boundary sets as the scheme sees them.
pub struct Boundaries<'a> {
    pub tool: &'a ParticleSet,
    pub wall: &'a ParticleSet,
    pub pin: Option<(V2, f64, V2, f64)>,
    pub walls: Option<WallShape>,
}

/// Bound of |grad mu| h / mu_a in the full-stress term.
pub const GRAD_MU_CAP: f64 = 1.0;

pub(crate) fn inv2(m: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let scale_ = 0.25 * (m[0][0].abs() + m[1][1].abs()).powi(2);
    if !(det.abs() > 1e-3 * scale_) {
        return [[1.0, 0.0], [0.0, 1.0]];
    }
    [[m[1][1] / det, -m[0][1] / det], [-m[1][0] / det, m[0][0] / det]]
}

#[inline]
fn mat_vec(m: [[f64; 2]; 2], v: V2) -> V2 {
    [m[0][0] * v[0] + m[0][1] * v[1], m[1][0] * v[0] + m[1][1] * v[1]]
}

/// Builds the operator weights of every workpiece particle at time `t` with viscosities `mu`
/// (the tool pairs with the wall layer's, `wall_layer.rs`, where `wall` asks for it).
pub fn build_ops(model: &Model, t: f64, work: &ParticleSet, bd: &Boundaries, nb: &SetNeighbors, mu: &[f64], op: ViscousOperator, wall: WallLayer) -> Vec<ParticleOps> {
    let need_grad_mu = op == ViscousOperator::FullStress;
    let central = op == ViscousOperator::Central;
    let k = model.kernel;
    let eta2 = model.eta2;
    let per = model.periodic;
    let extrapolate = model.boundary_velocity == BoundaryVelocity::Extrapolated;
    let d_min = 0.5 * model.dx;
    let wall_layer = central && wall == WallLayer::Extrapolated && bd.pin.is_some();
    let _ = t;
    let moment = laplacian_moments(model, work, bd.tool, bd.wall, nb);
    let corr = if central { central_corrections(model, work, bd.tool, bd.wall, nb) } else { Vec::new() };
    (0..work.len())
        .into_par_iter()
        .map(|a| {
            let xa = work.x[a];
            let mu_a = mu[a];
            let mut ops = ParticleOps { vol: work.mass[a] / work.rho[a], mu: mu_a, ..Default::default() };
            let mut b_all = [[0.0; 2]; 2];
            let mut b_w = [[0.0; 2]; 2];
            let geom = |xb: V2, vol_b: f64| {
                let x_ab = per.min_image(sub(xa, xb));
                let r2 = dot(x_ab, x_ab);
                let fr = k.f_over_r(r2.sqrt());
                let vgrad = scale(x_ab, fr * vol_b);
                let f = 2.0 * vol_b * fr * r2 / (r2 + eta2);
                let gam = if central { gamma(vol_b, fr, r2, eta2) } else { 0.0 };
                (x_ab, vgrad, f, gam)
            };
            for &b in nb.ww.row(a) {
                let bu = b as usize;
                let (x_ab, vgrad, lap, gam) = geom(work.x[bu], work.mass[bu] / work.rho[bu]);
                for i in 0..2 {
                    for j in 0..2 {
                        b_w[i][j] -= vgrad[i] * x_ab[j];
                    }
                }
                let c = -harmonic_mean(mu_a, mu[bu]) * lap * pair_factor(moment[a], moment[bu]);
                let k = if central {
                    let e = unit(x_ab);
                    // S_a at the direction a -> b, S_b at b -> a (the odd part of S flips).
                    let f = 0.5 * (corr[a].s(scale(e, -1.0)) + corr[bu].s(e));
                    harmonic_mean(mu_a, mu[bu]) * gam * f
                } else {
                    0.0
                };
                ops.work.push(WorkNb { b, c, k, lap, g_all: [0.0; 2], g_w: [0.0; 2], vgrad, x_ab });
            }
            b_all = add2(b_all, b_w);
            let mut push_bnd = |side: Side, set: &ParticleSet, list: &NeighborList| {
                for &b in list.row(a) {
                    let bu = b as usize;
                    let xb = set.x[bu];
                    let (x_ab, vgrad, lap, gam) = geom(xb, set.mass[bu] / set.rho[bu]);
                    for i in 0..2 {
                        for j in 0..2 {
                            b_all[i][j] -= vgrad[i] * x_ab[j];
                        }
                    }
                    let (beta, vw_a, x_rel) = match side {
                        Side::Tool => {
                            let (c, r, vel, om) = bd.pin.expect("tool neighbours need a pin");
                            let d_a = norm(sub(xa, c)) - r;
                            let d_b = r - norm(sub(xb, c));
                            let beta = if extrapolate { morris_beta(d_a, d_b, d_min) } else { 1.0 };
                            (beta, add(vel, omega_cross(om, sub(xa, c))), sub(xb, c))
                        }
                        Side::Wall => {
                            let w = bd.walls.expect("wall neighbours need walls");
                            let beta = if extrapolate { morris_beta(w.inner_distance(xa), w.outer_distance(xb), d_min) } else { 1.0 };
                            (beta, set.v[bu], xb)
                        }
                    };
                    let k = if central { mu_a * gam * corr[a].s(scale(unit(x_ab), -1.0)) } else { 0.0 };
                    // The centre the wall curves about: the pin's, or a circular wall's.
                    let centre = match (side, bd.pin, bd.walls) {
                        (Side::Tool, Some((c, ..)), _) => Some(c),
                        (Side::Wall, _, Some(WallShape::Circle { c, .. })) => Some(c),
                        _ => None,
                    };
                    let rot = match centre {
                        Some(c) if central => rotation_about(c, xa, xb),
                        _ => [1.0, 0.0],
                    };
                    ops.bnd.push(BndNb { side, b, c: -mu_a * lap / moment[a], k, rot, beta, vw_a, v_b: set.v[bu], g_all: [0.0; 2], vgrad, x_ab, x_b: x_rel });
                }
            };
            if bd.pin.is_some() {
                push_bnd(Side::Tool, bd.tool, &nb.wt);
            }
            if bd.walls.is_some() {
                push_bnd(Side::Wall, bd.wall, &nb.wl);
            }
            let ia = inv2(b_all);
            let iw = inv2(b_w);
            let mut gmu = [0.0; 2];
            for w in ops.work.iter_mut() {
                w.g_all = mat_vec(ia, w.vgrad);
                w.g_w = mat_vec(iw, w.vgrad);
                if need_grad_mu {
                    gmu = add(gmu, scale(w.g_w, mu[w.b as usize] - mu_a));
                }
            }
            // The pin's wall layer (`wall_layer.rs`): the tool pairs see the layer's viscosity.
            if wall_layer && ops.bnd.iter().any(|w| w.side == Side::Tool) {
                let (c, r, _, _) = bd.pin.expect("tool neighbours need a pin");
                let ta = work.temp[a];
                let mut grad_t = [0.0; 2];
                for w in ops.work.iter() {
                    grad_t = add(grad_t, scale(w.g_w, work.temp[w.b as usize] - ta));
                }
                let rel = sub(xa, c);
                let dist = norm(rel);
                let t_w = wall_temperature(ta, grad_t, scale(rel, 1.0 / dist), dist - r);
                // The layer's viscosity relative to the law's at T_a (exactly 1 where T_w = T_a),
                // applied to the iterate mu_a (the Picard iteration's, `picard.rs`).
                let eps = work.strain_rate[a];
                let f = layer_viscosity(&model.law, ta, t_w, eps, xa) / model.law.mu_at(ta, eps, xa);
                let mu_w = f * mu_a;
                for w in ops.bnd.iter_mut().filter(|w| w.side == Side::Tool) {
                    w.c *= f;
                    w.k *= f;
                }
                ops.wall = Some((t_w - ta, mu_w));
            }
            for w in ops.bnd.iter_mut() {
                w.g_all = mat_vec(ia, w.vgrad);
                if need_grad_mu {
                    // mu of a boundary pair at the pair midpoint (which lies on the wall on
                    // average), extrapolated with grad mu, instead of mu_a: where mu varies across
                    // the first layer (V4b: 9% over dx/2) mu_a misstates the wall traction.
                    let mu_mid = (mu_a - 0.5 * dot(gmu, w.x_ab)).clamp(0.5 * mu_a, 2.0 * mu_a);
                    w.c *= mu_mid / mu_a;
                }
            }
            // Cap |grad mu| h at GRAD_MU_CAP mu_a: the non-conservative term E = (grad v)^T grad mu
            // would otherwise dominate the Laplacian (and make the operator indefinite) on the
            // soft side of a front where mu jumps by orders of magnitude within one spacing (the
            // weld's hot layer at the pin: 2e5 next to 2e8 Pa s). V4b has |grad mu| h / mu =
            // 2 h / r <= 0.52 and is untouched.
            let gn = norm(gmu);
            let cap = GRAD_MU_CAP * mu_a / model.h;
            if gn > cap {
                gmu = scale(gmu, cap / gn);
            }
            ops.grad_mu = gmu;
            ops
        })
        .collect()
}

/// x / |x| (zero for zero).
#[inline]
pub fn unit(x: V2) -> V2 {
    let r = norm(x);
    if r > 0.0 {
        scale(x, 1.0 / r)
    } else {
        [0.0; 2]
    }
}

fn add2(a: [[f64; 2]; 2], b: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    [[a[0][0] + b[0][0], a[0][1] + b[0][1]], [a[1][0] + b[1][0], a[1][1] + b[1][1]]]
}

/// Velocity gradient L_ij = dv_i/dx_j of particle a (corrected, boundary particles at their velocity).
pub fn velocity_gradient(ops: &ParticleOps, a: usize, v: &[V2]) -> [[f64; 2]; 2] {
    let va = v[a];
    let mut l = [[0.0; 2]; 2];
    let mut acc = |dv: V2, g: V2| {
        for i in 0..2 {
            for j in 0..2 {
                l[i][j] += dv[i] * g[j];
            }
        }
    };
    for w in &ops.work {
        acc(sub(v[w.b as usize], va), w.g_all);
    }
    for w in &ops.bnd {
        acc(sub(w.ghost(va), va), w.g_all);
    }
    l
}
