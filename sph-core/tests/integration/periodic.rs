//! Periodic neighbour search against the brute-force oracle with minimum-image distances:
//! random clouds (inside and outside the box, every axis or some axes periodic, dense and
//! hashed layouts), points anywhere, and a lattice whose every particle must see a full
//! neighbourhood across the seams, which the open grid (the control) does not.

use proptest::prelude::*;
use sph_core::Vector;
use sph_core::glam::{DVec2, DVec3};
use sph_core::lattice::{block_points, for_each_point_around_origin};
use sph_core::neighbours::{GridError, NeighbourGrid, brute_force_periodic_neighbours};
use sph_core::periodic::{PeriodicBox, PeriodicBoxError};

fn to_vector<V: Vector>(a: [f64; 3]) -> V {
    V::from_fn(|axis| a[axis])
}

/// The grid's neighbours of particle i, sorted, after checking that each r is the minimum
/// image of x_i - x_j bit for bit (both subtract the same whole period from the same
/// difference) and r2 its square.
fn grid_neighbours<V: Vector>(
    grid: &NeighbourGrid<V>,
    domain: &PeriodicBox<V>,
    wrapped: &[V],
    i: usize,
) -> Vec<usize> {
    let mut found = Vec::new();
    grid.for_each_neighbour(i, |j, r, r2| {
        let expected = domain.minimum_image(wrapped[i] - wrapped[j]);
        assert_eq!(r, expected, "r_ij of pair ({i}, {j})");
        assert_eq!(r2, r.length_squared());
        found.push(j);
    });
    found.sort_unstable();
    found
}

/// A box of 2 h to 6 h per axis anywhere in [-50, 50]^D, which axes wrap, and up to 150
/// particles spread over three periods of each axis (so that most start outside the box).
#[allow(clippy::type_complexity)]
fn periodic_cloud<V: Vector>() -> impl Strategy<Value = (f64, PeriodicBox<V>, Vec<V>)> {
    (
        0.01f64..2.0,
        prop::array::uniform3(2.0f64..6.0),
        prop::array::uniform3(-50.0f64..50.0),
        prop::array::uniform3(any::<bool>()),
        prop::collection::vec(prop::array::uniform3(-1.0f64..2.0), 1..150),
    )
        .prop_map(|(h, lengths, corner, periodic, unit)| {
            let min: V = to_vector(corner);
            let length: V = to_vector::<V>(lengths) * h;
            let domain = PeriodicBox::along(min, min + length, periodic).unwrap();
            let positions = unit
                .into_iter()
                .map(|p| min + V::from_fn(|a| p[a] * length.component(a)))
                .collect();
            (h, domain, positions)
        })
}

fn assert_matches_brute_force<V: Vector>(
    h: f64,
    domain: PeriodicBox<V>,
    positions: &[V],
    hashed: bool,
) {
    let mut grid = NeighbourGrid::new(h).with_periodic_box(domain).unwrap();
    if hashed {
        grid = grid.with_max_cells_per_particle(0);
    }
    grid.build(positions);
    let wrapped: Vec<V> = positions.iter().map(|&x| domain.wrap(x)).collect();
    for (i, x) in positions.iter().enumerate() {
        assert_eq!(
            grid_neighbours(&grid, &domain, &wrapped, i),
            brute_force_periodic_neighbours(&wrapped, h, &domain, i),
            "neighbours of particle {i} at {x:?} (h = {h}, hashed = {hashed})",
        );
    }
}

