//! Heat losses (paper eq 50, term -h (T_a - T_ref)).
//!
//! - Edges: convection h_edge (T - T0) per unit edge area through the plate edges. A workpiece
//!   particle within dx/2 + dx/2 = dx of an edge carries the flux of a strip of edge of length dx
//!   (per unit thickness): its loss is h_edge (T - T0) dx / m_a per unit mass.
//! - Faces: q = 2 h_face (T - T0) / e per unit volume (both faces of a plate of thickness e),
//!   i.e. 2 h_face (T - T0) / (e rho) per unit mass.

/// Edge loss per unit mass (W/kg) of a particle of mass `m` (kg/m) that carries `edge_length` (m) of edge.
#[inline(always)]
pub fn edge_loss(h_edge: f64, t: f64, t0: f64, edge_length: f64, m: f64) -> f64 {
    h_edge * (t - t0) * edge_length / m
}

/// Face loss per unit mass (W/kg).
#[inline(always)]
pub fn face_loss(h_face: f64, t: f64, t0: f64, thickness: f64, rho: f64) -> f64 {
    2.0 * h_face * (t - t0) / (thickness * rho)
}
