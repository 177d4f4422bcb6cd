//! The distribution of the run's time steps, in a size that does not grow with the run: counts
//! per logarithmic bin of BINS_PER_DECADE bins a decade. The median it gives is the geometric
//! centre of the bin that holds the median step, within a factor 10^(1/(2 BINS_PER_DECADE))
//! (0.58%) of the exact median.
use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

pub const BINS_PER_DECADE: f64 = 200.0;

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct DtHistogram {
    /// Bin k holds steps with floor(BINS_PER_DECADE log10 dt) = k.
    pub counts: BTreeMap<i32, u64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl DtHistogram {
    pub fn add(&mut self, dt: f64) {
        if !(dt > 0.0 && dt.is_finite()) {
            return;
        }
        let k = (BINS_PER_DECADE * dt.log10()).floor() as i32;
        *self.counts.entry(k).or_insert(0) += 1;
        self.min = Some(self.min.map_or(dt, |m| m.min(dt)));
        self.max = Some(self.max.map_or(dt, |m| m.max(dt)));
    }

    pub fn count(&self) -> u64 {
        self.counts.values().sum()
    }

    /// The step of rank count / 2 (as the median of a sorted list), to the bin's width; 0 when
    /// empty.
    pub fn median(&self) -> f64 {
        let rank = self.count() / 2;
        let mut seen = 0;
        for (&k, &c) in &self.counts {
            seen += c;
            if seen > rank {
                let centre = 10f64.powf((k as f64 + 0.5) / BINS_PER_DECADE);
                return centre.clamp(self.min.unwrap_or(centre), self.max.unwrap_or(centre));
            }
        }
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The median of a known list to within the bin's half-width, min and max exact.
    #[test]
    fn median_within_a_bin() {
        let mut h = DtHistogram::default();
        let steps: Vec<f64> = (0..1001).map(|i| 1e-4 * (1.0 + i as f64 / 1000.0)).collect();
        for &dt in steps.iter().rev() {
            h.add(dt);
        }
        let exact = steps[500];
        let tol = 10f64.powf(1.0 / BINS_PER_DECADE) - 1.0;
        assert!((h.median() / exact - 1.0).abs() <= tol, "{} vs {exact}", h.median());
        assert_eq!(h.min, Some(1e-4));
        assert_eq!(h.max, Some(steps[1000]));
        assert_eq!(h.count(), 1001);
        assert_eq!(DtHistogram::default().median(), 0.0);
    }
}
