//! Uniform-grid neighbour search with cells of h/2, half the kernel's support radius h
//! (W = 0 for r >= h).
//!
//! # What a query returns
//!
//! The neighbours of a point x are every particle j with
//!
//! ```text
//! r_ij = x - x_j,   r^2 = r_ij . r_ij,   r^2 < h^2   (strictly, computed in f64 as h * h)
//! ```
//!
//! so a pair at exactly r = h is *not* a neighbour: every kernel of this workspace has
//! W(h) = 0, so nothing is lost. The neighbours of particle i include i itself (r_ii = 0),
//! because the density sum rho_i = sum_j m_j W(r_ij) needs the self term m_i W(0); skip
//! `j == i` in the callback where a sum must not have it (pressure and viscosity forces
//! vanish for it anyway: grad W(0) = 0). [`brute_force_neighbours`] applies the same test to
//! every pair and is the reference the grid is tested against.
//!
//! # How it works
//!
//! Cell coordinates are k_a = floor(2 x_a / h) on each axis a, taken from the origin rather
//! than from a corner of the bounding box, so one far-away particle costs the others no
//! precision. Each [`NeighbourGrid::build`]
//! takes the bounding box of the current positions (so particles that moved anywhere are
//! found), computes one bucket key per particle, and counting-sorts the particles by key
//! (histogram, prefix sum, stable scatter): the indices of one cell are contiguous in
//! `sorted`, delimited by the flat offsets `cell_start`. A copy of the positions in that
//! order is kept, so a query walks contiguous memory.
//!
//! A query for x visits, on each axis, the cells from k(x_a - h) to k(x_a + h): 5 cells (one
//! more or fewer where rounding lands on a cell face), 5^D in all. Floor and rounding are
//! monotone, so every x_j with |x_a - x_{j,a}| < h on every axis (which r^2 < h^2, as
//! computed, implies) lies in that range: the range, not "cell of x plus or minus one", is
//! what keeps the search exact to the last bit.
//!
//! Two layouts, chosen at each build:
//! - **dense** (the normal case): one bucket per cell of the bounding box, key = linear cell
//!   index; the five cells of a row along x are adjacent, so a query scans 5^(D-1)
//!   contiguous ranges.
//! - **hashed**, when the bounding box has more cells than
//!   `max_cells_per_particle * max(n, 512)` (default 8 per particle; one particle far away
//!   is enough): only occupied cells get a bucket, found through an open-addressing hash table
//!   keyed by the exact cell coordinates. Memory and build time stay O(n) whatever the spread.
//!
//! Cell coordinates are clamped to +-2^50, which is monotone, so it keeps every true neighbour;
//! only particles beyond 2^49 h from the origin (where the spacing of f64 values is already
//! h/8) share edge cells, and are then searched more slowly.
//!
//! # Periodic domains
//!
//! [`NeighbourGrid::with_periodic_box`] makes chosen axes wrap around (see
//! [`periodic`](crate::periodic)). A build then sorts each particle by its position wrapped
//! into the box, and a query reports every particle whose **minimum image** lies within h,
//! once, with `r_ij` the minimum-image displacement. The query visits the cells around x as
//! above and, where that range crosses a periodic face, the cells around the image
//! x + s of x, with s a combination of +-L_a on the axes whose face is within h; there it
//! reports `r = (x - x_j) + s`. Particles on open axes are treated as without a box.
//!
//! # Non-finite positions
//!
//! A particle whose position has a NaN or infinite component is kept in the sort order (in
//! a bucket of its own that no query visits) and has no neighbours, not even itself; it is
//! nobody's neighbour either. This is what the brute-force test gives too (NaN compares
//! false). [`NeighbourGrid::non_finite`] lists such particles and [`NeighbourGrid::try_build`]
//! reports the first one as an error.
//!
//! # Example
//!
//! ```
//! use sph_core::glam::DVec2;
//! use sph_core::neighbours::{NeighbourGrid, brute_force_neighbours};
//!
//! let (dx, h) = (0.25, 0.5); // h = 2 dx, dyadic so that distances are exact
//! let positions: Vec<DVec2> = (0..100)
//!     .map(|k| DVec2::new((k % 10) as f64, (k / 10) as f64) * dx)
//!     .collect();
//! let mut grid = NeighbourGrid::new(h);
//! grid.build(&positions);
//!
//! let mut found = Vec::new();
//! grid.for_each_neighbour(44, |j, r_ij, r2| {
//!     assert_eq!(r_ij, positions[44] - positions[j]);
//!     assert!(r2 < h * h);
//!     found.push(j);
//! });
//! found.sort_unstable();
//! assert_eq!(found, brute_force_neighbours(&positions, h, 44));
//! assert!(found.contains(&44)); // self included
//! // r = 0, dx (4 of them), sqrt(2) dx (4); r = 2 dx = h is excluded.
//! assert_eq!(found.len(), 9);
//! ```