macro_rules! periodic_tests {
    ($dim:ident, $V:ty) => {
        mod $dim {
            use super::*;

            proptest! {
                #[test]
                fn periodic_grid_equals_minimum_image_brute_force(
                    (h, domain, positions) in periodic_cloud::<$V>(),
                ) {
                    for hashed in [false, true] {
                        assert_matches_brute_force(h, domain, &positions, hashed);
                    }
                }

                #[test]
                fn points_anywhere_equal_minimum_image_brute_force(
                    (h, domain, positions) in periodic_cloud::<$V>(),
                    points in prop::collection::vec(prop::array::uniform3(-3.0f64..3.0), 1..10),
                ) {
                    let mut grid = NeighbourGrid::new(h).with_periodic_box(domain).unwrap();
                    grid.build(&positions);
                    let h2 = h * h;
                    for p in points {
                        let x = domain.min() + to_vector::<$V>(p) * (4.0 * h);
                        let mut found = Vec::new();
                        grid.for_each_neighbour_of_point(x, |j, _, _| found.push(j));
                        found.sort_unstable();
                        let wrapped = domain.wrap(x);
                        let expected: Vec<usize> = (0..positions.len())
                            .filter(|&j| {
                                let d = wrapped - domain.wrap(positions[j]);
                                domain.minimum_image(d).length_squared() < h2
                            })
                            .collect();
                        prop_assert_eq!(found, expected);
                    }
                }
            }

            /// On a periodic lattice every particle has the infinite lattice's neighbours,
            /// across the seams too; the open grid (control) gives edge particles fewer.
            #[test]
            fn a_periodic_lattice_is_a_full_neighbourhood_everywhere() {
                let (n, dx) = (10, 0.125);
                let h = 2.5 * dx;
                let full = {
                    let mut count = 0;
                    for_each_point_around_origin::<$V>(3, dx, |x| {
                        count += usize::from(x.length() < h)
                    });
                    count
                };
                let counts = vec![n; <$V>::DIM];
                let positions: Vec<$V> = block_points(<$V>::ZERO, &counts, dx).collect();
                let domain = PeriodicBox::new(<$V>::ZERO, <$V>::splat(n as f64 * dx)).unwrap();
                let periodic = {
                    let mut grid = NeighbourGrid::new(h).with_periodic_box(domain).unwrap();
                    grid.build(&positions);
                    grid
                };
                let mut open = NeighbourGrid::new(h);
                open.build(&positions);
                let (mut seam_pairs, mut short) = (0, 0);
                for i in 0..positions.len() {
                    let (mut count, mut sum) = (0, <$V>::ZERO);
                    periodic.for_each_neighbour(i, |j, r, _| {
                        count += 1;
                        sum += r;
                        seam_pairs += usize::from(r != positions[i] - positions[j]);
                    });
                    assert_eq!(count, full, "particle {i}");
                    assert!(
                        sum.length() < 1e-12,
                        "r sums to zero on a full lattice: {sum:?}"
                    );
                    let mut open_count = 0;
                    open.for_each_neighbour(i, |_, _, _| open_count += 1);
                    short += usize::from(open_count < full);
                }
                assert!(seam_pairs > 0, "some pairs must cross a seam");
                assert!(
                    short > 0,
                    "the open grid must miss the pairs across the seams"
                );
            }

            /// Pairs 0.9999 h and 1.0001 h apart through a face, one partner anywhere from on
            /// the face to 0.9998 h inside: the image must be visited whenever the face is
            /// within h, not only when it is well within.
            #[test]
            fn pairs_at_the_support_radius_across_a_seam() {
                let h = 0.3;
                let domain = PeriodicBox::new(<$V>::ZERO, <$V>::splat(1.0)).unwrap();
                let mut grid = NeighbourGrid::new(h).with_periodic_box(domain).unwrap();
                for axis in 0..<$V>::DIM {
                    for inside in [0.0, 1e-3, 0.01, 0.5, 0.9, 0.995, 0.9998] {
                        for (factor, neighbours) in [(0.9999, 2), (1.0001, 1)] {
                            let at = |c: f64| <$V>::from_fn(|a| if a == axis { c } else { 0.5 });
                            let positions = [at(inside * h), at(1.0 - (factor - inside) * h)];
                            grid.build(&positions);
                            for i in 0..2 {
                                let mut count = 0;
                                grid.for_each_neighbour(i, |_, _, _| count += 1);
                                assert_eq!(
                                    count, neighbours,
                                    "axis {axis}, {inside} h inside, {factor} h apart, particle {i}"
                                );
                            }
                        }
                    }
                }
            }
        }
    };
}

periodic_tests!(two_d, DVec2);
periodic_tests!(three_d, DVec3);

#[test]
fn a_period_shorter_than_two_support_radii_is_refused() {
    let unit = PeriodicBox::new(DVec2::ZERO, DVec2::ONE).unwrap();
    let error = NeighbourGrid::<DVec2>::new(0.6)
        .with_periodic_box(unit)
        .unwrap_err();
    assert_eq!(
        error,
        GridError::Periodic(PeriodicBoxError::PeriodTooShort {
            axis: 0,
            length: 1.0,
            h: 0.6
        })
    );
    assert!(
        NeighbourGrid::<DVec2>::new(0.5)
            .with_periodic_box(unit)
            .is_ok()
    );
}
