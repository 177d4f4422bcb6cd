//! Between solves the particles move with the last solved velocity field carried with the pin
//! (the flow is nearly steady in the frame that translates with the tool): a snapshot holds the
//! solved cloud (workpiece, tool and wall particles, positions relative to the pin centre at the
//! solve) and is sampled by first-order moving least squares (exact for linear fields, also at
//! the one-sided support next to the pin), the same fit as `probe.rs`. The fit's weights are
//! Wendland C2 with the run's h (support 2h) whatever the run's kernel: sampling is an
//! interpolation of the solved field, not part of the discretisation, and a compact polynomial
//! weight costs a fifth of the 3h Gaussian (21 instead of 49 points, no exponential). The fit is
//! made once per solve at the nodes of two grids (`grid_field.rs`): spacing dx/4 in a box of
//! half-width R + 10 h around the pin, where the shear layer is, and dx/2 elsewhere; particles
//! read the field by bilinear interpolation (the difference to fitting at each particle is
//! measured in `tests.rs`).
//!
//! Advection is the explicit midpoint rule (RK2), x^(n+1) = x^n + dt v(x^n + dt/2 v(x^n), t + dt/2):
//! around the pin a first-order step would spiral particles outwards by O(dtheta^2) per step.
//! Particle shifting (Skillen et al. 2013, Fickian form): dr_a = -C h |v_a| dt grad C_a with
//! grad C_a = sum_b V_b grad_a W_ab over every set (walls and pin included, so particles are kept
//! off them), capped at 0.1 dx per step; the temperature follows, T_a += dr_a . grad T_a.
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::grid_field::GridField;
use super::pair_weights::PairWeights;
use crate::kernel::{Kernel, KernelKind};
use crate::model::Model;
use crate::neighbors::{CellGrid, NeighborList};
use crate::particles::ParticleSet;
use crate::vec2::{add, dot, norm, scale, sub, V2};

pub struct Snapshot {
    /// The solved cloud (what a checkpoint stores).
    pub p: SnapshotParts,
    pub grid: CellGrid,
    /// Weight of the moving-least-squares fit (Wendland C2, the run's h).
    pub weight: Kernel,
    /// The fit at grid nodes: fine around the pin (if any), coarse over everything.
    pub fine: Option<GridField>,
    pub coarse: Option<GridField>,
}

/// Grid spacings over dx: around the pin, and elsewhere.
pub const FINE_SPACING_OVER_DX: f64 = 0.25;
pub const COARSE_SPACING_OVER_DX: f64 = 0.5;
/// Half-width of the fine box beyond the pin radius, over h.
pub const FINE_MARGIN_OVER_H: f64 = 10.0;

/// What a snapshot is made of: the solved cloud and what the fit needs. The grids and the cell
/// grid are a deterministic function of these (`Snapshot::from_parts`), so a checkpoint stores
/// the parts and a restored run samples the same field bit for bit.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SnapshotParts {
    /// Pin centre at the solve (zero without a pin).
    pub centre: V2,
    pub x: Vec<V2>,
    pub v: Vec<V2>,
    /// Plastic heating beta 2 mu D:D (W/m3) of the workpiece (0 on boundaries).
    pub dd: Vec<f64>,
    /// The same heating per unit viscosity, q / mu = beta 2 D:D (W/(m3 Pa s)), of the workpiece
    /// at the solve (0 on boundaries): with `dd` it gives the viscosity the solve had where a
    /// particle now is (`heating_viscosity`).
    pub dd_per_mu: Vec<f64>,
    pub vol: Vec<f64>,
    pub vmax: f64,
    /// Pin radius and translation velocity at the solve (`pin_no_penetration`).
    pub pin: Option<(f64, V2)>,
}

