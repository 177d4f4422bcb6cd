//! Small helpers for 2D vectors stored as `[f64; 2]`.

pub type V2 = [f64; 2];

#[inline(always)]
pub fn add(a: V2, b: V2) -> V2 {
    [a[0] + b[0], a[1] + b[1]]
}
#[inline(always)]
pub fn sub(a: V2, b: V2) -> V2 {
    [a[0] - b[0], a[1] - b[1]]
}
#[inline(always)]
pub fn scale(a: V2, s: f64) -> V2 {
    [a[0] * s, a[1] * s]
}
#[inline(always)]
pub fn dot(a: V2, b: V2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
#[inline(always)]
pub fn norm(a: V2) -> f64 {
    dot(a, a).sqrt()
}
/// z component of a x b.
#[inline(always)]
pub fn cross(a: V2, b: V2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
/// (w e_z) x r.
#[inline(always)]
pub fn omega_cross(w: f64, r: V2) -> V2 {
    [-w * r[1], w * r[0]]
}
