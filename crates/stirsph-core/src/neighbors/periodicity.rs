//! Optional periodicity along x, and the pair-distance test shared by the cell-grid search
//! and the brute-force oracle (sharing it makes both give bit-identical answers).

/// Optional periodicity along x: `Some((x_min, period))`; the periodic cell is
/// [x_min, x_min + period).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Periodicity {
    pub x: Option<(f64, f64)>,
}

impl Periodicity {
    /// No periodicity.
    pub fn none() -> Self {
        Periodicity { x: None }
    }

    /// Periodic in x with cell [x_min, x_min + period). Panics unless period is finite and > 0.
    pub fn periodic_x(x_min: f64, period: f64) -> Self {
        assert!(
            period > 0.0 && period.is_finite(),
            "periodic_x: period must be > 0, got {period}"
        );
        assert!(
            x_min.is_finite(),
            "periodic_x: x_min must be finite, got {x_min}"
        );
        Periodicity {
            x: Some((x_min, period)),
        }
    }

    /// Folds a separation d = x_a - x_b to its nearest periodic image:
    /// d_x - L round(d_x / L), so that |d_x| <= L/2 (d_x is returned as is when already
    /// |d_x| <= L/2, which also fixes the tie d_x = +-L/2). d_y is unchanged.
    #[inline]
    pub fn min_image(&self, d: [f64; 2]) -> [f64; 2] {
        match self.x {
            None => d,
            // Most pairs need no fold: skip the (library-call) rounding for them.
            Some((_, period)) if d[0].abs() <= 0.5 * period => d,
            Some((_, period)) => [d[0] - period * (d[0] / period).round(), d[1]],
        }
    }

    /// Folds a position into [x_min, x_min + period): x_min + (x - x_min) mod L. y is unchanged.
    #[inline]
    pub fn wrap(&self, p: [f64; 2]) -> [f64; 2] {
        match self.x {
            None => p,
            Some((x_min, period)) => {
                let x = x_min + (p[0] - x_min).rem_euclid(period);
                // rem_euclid of a tiny negative number, or the addition, can round up to exactly
                // x_min + period; that point is the image of x_min.
                let x = if x >= x_min + period { x_min } else { x };
                [x, p[1]]
            }
        }
    }

    /// Squared minimum-image distance |min_image(a - b)|^2: the pair test of both searches
    /// (the cell-grid search inlines exactly this expression).
    #[inline]
    pub(crate) fn dist2(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        let d = self.min_image([a[0] - b[0], a[1] - b[1]]);
        d[0] * d[0] + d[1] * d[1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn none_is_identity() {
        let p = Periodicity::none();
        assert_eq!(p, Periodicity::default());
        assert_eq!(p.min_image([7.5, -3.0]), [7.5, -3.0]);
        assert_eq!(p.wrap([-123.0, 4.0]), [-123.0, 4.0]);
    }

    #[test]
    fn min_image_folds_to_half_period() {
        let p = Periodicity::periodic_x(-1.0, 2.5);
        for (d, expected) in [
            (0.3, 0.3),
            (1.2, 1.2),
            (1.3, -1.2),
            (-1.3, 1.2),
            (5.1, 0.1),
            (-7.4, 0.1),
        ] {
            let m = p.min_image([d, 9.0]);
            assert!(
                (m[0] - expected).abs() < 1e-12,
                "d {d}: {} vs {expected}",
                m[0]
            );
            assert_eq!(m[1], 9.0);
        }
    }

    #[test]
    fn wrap_lands_in_half_open_period() {
        let (x_min, period) = (-1.0, 2.5);
        let p = Periodicity::periodic_x(x_min, period);
        for (x, expected) in [
            (0.0, 0.0),
            (-1.0, -1.0),
            (1.5, -1.0),
            (1.6, -0.9),
            (-3.4, -0.9),
            (26.1, 1.1),
        ] {
            let w = p.wrap([x, 2.0]);
            assert!(
                (w[0] - expected).abs() < 1e-12,
                "x {x}: {} vs {expected}",
                w[0]
            );
            assert_eq!(w[1], 2.0);
        }
        for x in [
            -1e-17 - 1.0,
            x_min + period - 1e-17,
            -1e-300,
            1e6 + 0.3,
            -1e6 - 0.7,
        ] {
            let w = p.wrap([x, 0.0])[0];
            assert!(w >= x_min && w < x_min + period, "x {x} wrapped to {w}");
        }
    }

    #[test]
    #[should_panic(expected = "period")]
    fn rejects_zero_period() {
        Periodicity::periodic_x(0.0, 0.0);
    }
}
