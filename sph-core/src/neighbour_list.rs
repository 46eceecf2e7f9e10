//! Per-step neighbour lists: each particle's neighbours found once through the
//! [grid](crate::neighbours::NeighbourGrid) and then read by every pass of the step.
//!
//! A [`NeighbourList`] holds, for each of its *slots*, the indices of the owner's neighbours
//! (the owner itself left out) and a copy of every particle's position at the build, so that
//! a pass recomputes `r_ij = x_i - x_j` exactly as the grid computed it: the same
//! subtraction of the same numbers, so a pass over the list sees the same `r_ij` and `r^2`,
//! bit for bit, as one over the grid. With a periodic box the positions are the wrapped ones,
//! and a neighbour across a periodic face is one with `|x_i,a - x_j,a| >= h` on a periodic
//! axis a (the direct separation of a true neighbour is below h on every axis, and its image
//! is at least `L_a - h >= h` away since the box is at least 2 h long): there
//! `r_ij,a` gets the shift `-+L_a` the grid's image query adds.
//!
//! The order of one slot's neighbours is the grid's query order. The slots are built and
//! read in fixed chunks of [`CHUNK`] consecutive slots, each chunk with its own buffers, so a
//! parallel build writes no shared memory and the lists are the same for any number of
//! threads. The buffers keep their capacity: once they have grown to a step's pair count,
//! building again allocates nothing. Every chunk keeps room for one and a half times the
//! largest chunk's pair count, regrown whenever less than a quarter of room is left, so a
//! re-sort that moves bulk fluid into a chunk of surface particles, or a pair count that
//! grows during a run, reallocates once per 25 % of growth; chunks are kept when the slot
//! count falls.
//!
//! [`PairLists`] are the two lists a WCSPH step needs: every fluid particle's neighbours
//! (fluid and wall), and the fluid neighbours of each wall particle that has any. Walls with
//! no fluid within h (most of a tank's walls) get no slot, so the wall pass does not scan
//! them.
//!
//! ```
//! use sph_core::glam::DVec2;
//! use sph_core::passes::NeighbourList;
//! use sph_core::neighbours::NeighbourGrid;
//!
//! let positions: Vec<DVec2> = (0..100)
//!     .map(|k| DVec2::new((k % 10) as f64, (k / 10) as f64) * 0.25)
//!     .collect();
//! let mut grid = NeighbourGrid::new(0.5);
//! grid.build(&positions);
//! let mut list = NeighbourList::default();
//! list.build_all(&grid, |_| true, |_, _| true);
//! let mut found = Vec::new();
//! list.for_each_neighbour(44, |j, r_ij, _| found.push((j, r_ij)));
//! let mut expected = Vec::new();
//! grid.for_each_neighbour(44, |j, r_ij, _| if j != 44 { expected.push((j, r_ij)) });
//! assert_eq!(found, expected); // the grid's neighbours, order and separations, without 44
//! assert_eq!(found.len(), 8);
//! ```

use crate::Vector;
use crate::neighbours::NeighbourGrid;
use crate::particles::Kind;
use crate::periodic::PeriodicBox;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Slots per chunk: the unit of parallel work of a build and of a pass over a list.
pub const CHUNK: usize = 256;

/// The neighbours of a set of owner particles, in the slot layout the passes read (the
/// layout is described at the top of `neighbour_list.rs`).
#[derive(Debug, Clone, Default)]
pub struct NeighbourList<V> {
    /// Every particle's position at the build (wrapped into the periodic box, if any).
    positions: Vec<V>,
    /// The periodic axes and the support radius, for the image shift.
    periodic: Option<(PeriodicBox<V>, f64)>,
    /// Owner of each slot; empty when slot = particle index.
    owners: Vec<u32>,
    /// Number of slots.
    len: usize,
    /// Slot s is entry `s % CHUNK` of chunk `s / CHUNK`.
    chunks: Vec<Chunk>,
}

