//! The neighbour grid against the brute-force oracle: random clouds, pairs at the support
//! boundary, particles leaving the first bounding box, huge bounding boxes, non-finite
//! positions, and the sort order as a permutation.

use proptest::prelude::*;
use sph_core::glam::{DVec2, DVec3};
use sph_core::neighbours::{
    GridError, NeighbourGrid, brute_force_neighbours, brute_force_neighbours_of_point,
};
use sph_core::{Kind, Particles, PermuteScratch, Vector};
use std::time::{Duration, Instant};

/// The grid's neighbours of particle i, sorted; also checks what the callback is given.
fn grid_neighbours<V: Vector>(grid: &NeighbourGrid<V>, positions: &[V], i: usize) -> Vec<usize> {
    let mut found = Vec::new();
    grid.for_each_neighbour(i, |j, r, r2| {
        let expected = positions[i] - positions[j];
        assert_eq!(r, expected, "r_ij of pair ({i}, {j}) must be x_i - x_j");
        assert_eq!(r2, r.length_squared(), "r^2 of pair ({i}, {j})");
        found.push(j);
    });
    found.sort_unstable();
    found
}

fn point_neighbours<V: Vector>(grid: &NeighbourGrid<V>, x: V) -> Vec<usize> {
    let mut found = Vec::new();
    grid.for_each_neighbour_of_point(x, |j, _, _| found.push(j));
    found.sort_unstable();
    found
}

/// Every particle's grid neighbours equal the brute-force ones (as sets, and each found
/// once: a duplicate would survive the sort and fail the comparison).
fn assert_matches_brute_force<V: Vector>(grid: &NeighbourGrid<V>, positions: &[V], h: f64) {
    assert_eq!(grid.len(), positions.len());
    for i in 0..positions.len() {
        let expected = brute_force_neighbours(positions, h, i);
        assert_eq!(
            grid_neighbours(grid, positions, i),
            expected,
            "neighbours of particle {i} at {:?} (h = {h}, hashed = {})",
            positions[i],
            grid.uses_hashing()
        );
    }
}

fn built<V: Vector>(h: f64, positions: &[V], hashed: bool) -> NeighbourGrid<V> {
    let mut grid = NeighbourGrid::new(h);
    if hashed {
        grid = grid.with_max_cells_per_particle(0);
    }
    grid.build(positions);
    assert!(
        grid.uses_hashing() || !hashed,
        "a zero cell budget forces hashing"
    );
    grid
}

fn to_vector<V: Vector>(a: [f64; 3]) -> V {
    V::from_fn(|axis| a[axis])
}

/// (h, positions): up to 200 particles in a box of 0.1 h to 10 h, shifted anywhere in
/// [-100, 100]^D.
fn cloud<V: Vector>() -> impl Strategy<Value = (f64, Vec<V>)> {
    (
        0.01f64..2.0,
        0.1f64..10.0,
        prop::array::uniform3(-100.0f64..100.0),
        prop::collection::vec(prop::array::uniform3(0.0f64..1.0), 1..200),
    )
        .prop_map(|(h, size, offset, unit)| {
            let offset: V = to_vector(offset);
            let positions = unit
                .into_iter()
                .map(|p| offset + to_vector::<V>(p) * (size * h))
                .collect();
            (h, positions)
        })
}

/// Pairs at distance 0.9999 h, h and 1.0001 h in random directions, from random points of a
/// box of a few h (so that pairs also interact with each other).
fn boundary_pairs<V: Vector>() -> impl Strategy<Value = (f64, Vec<V>)> {
    (
        0.01f64..2.0,
        prop::collection::vec(
            (
                prop::array::uniform3(-2.0f64..2.0),
                prop::array::uniform3(-1.0f64..1.0),
                prop::sample::select(vec![0.9999, 1.0, 1.0001]),
            ),
            1..60,
        ),
    )
        .prop_map(|(h, pairs)| {
            let mut positions = Vec::new();
            for (base, direction, factor) in pairs {
                let base: V = to_vector::<V>(base) * h;
                let direction: V = to_vector(direction);
                let unit = if direction.length() > 1e-3 {
                    direction / direction.length()
                } else {
                    V::from_fn(|axis| if axis == 0 { 1.0 } else { 0.0 })
                };
                positions.push(base);
                positions.push(base + unit * (factor * h));
            }
            (h, positions)
        })
}

