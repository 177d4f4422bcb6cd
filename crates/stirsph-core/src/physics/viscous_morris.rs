//! Viscous term in Morris, Fox and Zhu's form (J. Comput. Phys. 136, 1997), with the
//! harmonic-mean viscosity of the paper's eq 49:
//!
//! a_a = sum_b (m_b / (rho_a rho_b)) 2 mu_bar_ab (x_ab . nabla_a W_ab) / (r^2 + eta^2) v_ab,
//! mu_bar_ab = 2 mu_a mu_b / (mu_a + mu_b).
//!
//! It tends to (mu/rho) Laplacian v and depends on the second moment of the kernel only, so on a
//! regular lattice at h = 1.3 dx it is within about 1% of the continuum for shear (exact after
//! the second-moment renormalisation of `laplacian_moment.rs`, which `schemes/rates.rs` applies
//! through mu_bar), where Cleary's
//! form (`viscous_cleary`, fourth moment) gives 0.86 (cubic spline) or 0.93 (Gaussian) of the
//! viscosity (`tests_viscous_lattice.rs`). The pair force is along v_ab, not x_ab: it conserves
//! linear momentum exactly but angular momentum only to discretisation error (measured in
//! `tests_conservation.rs`).
use crate::vec2::{dot, scale, V2};

/// Viscous acceleration of a due to b (m/s2), physical units.
#[inline(always)]
pub fn viscous_acc_morris(m_b: f64, rho_a: f64, rho_b: f64, mu_bar: f64, v_ab: V2, x_ab: V2, r2: f64, eta2: f64, grad: V2) -> V2 {
    scale(v_ab, m_b / (rho_a * rho_b) * 2.0 * mu_bar * dot(x_ab, grad) / (r2 + eta2))
}