use crate::Vector;
use crate::periodic::{PeriodicBox, PeriodicBoxError};
use rayon::prelude::*;
use std::ops::Range;

/// Cell coordinates are clamped to +-`MAX_CELL_COORD` (about 1.1e15): monotone, so no
/// neighbour is lost, and small enough that f64 resolves a cell everywhere inside.
const MAX_CELL_COORD: i64 = 1 << 50;
/// Cells per support radius on each axis: cells of h/2, so that a query scans the 5^D
/// cells around a point (volume (5/2)^D h^D) rather than 3^D cells of h (3^D h^D). In 3D
/// that is 3.7 candidates per neighbour instead of 6.4 (the sphere is 4.19 h^3).
pub const CELLS_PER_SUPPORT: usize = 2;
/// Default cell budget of the dense layout, in cells per particle.
const DEFAULT_MAX_CELLS_PER_PARTICLE: usize = 8;
/// The dense budget is computed for at least this many particles, so small clouds in a
/// roomy box stay dense.
const MIN_BUDGET_PARTICLES: usize = 512;
/// Bucket of the particles with a non-finite position; no query visits it.
const NON_FINITE_BUCKET: usize = 0;
/// Smallest piece of work handed to a rayon thread by [`NeighbourGrid::par_build`].
const PAR_MIN_LEN: usize = 4096;

/// Why a grid could not be made or built as asked.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum GridError {
    /// The support radius is not a positive finite number with a finite inverse.
    #[error("support radius h = {h} must be finite and positive (with 1/h finite): choose h > 0")]
    InvalidSupport {
        /// The rejected support radius (m).
        h: f64,
    },
    /// A position has a NaN or infinite component (the grid was still built, without it).
    #[error(
        "particle {index} has a non-finite position (NaN or infinite): the simulation has blown up, reduce the time step"
    )]
    NonFinitePosition {
        /// The first particle (lowest index) with a non-finite position.
        index: usize,
    },
    /// The periodic box does not suit the support radius.
    #[error(transparent)]
    Periodic(#[from] PeriodicBoxError),
}

/// A uniform grid of cell size h over the particles of the last build, sorted by cell.
///
/// Build it with [`build`](Self::build) (or [`par_build`](Self::par_build)) from the
/// current positions, then query with [`for_each_neighbour`](Self::for_each_neighbour) or
/// [`for_each_neighbour_of_point`](Self::for_each_neighbour_of_point). Queries read the
/// positions copied at the last build (the caller may move its particles meanwhile) and
/// never allocate. The grid is `Sync`: query it from a rayon `par_iter` in gather form (each
/// particle sums its own neighbours, in a fixed order, so results do not depend on the
/// number of threads). See the [module documentation](self) for the conventions.
#[derive(Debug, Clone)]
pub struct NeighbourGrid<V> {
    /// Support radius h = cell size (m).
    h: f64,
    /// h * h, the exclusive bound on r^2.
    h2: f64,
    /// 1 / cell size = [`CELLS_PER_SUPPORT`] / h.
    inv_cell: f64,
    /// Dense-layout budget, in cells per particle.
    max_cells_per_particle: usize,
    /// Inclusive cell-coordinate bounds of the finite positions of the last build.
    bounds: CellBox,
    /// Dense or hashed buckets.
    layout: Layout,
    /// Bucket of each particle (scratch of the counting sort).
    keys: Vec<usize>,
    /// Bucket b holds `sorted[cell_start[b]..cell_start[b + 1]]`.
    cell_start: Vec<usize>,
    /// Particle indices in bucket order (stable: increasing within a bucket).
    sorted: Vec<usize>,
    /// `rank[i]` is the place of particle i in `sorted`.
    rank: Vec<usize>,
    /// `sorted_pos[k]` is the position of particle `sorted[k]` at the last build.
    sorted_pos: Vec<V>,
    /// Hash table of the hashed layout: occupied cell -> bucket.
    table: Vec<Slot>,
    /// The periodic box, if any axis wraps.
    periodic: Option<PeriodicBox<V>>,
}

/// Inclusive integer cell bounds; axes beyond `V::DIM` are 0..=0.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CellBox {
    lo: [i64; 3],
    hi: [i64; 3],
}

impl CellBox {
    /// Contains no cell (no finite particle).
    const EMPTY: Self = Self {
        lo: [0; 3],
        hi: [-1; 3],
    };
}

/// How cells map to buckets.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Layout {
    /// Bucket = 1 + sum_a (k_a - lo_a) strides[a], with strides (1, d_x, d_x d_y).
    Dense { strides: [usize; 3] },
    /// Bucket looked up in `table`, of size mask + 1 (a power of two).
    Hashed { mask: usize },
}

/// One entry of the hash table; `bucket == NON_FINITE_BUCKET` marks an empty slot.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Slot {
    cell: [i64; 3],
    bucket: usize,
}

