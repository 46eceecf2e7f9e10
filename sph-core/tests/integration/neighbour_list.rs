//! The step's neighbour lists against the grid and the brute-force oracle: every fluid
//! particle's list is its grid query without itself (same order, same separations to the
//! bit), the wall list holds exactly the walls with a fluid neighbour, a periodic box's
//! image separations are the grid's, and the lists do not depend on the thread count.

use proptest::prelude::*;
use sph_core::glam::{DVec2, DVec3};
use sph_core::neighbours::{NeighbourGrid, brute_force_neighbours};
use sph_core::passes::PairLists;
use sph_core::periodic::PeriodicBox;
use sph_core::{Kind, Vector};

/// (h, positions, kinds): up to 300 particles in a box of 4 h, every third one a wall.
fn cloud<V: Vector>() -> impl Strategy<Value = (f64, Vec<V>, Vec<Kind>)> {
    (
        0.05f64..2.0,
        prop::collection::vec(prop::array::uniform3(0.0f64..1.0), 2..300),
    )
        .prop_map(|(h, unit)| {
            let positions: Vec<V> = unit
                .iter()
                .map(|p| V::from_fn(|a| p[a] * 4.0 * h))
                .collect();
            let kinds = (0..positions.len())
                .map(|i| if i % 3 == 0 { Kind::Wall } else { Kind::Fluid })
                .collect();
            (h, positions, kinds)
        })
}

/// The grid query of particle i without i itself: (j, r_ij bits, r^2 bits) in grid order.
fn query<V: Vector>(
    grid: &NeighbourGrid<V>,
    i: usize,
    keep: impl Fn(usize) -> bool,
) -> Vec<(usize, [u64; 3], u64)> {
    let mut found = Vec::new();
    grid.for_each_neighbour(i, |j, r, r2| {
        if j != i && keep(j) {
            found.push((j, r.embed3().to_array().map(f64::to_bits), r2.to_bits()));
        }
    });
    found
}

fn listed<V: Vector>(
    list: &sph_core::passes::NeighbourList<V>,
    slot: usize,
) -> Vec<(usize, [u64; 3], u64)> {
    let mut found = Vec::new();
    list.for_each_neighbour(slot, |j, r, r2| {
        found.push((j, r.embed3().to_array().map(f64::to_bits), r2.to_bits()));
    });
    found
}

fn assert_lists_match_the_grid<V: Vector>(
    grid: &NeighbourGrid<V>,
    kinds: &[Kind],
    lists: &PairLists<V>,
) {
    let fluid = |j: usize| kinds[j] == Kind::Fluid;
    for i in 0..kinds.len() {
        let expected = if fluid(i) {
            query(grid, i, |_| true)
        } else {
            Vec::new()
        };
        assert_eq!(
            listed(&lists.fluid, i),
            expected,
            "fluid list of particle {i}"
        );
    }
    let wetted: Vec<u32> = (0..kinds.len())
        .filter(|&w| !fluid(w) && !query(grid, w, fluid).is_empty())
        .map(|w| w as u32)
        .collect();
    assert_eq!(
        lists.walls.owners(),
        wetted,
        "the walls with a fluid neighbour"
    );
    for (slot, &w) in wetted.iter().enumerate() {
        assert_eq!(
            listed(&lists.walls, slot),
            query(grid, w as usize, fluid),
            "wall {w}"
        );
    }
}

fn check_cloud<V: Vector>(h: f64, positions: &[V], kinds: &[Kind]) {
    let mut grid = NeighbourGrid::new(h);
    grid.build(positions);
    let mut lists = PairLists::default();
    lists.build(&grid, kinds);
    assert_lists_match_the_grid(&grid, kinds, &lists);
    // And the grid is the brute-force oracle's: the fluid lists hold every neighbour.
    for i in (0..kinds.len()).filter(|&i| kinds[i] == Kind::Fluid) {
        let mut found: Vec<usize> = lists
            .fluid
            .neighbours(i)
            .iter()
            .map(|&j| j as usize)
            .collect();
        found.sort_unstable();
        let expected: Vec<usize> = brute_force_neighbours(positions, h, i)
            .into_iter()
            .filter(|&j| j != i)
            .collect();
        assert_eq!(found, expected, "particle {i} against brute force");
    }
}

proptest! {
    #[test]
    fn lists_are_the_grid_queries_2d((h, positions, kinds) in cloud::<DVec2>()) {
        check_cloud(h, &positions, &kinds);
    }

    #[test]
    fn lists_are_the_grid_queries_3d((h, positions, kinds) in cloud::<DVec3>()) {
        check_cloud(h, &positions, &kinds);
    }
}

/// A lattice filling a periodic unit square (h = 0.1, dx = 0.04, jittered): the list's
/// separations across the seams are the grid's minimum images, bit for bit. Control: the
/// plain difference `x_i - x_j` of a seam pair is longer than h, so the shift was needed.
#[test]
fn periodic_separations_are_the_grids_minimum_images() {
    let h = 0.1;
    let positions: Vec<DVec2> = (0..625)
        .map(|k| {
            let jitter = ((k * 7919) % 13) as f64 * 1e-3;
            DVec2::new(
                (k % 25) as f64 * 0.04 + jitter,
                (k / 25) as f64 * 0.04 + 0.5 * jitter,
            )
        })
        .collect();
    let kinds = vec![Kind::Fluid; positions.len()];
    let domain = PeriodicBox::new(DVec2::ZERO, DVec2::ONE).unwrap();
    let mut grid = NeighbourGrid::new(h).with_periodic_box(domain).unwrap();
    grid.build(&positions);
    let mut lists = PairLists::default();
    lists.build(&grid, &kinds);
    assert_lists_match_the_grid(&grid, &kinds, &lists);
    let seam_pairs = (0..positions.len())
        .flat_map(|i| {
            lists
                .fluid
                .neighbours(i)
                .iter()
                .map(move |&j| (i, j as usize))
        })
        .filter(|&(i, j)| (positions[i] - positions[j]).length() >= h)
        .count();
    assert!(
        seam_pairs > 100,
        "control: {seam_pairs} pairs across the seams"
    );
}

/// The lists built on 1 and on 2 threads are the same.
#[test]
fn lists_do_not_depend_on_the_thread_count() {
    let positions: Vec<DVec3> = (0..4000)
        .map(|k| DVec3::new((k % 20) as f64, ((k / 20) % 20) as f64, (k / 400) as f64) * 0.01)
        .collect();
    let kinds: Vec<Kind> = (0..positions.len())
        .map(|i| if i % 5 == 0 { Kind::Wall } else { Kind::Fluid })
        .collect();
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut grid = NeighbourGrid::new(0.02);
            grid.par_build(&positions);
            let mut lists = PairLists::default();
            lists.build(&grid, &kinds);
            let fluid: Vec<Vec<u32>> = (0..kinds.len())
                .map(|i| lists.fluid.neighbours(i).to_vec())
                .collect();
            let walls: Vec<Vec<u32>> = (0..lists.walls.len())
                .map(|s| lists.walls.neighbours(s).to_vec())
                .collect();
            (fluid, lists.walls.owners().to_vec(), walls)
        })
    };
    let one = build(1);
    assert!(
        one.0.iter().map(Vec::len).sum::<usize>() > 50_000,
        "a dense lattice"
    );
    assert_eq!(one, build(2));
}
