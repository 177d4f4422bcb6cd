//! Heat conduction, paper eqs 38 and 50 (Cleary and Monaghan 1999):
//! c_p,a dT_a/dt = sum_b (m_b/(rho_a rho_b)) (4 k_a k_b/(k_a + k_b)) (T_a - T_b) (x_ab . nabla_a W_ab)/(r^2 + eta^2).
//! The harmonic mean keeps the flux continuous across a jump in k; the pair term is antisymmetric
//! (heat leaving a enters b), so energy is conserved exactly.
use crate::vec2::{dot, V2};

/// Heat per unit mass of a (W/kg) conducted from b; `vol_b` = m_b / rho_b is b's volume (area in
/// 2D) and `rho_a` the density of a's material (the tool's own density for tool particles).
#[inline(always)]
pub fn conduction(vol_b: f64, rho_a: f64, k_a: f64, k_b: f64, t_a: f64, t_b: f64, x_ab: V2, r2: f64, eta2: f64, grad: V2) -> f64 {
    let ks = k_a + k_b;
    if ks <= 0.0 {
        return 0.0;
    }
    vol_b / rho_a * (4.0 * k_a * k_b / ks) * (t_a - t_b) * dot(x_ab, grad) / (r2 + eta2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{Kernel, KernelKind};
    use crate::physics::laplacian_moment::lattice_moment;

    /// On a square lattice the printed sum applied to T = |x|^2 (Laplacian 4 in 2D) gives
    /// m_L (k / rho) 4 at a particle: 0.9998 / 0.9904 / 0.9627 of it for the cubic spline /
    /// Gaussian / Wendland C2 at h = 1.3 dx. Divided by m_L (`thermal.conduction =
    /// "lattice-normalised"`) it is exact to rounding; the pair term stays antisymmetric.
    #[test]
    fn lattice_normalised_sum_is_exact_for_a_quadratic() {
        let (dx, rho, k) = (5e-4, 2780.0, 140.0);
        for (kind, expect) in [(KernelKind::CubicSpline, 0.9998), (KernelKind::Gaussian, 0.9904), (KernelKind::WendlandC2, 0.9627)] {
            let h = 1.3 * dx;
            let kern = Kernel::new(kind, 2, h);
            let eta2 = 0.01 * h * h;
            let m_l = lattice_moment(&kern, dx, eta2);
            assert!((m_l - expect).abs() < 2e-4, "{kind:?}: m_L = {m_l}");
            let n = (kern.support_radius() / dx).ceil() as i32;
            let mut sum = 0.0;
            for i in -n..=n {
                for j in -n..=n {
                    if i == 0 && j == 0 {
                        continue;
                    }
                    // a at the origin (T_a = 0), b at x_b: x_ab = -x_b, T_b = |x_b|^2.
                    let x_ab = [-(i as f64) * dx, -(j as f64) * dx];
                    let r2 = x_ab[0] * x_ab[0] + x_ab[1] * x_ab[1];
                    let grad = [kern.f_over_r(r2.sqrt()) * x_ab[0], kern.f_over_r(r2.sqrt()) * x_ab[1]];
                    let q = conduction(dx * dx, rho, k, k, 0.0, r2, x_ab, r2, eta2, grad);
                    let q_ba = conduction(dx * dx, rho, k, k, r2, 0.0, [-x_ab[0], -x_ab[1]], r2, eta2, [-grad[0], -grad[1]]);
                    assert!((q + q_ba).abs() <= 1e-12 * q.abs(), "antisymmetric");
                    sum += q;
                }
            }
            let exact = k / rho * 4.0;
            assert!((sum / exact - m_l).abs() < 1e-12, "{kind:?}: printed sum {} of the exact", sum / exact);
            assert!((sum / m_l / exact - 1.0).abs() < 1e-12, "{kind:?}: normalised {}", sum / m_l / exact);
        }
        // 3D: a moment of the same size (the cubic lattice).
        let kern = Kernel::new(KernelKind::Gaussian, 3, 1.3e-3);
        let m3 = lattice_moment(&kern, 1e-3, 0.01 * 1.3e-3 * 1.3e-3);
        assert!(m3 > 0.97 && m3 < 1.01, "3D Gaussian m_L = {m3}");
    }
}
