//! Material-point histories of the workpiece (issue #17): what a macrograph and a hardness
//! profile are read against. After every step of length dt, for each workpiece particle a,
//!
//! ```text
//! T_peak,a  <- max(T_peak,a, T_a^(n+1))
//! t_above,a,k <- t_above,a,k + dt   where T_a^(n+1) >= T_k   (each zone threshold T_k)
//! ```
//!
//! (the end-of-step temperature over the step: first order in dt, exact for a temperature that is
//! constant over the step). The explicit scheme's particles are material points; the quasi-static
//! scheme shifts its particles towards uniform spacing by at most 0.1 dx a step, so there the
//! history is the particle's, which drifts from the material it started as by the accumulated
//! shift (its tracers, the exact material points, carry positions only).
use crate::particles::{ParticleSet, MAX_ZONE_THRESHOLDS};

/// Starts the histories at the current state: peak = current temperature, no time above.
pub fn init(set: &mut ParticleSet) {
    set.t_peak = set.temp.clone();
    set.time_above = vec![[0.0; MAX_ZONE_THRESHOLDS]; set.len()];
}

/// Records a step of length `dt` ending at the set's current temperatures; `thresholds_k` in K
/// (at most MAX_ZONE_THRESHOLDS, checked by `Case::validate`).
pub fn record(set: &mut ParticleSet, thresholds_k: &[f64], dt: f64) {
    if set.t_peak.len() != set.len() || set.time_above.len() != set.len() {
        init(set);
    }
    for a in 0..set.len() {
        let t = set.temp[a];
        if t > set.t_peak[a] {
            set.t_peak[a] = t;
        }
        for (k, &tk) in thresholds_k.iter().enumerate().take(MAX_ZONE_THRESHOLDS) {
            if t >= tk {
                set.time_above[a][k] += dt;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A particle heated linearly and cooled back: its peak is the highest temperature of the
    /// steps, its time above each threshold the steps' total length at or above it.
    #[test]
    fn peak_and_time_above_of_a_known_cycle() {
        let mut s = ParticleSet::default();
        s.push(0, [0.0, 0.0], 1.0, 1.0, 300.0, 0);
        init(&mut s);
        let temps = [350.0, 400.0, 450.0, 400.0, 350.0, 300.0];
        for &t in &temps {
            s.temp[0] = t;
            record(&mut s, &[380.0, 420.0], 0.5);
        }
        assert_eq!(s.t_peak[0], 450.0);
        assert_eq!(s.time_above[0][0], 1.5);
        assert_eq!(s.time_above[0][1], 0.5);
        assert_eq!(s.time_above[0][2], 0.0);
        assert!(s.t_peak[0] >= s.temp[0]);
    }
}
