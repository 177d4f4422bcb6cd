//! The work of the pressure forces in one quasi-static solve: the part of the tool's power that the
//! viscous pair forces do not dissipate, i.e. the whole residual of the weld's energy balance
//! heat = beta x tool power (verification V8-qs) with the central operator.
//!
//! Multiplying the momentum rows of `assembly.rs` by V_a v_a and summing over the workpiece, the
//! central pairs give exactly their dissipation minus the power the tool and the walls supply
//! through them (`flow.rs`, `central_dissipation`), so
//!
//! ```text
//! sum_a V_a q_a / beta = P_visc - Pi,        Pi  = sum_a V_a v_a . (G p)_a
//! P = P_visc + P_p,                          P_p = sum_{a, B in tool, walls} f^p_aB . v_B,
//!                                            f^p_aB = -2 V_a p_a V_B grad_a W_aB
//! heat / beta - P = -(Pi + P_p)                                                (exact)
//! ```
//!
//! with G the corrected pressure gradient of the momentum rows and f^p the boundary pressure pair
//! forces of the reported loads (P is the power of the tool and of moving walls). The identity
//! holds for the central operator only: the Morris and full-stress heatings are beta 2 mu D:D,
//! not their operators' dissipation (test: `pressure_work_is_the_whole_energy_residual`, gap
//! below 1e-10 of P on the weld and on a plane Couette flow).
//!
//! In the continuum Pi + P_p = -int p div v = 0. Discretely -(Pi + P_p) = S + R:
//! S = sum_a V_a p_a (D v)_a, D the corrected divergence of the continuity rows (which make D v
//! equal to eps (h^2/mu_a) Lap p_a), is the work of the pressure stabilisation; R is the defect of
//! the discrete integration by parts (G and D are not adjoint; f^p takes p_B = p_a). Both are
//! reported per solve (the time series' `pressure_power_W_per_m`, `stabilisation_power_W_per_m`),
//! S also over the particles that see the tool.
//!
//! Measured on V8-qs with the heating rule of that time (sixth session, 2026-12-14; the current
//! rule's numbers are below; S and R: means over the solves in [1, 2] s as
//! shares of P, S there summed as V p eps (h^2/mu) Lap p, which the continuity rows make equal to
//! V p (D v) to the solver's tolerance (1-4% apart); `stirsph run cases/verify/energy-balance.toml --set solver.scheme="quasi-static" --set
//! particles.dx=DX`):
//!
//! | dx (mm) | 1 | 0.8 | 0.625 | 0.5 | 0.35 | 0.25 |
//! |---|---|---|---|---|---|---|
//! | V8-qs: heat / (beta work) - 1 over [1, 2] s | -1.14e-3 | -1.31e-3 | -1.60e-3 | -1.47e-3 | -2.88e-3 | -3.92e-3 |
//! | S | -1.71e-3 | -1.86e-3 | -2.34e-3 | -2.67e-3 | -3.93e-3 | -4.74e-3 |
//! | S within R + 3h of the pin | -1.49e-3 | | -2.20e-3 | -2.49e-3 | -2.99e-3 | -2.18e-3 |
//! | R | +5.9e-4 | +5.6e-4 | +7.4e-4 | +1.19e-3 | +1.03e-3 | +7.8e-4 |
//!
//! The residual grew as dx fell (within V8's 1% bound to 0.25 mm), and S was all of it. The
//! case's law (the paper's eq 52, mu = A (T_melt - T)/(T_melt - T_ref), floored at 1e-3 A) goes to
//! its floor at the pin: mu_min 3.0e5, 3.1e5, 2.0e5, 2.0e5, 2.0e5, 2.0e5 Pa s and T_max 501.3,
//! 501.3, 501.5, 501.6, 505.7, 513.8 C (T_melt 502 C) at the six sizes, so the viscosity falls
//! 100-1000-fold within a spacing or two of the wall, and the weld's shear localises there into a
//! layer thinner than the spacing: at t = 2 s the first
//! particle layer turns at 41%, 55%, 64% of the rim speed at dx = 1, 0.5, 0.35 mm (the second at
//! 19%, 31%, 39%), so the flow there is not resolved at any of these sizes; h^2 Lap p / p (rms)
//! there is 0.7, 0.35, 0.26, far from the h^2 fall of a smooth field, and away from the pin about
//! 0.09, 0.06, 0.05 once the particles have moved (0.073, 0.027, 0.016 on the initial lattice).
//! With the floor at 1e-2 A instead (`--set material.linear_temperature.mu_min_fraction=1e-2`,
//! reached at the pin at every size; T_max 524-529 C) the residual falls with dx, slowly:
//! -2.02e-3, -1.73e-3, -1.61e-3 at 1, 0.5, 0.35 mm (S -3.55e-3, -4.67e-3, -5.11e-3, with R
//! growing against it; means over the time-series rows). That pointed at the floor, but the
//! finer runs reached it only through the heating error found in the eighth session (below).
//! S is not the stabilisation's coefficient at work: at 0.5 mm it is -2.67e-3, -2.67e-3, -2.55e-3
//! at eps = 0.25, 0.5, 1 (1 mm: -2.60e-3, -1.71e-3, -1.32e-3) and larger at eps = 0.05 (-3.5e-3,
//! 1 mm -6.0e-3: the odd-even pressure modes come back). Tried, none converges with dx (residual
//! at 1 / 0.8 / 0.625 / 0.5 mm): the stabilisation Laplacian corrected for its first moment, exact
//! for linear p at the wall (-4.3e-4, -8.7e-4, -6.2e-4, -1.05e-3); the divergence with the boundary
//! ghost turned with the pin as the central pairs' (-1.13e-3, -1.13e-3, -1.44e-3, -1.67e-3); twice
//! the particle shifting (1 mm -1.33e-3, 0.5 mm -1.30e-3); the consistent (projection)
//! stabilisation eps (h^2/mu) (Lap p - D G p_last), D G p of the last pressure on the right-hand
//! side (1 mm -1.79e-3, 0.5 mm -0.99e-3), with the first-moment correction as well (-0.76e-3,
//! +2.25e-3). Seventh session: a symmetric pair coefficient in the stabilisation, so that it
//! moves no net volume (sum_a V_a (D v)_a = 0) and its work is a negative quadratic form, with
//! eps h^2 / mu_a replaced by eps h^2 (1/mu_a + 1/mu_b)/2: -7.8e-4, -8.8e-4, -8.7e-4, -1.38e-3
//! at 1 / 0.8 / 0.625 / 0.5 mm (S -2.6e-3 to -3.2e-3); by 2 eps h^2 / (mu_a + mu_b): -4.4e-4,
//! -1.00e-3, -1.11e-3 at 1 / 0.8 / 0.625 mm; by eps h^2 / sqrt(mu_a mu_b): -5.8e-4, -1.28e-3 at
//! 1 / 0.8 mm. None falls with dx (and each moves the 1 mm torque by 1%: 6818 and 6809 against
//! 6891 N m/m); not kept.
//!
//! The layer, measured on each run's last frame (`python/stirsph/post/wall_layer.py`, rerun by
//! `python studies/v8qs_wall_layer.py`; tables in docs/validation.md, V8-qs): the wall stress
//! tau_w = M / (2 pi R^2) is 1.4-1.9e8 Pa, so at the law's floor the velocity gradient at the wall
//! takes the rim speed U within l = U mu_floor / tau_w = 0.05-0.07 mm, 3.8 to 14 times below the
//! spacings run. It is not what made the residual grow: with a velocity solve at every step
//! (`solver.quasi_static.refresh_every = 1`) and the layer as unresolved, the residual fell with
//! dx, -2.23e-3, -2.00e-3, -1.85e-3, -1.48e-3, -1.08e-3 at 1 / 0.8 / 0.625 / 0.5 / 0.35 mm.
//!
//! What made it grow (eighth session): between solves a particle's heating was referred to its
//! own viscosity at the solve (`heat.rs`: q_loc min(1, mu(T_a) / mu_ref,a)), so a particle that
//! was soft at the solve took the whole power density of the stiffer material the solve had
//! where it then was; single particles next to the pin heated past the law's floor in the 20
//! steps between solves (0.35 mm: 0.4 K per step, up to 503 C), and the solves that followed saw
//! those spots. The reference is now the viscosity the solve had at the particle's place
//! (`advection::heating_viscosity`), and with the default 20-step interval the residual falls
//! with dx at about first order, T_max staying below the floor's 501.5 C at every size (2 threads,
//! same command as the table above):
//!
//! | dx (mm) | 1 | 0.8 | 0.625 | 0.5 | 0.35 | 0.25 |
//! |---|---|---|---|---|---|---|
//! | heat / (beta work) - 1 over [1, 2] s | -1.92e-3 | -1.57e-3 | -1.48e-3 | -1.04e-3 | -7.3e-4 | -4.8e-4 |
//! | S / P (means of the time-series rows) | -2.08e-3 | -2.19e-3 | -2.24e-3 | -2.13e-3 | -2.30e-3 | -1.82e-3 |
//! | T_max (C) | 501.1 | 501.1 | 501.2 | 501.3 | 501.3 | 501.4 |
//!
//! S no longer grows, but it does not fall either; R rises against it (about +2e-4 to +1.3e-3),
//! and their sum is what converges.
use rayon::prelude::*;

