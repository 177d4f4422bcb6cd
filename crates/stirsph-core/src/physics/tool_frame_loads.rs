//! The loads the tool supplies, from the viscous pair forces evaluated in the tool's rigid frame
//! (the quasi-static scheme's loads, `schemes/quasi_static/flow.rs`, brought to the explicit one).
//!
//! The Laplacian (Morris) form's wall traction mu dv/dn is not objective: in the lab frame the
//! Taylor-Couette torque it gives is (R1^2 + R2^2) / (2 R2^2) of the exact one (0.53 for V4).
//! In the frame of a rigid no-slip wall it equals the traction of the full stress
//! mu (grad v + grad v^T) n (there grad v^T n = 0 for div v = 0). So, for a workpiece particle a
//! and a tool particle B, the viscous pair force the tool exerts is evaluated with the relative
//! velocity of the tool frame, where a moves at v_a - v_tool(x_a) and B's ghost velocity is the
//! Morris extrapolation of it through the wall:
//!
//! ```text
//! v'_aB = beta_aB (v_a - v_tool(x_a)),   v_tool(x) = V + omega e_z x (x - c)
//! f_aB  = m_a (a_visc(v'_aB) + a_p,aB) + m_a s a_av,aB       (a_p, a_av: pressure, art. visc.)
//! F     = sum_aB f_aB,   T = sum_aB arm_aB x f_aB,   P = T omega + F . V
//! arm_aB = R (m_aB / |m_aB|),   m_aB = (x_B - c) + x_aB / 2   (pair midpoint relative to c)
//! ```
//!
//! with beta = 1 + d_B / max(d_A, dx/2) (1 for `boundary_velocity = "prescribed"`). The arm is
//! where the pair force crosses the wall: the projection of the pair midpoint on the pin surface
//! (the quasi-static scheme measured 6% low with the arm at the tool particle, 6% high with it at
//! the workpiece particle, V4 at dx = 0.25 mm). The momentum equation keeps the lab-frame pair
//! force, whose support sums are symmetric: only the loads use these.
use crate::vec2::{add, norm, scale, sub, V2};

/// Relative velocity v'_aB = beta (v_a - v_tool(x_a)) of a workpiece particle and a tool particle
/// in the tool's rigid frame.
#[inline(always)]
pub fn tool_frame_relative_velocity(beta: f64, v_a: V2, v_tool_at_a: V2) -> V2 {
    scale(sub(v_a, v_tool_at_a), beta)
}

/// Arm of the pair force about the pin centre: the pair midpoint (x_B - c) + x_aB / 2 projected
/// radially on the pin surface of radius `radius`.
#[inline(always)]
pub fn wall_arm(x_b_rel: V2, x_ab: V2, radius: f64) -> V2 {
    let m = add(x_b_rel, scale(x_ab, 0.5));
    let r = norm(m);
    if r > 0.0 {
        scale(m, radius / r)
    } else {
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vec2::{cross, omega_cross};

    #[test]
    fn rigid_rotation_with_the_tool_exerts_no_force() {
        // A particle moving with the tool's rigid field has no relative velocity in its frame,
        // whatever beta; in the lab frame v_a - v_tool(x_B) would not vanish.
        let (c, om) = ([1e-3, -2e-3], 20.0);
        let xa = [4e-3, 1e-3];
        let va = omega_cross(om, sub(xa, c));
        assert_eq!(tool_frame_relative_velocity(1.7, va, va), [0.0, 0.0]);
        let vr = tool_frame_relative_velocity(2.0, add(va, [1.0, 0.0]), va);
        assert!((vr[0] - 2.0).abs() < 1e-12 && vr[1].abs() < 1e-12);
    }

    #[test]
    fn arm_lies_on_the_pin_surface_along_the_midpoint() {
        let xb = [2.3e-3, 0.1e-3];
        let x_ab = [0.4e-3, 0.3e-3];
        let arm = wall_arm(xb, x_ab, 2.5e-3);
        assert!((norm(arm) - 2.5e-3).abs() < 1e-15);
        let mid = add(xb, scale(x_ab, 0.5));
        assert!(cross(arm, mid).abs() < 1e-18);
    }
}