impl Slot {
    const EMPTY: Self = Self {
        cell: [0; 3],
        bucket: NON_FINITE_BUCKET,
    };
}

impl<V: Vector> NeighbourGrid<V> {
    /// An empty grid for support radius `h` (m), which is also its cell size.
    ///
    /// # Panics
    /// If `h` is not finite and positive, or 1/h overflows; [`try_new`](Self::try_new) is the
    /// checked form.
    pub fn new(h: f64) -> Self {
        match Self::try_new(h) {
            Ok(grid) => grid,
            Err(error) => panic!("{error}"),
        }
    }

    /// An empty grid for support radius `h` (m), or [`GridError::InvalidSupport`].
    pub fn try_new(h: f64) -> Result<Self, GridError> {
        let inv_cell = CELLS_PER_SUPPORT as f64 / h;
        if !(h.is_finite() && h > 0.0 && inv_cell.is_finite()) {
            return Err(GridError::InvalidSupport { h });
        }
        Ok(Self {
            h,
            h2: h * h,
            inv_cell,
            max_cells_per_particle: DEFAULT_MAX_CELLS_PER_PARTICLE,
            bounds: CellBox::EMPTY,
            layout: Layout::Dense { strides: [0; 3] },
            keys: Vec::new(),
            cell_start: vec![0, 0],
            sorted: Vec::new(),
            rank: Vec::new(),
            sorted_pos: Vec::new(),
            table: Vec::new(),
            periodic: None,
        })
    }

    /// Sets the dense layout's budget: a build whose bounding box has more than
    /// `ratio * max(n, 512)` cells uses the hashed layout instead (default 8). `0` forces the
    /// hashed layout (for tests and benchmarks); results are the same either way.
    pub fn with_max_cells_per_particle(mut self, ratio: usize) -> Self {
        self.max_cells_per_particle = ratio;
        self
    }

