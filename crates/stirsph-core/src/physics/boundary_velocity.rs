//! Velocity of a boundary particle as the viscous term sees it (Morris, Fox and Zhu 1997).
//!
//! `Extrapolated`: the relative velocity to the wall is extrapolated linearly through the wall,
//! u_B = -(d_B / d_A) u_A in the wall's frame, so that a linear profile ends exactly at the
//! effective wall; in the lab frame
//! v_ab = (v_a - v_w(x_b)) + (beta - 1) (v_a - v_w(x_a)), beta = 1 + d_B / max(d_A, d_min),
//! with v_w the wall's rigid velocity field, d_A >= 0 the distance of a from the wall surface and
//! d_B >= 0 that of b behind it. Morris et al. cap beta at 1.5; with several wall layers filling
//! the support that cap truncates the extrapolation of every layer but the first (the linear
//! profile then ends about one spacing beyond the wall), so the code bounds d_A from below
//! instead (d_min = dx/2, the first lattice layer), which keeps beta <= 1 + support/d_min.
//! `Prescribed`: beta = 1, the boundary particle moves with the wall (paper eq 54).
use crate::vec2::{add, scale, sub, V2};

/// beta = 1 + d_B / max(d_A, d_min) (d_A floored so that a particle touching the wall stays bounded).
#[inline(always)]
pub fn morris_beta(d_a: f64, d_b: f64, d_min: f64) -> f64 {
    1.0 + d_b.max(0.0) / d_a.max(d_min)
}

/// Relative velocity v_ab used by the viscous term for a workpiece particle a and a boundary particle b.
#[inline(always)]
pub fn viscous_relative_velocity(beta: f64, v_a: V2, v_wall_at_b: V2, v_wall_at_a: V2) -> V2 {
    add(sub(v_a, v_wall_at_b), scale(sub(v_a, v_wall_at_a), beta - 1.0))
}
