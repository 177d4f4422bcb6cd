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

/// (cos, sin) of the angle from x_a to x_b about `centre` ((1, 0) where either is at the centre).
#[inline(always)]
pub fn rotation_about(centre: V2, x_a: V2, x_b: V2) -> V2 {
    let (ua, ub) = (sub(x_a, centre), sub(x_b, centre));
    let n = (ua[0] * ua[0] + ua[1] * ua[1]).sqrt() * (ub[0] * ub[0] + ub[1] * ub[1]).sqrt();
    if n > 0.0 {
        [(ua[0] * ub[0] + ua[1] * ub[1]) / n, (ua[0] * ub[1] - ua[1] * ub[0]) / n]
    } else {
        [1.0, 0.0]
    }
}

/// Q u for the rotation q = (cos, sin).
#[inline(always)]
pub fn rotate(q: V2, u: V2) -> V2 {
    [q[0] * u[0] - q[1] * u[1], q[1] * u[0] + q[0] * u[1]]
}

/// Relative velocity v_a - v_B of a central (Cleary-type) pair with a boundary particle on a
/// curved wall: the ghost velocity v_B = v_w(x_B) - (beta - 1) Q (v_a - v_w(x_a)), with Q (`q`)
/// the rotation from x_a to x_B about the wall's centre of curvature, so that a's relative
/// (tangential) velocity turns with the wall:
/// v_a - v_B = (v_a - v_w(x_B)) + (beta - 1) Q (v_a - v_w(x_a)).
/// The Morris pair (force along v_ab) does not need the turn; the central pair (force along x_ab)
/// does: the unturned mirror has a radial part at x_B, of order (beta - 1) |u_a| s / R for a
/// tangential offset s, which the central pair projects onto its tangential force (V4 in the
/// quasi-static scheme: u_theta 0.91% instead of 0.31% at dx = 0.25 mm). q = (1, 0) on straight walls.
#[inline(always)]
pub fn central_relative_velocity(beta: f64, v_a: V2, v_wall_at_b: V2, v_wall_at_a: V2, q: V2) -> V2 {
    add(sub(v_a, v_wall_at_b), scale(rotate(q, sub(v_a, v_wall_at_a)), beta - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vec2::{dot, norm};

    /// Shear along a fixed circular wall of radius R about c, u = g (r - R) theta_hat: the turned
    /// ghost velocity of a boundary particle at another angle is the field's own value there,
    /// -g d_B theta_hat_B; the unturned mirror points along theta_hat_a and has a radial part.
    /// A rigid rotation with the wall gives a central pair no relative velocity along x_aB.
    #[test]
    fn turned_ghost_is_the_extrapolated_field_on_a_curved_wall() {
        let (c, r_w, g) = ([0.3, -0.2], 2.5e-3, 40.0);
        let at = |r: f64, th: f64| [c[0] + r * th.cos(), c[1] + r * th.sin()];
        let tang = |th: f64| [-th.sin(), th.cos()];
        let (d_a, d_b, th_a, th_b) = (0.4e-3, 0.7e-3, 0.3, 0.55);
        let (xa, xb) = (at(r_w + d_a, th_a), at(r_w - d_b, th_b));
        let v_a = scale(tang(th_a), g * d_a);
        let beta = morris_beta(d_a, d_b, 0.0);
        let rel = central_relative_velocity(beta, v_a, [0.0; 2], [0.0; 2], rotation_about(c, xa, xb));
        let exact_b = scale(tang(th_b), -g * d_b);
        let err = norm(sub(sub(v_a, rel), exact_b));
        assert!(err < 1e-12 * g * d_b, "turned ghost off by {err}");
        let unturned = viscous_relative_velocity(beta, v_a, [0.0; 2], [0.0; 2]);
        assert!(norm(sub(sub(v_a, unturned), exact_b)) > 0.2 * g * d_b);
        // Rigid rotation of fluid and wall: v = w x (x - c) everywhere.
        let w = 20.0;
        let rigid = |x: V2| [-w * (x[1] - c[1]), w * (x[0] - c[0])];
        let rel = central_relative_velocity(beta, rigid(xa), rigid(xb), rigid(xa), rotation_about(c, xa, xb));
        let e = sub(xa, xb);
        assert!(dot(rel, e).abs() < 1e-12 * w * norm(e) * norm(e), "rigid rotation: e . v_aB = {}", dot(rel, e));
    }
}