    /// Makes the axes of `domain` that are periodic wrap around: builds sort the particles by
    /// their wrapped positions and queries report minimum-image neighbours (see the [module
    /// documentation](self)). [`GridError::Periodic`] if a periodic axis is shorter than 2 h.
    ///
    /// ```
    /// use sph_core::{glam::DVec2, neighbours::NeighbourGrid, periodic::PeriodicBox};
    /// let unit = PeriodicBox::new(DVec2::ZERO, DVec2::ONE)?;
    /// let mut grid = NeighbourGrid::new(0.25).with_periodic_box(unit)?;
    /// let positions = [DVec2::new(0.05, 0.5), DVec2::new(0.95, 0.5)];
    /// grid.build(&positions);
    /// let mut found = Vec::new();
    /// grid.for_each_neighbour(0, |j, r, _| found.push((j, r)));
    /// // Particle 1 is 0.1 away through the face x = 0 = 1: r_01 = x_0 - (x_1 - 1).
    /// assert_eq!(found.len(), 2);
    /// assert!((found[1].1 - DVec2::new(0.1, 0.0)).length() < 1e-15);
    /// assert!(NeighbourGrid::<DVec2>::new(0.6).with_periodic_box(unit).is_err());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn with_periodic_box(mut self, domain: PeriodicBox<V>) -> Result<Self, GridError> {
        domain.check_support(self.h)?;
        self.periodic = Some(domain);
        Ok(self)
    }

    /// The periodic box, if the grid has one.
    pub fn periodic_box(&self) -> Option<&PeriodicBox<V>> {
        self.periodic.as_ref()
    }

    /// The support radius h (m), also the cell size.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Number of particles of the last build.
    pub fn len(&self) -> usize {
        self.sorted.len()
    }

    /// True if the last build had no particles (or there was none).
    pub fn is_empty(&self) -> bool {
        self.sorted.is_empty()
    }

    /// True if the last build used the hashed layout (bounding box too large for a dense
    /// grid within the cell budget).
    pub fn uses_hashing(&self) -> bool {
        matches!(self.layout, Layout::Hashed { .. })
    }

    /// Number of cells with a bucket: all cells of the bounding box (dense layout) or the
    /// occupied cells (hashed layout). At most `max(8 n, 4096)` with the default budget.
    pub fn cell_count(&self) -> usize {
        self.cell_start.len() - 2
    }

    /// The particle indices in cell order: `sort_order()[k]` is the particle in place k.
    ///
    /// Pass it to [`Particles::permute`](crate::Particles::permute) to bring neighbours close
    /// in memory; after permuting and building again, the order is the identity.
    pub fn sort_order(&self) -> &[usize] {
        &self.sorted
    }

    /// The positions of the last build in particle order (wrapped into the periodic box, if
    /// any), written into `out`: what the queries measure separations from.
    pub fn positions_into(&self, out: &mut Vec<V>) {
        out.resize(self.rank.len(), V::ZERO);
        out.par_iter_mut()
            .zip(self.rank.par_iter())
            .with_min_len(PAR_MIN_LEN)
            .for_each(|(x, &k)| *x = self.sorted_pos[k]);
    }

    /// The particles of the last build whose position is not finite, in increasing order
    /// (empty unless the simulation has blown up). They have no neighbours.
    pub fn non_finite(&self) -> &[usize] {
        &self.sorted[self.bucket_range(NON_FINITE_BUCKET)]
    }

    /// Sorts `positions` into the grid, reusing its buffers: no allocation once the buffers
    /// have grown to the particle count and cell count. Never fails: non-finite positions
    /// are set aside (see [`non_finite`](Self::non_finite)).
    pub fn build(&mut self, positions: &[V]) {
        self.build_with(positions, false);
    }

    /// [`build`](Self::build), with the bounding box, the cell keys and the position copy
    /// computed on rayon's threads. The counting sort itself stays serial (it is stable), so
    /// the grid is identical to the serial build's, element for element.
    pub fn par_build(&mut self, positions: &[V]) {
        self.build_with(positions, true);
    }

    /// [`build`](Self::build), then [`GridError::NonFinitePosition`] naming the first particle
    /// with a non-finite position, if any. The grid is built (and usable) either way.
    pub fn try_build(&mut self, positions: &[V]) -> Result<(), GridError> {
        self.build(positions);
        match self.non_finite().first() {
            Some(&index) => Err(GridError::NonFinitePosition { index }),
            None => Ok(()),
        }
    }

    /// Calls `f(j, r_ij, r2)` for every neighbour j of particle `i` of the last build, i
    /// itself included, where r_ij = x_i - x_j and r2 = |r_ij|^2 < h^2. Order: by cell, then
    /// by increasing index within a cell (fixed for a given build).
    ///
    /// # Panics
    /// If `i >= self.len()`.
    #[inline]
    pub fn for_each_neighbour(&self, i: usize, mut f: impl FnMut(usize, V, f64)) {
        let x = self.sorted_pos[self.rank[i]];
        self.visit_point(x, &mut f);
        if let Some(domain) = self.periodic {
            self.visit_images(&domain, x, &mut f);
        }
    }

    /// Calls `f(j, r, r2)` for every particle j of the last build with r = x - x_j and
    /// r2 = |r|^2 < h^2. `x` may lie anywhere (also outside the particles' bounding box); a
    /// non-finite `x` has no neighbours.
    ///
    /// With a periodic box, r is the minimum-image displacement from x wrapped into the box.
    #[inline]
    pub fn for_each_neighbour_of_point(&self, x: V, mut f: impl FnMut(usize, V, f64)) {
        match self.periodic {
            None => self.visit_point(x, &mut f),
            Some(domain) => {
                let x = domain.wrap(x);
                self.visit_point(x, &mut f);
                self.visit_images(&domain, x, &mut f);
            }
        }
    }

    /// The neighbours of x itself (no periodic image).
    #[inline]
    fn visit_point(&self, x: V, f: &mut impl FnMut(usize, V, f64)) {
        if let Some(cells) = self.query_box(x) {
            self.visit_cells(&cells, |range| self.scan(range, x, f));
        }
    }

    /// The neighbours through the periodic faces within h of x (inside the box): for every
    /// combination s != 0 of shifts +-L_a on those axes, the particles within h of x + s,
    /// reported with `r = (x - x_j) + s`.
    fn visit_images(&self, domain: &PeriodicBox<V>, x: V, f: &mut impl FnMut(usize, V, f64)) {
        // Per axis: the shifts 0, and +L (-L) if the lower (upper) face is within h.
        let mut shifts = [[0.0; 3]; 3];
        let mut counts = [1; 3];
        for axis in domain.axes() {
            let (c, length) = (x.component(axis), domain.length(axis));
            if c - self.h <= domain.min().component(axis) {
                shifts[axis][counts[axis]] = length;
                counts[axis] += 1;
            }
            if c + self.h >= domain.max().component(axis) {
                shifts[axis][counts[axis]] = -length;
                counts[axis] += 1;
            }
        }
        for combination in 1..counts.iter().product() {
            let mut rest = combination;
            let shift = V::from_fn(|axis| {
                let k = rest % counts[axis];
                rest /= counts[axis];
                shifts[axis][k]
            });
            if let Some(cells) = self.query_box(x + shift) {
                self.visit_cells(&cells, |range| self.scan_image(range, x, shift, f));
            }
        }
    }

    fn build_with(&mut self, positions: &[V], parallel: bool) {
        let periodic = self.periodic;
        let bbox = if parallel {
            positions
                .par_iter()
                .with_min_len(PAR_MIN_LEN)
                .fold(Aabb::empty, |b, &x| b.include(place(&periodic, x)))
                .reduce(Aabb::empty, Aabb::merge)
        } else {
            let include = |b: Aabb, &x: &V| b.include(place(&periodic, x));
            positions.iter().fold(Aabb::empty(), include)
        };
        self.bounds = bbox.cells(self.inv_cell, V::DIM);
        let budget = self
            .max_cells_per_particle
            .saturating_mul(positions.len().max(MIN_BUDGET_PARTICLES));
        let buckets = match dense_strides(&self.bounds, budget) {
            Some((strides, cells)) => {
                self.layout = Layout::Dense { strides };
                self.dense_keys(positions, strides, parallel);
                cells + 1
            }
            None => self.hashed_keys(positions),
        };
        counting_sort(&self.keys, buckets, &mut self.cell_start, &mut self.sorted);
        self.gather(positions, parallel);
    }

    /// Dense layout: key = 1 + linear cell index (0 for non-finite positions).
    fn dense_keys(&mut self, positions: &[V], strides: [usize; 3], parallel: bool) {
        let (inv_cell, lo, periodic) = (self.inv_cell, self.bounds.lo, self.periodic);
        let key = move |x: V| {
            let x = place(&periodic, x);
            if !x.is_finite() {
                return NON_FINITE_BUCKET;
            }
            let k = cell_of(x, inv_cell);
            let offset = |a: usize| (k[a] - lo[a]) as usize * strides[a];
            1 + offset(0) + offset(1) + offset(2)
        };
        self.keys.resize(positions.len(), 0);
        if parallel {
            self.keys
                .par_iter_mut()
                .zip(positions.par_iter())
                .with_min_len(PAR_MIN_LEN)
                .for_each(|(k, &x)| *k = key(x));
        } else {
            for (k, &x) in self.keys.iter_mut().zip(positions) {
                *k = key(x);
            }
        }
    }

    /// Hashed layout: buckets 1, 2, ... for the occupied cells in order of first appearance.
    /// Returns the number of buckets.
    fn hashed_keys(&mut self, positions: &[V]) -> usize {
        let size = (2 * positions.len()).next_power_of_two().max(16);
        let mask = size - 1;
        self.layout = Layout::Hashed { mask };
        self.table.clear();
        self.table.resize(size, Slot::EMPTY);
        self.keys.resize(positions.len(), 0);
        let mut buckets = NON_FINITE_BUCKET + 1;
        for (k, &x) in self.keys.iter_mut().zip(positions) {
            let x = place(&self.periodic, x);
            *k = if x.is_finite() {
                insert(
                    &mut self.table,
                    mask,
                    cell_of(x, self.inv_cell),
                    &mut buckets,
                )
            } else {
                NON_FINITE_BUCKET
            };
        }
        buckets
    }

    /// Copies the positions into bucket order and records each particle's place.
    fn gather(&mut self, positions: &[V], parallel: bool) {
        let periodic = self.periodic;
        self.sorted_pos.resize(positions.len(), V::ZERO);
        if parallel {
            self.sorted_pos
                .par_iter_mut()
                .zip(self.sorted.par_iter())
                .with_min_len(PAR_MIN_LEN)
                .for_each(|(p, &i)| *p = place(&periodic, positions[i]));
        } else {
            for (p, &i) in self.sorted_pos.iter_mut().zip(&self.sorted) {
                *p = place(&periodic, positions[i]);
            }
        }
        self.rank.resize(positions.len(), 0);
        for (k, &i) in self.sorted.iter().enumerate() {
            self.rank[i] = k;
        }
    }

    /// The cells k(x_a - h) ..= k(x_a + h) on each axis, cut to the occupied bounds; `None`
    /// if that leaves nothing (or x is not finite).
    #[inline]
    fn query_box(&self, x: V) -> Option<CellBox> {
        if !x.is_finite() {
            return None;
        }
        let mut cells = CellBox {
            lo: [0; 3],
            hi: [0; 3],
        };
        for axis in 0..V::DIM {
            let c = x.component(axis);
            let lo = cell_coord(c - self.h, self.inv_cell).max(self.bounds.lo[axis]);
            let hi = cell_coord(c + self.h, self.inv_cell).min(self.bounds.hi[axis]);
            if lo > hi {
                return None;
            }
            cells.lo[axis] = lo;
            cells.hi[axis] = hi;
        }
        Some(cells)
    }

    /// Calls `scan` with the ranges of `sorted` that hold the particles of `cells`.
    #[inline]
    fn visit_cells(&self, cells: &CellBox, scan: impl FnMut(Range<usize>)) {
        match self.layout {
            Layout::Dense { strides } => self.visit_dense(cells, strides, scan),
            Layout::Hashed { mask } => self.visit_hashed(cells, mask, scan),
        }
    }

    /// Dense layout: one contiguous range per row of cells along x.
    #[inline]
    fn visit_dense(
        &self,
        cells: &CellBox,
        strides: [usize; 3],
        mut scan: impl FnMut(Range<usize>),
    ) {
        let local = |k: i64, axis: usize| (k - self.bounds.lo[axis]) as usize;
        let (x_lo, x_hi) = (local(cells.lo[0], 0), local(cells.hi[0], 0));
        for z in local(cells.lo[2], 2)..=local(cells.hi[2], 2) {
            for y in local(cells.lo[1], 1)..=local(cells.hi[1], 1) {
                let row = 1 + y * strides[1] + z * strides[2];
                scan(self.cell_start[row + x_lo]..self.cell_start[row + x_hi + 1]);
            }
        }
    }

    /// Hashed layout: look up each cell of the box.
    fn visit_hashed(&self, cells: &CellBox, mask: usize, mut scan: impl FnMut(Range<usize>)) {
        for z in cells.lo[2]..=cells.hi[2] {
            for y in cells.lo[1]..=cells.hi[1] {
                for k in cells.lo[0]..=cells.hi[0] {
                    if let Some(bucket) = find(&self.table, mask, [k, y, z]) {
                        scan(self.bucket_range(bucket));
                    }
                }
            }
        }
    }

    /// Calls `f` for the particles of `sorted[range]` strictly within h of x.
    #[inline]
    fn scan(&self, range: Range<usize>, x: V, f: &mut impl FnMut(usize, V, f64)) {
        let indices = &self.sorted[range.clone()];
        let positions = &self.sorted_pos[range];
        for (&j, &xj) in indices.iter().zip(positions) {
            let r = x - xj;
            let r2 = r.length_squared();
            if r2 < self.h2 {
                f(j, r, r2);
            }
        }
    }

    /// [`scan`](Self::scan) of a periodic image: the particles of `sorted[range]` with
    /// `r = (x - x_j) + shift` strictly shorter than h.
    fn scan_image(&self, range: Range<usize>, x: V, shift: V, f: &mut impl FnMut(usize, V, f64)) {
        let indices = &self.sorted[range.clone()];
        let positions = &self.sorted_pos[range];
        for (&j, &xj) in indices.iter().zip(positions) {
            let r = (x - xj) + shift;
            let r2 = r.length_squared();
            if r2 < self.h2 {
                f(j, r, r2);
            }
        }
    }

    #[inline]
    fn bucket_range(&self, bucket: usize) -> Range<usize> {
        self.cell_start[bucket]..self.cell_start[bucket + 1]
    }
}