impl Snapshot {
    pub fn new(model: &Model, centre: V2, sets: [&ParticleSet; 3], dd_work: &[f64], mu_work: &[f64]) -> Snapshot {
        let (mut x, mut v, mut dd, mut vol) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut dd_per_mu = Vec::new();
        let mut vmax: f64 = 0.0;
        for (k, s) in sets.iter().enumerate() {
            for i in 0..s.len() {
                x.push(model.periodic.wrap(sub(s.x[i], centre)));
                v.push(s.v[i]);
                dd.push(if k == 0 { dd_work[i] } else { 0.0 });
                dd_per_mu.push(if k == 0 && mu_work[i] > 0.0 { dd_work[i] / mu_work[i] } else { 0.0 });
                vol.push(s.mass[i] / s.rho[i]);
                if k == 0 {
                    vmax = vmax.max(norm(s.v[i]));
                }
            }
        }
        let pin = model.pin.map(|p| (p.radius, p.motion.velocity));
        Snapshot::from_parts(model, SnapshotParts { centre, x, v, dd, dd_per_mu, vol, vmax, pin })
    }

    /// The snapshot of `parts`: the cell grid of the cloud and the fit at the grids' nodes.
    pub fn from_parts(model: &Model, parts: SnapshotParts) -> Snapshot {
        let weight = Kernel::new(KernelKind::WendlandC2, 2, model.h);
        let grid = CellGrid::build(&parts.x, weight.support_radius(), model.periodic);
        let mut snap = Snapshot { p: parts, grid, weight, fine: None, coarse: None };
        if !snap.p.x.is_empty() {
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for p in &snap.p.x {
                for c in 0..2 {
                    lo[c] = lo[c].min(p[c]);
                    hi[c] = hi[c].max(p[c]);
                }
            }
            let fit = |p: V2| {
                let (v, q) = snap.sample_mls(model, p);
                [v[0], v[1], q[0], q[1]]
            };
            let coarse = GridField::build(lo, hi, COARSE_SPACING_OVER_DX * model.dx, model.periodic, fit);
            let fine = model.pin.map(|pin| {
                let half = pin.radius + FINE_MARGIN_OVER_H * model.h;
                let (flo, fhi) = ([(-half).max(lo[0]), (-half).max(lo[1])], [half.min(hi[0]), half.min(hi[1])]);
                GridField::build(flo, fhi, FINE_SPACING_OVER_DX * model.dx, crate::neighbors::Periodicity::none(), fit)
            });
            snap.fine = fine;
            snap.coarse = Some(coarse);
        }
        snap
    }

    /// The parts this snapshot was made of (for a checkpoint).
    pub fn parts(&self) -> SnapshotParts {
        self.p.clone()
    }

    /// The field at `p` (relative to the pin centre at the solve) that particles move with: the
    /// grids' (`sample_grid`), its velocity made tangent to the pin at the pin's surface
    /// (`pin_no_penetration`).
    pub fn sample(&self, model: &Model, p: V2) -> (V2, [f64; 2]) {
        let (v, q) = self.sample_grid(model, p);
        (self.pin_no_penetration(model, p, v), q)
    }

    /// The no-penetration condition of the pin's surface r = R on the sampled velocity. The
    /// discrete solution meets the tool's velocity condition only through the pair sums, so the
    /// interpolated field has a normal component at r = R (dx = 0.3 mm weld: (v - V).e_r up to
    /// 1.4e-2 omega R at the surface, mean over the circle below 1e-3 omega R: the material is
    /// carried in on one side and out on the other), which moved particles of the layer at
    /// the pin across its surface (`keep_out_of_pin`). Within a band of width h outside the pin
    /// the wall's normal velocity is taken out with a linear weight,
    ///
    /// ```text
    /// v(p) <- v(p) - phi(r) [(v(R e) - V) . e] e,   e = p / r,   phi = 1 - (r - R)/h on [R, R + h], 1 for r < R, 0 beyond
    /// ```
    ///
    /// (V the pin's translation velocity; relative to the pin the tool's own velocity omega e_z x p
    /// is tangent to the circle), so the field is exactly tangent at r = R and unchanged beyond
    /// R + h; a particle approaching the surface slows down in r as (r - R) and the midpoint rule
    /// no longer carries it across.
    pub fn pin_no_penetration(&self, model: &Model, p: V2, v: V2) -> V2 {
        let Some((radius, vp)) = self.p.pin else { return v };
        let p = model.periodic.wrap(p);
        let r = norm(p);
        let band = model.h;
        if r >= radius + band || r <= 0.0 {
            return v;
        }
        let e = scale(p, 1.0 / r);
        let (vw, _) = self.sample_grid(model, scale(e, radius));
        let vr_wall = dot(sub(vw, vp), e);
        let phi = if r <= radius { 1.0 } else { 1.0 - (r - radius) / band };
        sub(v, scale(e, phi * vr_wall))
    }