use super::geometry::{ParticleOps, Side};
use crate::particles::ParticleSet;
use crate::vec2::{add, dot, omega_cross, scale, sub};

/// The pressure forces' part of one solve's energy balance (W/m, per unit thickness).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PressureWork {
    /// -(Pi + P_p) = heat / beta - tool power.
    pub pressure_power: f64,
    /// S = sum_a V_a p_a (D v)_a, the stabilisation's work.
    pub stabilisation_power: f64,
    /// S over the particles with a tool particle in their support.
    pub stabilisation_power_near_tool: f64,
}

/// The terms of the module doc for the solved `work.v`, `work.p` on the operator weights `ops`
/// (Pi is gauge free, P_p and S are not); `pin` is (centre, radius, velocity, angular velocity)
/// of the tool.
pub fn pressure_work(work: &ParticleSet, ops: &[ParticleOps], pin: Option<([f64; 2], f64, [f64; 2], f64)>) -> PressureWork {
    let (vel, om) = pin.map(|(_, _, v, w)| (v, w)).unwrap_or(([0.0; 2], 0.0));
    let parts: Vec<[f64; 4]> = (0..work.len())
        .into_par_iter()
        .map(|a| {
            let o = &ops[a];
            let pa = work.p[a];
            let va = work.v[a];
            let (mut gp, mut div) = ([0.0; 2], 0.0);
            for w in &o.work {
                let b = w.b as usize;
                gp = add(gp, scale(w.g_w, work.p[b] - pa));
                div += dot(w.g_all, sub(work.v[b], va));
            }
            let mut p_bnd = 0.0;
            let mut sees_tool = false;
            for w in &o.bnd {
                div += dot(w.g_all, sub(w.ghost(va), va));
                let v_b = match w.side {
                    // w.x_b is relative to the pin centre: v_B = v_pin + omega x x_B.
                    Side::Tool => {
                        sees_tool = true;
                        add(vel, omega_cross(om, w.x_b))
                    }
                    Side::Wall => w.v_b,
                };
                p_bnd += dot(scale(w.vgrad, -2.0 * o.vol * pa), v_b);
            }
            let s = o.vol * pa * div;
            [o.vol * dot(work.v[a], gp), p_bnd, s, if sees_tool { s } else { 0.0 }]
        })
        .collect();
    let t = parts.iter().fold([0.0; 4], |acc, r| [acc[0] + r[0], acc[1] + r[1], acc[2] + r[2], acc[3] + r[3]]);
    PressureWork { pressure_power: -(t[0] + t[1]), stabilisation_power: t[2], stabilisation_power_near_tool: t[3] }
}
