//! Property tests: the cell-grid search against the brute-force oracle, grid ordering,
//! and permutation round trips.

use super::*;
use proptest::prelude::*;

/// A random test scene: a source cloud, a destination cloud, a radius, a cell size and a
/// periodicity, all built from unit-square samples so that extents, densities and radius vary
/// together (the radius is set from a mean neighbour count, to keep lists small).
#[derive(Debug, Clone)]
struct Scene {
    src: Vec<[f64; 2]>,
    dest: Vec<[f64; 2]>,
    radius: f64,
    cell_size: f64,
    per: Periodicity,
}

/// Snaps u in [0, 1) to a lattice of spacing 1/k when `k > 0` (duplicate points and pairs at
/// exactly a lattice distance, which may equal the radius).
fn snap(u: f64, k: u32) -> f64 {
    if k == 0 {
        u
    } else {
        (u * k as f64).floor() / k as f64
    }
}

prop_compose! {
    fn scene()(
        src_u in prop::collection::vec((0.0..1.0f64, 0.0..1.0f64), 0..2000),
        dest_u in prop::collection::vec((0.0..1.0f64, 0.0..1.0f64), 0..800),
        x0 in -20.0..20.0f64,
        y0 in -20.0..20.0f64,
        lx in 0.05..4.0f64,
        ly in 0.05..4.0f64,
        neighbours in 0.3..60.0f64,
        cell_factor in 1.0..2.5f64,
        periodic in any::<bool>(),
        unwrapped in any::<bool>(),
        lattice in prop_oneof![Just(0u32), 3u32..40],
    ) -> Scene {
        // Radius for the wanted mean neighbour count (large against the box when points are few).
        let radius = (neighbours * lx * ly / (std::f64::consts::PI * src_u.len().max(1) as f64)).sqrt();
        let per = if periodic { Periodicity::periodic_x(x0, lx) } else { Periodicity::none() };
        // Periodic sources lie in [x0, x0 + lx), or over three periods when `unwrapped`.
        let (sx0, slx) = if periodic && unwrapped { (x0 - lx, 3.0 * lx) } else { (x0, lx) };
        let src = src_u.iter().map(|&(u, v)| [sx0 + slx * snap(u, lattice), y0 + ly * snap(v, lattice)]).collect();
        // Destinations extend one extent (plus a radius) beyond the source box on every side.
        let dest = dest_u
            .iter()
            .map(|&(u, v)| {
                [x0 - lx - radius + (3.0 * lx + 2.0 * radius) * snap(u, lattice), y0 - ly - radius + (3.0 * ly + 2.0 * radius) * snap(v, lattice)]
            })
            .collect();
        // With a lattice, make the radius a lattice distance now and then (exact boundary cases).
        let radius = if lattice > 0 && cell_factor < 1.5 { lx.min(ly) / lattice as f64 } else { radius };
        let cell_size = if cell_factor < 1.2 { radius } else { radius * cell_factor };
        Scene { src, dest, radius, cell_size, per }
    }
}