    /// The field at `p` (relative to the pin centre at the solve): bilinear on the grids.
    pub fn sample_grid(&self, model: &Model, p: V2) -> (V2, [f64; 2]) {
        let p = model.periodic.wrap(p);
        let g = match (&self.fine, &self.coarse) {
            (Some(f), _) if f.contains(p) => f,
            (_, Some(c)) => c,
            _ => return self.sample_mls(model, p),
        };
        let s = g.sample(p);
        ([s[0], s[1]], [s[2], s[3]])
    }

    /// The moving-least-squares fit of the snapshot's field at `p` (relative to the pin centre):
    /// (v, [heating q (W/m3), q / mu (W/(m3 Pa s))]).
    pub fn sample_mls(&self, model: &Model, p: V2) -> (V2, [f64; 2]) {
        let k = self.weight;
        let sp = &self.p;
        let (m, rhs) = crate::mls::moments(&self.grid, &sp.x, model.periodic.wrap(p), model.periodic, k.support_radius(), |b, r| sp.vol[b] * k.w(r), |b| {
            [sp.v[b][0], sp.v[b][1], sp.dd[b], sp.dd_per_mu[b]]
        });
        if m[0][0] <= 0.0 {
            return ([0.0; 2], [0.0; 2]);
        }
        let out = crate::mls::values(m, rhs);
        ([out[0], out[1]], [out[2].max(0.0), out[3].max(0.0)])
    }
}

/// The viscosity the solve had at a sampled point, mu_loc = q_loc / (q / mu)_loc from the
/// snapshot's two heating fields `sampled` = [q, q / mu] (`Snapshot::sample`), or `mu_own` (the
/// particle's own mu at the solve) where the solve had no heating there. Between solves the
/// heating of a particle is q_loc min(1, mu(T_a) / mu_loc) (`heat.rs`): the location's strain
/// rate at the particle's own viscosity, capped at the location's power density.
///
/// Referring the particle's mu(T_a) to its own mu at the solve instead (before 2026-12-14,
/// eighth session) gave a particle that was soft at the solve and has since moved to where the
/// solve's material was stiffer that material's whole power density: at dx = 0.35 mm on V8-qs
/// single particles next to the pin heated at about 160 K/s past the viscosity law's floor
/// within the 20 steps between solves (up to 503 C against T_melt 502 C), and a conducting
/// spot that hot is gone within one step of the next solve.
pub fn heating_viscosity(sampled: [f64; 2], mu_own: f64) -> f64 {
    let [q, q_per_mu] = sampled;
    if q > 0.0 && q_per_mu > 0.0 {
        q / q_per_mu
    } else {
        mu_own
    }
}

/// First stage of the midpoint rule: the snapshot's velocity and heating at every position
/// `x` (pin centre at `c0`, the start of the step). With the coupled model's flow zone
/// (`zone.rs`) only the particles within its solved set move: the others get zero (the
/// snapshot's field is zero at the held ring and undefined beyond it).
pub fn sample_all(model: &Model, snap: &Snapshot, x: &[V2], c0: V2) -> Vec<(V2, [f64; 2])> {
    x.par_iter()
        .map(|&x| match model.zone {
            Some(z) if !z.moves(x, c0) => ([0.0; 2], [0.0; 2]),
            _ => snap.sample(model, sub(x, c0)),
        })
        .collect()
}