/// The lists of [`CHUNK`] consecutive slots.
#[derive(Debug, Clone, Default)]
struct Chunk {
    /// Slot k of the chunk has `neighbours[ends[k - 1]..ends[k]]` (from 0 for k = 0).
    ends: Vec<u32>,
    neighbours: Vec<u32>,
}

impl Chunk {
    /// Keeps room for `largest`, the largest pair count of any full chunk of the build,
    /// plus a quarter: when less is left, grows the neighbour buffer to one and a half times
    /// `largest`. A re-sort moves any part of the fluid into any chunk (a chunk at the free
    /// surface holds about half the pairs of one in the bulk), and a flow whose pair count
    /// creeps up (a dam break wetting more walls, a fluid compressing) then reallocates once
    /// per 25 % of growth, not whenever a push happens to cross a power of two. The slot
    /// ends are sized for a full chunk at once (a last chunk fills as slots are added).
    fn keep_headroom(&mut self, largest: usize) {
        self.ends
            .reserve_exact(CHUNK.saturating_sub(self.ends.len()));
        if self.neighbours.capacity() < largest + largest / 4 {
            let target = largest + largest / 2;
            self.neighbours
                .reserve_exact(target.saturating_sub(self.neighbours.len()));
        }
    }

    #[inline]
    fn slot(&self, k: usize) -> &[u32] {
        let start = if k == 0 { 0 } else { self.ends[k - 1] as usize };
        &self.neighbours[start..self.ends[k] as usize]
    }
}

impl<V: Vector> NeighbourList<V> {
    /// Lists, for every particle i of the grid's last build (slot i), the neighbours j != i
    /// with `keep(i, j)`, and nothing for a particle with `!owns(i)`.
    pub fn build_all(
        &mut self,
        grid: &NeighbourGrid<V>,
        owns: impl Fn(usize) -> bool + Sync,
        keep: impl Fn(usize, usize) -> bool + Sync,
    ) {
        self.owners.clear();
        let len = grid.len();
        self.fill(grid, len, len, |slot| owns(slot).then_some(slot), keep);
    }

    /// Lists, for each owner in `owners` (slot k for `owners[k]`), its neighbours j with
    /// `keep(owner, j)`. `room` is the most owners a later build may list (e.g. every wall
    /// particle, of which `owners` are the wetted ones): the buffers are sized for that many
    /// from the first build, so that a flow wetting more walls does not reallocate them.
    pub fn build_for(
        &mut self,
        grid: &NeighbourGrid<V>,
        owners: impl IntoIterator<Item = usize>,
        room: usize,
        keep: impl Fn(usize, usize) -> bool + Sync,
    ) {
        let mut list = std::mem::take(&mut self.owners);
        list.clear();
        list.reserve(room);
        list.extend(
            owners.into_iter().map(|i| {
                u32::try_from(i).expect("a neighbour list holds at most u32::MAX particles")
            }),
        );
        let len = list.len();
        self.fill(
            grid,
            len,
            room.max(len),
            |slot| Some(list[slot] as usize),
            keep,
        );
        self.owners = list;
    }

    /// Builds `len` slots, with buffers for `room` slots (see [`Chunk::keep_headroom`]).
    fn fill(
        &mut self,
        grid: &NeighbourGrid<V>,
        len: usize,
        room: usize,
        owner: impl Fn(usize) -> Option<usize> + Sync,
        keep: impl Fn(usize, usize) -> bool + Sync,
    ) {
        assert!(
            u32::try_from(grid.len()).is_ok(),
            "a neighbour list holds at most u32::MAX particles"
        );
        grid.positions_into(&mut self.positions);
        self.periodic = grid.periodic_box().map(|&domain| (domain, grid.h()));
        self.len = len;
        // Chunks are never dropped, so that a list whose slot count falls and rises again
        // (walls drying and wetting) keeps their buffers.
        let used = len.div_ceil(CHUNK);
        let roomy = room.div_ceil(CHUNK).max(used);
        if self.chunks.len() < roomy {
            self.chunks.resize_with(roomy, Chunk::default);
        }
        self.chunks[..used]
            .par_iter_mut()
            .enumerate()
            .for_each(|(c, chunk)| {
                chunk.ends.clear();
                chunk.neighbours.clear();
                for slot in c * CHUNK..((c + 1) * CHUNK).min(len) {
                    if let Some(i) = owner(slot) {
                        grid.for_each_neighbour(i, |j, _, _| {
                            if j != i && keep(i, j) {
                                chunk.neighbours.push(j as u32);
                            }
                        });
                    }
                    chunk.ends.push(chunk.neighbours.len() as u32);
                }
            });
        // The pairs of the fullest chunk, scaled to a full chunk's slots.
        let largest = self.chunks[..used]
            .iter()
            .map(|c| (c.neighbours.len() * CHUNK).div_ceil(c.ends.len().max(1)))
            .max()
            .unwrap_or(0);
        for chunk in &mut self.chunks[..roomy] {
            chunk.keep_headroom(largest);
        }
    }