fn assert_same(got: &NeighborList, want: &NeighborList) -> Result<(), TestCaseError> {
    prop_assert_eq!(got.rows(), want.rows());
    for i in 0..want.rows() {
        prop_assert_eq!(got.row(i), want.row(i), "row {}", i);
    }
    prop_assert_eq!(&got.offsets, &want.offsets);
    prop_assert_eq!(&got.indices, &want.indices);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn grid_search_equals_brute_force(s in scene()) {
        let grid = CellGrid::build(&s.src, s.cell_size, s.per);
        // Same set: j == i left out.
        let got = build_neighbor_list(&s.src, &s.src, &grid, s.radius, true, s.per);
        let want = brute_force_neighbor_list(&s.src, &s.src, s.radius, true, s.per);
        assert_same(&got, &want)?;
        let self_excluded_total = want.total();
        // Distinct sets, destinations partly outside the source bounding box.
        let got = build_neighbor_list(&s.dest, &s.src, &grid, s.radius, false, s.per);
        let want = brute_force_neighbor_list(&s.dest, &s.src, s.radius, false, s.per);
        assert_same(&got, &want)?;
        // The same array passed as distinct sets keeps j == i: one more entry per row.
        let got = build_neighbor_list(&s.src, &s.src, &grid, s.radius, false, s.per);
        prop_assert_eq!(got.total(), self_excluded_total + s.src.len());
        for i in 0..s.src.len() {
            prop_assert!(got.row(i).binary_search(&(i as u32)).is_ok(), "row {} lacks itself", i);
        }
    }

    #[test]
    fn sorted_indices_is_a_cell_ordered_permutation(s in scene()) {
        let grid = CellGrid::build(&s.src, s.cell_size, s.per);
        let perm = grid.sorted_indices();
        prop_assert_eq!(perm.len(), s.src.len());
        let mut seen = vec![false; s.src.len()];
        for &j in perm {
            prop_assert!(!seen[j as usize], "index {} twice", j);
            seen[j as usize] = true;
        }
        for w in perm.windows(2) {
            let (ca, cb) = (grid.cell_index(s.src[w[0] as usize]), grid.cell_index(s.src[w[1] as usize]));
            prop_assert!(ca < cb || (ca == cb && w[0] < w[1]), "order broken at {:?}", w);
        }
        let (nx, ny) = grid.dims();
        prop_assert_eq!(grid.cell_start().len(), nx * ny + 1);
        if let Some((_, period)) = s.per.x {
            // floor(period / cell_size) columns (bins carry a 1e-9 relative margin), at least 3:
            // columns are >= cell_size unless 3 are forced, and one more column would be too small.
            prop_assert!(nx >= 3);
            prop_assert!(nx == 3 || period / (nx as f64) >= s.cell_size, "nx {} period {}", nx, period);
            prop_assert!(period / ((nx + 1) as f64) < s.cell_size * (1.0 + 1e-9), "nx {} period {}", nx, period);
        }
    }

    #[test]
    fn permute_round_trip_and_lists_follow_the_permutation(s in scene()) {
        let grid = CellGrid::build(&s.src, s.cell_size, s.per);
        let perm = grid.sorted_indices().to_vec();
        let mut inverse = vec![0u32; perm.len()];
        for (k, &p) in perm.iter().enumerate() {
            inverse[p as usize] = k as u32;
        }
        let sorted = permute(&s.src, &perm);
        prop_assert_eq!(&permute(&sorted, &inverse), &s.src);
        let ids: Vec<u32> = (0..s.src.len() as u32).collect();
        prop_assert_eq!(&permute(&ids, &perm), &perm);
        // Neighbour lists of the reordered set are the original lists relabelled.
        let grid_sorted = CellGrid::build(&sorted, s.cell_size, s.per);
        let a = build_neighbor_list(&s.src, &s.src, &grid, s.radius, true, s.per);
        let b = build_neighbor_list(&sorted, &sorted, &grid_sorted, s.radius, true, s.per);
        for k in 0..sorted.len() {
            let mut mapped: Vec<u32> = b.row(k).iter().map(|&j| perm[j as usize]).collect();
            mapped.sort_unstable();
            prop_assert_eq!(&mapped[..], a.row(perm[k] as usize));
        }
    }
}

#[test]
fn hand_checked_periodic_pairs_across_the_seam() {
    // Period [0, 1): x = 0.02 and x = 0.97 are 0.05 apart through the seam.
    let pts = [[0.02, 0.5], [0.97, 0.5], [0.5, 0.5], [0.97, 0.56]];
    let per = Periodicity::periodic_x(0.0, 1.0);
    let grid = CellGrid::build(&pts, 0.1, per);
    let l = build_neighbor_list(&pts, &pts, &grid, 0.1, true, per);
    assert_eq!(l.row(0), &[1, 3]);
    assert_eq!(l.row(1), &[0, 3]);
    assert!(l.row(2).is_empty());
    assert_eq!(l.row(3), &[0, 1]);
    let open = CellGrid::build(&pts, 0.1, Periodicity::none());
    let l = build_neighbor_list(&pts, &pts, &open, 0.1, true, Periodicity::none());
    assert!(l.row(0).is_empty());
    assert_eq!(l.row(1), &[3]);
}

#[test]
fn square_lattice_neighbour_counts() {
    // Spacing 1, radius 2.6 (strict): 20 neighbours in the interior (|d|^2 in {1,2,4,5}).
    let n = 30;
    let pts: Vec<[f64; 2]> = (0..n * n)
        .map(|k| [(k % n) as f64, (k / n) as f64])
        .collect();
    let grid = CellGrid::build(&pts, 2.6, Periodicity::none());
    let l = build_neighbor_list(&pts, &pts, &grid, 2.6, true, Periodicity::none());
    let centre = 15 * n + 15;
    assert_eq!(l.row(centre).len(), 20);
    assert_eq!(l.row(0).len(), 7); // corner: (1,0) (2,0) (0,1) (0,2) (1,1) (2,1) (1,2)
}

#[test]
#[should_panic(expected = "exceeds the grid's cell size")]
fn rejects_radius_above_cell_size() {
    let pts = [[0.0, 0.0], [1.0, 0.0]];
    let grid = CellGrid::build(&pts, 0.5, Periodicity::none());
    build_neighbor_list(&pts, &pts, &grid, 0.6, true, Periodicity::none());
}
