//! O(N M) brute-force neighbour search: the test oracle for the cell-grid search.

use super::{NeighborList, Periodicity};

/// O(N M) oracle with the same contract as [`super::build_neighbor_list`]: row i holds, in
/// ascending order, every j with |min_image(dest_i - src_j)| < radius (strict), leaving out
/// j == i when `same_set`.
pub fn brute_force_neighbor_list(
    dest: &[[f64; 2]],
    src: &[[f64; 2]],
    radius: f64,
    same_set: bool,
    per: Periodicity,
) -> NeighborList {
    if same_set {
        assert_eq!(
            dest.len(),
            src.len(),
            "same_set: dest and src must be the same array"
        );
    }
    let r2 = radius * radius;
    let mut offsets = Vec::with_capacity(dest.len() + 1);
    let mut indices = Vec::new();
    offsets.push(0u32);
    for (i, &p) in dest.iter().enumerate() {
        for (j, &q) in src.iter().enumerate() {
            if !(same_set && i == j) && per.dist2(p, q) < r2 {
                indices.push(j as u32);
            }
        }
        offsets.push(u32::try_from(indices.len()).expect("more than u32::MAX pairs"));
    }
    NeighborList { offsets, indices }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_hand_checked_case() {
        // Points on a line at x = 0, 1, 2, 3.5; radius 1.6.
        let pts = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.5, 0.0]];
        let l = brute_force_neighbor_list(&pts, &pts, 1.6, true, Periodicity::none());
        assert_eq!(l.row(0), &[1]);
        assert_eq!(l.row(1), &[0, 2]);
        assert_eq!(l.row(2), &[1, 3]);
        assert_eq!(l.row(3), &[2]);
        // Radius exactly 1.5: the pair (2, 3) at distance 1.5 is excluded (strict inequality).
        let l = brute_force_neighbor_list(&pts, &pts, 1.5, true, Periodicity::none());
        assert_eq!(l.row(2), &[1]);
        assert!(l.row(3).is_empty());
        // Periodic with period 4 from 0: 3.5 is 0.5 from 0 and 1.5 from 1 through the seam.
        let l = brute_force_neighbor_list(&pts, &pts, 1.6, true, Periodicity::periodic_x(0.0, 4.0));
        assert_eq!(l.row(0), &[1, 3]);
        assert_eq!(l.row(1), &[0, 2, 3]);
        assert_eq!(l.row(2), &[1, 3]);
        assert_eq!(l.row(3), &[0, 1, 2]);
        // Not the same set: i == j is kept.
        let l = brute_force_neighbor_list(&pts, &pts, 0.5, false, Periodicity::none());
        assert_eq!(l.indices, vec![0, 1, 2, 3]);
    }
}