    /// Number of slots.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True if the list has no slot.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The particle that owns `slot`.
    #[inline]
    pub fn owner(&self, slot: usize) -> usize {
        if self.owners.is_empty() {
            slot
        } else {
            self.owners[slot] as usize
        }
    }

    /// The owners of the slots, in slot order (empty if slot = particle index).
    pub fn owners(&self) -> &[u32] {
        &self.owners
    }

    /// Total number of listed pairs.
    pub fn pair_count(&self) -> usize {
        self.chunks[..self.len.div_ceil(CHUNK)]
            .iter()
            .map(|c| c.neighbours.len())
            .sum::<usize>()
    }

    /// The listed neighbours of `slot`, in the grid's order.
    #[inline]
    pub fn neighbours(&self, slot: usize) -> &[u32] {
        self.chunks[slot / CHUNK].slot(slot % CHUNK)
    }

    /// The position of particle `i` at the build (wrapped into the periodic box).
    #[inline]
    pub fn position(&self, i: usize) -> V {
        self.positions[i]
    }

    /// `r_ij = x_i - x_j` as the grid reports it (the minimum image across periodic faces).
    #[inline]
    pub fn separation(&self, x_i: V, j: usize) -> V {
        let r = x_i - self.positions[j];
        match &self.periodic {
            None => r,
            Some((domain, h)) => r + image_shift(domain, *h, r),
        }
    }

    /// Calls `f(j, r_ij, r^2)` for every listed neighbour j of `slot`, in order.
    #[inline]
    pub fn for_each_neighbour(&self, slot: usize, mut f: impl FnMut(usize, V, f64)) {
        let x_i = self.positions[self.owner(slot)];
        for &j in self.neighbours(slot) {
            let r = self.separation(x_i, j as usize);
            f(j as usize, r, r.length_squared());
        }
    }

    /// Runs `f(slot, out[slot])` for every slot on rayon's threads, chunk by chunk (gather
    /// form: each slot writes only its own output). `out.len()` must be [`len`](Self::len).
    pub fn par_gather<T: Send>(&self, out: &mut [T], f: impl Fn(usize, &mut T) + Sync) {
        assert_eq!(out.len(), self.len, "one output per slot");
        par_each(out, f);
    }
}

impl<V: Vector> NeighbourList<V> {
    /// [`par_gather`](Self::par_gather) with two outputs per slot.
    pub fn par_gather2<A: Send, B: Send>(
        &self,
        a: &mut [A],
        b: &mut [B],
        f: impl Fn(usize, &mut A, &mut B) + Sync,
    ) {
        assert!(
            a.len() == self.len && b.len() == self.len,
            "one output per slot"
        );
        let chunk = |c: usize, a: &mut [A], b: &mut [B]| {
            for (k, (a, b)) in a.iter_mut().zip(b).enumerate() {
                f(c * CHUNK + k, a, b);
            }
        };
        par_chunks2(a, b, &chunk);
    }
}