/// Particles at the origin and at 0.9999 h, h and 1.0001 h along every axis, both ways.
/// x_0 - x_j is exactly -(f h) e_a, so r^2 is computed exactly as h * h for f = 1.
fn axis_pairs<V: Vector>(h: f64) -> (Vec<V>, Vec<usize>) {
    let mut positions = vec![V::ZERO];
    let mut inside = vec![0];
    for axis in 0..V::DIM {
        for sign in [1.0, -1.0] {
            for factor in [0.9999, 1.0, 1.0001] {
                if factor < 1.0 {
                    inside.push(positions.len());
                }
                let e = V::from_fn(|a| if a == axis { sign * factor * h } else { 0.0 });
                positions.push(e);
            }
        }
    }
    (positions, inside)
}

macro_rules! neighbour_tests {
    ($dim:ident, $V:ty) => {
        mod $dim {
            use super::*;

            proptest! {
                #[test]
                fn grid_equals_brute_force((h, positions) in cloud::<$V>()) {
                    assert_matches_brute_force(&built(h, &positions, false), &positions, h);
                }

                #[test]
                fn hashed_grid_equals_brute_force((h, positions) in cloud::<$V>()) {
                    let grid = built(h, &positions, true);
                    prop_assert!(grid.uses_hashing());
                    assert_matches_brute_force(&grid, &positions, h);
                }

                #[test]
                fn pairs_at_the_support_radius_follow_brute_force(
                    (h, positions) in boundary_pairs::<$V>(),
                ) {
                    for hashed in [false, true] {
                        assert_matches_brute_force(&built(h, &positions, hashed), &positions, h);
                    }
                }

                #[test]
                fn points_anywhere_equal_brute_force(
                    (h, positions) in cloud::<$V>(),
                    points in prop::collection::vec(prop::array::uniform3(-3.0f64..3.0), 1..20),
                ) {
                    // Points in a box three times the cloud's, around its first particle.
                    let grid = built(h, &positions, false);
                    let spread = 10.0 * h;
                    for p in points {
                        let x = positions[0] + to_vector::<$V>(p) * spread;
                        prop_assert_eq!(
                            point_neighbours(&grid, x),
                            brute_force_neighbours_of_point(&positions, h, x)
                        );
                    }
                }

                #[test]
                fn particles_moved_outside_the_first_bounds_are_found(
                    (h, mut positions) in cloud::<$V>(),
                    moves in prop::collection::vec(
                        (any::<prop::sample::Index>(), prop::array::uniform3(-1.0f64..1.0)),
                        1..20,
                    ),
                    far in 1.0f64..1e6,
                ) {
                    let mut grid = built(h, &positions, false);
                    // Far out in random directions; some moved particles land together.
                    for (k, (index, direction)) in moves.iter().enumerate() {
                        let i = index.index(positions.len());
                        let step = to_vector::<$V>(*direction) * (far * h);
                        positions[i] = if k % 3 == 2 { positions[0] + step * 1e-6 } else { positions[i] + step };
                    }
                    grid.build(&positions);
                    assert_matches_brute_force(&grid, &positions, h);
                    grid.par_build(&positions);
                    assert_matches_brute_force(&grid, &positions, h);
                }
            }

            #[test]
            fn pair_at_exactly_h_is_excluded() {
                for h in [0.1, 0.25, 1.0 / 3.0, 1e-3, 7.0, 0.0123] {
                    let (positions, inside) = axis_pairs::<$V>(h);
                    for hashed in [false, true] {
                        let grid = built(h, &positions, hashed);
                        assert_eq!(
                            grid_neighbours(&grid, &positions, 0),
                            inside,
                            "h = {h}: only self and the pairs at 0.9999 h are neighbours"
                        );
                        assert_matches_brute_force(&grid, &positions, h);
                    }
                }
            }

            #[test]
            fn lattice_at_two_spacings_per_h() {
                // dx = 0.25, h = 0.5: distances are exact, 2 dx = h is excluded.
                let (dx, h) = (0.25, 0.5);
                let side = 8;
                let count = side * side * if <$V>::DIM == 3 { side } else { 1 };
                let positions: Vec<$V> = (0..count)
                    .map(|k| {
                        let mut rest = k;
                        <$V>::from_fn(|_| {
                            let c = rest % side;
                            rest /= side;
                            c as f64 * dx
                        })
                    })
                    .collect();
                let grid = built(h, &positions, false);
                assert_matches_brute_force(&grid, &positions, h);
                let centre = (0..count)
                    .find(|&k| positions[k] == <$V>::splat(4.0 * dx))
                    .expect("lattice has a centre");
                // 2D: 1 + 4 + 4; 3D: 1 + 6 + 12 + 8 (r = 0, dx, sqrt(2) dx, sqrt(3) dx).
                let expected = if <$V>::DIM == 3 { 27 } else { 9 };
                assert_eq!(grid_neighbours(&grid, &positions, centre).len(), expected);
            }

            #[test]
            fn permuting_by_the_sort_order_makes_it_the_identity() {
                for hashed in [false, true] {
                    let (h, n) = (0.1, 3000);
                    let mut particles = Particles::<$V>::new();
                    for k in 0..n {
                        // A scrambled but deterministic cloud in [0, 1]^D.
                        let x = <$V>::from_fn(|a| ((k * (7 + 13 * a) + 5 * a) % n) as f64 / n as f64);
                        particles.push(Kind::Fluid, x, <$V>::ZERO, 1.0, 1000.0);
                    }
                    let before = particles.position.clone();
                    let grid = built(h, &particles.position, hashed);
                    let order = grid.sort_order().to_vec();
                    particles.permute(&order, &mut PermuteScratch::default());
                    let rebuilt = built(h, &particles.position, hashed);
                    let identity: Vec<usize> = (0..n).collect();
                    assert_eq!(rebuilt.sort_order(), &identity[..], "hashed = {hashed}");
                    for new in (0..n).step_by(97) {
                        let mut mapped: Vec<usize> = grid_neighbours(&rebuilt, &particles.position, new)
                            .into_iter()
                            .map(|j| order[j])
                            .collect();
                        mapped.sort_unstable();
                        assert_eq!(mapped, brute_force_neighbours(&before, h, order[new]));
                    }
                }
            }

            #[test]
            fn non_finite_positions_are_set_aside_without_panicking() {
                let h = 0.2;
                let mut positions: Vec<$V> = (0..400)
                    .map(|k| <$V>::from_fn(|a| ((k * (3 + a)) % 20) as f64 * 0.05))
                    .collect();
                let bad = [3, 77, 78, 399];
                positions[3] = <$V>::splat(f64::NAN);
                positions[77] = <$V>::from_fn(|a| if a == 0 { f64::INFINITY } else { 0.0 });
                positions[78] = <$V>::from_fn(|a| if a == 1 { f64::NEG_INFINITY } else { 0.1 });
                positions[399] = <$V>::from_fn(|a| if a == 0 { 0.3 } else { f64::NAN });
                for hashed in [false, true] {
                    let mut grid = built(h, &positions, hashed);
                    assert_eq!(grid.non_finite(), &bad[..]);
                    assert_matches_brute_force(&grid, &positions, h);
                    for &i in &bad {
                        assert!(grid_neighbours(&grid, &positions, i).is_empty());
                    }
                    assert!(point_neighbours(&grid, <$V>::splat(f64::NAN)).is_empty());
                    assert_eq!(
                        grid.try_build(&positions),
                        Err(GridError::NonFinitePosition { index: 3 })
                    );
                    grid.par_build(&positions);
                    assert_eq!(grid.non_finite(), &bad[..]);
                    assert_matches_brute_force(&grid, &positions, h);
                    let finite: Vec<$V> = positions.iter().copied().filter(|x| x.is_finite()).collect();
                    assert_eq!(grid.try_build(&finite), Ok(()));
                    assert!(grid.non_finite().is_empty());
                }
            }

            #[test]
            fn far_particles_and_huge_coordinates() {
                let h = 0.1;
                let mut positions: Vec<$V> = (0..2000)
                    .map(|k| <$V>::from_fn(|a| ((k * (11 + 2 * a)) % 50) as f64 * 0.03))
                    .collect();
                let huge = [1e12, -1e300, f64::MAX, -f64::MAX, 1e300];
                for c in huge {
                    positions.push(<$V>::splat(c));
                }
                // Two particles at the same huge point are each other's neighbours.
                positions.push(<$V>::splat(1e300));
                positions.push(<$V>::from_fn(|a| if a == 0 { f64::MAX } else { 0.0 }));
                for hashed in [false, true] {
                    let grid = built(h, &positions, hashed);
                    assert!(grid.uses_hashing(), "a 1e300-wide box must not be dense");
                    assert!(grid.cell_count() <= positions.len());
                    assert_matches_brute_force(&grid, &positions, h);
                    let last = positions.len() - 3;
                    assert_eq!(grid_neighbours(&grid, &positions, last), vec![last, last + 1]);
                }
            }

            #[test]
            fn empty_and_single_particle() {
                let mut grid = NeighbourGrid::<$V>::new(0.5);
                assert!(point_neighbours(&grid, <$V>::ZERO).is_empty());
                grid.build(&[]);
                assert!(grid.is_empty());
                assert_eq!(grid.cell_count(), 0);
                assert!(point_neighbours(&grid, <$V>::ZERO).is_empty());
                let one = [<$V>::splat(-3.0)];
                grid.build(&one);
                assert_eq!(grid_neighbours(&grid, &one, 0), vec![0]);
                assert_eq!(grid.cell_count(), 1);
                assert!(point_neighbours(&grid, <$V>::splat(-2.0)).is_empty());
            }
        }
    };
}