/// Every j with |x_i - x_j|^2 < h^2 (computed as in the grid), i itself included, in
/// increasing order: the O(n) per particle reference for tests.
///
/// # Panics
/// If `i >= positions.len()`.
pub fn brute_force_neighbours<V: Vector>(positions: &[V], h: f64, i: usize) -> Vec<usize> {
    brute_force_neighbours_of_point(positions, h, positions[i])
}

/// Every j whose minimum image (see [`PeriodicBox::minimum_image`]) lies strictly within h
/// of particle i, i itself included, in increasing order: the reference for a grid with a
/// periodic box.
///
/// # Panics
/// If `i >= positions.len()`.
pub fn brute_force_periodic_neighbours<V: Vector>(
    positions: &[V],
    h: f64,
    domain: &PeriodicBox<V>,
    i: usize,
) -> Vec<usize> {
    let h2 = h * h;
    let x = positions[i];
    (0..positions.len())
        .filter(|&j| domain.minimum_image(x - positions[j]).length_squared() < h2)
        .collect()
}

/// Every j with |x - x_j|^2 < h^2, in increasing order: the reference for
/// [`NeighbourGrid::for_each_neighbour_of_point`].
pub fn brute_force_neighbours_of_point<V: Vector>(positions: &[V], h: f64, x: V) -> Vec<usize> {
    let h2 = h * h;
    (0..positions.len())
        .filter(|&j| (x - positions[j]).length_squared() < h2)
        .collect()
}