/// Moves the particles by the midpoint rule x += dt v(x + dt/2 v1, t + dt/2), with `v1` the first
/// stage (`sample_all`) and `c_mid` the pin centre at t + dt/2; with a flow zone, the particles
/// outside its solved set at the start of the step (pin centre `c0`) stay. Returns the midpoint
/// velocity of every particle.
pub fn advect(model: &Model, snap: &Snapshot, set: &mut ParticleSet, dt: f64, first: &[(V2, [f64; 2])], c0: V2, c_mid: V2) -> Vec<V2> {
    let res: Vec<(V2, V2)> = set
        .x
        .par_iter()
        .zip(first.par_iter())
        .map(|(&x, &(v1, _))| {
            if let Some(z) = model.zone {
                if !z.moves(x, c0) {
                    return (x, [0.0; 2]);
                }
            }
            let xm = add(x, scale(v1, 0.5 * dt));
            let (v2, _) = snap.sample(model, sub(xm, c_mid));
            (model.periodic.wrap(add(x, scale(v2, dt))), v2)
        })
        .collect();
    let mut vs = Vec::with_capacity(res.len());
    for (i, (x, v)) in res.into_iter().enumerate() {
        set.x[i] = x;
        vs.push(v);
    }
    vs
}

/// Particle shifting with the temperature correction, planned at the start-of-step positions
/// (after heat, before advection): dr_a = -C h |v_a| dt grad C_a (capped at 0.1 dx), with v_a the
/// first-stage velocity, and grad T_a = sum_b fv_ab x_ab (T_b - T_a) for dT_a = dr_a . grad T_a.
/// Returns (dr_a, grad T_a), applied by `apply_shift` after the advection.
pub fn plan_shift(model: &Model, coef: f64, dt: f64, work: &ParticleSet, w: &PairWeights, ww: &NeighborList, first: &[(V2, [f64; 2])]) -> Vec<(V2, V2)> {
    let per = model.periodic;
    let h = model.h;
    let cap = 0.1 * model.dx;
    (0..work.len())
        .into_par_iter()
        .map(|a| {
            if coef <= 0.0 {
                return ([0.0; 2], [0.0; 2]);
            }
            let xa = work.x[a];
            let mut gt = [0.0; 2];
            let lo = ww.offsets[a] as usize;
            for (&b, &f) in ww.row(a).iter().zip(&w.fv[lo..]) {
                let b = b as usize;
                let x_ab = per.min_image(sub(xa, work.x[b]));
                gt = add(gt, scale(x_ab, f * (work.temp[b] - work.temp[a])));
            }
            let mut dr = scale(w.grad_c[a], -coef * h * norm(first[a].0) * dt);
            let len = norm(dr);
            if len > cap {
                dr = scale(dr, cap / len);
            }
            (dr, gt)
        })
        .collect()
}

/// Closest distance to the pin's surface, over dx, to which a shift may bring a particle.
pub const SHIFT_PIN_GAP_MIN: f64 = 0.25;

/// The shift towards the pin, limited: with the pin centre `centre`, a particle at distance
/// g = r - R from the surface moves inwards by at most max(0, g - SHIFT_PIN_GAP_MIN dx) (the radial
/// component of dr is clipped, the tangential one kept; advection alone brings a particle
/// closer). The concentration gradient counts the tool particles, which sit from half a spacing
/// inside R, so where the layer at the pin is denser than the tool's rings -grad C points into
/// the pin: measured on the coarse weld (`no_particle_ends_a_step_inside_the_pin`), every
/// particle put back by `keep_out_of_pin` once the sampled field was made tangent
/// (`Snapshot::pin_no_penetration`) had been shifted there (7 with shifting, 0 without).
pub fn limit_shift_at_pin(model: &Model, x: V2, dr: V2, centre: V2) -> V2 {
    let Some(pin) = model.pin else { return dr };
    let d = model.periodic.min_image(sub(x, centre));
    let r = norm(d);
    if r <= 0.0 {
        return dr;
    }
    let e = scale(d, 1.0 / r);
    let dn = dot(dr, e);
    let floor = -(r - pin.radius - SHIFT_PIN_GAP_MIN * model.dx).max(0.0);
    if dn < floor {
        add(dr, scale(e, floor - dn))
    } else {
        dr
    }
}