neighbour_tests!(dim2, DVec2);
neighbour_tests!(dim3, DVec3);

#[test]
fn invalid_support_radius_is_an_error() {
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-320] {
        let error = NeighbourGrid::<DVec2>::try_new(h).err();
        assert!(
            matches!(error, Some(GridError::InvalidSupport { h: e }) if e.to_bits() == h.to_bits()),
            "h = {h}: {error:?}"
        );
        assert!(NeighbourGrid::<DVec3>::try_new(h).is_err(), "h = {h}");
    }
    assert!(NeighbourGrid::<DVec3>::try_new(1e-300).is_ok());
}

/// Time to build and query every particle once.
fn build_and_query(grid: &mut NeighbourGrid<DVec3>, positions: &[DVec3]) -> (Duration, usize) {
    let start = Instant::now();
    grid.build(positions);
    let mut pairs = 0;
    for i in 0..positions.len() {
        grid.for_each_neighbour(i, |_, _, _| pairs += 1);
    }
    (start.elapsed(), pairs)
}

#[test]
fn one_far_particle_does_not_make_the_search_quadratic() {
    // 60 000 particles at ~2 per cell: a quadratic search (everything in a few cells) would
    // take about 3.6e9 distance tests, i.e. seconds, instead of milliseconds.
    let h = 0.05;
    let side = 40;
    let mut positions: Vec<DVec3> = (0..side * side * side)
        .map(|k| {
            DVec3::new(
                (k % side) as f64,
                ((k / side) % side) as f64,
                (k / side / side) as f64,
            ) * 0.6
                * h
        })
        .collect();
    positions.truncate(60_000);
    let mut grid = NeighbourGrid::new(h);
    let (near_time, near_pairs) = build_and_query(&mut grid, &positions);
    assert!(!grid.uses_hashing());

    positions[30_000] = DVec3::new(1e9, -1e9, 3e8);
    let (far_time, far_pairs) = build_and_query(&mut grid, &positions);
    assert!(grid.uses_hashing());
    assert!(far_pairs < near_pairs, "{far_pairs} vs {near_pairs}");
    // Generous: hashing costs a few times the dense grid, quadratic would cost ~1000 times.
    let ratio = far_time.as_secs_f64() / near_time.as_secs_f64().max(1e-3);
    assert!(
        ratio < 30.0,
        "far cloud took {far_time:?} vs {near_time:?} without the far particle (ratio {ratio:.1}, limit 30)"
    );
    for i in (0..positions.len()).step_by(599).chain([30_000]) {
        assert_eq!(
            grid_neighbours(&grid, &positions, i),
            brute_force_neighbours(&positions, h, i)
        );
    }
}