/// Where the grid keeps a particle at `x`: x itself, or x wrapped into the periodic box.
#[inline]
fn place<V: Vector>(periodic: &Option<PeriodicBox<V>>, x: V) -> V {
    match periodic {
        None => x,
        Some(domain) => domain.wrap(x),
    }
}

/// Cell coordinate floor(c / h), clamped to +-`MAX_CELL_COORD` (monotone in c; 0 for NaN).
///
/// The floor is taken by truncation and a correction, exact for the clamped value, and
/// cheaper than `f64::floor`, a library call on baseline x86-64.
#[inline]
fn cell_coord(c: f64, inv_cell: f64) -> i64 {
    const LIMIT: f64 = MAX_CELL_COORD as f64;
    let scaled = (c * inv_cell).clamp(-LIMIT, LIMIT);
    let truncated = scaled as i64;
    truncated - i64::from(truncated as f64 > scaled)
}

/// Cell coordinates of a finite position; axes beyond `V::DIM` are 0.
#[inline]
fn cell_of<V: Vector>(x: V, inv_cell: f64) -> [i64; 3] {
    let mut k = [0; 3];
    for (axis, k) in k.iter_mut().enumerate().take(V::DIM) {
        *k = cell_coord(x.component(axis), inv_cell);
    }
    k
}