/// Applies the plan at the advected positions (pin centre `centre`), the shift limited at the pin
/// (`limit_shift_at_pin`). The correction dT_a = dr_a . grad T_a re-samples the temperature field at
/// the moved points, and its heat sum_a m_a c_p,a dT_a is the change of the quadrature of the
/// same field, not zero (0.4% of the heat generated by t = 0.3 s on a 1-mm weld). That change
/// E is taken back from the shifted particles in proportion to their own correction,
/// dT_a' = dT_a - E |dT_a| / sum_b m_b c_p,b |dT_b| (|dT_a'| <= 2 |dT_a|; a conservative fixer,
/// as remapping schemes use), so shifting neither creates nor destroys heat and the energy
/// ledger closes to rounding.
pub fn apply_shift(model: &Model, work: &mut ParticleSet, plan: &[(V2, V2)], centre: V2) {
    let cp = |a: usize| if model.second.is_some() { model.thermal_at(work.x0[a]).specific_heat } else { model.work_thermal.specific_heat };
    let moves: Vec<(V2, f64)> = plan
        .iter()
        .enumerate()
        .map(|(a, &(dr, gt))| {
            let dr = limit_shift_at_pin(model, work.x[a], dr, centre);
            (dr, dot(dr, gt))
        })
        .collect();
    let (mut e, mut w) = (0.0, 0.0);
    for (a, &(_, dtemp)) in moves.iter().enumerate() {
        let mc = work.mass[a] * cp(a);
        e += mc * dtemp;
        w += mc * dtemp.abs();
    }
    let fix = if w > 0.0 { e / w } else { 0.0 };
    for (a, &(dr, dtemp)) in moves.iter().enumerate() {
        work.x[a] = model.periodic.wrap(add(work.x[a], dr));
        work.temp[a] += dtemp - fix * dtemp.abs();
    }
}

/// Fraction of dx outside the pin's radius where a particle that crossed into the pin is put
/// back (`keep_out_of_pin`).
pub const PIN_CLEARANCE: f64 = 0.1;

/// Non-penetration of the pin, the last line of defence (the sampled field is tangent at the
/// surface, `Snapshot::pin_no_penetration`, and shifts stop short of it, `limit_shift_at_pin`;
/// the coarse weld's test asserts this finds none): a particle (workpiece or tracer) that the step has carried inside
/// the pin's radius R (the effective wall of the tool particles, which sit from half a spacing
/// inside it) is put back on the same ray at R + PIN_CLEARANCE dx. The midpoint rule's radial
/// error and shifting move a few particles of the layer at the pin across R by a fraction of dx;
/// without this a particle that got deeper stayed inside the rotating tool, took its shear and
/// overheated (dx = 0.2 mm: 17 particles up to 6 dx deep by t = 2 s, T_max 666 C at 9 s).
/// Returns how many particles were put back.
pub fn keep_out_of_pin(model: &Model, set: &mut ParticleSet, centre: V2) -> u64 {
    let Some(pin) = model.pin else { return 0 };
    let r_min = pin.radius + PIN_CLEARANCE * model.dx;
    let mut n = 0;
    for x in set.x.iter_mut() {
        let d = sub(*x, centre);
        let r = norm(d);
        if r < pin.radius {
            let dir = if r > 0.0 { scale(d, 1.0 / r) } else { [1.0, 0.0] };
            *x = add(centre, scale(dir, r_min));
            n += 1;
        }
    }
    n
}
