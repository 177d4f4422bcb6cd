//! SPH smoothing kernels W(r, h) for D = 2 and 3.
//!
//! A [`Kernel`] fixes kind, dimension and smoothing length h at construction and precomputes
//! the normalisation alpha_d and 1/h, so that evaluation is a branch on `kind` plus the
//! dimensionless shape of that kind:
//!
//! ```text
//! W(r)        = alpha_d w(q),                 q = r / h, alpha_d = sigma_d / h^d
//! dW/dr       = alpha_d / h   w'(q)
//! dW/dr / r   = alpha_d / h^2 (w'(q) / q)     (finite as r -> 0)
//! grad_a W_ab = (dW/dr / r) x_ab,             x_ab = x_a - x_b
//! ```
//!
//! Kinds (each file holds w(q), w'(q), sigma_d and the support in units of h):
//! * [`cubic_spline`]: M4 cubic spline, the seed paper's eq. (47), support 2h;
//! * [`gaussian`]: Gaussian truncated at 3h and renormalised to unit integral;
//! * [`wendland_c2`]: Wendland C2, support 2h.
//!
//! No global state: all functions take `r >= 0` and return 0 for r at or beyond the support.

pub mod cubic_spline;
pub mod gaussian;
pub mod wendland_c2;

#[cfg(test)]
mod tests;

/// Which kernel shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KernelKind {
    /// M4 cubic spline, paper eq. (47), support 2h. Serialised as `"cubic-spline"`.
    CubicSpline,
    /// Gaussian truncated at 3h and renormalised. Serialised as `"gaussian"`.
    Gaussian,
    /// Wendland C2, support 2h. Serialised as `"wendland-c2"`.
    WendlandC2,
}

impl KernelKind {
    /// All kinds, for loops in tests and tools.
    pub const ALL: [KernelKind; 3] = [
        KernelKind::CubicSpline,
        KernelKind::Gaussian,
        KernelKind::WendlandC2,
    ];

    /// Support radius in units of h: 2 (cubic spline, Wendland C2) or 3 (Gaussian).
    pub fn support_q(self) -> f64 {
        match self {
            KernelKind::CubicSpline => cubic_spline::SUPPORT_Q,
            KernelKind::Gaussian => gaussian::SUPPORT_Q,
            KernelKind::WendlandC2 => wendland_c2::SUPPORT_Q,
        }
    }

    /// Dimensionless normalisation sigma_d = alpha_d h^d. Panics on dim not in {2, 3}.
    pub fn sigma(self, dim: usize) -> f64 {
        match self {
            KernelKind::CubicSpline => cubic_spline::sigma(dim),
            KernelKind::Gaussian => gaussian::sigma(dim),
            KernelKind::WendlandC2 => wendland_c2::sigma(dim),
        }
    }

    #[inline]
    fn shape(self, q: f64) -> f64 {
        match self {
            KernelKind::CubicSpline => cubic_spline::w(q),
            KernelKind::Gaussian => gaussian::w(q),
            KernelKind::WendlandC2 => wendland_c2::w(q),
        }
    }

    #[inline]
    fn shape_dq(self, q: f64) -> f64 {
        match self {
            KernelKind::CubicSpline => cubic_spline::dw_dq(q),
            KernelKind::Gaussian => gaussian::dw_dq(q),
            KernelKind::WendlandC2 => wendland_c2::dw_dq(q),
        }
    }

    #[inline]
    fn shape_dq_over_q(self, q: f64) -> f64 {
        match self {
            KernelKind::CubicSpline => cubic_spline::dw_dq_over_q(q),
            KernelKind::Gaussian => gaussian::dw_dq_over_q(q),
            KernelKind::WendlandC2 => wendland_c2::dw_dq_over_q(q),
        }
    }
}

/// A kernel with kind, dimension (2 or 3) and smoothing length h fixed at construction.
#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    pub kind: KernelKind,
    pub dim: usize,
    pub h: f64,
    inv_h: f64,
    /// 1 / h^2.
    inv_h2: f64,
    support: f64,
    /// support^2.
    support2: f64,
    /// alpha_d = sigma_d / h^d.
    alpha: f64,
    /// alpha_d / h.
    alpha_dr: f64,
    /// alpha_d / h^2.
    alpha_f: f64,
}