/// The shift the grid adds to `r = x_i - x_j` for a neighbour across periodic faces: `-L_a`
/// where `r_a >= h`, `+L_a` where `r_a <= -h`, on the periodic axes; 0 elsewhere.
#[inline]
fn image_shift<V: Vector>(domain: &PeriodicBox<V>, h: f64, r: V) -> V {
    V::from_fn(|axis| {
        let c = r.component(axis);
        if !domain.is_periodic(axis) || c.abs() < h {
            0.0
        } else if c > 0.0 {
            -domain.length(axis)
        } else {
            domain.length(axis)
        }
    })
}

/// `f(i, &mut out[i])` for every i, in parallel over chunks of [`CHUNK`] (see
/// [`par_chunks`]): the gather form of a pass that needs no neighbour list.
pub(crate) fn par_each<T: Send>(out: &mut [T], f: impl Fn(usize, &mut T) + Sync) {
    let chunk = |c: usize, outs: &mut [T]| {
        for (k, out) in outs.iter_mut().enumerate() {
            f(c * CHUNK + k, out);
        }
    };
    par_chunks(out, &chunk);
}

/// `chunk(c, outs)` on every chunk `c` of [`CHUNK`] outputs, in parallel. The closure is
/// passed as a trait object so that rayon's machinery is compiled once per output type
/// rather than once per pass and kernel set (half of the engine's generated code before;
/// one indirect call per chunk of 256 slots costs nothing measurable). The chunks, and so
/// the results, are those of a direct `par_chunks_mut`.
fn par_chunks<T: Send>(out: &mut [T], chunk: &(dyn Fn(usize, &mut [T]) + Sync)) {
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, outs)| chunk(c, outs));
}

/// The work on chunk `c` of two output arrays ([`par_chunks2`]).
type ChunkPair<'a, A, B> = dyn Fn(usize, &mut [A], &mut [B]) + Sync + 'a;

/// [`par_chunks`] over two output arrays of the same length, chunked alike.
fn par_chunks2<A: Send, B: Send>(a: &mut [A], b: &mut [B], chunk: &ChunkPair<'_, A, B>) {
    a.par_chunks_mut(CHUNK)
        .zip(b.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(c, (a, b))| chunk(c, a, b));
}

/// The two lists of a WCSPH step: every fluid particle's neighbours (fluid and wall), and
/// the fluid neighbours of the wall particles that have any.
#[derive(Debug, Default)]
pub struct PairLists<V> {
    /// Slot i: the neighbours of particle i if it is fluid, nothing for a wall.
    pub fluid: NeighbourList<V>,
    /// One slot per wall particle with a fluid neighbour, in increasing index order: its
    /// fluid neighbours.
    pub walls: NeighbourList<V>,
    /// Whether each particle is a wall with a fluid neighbour (scratch of the build).
    wetted: Vec<AtomicBool>,
}

impl<V: Clone> Clone for PairLists<V> {
    /// The lists; the build's scratch starts empty.
    fn clone(&self) -> Self {
        Self {
            fluid: self.fluid.clone(),
            walls: self.walls.clone(),
            wetted: Vec::new(),
        }
    }
}

impl<V: Vector> PairLists<V> {
    /// Builds both lists from the grid's last build of the particles whose kinds are `kind`.
    pub fn build(&mut self, grid: &NeighbourGrid<V>, kind: &[Kind]) {
        assert_eq!(grid.len(), kind.len(), "one kind per particle of the grid");
        self.wetted.resize_with(kind.len(), AtomicBool::default);
        self.wetted
            .par_iter()
            .for_each(|w| w.store(false, Ordering::Relaxed));
        let wetted = &self.wetted;
        self.fluid.build_all(
            grid,
            |i| kind[i] == Kind::Fluid,
            |_, j| {
                if kind[j] == Kind::Wall {
                    wetted[j].store(true, Ordering::Relaxed);
                }
                true
            },
        );
        let owners = (0..kind.len()).filter(|&w| wetted[w].load(Ordering::Relaxed));
        let walls = kind.par_iter().filter(|&&k| k == Kind::Wall).count();
        self.walls
            .build_for(grid, owners, walls, |_, f| kind[f] == Kind::Fluid);
    }
}