/// Bounding box of the finite positions (empty: min = +inf, max = -inf).
#[derive(Debug, Clone, Copy)]
struct Aabb {
    min: [f64; 3],
    max: [f64; 3],
}

impl Aabb {
    fn empty() -> Self {
        Self {
            min: [f64::INFINITY; 3],
            max: [f64::NEG_INFINITY; 3],
        }
    }

    fn include<V: Vector>(mut self, x: V) -> Self {
        if x.is_finite() {
            for axis in 0..V::DIM {
                self.min[axis] = self.min[axis].min(x.component(axis));
                self.max[axis] = self.max[axis].max(x.component(axis));
            }
        }
        self
    }

    fn merge(self, other: Self) -> Self {
        Self {
            min: std::array::from_fn(|a| self.min[a].min(other.min[a])),
            max: std::array::from_fn(|a| self.max[a].max(other.max[a])),
        }
    }

    /// The cells of the box's corners (monotone, so they bound every particle's cell) on the
    /// first `dim` axes, 0..=0 on the others.
    fn cells(&self, inv_cell: f64, dim: usize) -> CellBox {
        if self.min[0] > self.max[0] {
            return CellBox::EMPTY;
        }
        let corner = |c: [f64; 3]| {
            std::array::from_fn(|a| {
                if a < dim {
                    cell_coord(c[a], inv_cell)
                } else {
                    0
                }
            })
        };
        CellBox {
            lo: corner(self.min),
            hi: corner(self.max),
        }
    }
}

/// Strides and cell count of a dense grid over `bounds`, or `None` if it would have more
/// than `budget` cells.
fn dense_strides(bounds: &CellBox, budget: usize) -> Option<([usize; 3], usize)> {
    let mut strides = [0; 3];
    let mut cells = 1usize;
    for (axis, stride) in strides.iter_mut().enumerate() {
        *stride = cells;
        let width = usize::try_from(bounds.hi[axis] - bounds.lo[axis] + 1).ok()?;
        cells = cells.checked_mul(width).filter(|&c| c <= budget)?;
    }
    Some((strides, cells))
}

/// Stable counting sort of the indices 0..keys.len() by key: histogram, prefix sum, then a
/// scatter in reverse order that leaves `cell_start[b]` at the start of bucket b.
fn counting_sort(
    keys: &[usize],
    buckets: usize,
    cell_start: &mut Vec<usize>,
    sorted: &mut Vec<usize>,
) {
    cell_start.clear();
    cell_start.resize(buckets + 1, 0);
    for &key in keys {
        cell_start[key] += 1;
    }
    let mut end = 0;
    for entry in cell_start.iter_mut() {
        end += *entry;
        *entry = end;
    }
    sorted.resize(keys.len(), 0);
    for (i, &key) in keys.iter().enumerate().rev() {
        cell_start[key] -= 1;
        sorted[cell_start[key]] = i;
    }
}

