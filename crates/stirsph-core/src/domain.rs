//! Geometry of the fluid region and its walls: which points are material, how far a point is from
//! a wall surface (for the Morris boundary velocity), and the reference scales that set the sound
//! speed.
use serde::{Deserialize, Serialize};

use crate::vec2::{norm, sub, V2};

/// The surface bounding the material on the outside (clamped edges or fixed outer walls).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub enum WallShape {
    /// Material inside the rectangle [x0, x1] x [y0, y1].
    Rect { x0: f64, x1: f64, y0: f64, y1: f64 },
    /// Material between y0 and y1 (periodic along x).
    Slab { y0: f64, y1: f64 },
    /// Material inside the circle of the given centre and radius.
    Circle { c: V2, r: f64 },
}

impl WallShape {
    /// Distance (>= 0) from a point inside the material to the wall surface.
    pub fn inner_distance(&self, p: V2) -> f64 {
        match *self {
            WallShape::Rect { x0, x1, y0, y1 } => (p[0] - x0).min(x1 - p[0]).min(p[1] - y0).min(y1 - p[1]).max(0.0),
            WallShape::Slab { y0, y1 } => (p[1] - y0).min(y1 - p[1]).max(0.0),
            WallShape::Circle { c, r } => (r - norm(sub(p, c))).max(0.0),
        }
    }
    /// Distance (>= 0) from a point outside the material (a wall particle) to the wall surface.
    pub fn outer_distance(&self, p: V2) -> f64 {
        match *self {
            WallShape::Rect { x0, x1, y0, y1 } => {
                let dx = (x0 - p[0]).max(p[0] - x1).max(0.0);
                let dy = (y0 - p[1]).max(p[1] - y1).max(0.0);
                dx.hypot(dy)
            }
            WallShape::Slab { y0, y1 } => (y0 - p[1]).max(p[1] - y1).max(0.0),
            WallShape::Circle { c, r } => (norm(sub(p, c)) - r).max(0.0),
        }
    }
    /// True when the point is inside the material region (walls excluded).
    pub fn contains(&self, p: V2) -> bool {
        match *self {
            WallShape::Rect { x0, x1, y0, y1 } => p[0] >= x0 && p[0] <= x1 && p[1] >= y0 && p[1] <= y1,
            WallShape::Slab { y0, y1 } => p[1] >= y0 && p[1] <= y1,
            WallShape::Circle { c, r } => norm(sub(p, c)) <= r,
        }
    }
    /// Like [`WallShape::edge_length`] for the edge x = x1 of a rectangle only (0 for other shapes).
    pub fn edge_length_x_max(&self, p: V2, dx: f64) -> f64 {
        match *self {
            WallShape::Rect { x1, .. } if x1 - p[0] < dx => dx,
            _ => 0.0,
        }
    }
    /// Length of wall surface (m, per unit thickness) that a workpiece particle at `p` carries for
    /// the edge losses: dx for each straight edge it lies within dx of (first lattice layer), 0 for
    /// periodic slabs' open ends; for circles, particles within dx of the surface.
    pub fn edge_length(&self, p: V2, dx: f64) -> f64 {
        match *self {
            WallShape::Rect { x0, x1, y0, y1 } => {
                let mut n = 0.0;
                for d in [p[0] - x0, x1 - p[0], p[1] - y0, y1 - p[1]] {
                    if d < dx {
                        n += 1.0;
                    }
                }
                n * dx
            }
            WallShape::Slab { y0, y1 } => {
                let mut n = 0.0;
                for d in [p[1] - y0, y1 - p[1]] {
                    if d < dx {
                        n += 1.0;
                    }
                }
                n * dx
            }
            WallShape::Circle { .. } => {
                if self.inner_distance(p) < dx {
                    dx
                } else {
                    0.0
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangle_distances() {
        let r = WallShape::Rect { x0: 0.0, x1: 5.0, y0: 0.0, y1: 2.0 };
        assert_eq!(r.inner_distance([1.0, 0.5]), 0.5);
        assert_eq!(r.outer_distance([-0.5, 1.0]), 0.5);
        assert!((r.outer_distance([-3.0, -4.0]) - 5.0).abs() < 1e-12);
        assert!(r.contains([5.0, 2.0]) && !r.contains([5.1, 1.0]));
        assert_eq!(r.edge_length([0.25, 0.25], 0.5), 1.0); // corner particle: two edges
        assert_eq!(r.edge_length([2.0, 1.0], 0.5), 0.0);
    }

    #[test]
    fn x_max_edge_only() {
        let r = WallShape::Rect { x0: 0.0, x1: 5.0, y0: 0.0, y1: 2.0 };
        assert_eq!(r.edge_length_x_max([4.75, 0.25], 0.5), 0.5); // the corner counts x = x1 only
        assert_eq!(r.edge_length_x_max([0.25, 1.0], 0.5), 0.0);
        let c = WallShape::Circle { c: [0.0, 0.0], r: 1.0 };
        assert_eq!(c.edge_length_x_max([0.99, 0.0], 0.5), 0.0);
    }

    #[test]
    fn circle_distances() {
        let c = WallShape::Circle { c: [1.0, 1.0], r: 2.0 };
        assert!((c.inner_distance([1.5, 1.0]) - 1.5).abs() < 1e-12);
        assert!((c.outer_distance([4.0, 1.0]) - 1.0).abs() < 1e-12);
    }
}