impl Kernel {
    /// Panics if `dim` is not 2 or 3, or if `h` is not a finite positive number.
    pub fn new(kind: KernelKind, dim: usize, h: f64) -> Self {
        assert!(
            dim == 2 || dim == 3,
            "Kernel::new: dimension must be 2 or 3, got {dim}"
        );
        assert!(
            h > 0.0 && h.is_finite(),
            "Kernel::new: smoothing length must be > 0, got {h}"
        );
        let inv_h = 1.0 / h;
        let support = kind.support_q() * h;
        let alpha = kind.sigma(dim) * inv_h.powi(dim as i32);
        Kernel {
            kind,
            dim,
            h,
            inv_h,
            inv_h2: inv_h * inv_h,
            support,
            support2: support * support,
            alpha,
            alpha_dr: alpha * inv_h,
            alpha_f: alpha * inv_h * inv_h,
        }
    }

    /// Support radius: 2h (cubic spline, Wendland C2) or 3h (Gaussian).
    #[inline]
    pub fn support_radius(&self) -> f64 {
        self.support
    }

    /// W(r) = alpha_d w(r/h); 0 for r >= support.
    #[inline]
    pub fn w(&self, r: f64) -> f64 {
        if r >= self.support {
            return 0.0;
        }
        self.alpha * self.kind.shape(r * self.inv_h)
    }

    /// dW/dr = (alpha_d / h) w'(r/h); 0 at r = 0 and for r >= support.
    #[inline]
    pub fn dw_dr(&self, r: f64) -> f64 {
        if r >= self.support {
            return 0.0;
        }
        self.alpha_dr * self.kind.shape_dq(r * self.inv_h)
    }

    /// (dW/dr) / r = (alpha_d / h^2) w'(q)/q, finite as r -> 0 (takes its limit at r = 0).
    /// Pair terms use grad_a W_ab = f_over_r(r_ab) x_ab.
    #[inline]
    pub fn f_over_r(&self, r: f64) -> f64 {
        if r >= self.support {
            return 0.0;
        }
        self.alpha_f * self.kind.shape_dq_over_q(r * self.inv_h)
    }

    /// f_over_r(r) from r^2 = |x_ab|^2, for pair loops that have r^2: the Gaussian's w'(q)/q =
    /// -2 exp(-q^2) needs no square root (q^2 = r^2 / h^2), the others take it. Equal to
    /// f_over_r(sqrt(r2)) to rounding (tested), 0 for r2 >= support^2.
    #[inline]
    pub fn f_over_r_sq(&self, r2: f64) -> f64 {
        if !(r2 < self.support2) {
            return 0.0;
        }
        match self.kind {
            KernelKind::Gaussian => self.alpha_f * (-2.0 * gaussian::exp_neg(r2 * self.inv_h2)),
            k => self.alpha_f * k.shape_dq_over_q(r2.sqrt() * self.inv_h),
        }
    }

    /// (W(r), dW/dr / r) together, for pair loops that need both: the Gaussian evaluates its
    /// exponential once. Equal to (`w(r)`, `f_over_r(r)`).
    #[inline]
    pub fn w_and_f_over_r(&self, r: f64) -> (f64, f64) {
        if r >= self.support {
            return (0.0, 0.0);
        }
        let q = r * self.inv_h;
        match self.kind {
            KernelKind::Gaussian => {
                let e = gaussian::exp_neg(q * q);
                (self.alpha * e, self.alpha_f * (-2.0 * e))
            }
            k => (self.alpha * k.shape(q), self.alpha_f * k.shape_dq_over_q(q)),
        }
    }

    /// grad_a W(|x_a - x_b|) in 2D: f_over_r(r) dx, with dx = x_a - x_b and r = |dx|.
    #[inline]
    pub fn grad_w2(&self, dx: [f64; 2], r: f64) -> [f64; 2] {
        let f = self.f_over_r(r);
        [f * dx[0], f * dx[1]]
    }

    /// grad_a W(|x_a - x_b|) in 3D: f_over_r(r) dx, with dx = x_a - x_b and r = |dx|.
    #[inline]
    pub fn grad_w3(&self, dx: [f64; 3], r: f64) -> [f64; 3] {
        let f = self.f_over_r(r);
        [f * dx[0], f * dx[1], f * dx[2]]
    }
}