/// Mixes cell coordinates into a table index (splitmix64 finaliser).
#[inline]
fn hash_cell(cell: [i64; 3]) -> u64 {
    let mut h = 0u64;
    for k in cell {
        h = (h ^ k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        h ^= h >> 31;
    }
    h ^ (h >> 29)
}

/// The bucket of `cell`, a new one (`*next`, then incremented) if it is not in the table.
/// The table has more slots than particles, so a free slot exists.
fn insert(table: &mut [Slot], mask: usize, cell: [i64; 3], next: &mut usize) -> usize {
    let mut slot = hash_cell(cell) as usize & mask;
    loop {
        let entry = &mut table[slot];
        if entry.bucket == NON_FINITE_BUCKET {
            *entry = Slot {
                cell,
                bucket: *next,
            };
            *next += 1;
            return entry.bucket;
        }
        if entry.cell == cell {
            return entry.bucket;
        }
        slot = (slot + 1) & mask;
    }
}

/// The bucket of `cell`, if occupied.
#[inline]
fn find(table: &[Slot], mask: usize, cell: [i64; 3]) -> Option<usize> {
    let mut slot = hash_cell(cell) as usize & mask;
    loop {
        let entry = table[slot];
        if entry.bucket == NON_FINITE_BUCKET {
            return None;
        }
        if entry.cell == cell {
            return Some(entry.bucket);
        }
        slot = (slot + 1) & mask;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DVec2, DVec3};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn cloud<V: Vector>(n: usize, size: f64, seed: u64) -> Vec<V> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| V::from_fn(|_| rng.random_range(0.0..size)))
            .collect()
    }

    /// Pointers and capacities of every buffer: equal before and after a build means that
    /// the build did not allocate.
    fn buffers<V: Vector>(grid: &NeighbourGrid<V>) -> Vec<(usize, usize)> {
        vec![
            (grid.keys.as_ptr() as usize, grid.keys.capacity()),
            (
                grid.cell_start.as_ptr() as usize,
                grid.cell_start.capacity(),
            ),
            (grid.sorted.as_ptr() as usize, grid.sorted.capacity()),
            (grid.rank.as_ptr() as usize, grid.rank.capacity()),
            (
                grid.sorted_pos.as_ptr() as usize,
                grid.sorted_pos.capacity(),
            ),
            (grid.table.as_ptr() as usize, grid.table.capacity()),
        ]
    }

    fn assert_no_reallocation(grid: NeighbourGrid<DVec3>) {
        let mut grid = grid;
        let mut positions = cloud::<DVec3>(2000, 1.0, 1);
        grid.build(&positions);
        let before = buffers(&grid);
        // Move every particle a little, inside the first bounding box.
        for x in &mut positions {
            *x = (*x * 0.9 + DVec3::splat(0.05)).clamp(DVec3::ZERO, DVec3::splat(0.999));
        }
        grid.build(&positions);
        grid.par_build(&positions);
        assert_eq!(
            before,
            buffers(&grid),
            "a second build of the same size reallocated"
        );
    }

    #[test]
    fn second_build_of_same_size_does_not_allocate() {
        assert_no_reallocation(NeighbourGrid::new(0.05));
    }

    #[test]
    fn second_hashed_build_of_same_size_does_not_allocate() {
        assert_no_reallocation(NeighbourGrid::new(0.05).with_max_cells_per_particle(0));
    }

    fn assert_par_build_identical<V: Vector>(positions: &[V], ratio: usize) {
        let mut serial = NeighbourGrid::new(0.07).with_max_cells_per_particle(ratio);
        let mut parallel = serial.clone();
        serial.build(positions);
        parallel.par_build(positions);
        assert_eq!(serial.bounds, parallel.bounds);
        assert_eq!(serial.layout, parallel.layout);
        assert_eq!(serial.keys, parallel.keys);
        assert_eq!(serial.cell_start, parallel.cell_start);
        assert_eq!(serial.sorted, parallel.sorted);
        assert_eq!(serial.rank, parallel.rank);
        let bits = |g: &NeighbourGrid<V>| -> Vec<[u64; 3]> {
            let bits_of = |x: &V| x.embed3().to_array().map(f64::to_bits);
            g.sorted_pos.iter().map(bits_of).collect()
        };
        assert_eq!(bits(&serial), bits(&parallel));
        assert_eq!(serial.table, parallel.table);
    }

    #[test]
    fn par_build_is_identical_to_build() {
        for ratio in [DEFAULT_MAX_CELLS_PER_PARTICLE, 0] {
            let mut positions = cloud::<DVec3>(30_000, 1.0, 2);
            positions[17] = DVec3::new(f64::NAN, 0.0, 0.0);
            positions[20_000] = DVec3::splat(-0.0);
            assert_par_build_identical(&positions, ratio);
            assert_par_build_identical(&cloud::<DVec2>(30_000, 3.0, 3), ratio);
        }
    }

    #[test]
    fn grid_is_sync_and_send() {
        fn assert_sync_send<T: Sync + Send>() {}
        assert_sync_send::<NeighbourGrid<DVec2>>();
        assert_sync_send::<NeighbourGrid<DVec3>>();
    }

    #[test]
    fn cell_coordinates_are_monotone_and_clamped() {
        let inv_h = 1.0 / 0.1;
        assert_eq!(cell_coord(-0.0, inv_h), 0);
        assert_eq!(cell_coord(-1e-300, inv_h), -1);
        assert_eq!(cell_coord(f64::MAX, inv_h), MAX_CELL_COORD);
        assert_eq!(cell_coord(f64::INFINITY, inv_h), MAX_CELL_COORD);
        assert_eq!(cell_coord(-f64::MAX, inv_h), -MAX_CELL_COORD);
        assert_eq!(cell_coord(f64::NAN, inv_h), 0);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for _ in 0..100_000 {
            let c: f64 = rng.random_range(-1e3..1e3) * 10f64.powi(rng.random_range(-8..12));
            let expected = (c * inv_h)
                .floor()
                .clamp(-1.125_899_906_842_624e15, 1.125_899_906_842_624e15);
            assert_eq!(cell_coord(c, inv_h) as f64, expected, "floor({c} / 0.1)");
        }
        for k in [-3.0, -1.0, -0.5, 0.5, 2.0, 1e14] {
            assert_eq!(cell_coord(k, 1.0) as f64, f64::floor(k), "floor({k})");
        }
    }
}
