//! The tool's motion program pose(t): a rigid translation at constant velocity plus a rotation
//! at constant angular velocity about the pin axis (paper eq 54, read as v = v_tool + w e_z x r).
use serde::{Deserialize, Serialize};

use crate::vec2::{add, omega_cross, sub, V2};

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct ToolMotion {
    /// Pin centre at t = 0 (m).
    pub centre0: V2,
    /// Translation velocity (m/s).
    pub velocity: V2,
    /// Angular velocity about +z (rad/s), counter-clockwise positive.
    pub omega: f64,
}

impl ToolMotion {
    /// Pin centre x_c(t) = x_c(0) + v t.
    pub fn centre(&self, t: f64) -> V2 {
        [self.centre0[0] + self.velocity[0] * t, self.centre0[1] + self.velocity[1] * t]
    }
    /// Rotation angle w t (rad).
    pub fn angle(&self, t: f64) -> f64 {
        self.omega * t
    }
    /// Position at time t of a body point given in the body frame (relative to the centre, at angle 0).
    pub fn place(&self, t: f64, body: V2) -> V2 {
        let (s, c) = self.angle(t).sin_cos();
        add(self.centre(t), [c * body[0] - s * body[1], s * body[0] + c * body[1]])
    }
    /// Rigid velocity field of the tool at point x and time t: eq 54, v = v_tool + w e_z x (x - x_c).
    pub fn velocity_at(&self, t: f64, x: V2) -> V2 {
        add(self.velocity, omega_cross(self.omega, sub(x, self.centre(t))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m() -> ToolMotion {
        ToolMotion { centre0: [7e-3, 10e-3], velocity: [2e-3, 0.0], omega: 20.0 }
    }

    #[test]
    fn centre_reaches_plate_centre_at_nine_seconds() {
        let c = m().centre(9.0);
        assert!((c[0] - 25e-3).abs() < 1e-15 && (c[1] - 10e-3).abs() < 1e-15);
    }

    #[test]
    fn placed_points_move_with_the_rigid_velocity() {
        // d/dt place(t, b) equals velocity_at(t, place(t, b)) (central difference, O(dt^2)).
        let mo = m();
        let b = [2.0e-3, -1.0e-3];
        for &t in &[0.0, 0.3, 4.5] {
            let dt = 1e-6;
            let p1 = mo.place(t + dt, b);
            let p0 = mo.place(t - dt, b);
            let fd = [(p1[0] - p0[0]) / (2.0 * dt), (p1[1] - p0[1]) / (2.0 * dt)];
            let v = mo.velocity_at(t, mo.place(t, b));
            assert!((fd[0] - v[0]).abs() < 1e-9 && (fd[1] - v[1]).abs() < 1e-9, "{fd:?} {v:?}");
        }
    }

    #[test]
    fn rotation_is_counter_clockwise_and_keeps_radius() {
        let mo = ToolMotion { centre0: [0.0, 0.0], velocity: [0.0, 0.0], omega: 1.0 };
        let p = mo.place(std::f64::consts::FRAC_PI_2, [1.0, 0.0]);
        assert!((p[0]).abs() < 1e-12 && (p[1] - 1.0).abs() < 1e-12);
        let v = mo.velocity_at(0.0, [1.0, 0.0]);
        assert_eq!(v, [0.0, 1.0]);
    }
}
