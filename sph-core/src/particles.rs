//! Particle storage: a plain structure of arrays, generic over 2D and 3D.

use crate::Vector;

/// What a particle is: moving fluid, or a fixed wall particle that contributes to the
/// density of the fluid near it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// A fluid particle, integrated in time.
    Fluid,
    /// A fixed boundary particle: contributes to density and pressure forces, never moves.
    Wall,
}

/// All particles of a simulation, one array per quantity (structure of arrays), in SI units.
///
/// Every array has the same length; index `i` is particle `i` in all of them. The solver
/// re-sorts the arrays by grid cell every `reorder_interval` steps, so an index names a
/// particle only until the next re-sort; [`id`](Self::id) names it for the whole run. A step
/// owns only scratch buffers, never the particles.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Particles<V> {
    /// Positions x_i (m).
    pub position: Vec<V>,
    /// Velocities v_i (m/s).
    pub velocity: Vec<V>,
    /// Masses m_i (kg).
    pub mass: Vec<f64>,
    /// Densities rho_i (kg/m^D), from the last density pass.
    pub density: Vec<f64>,
    /// Pressures p_i (Pa in 3D, N/m in 2D), from the last equation-of-state pass.
    pub pressure: Vec<f64>,
    /// Accelerations a_i (m/s^2), from the last force pass.
    pub acceleration: Vec<V>,
    /// Fluid or wall.
    pub kind: Vec<Kind>,
    /// Stable ids: the particle's creation index (its place in the order of
    /// [`push`](Self::push) calls), carried along by [`permute`](Self::permute), so that a
    /// particle can be followed from frame to frame.
    ///
    /// `u32` rather than `u64`: legacy VTK output indexes its points with 32-bit signed
    /// integers already (at most 2^31 - 1 particles), `u32` holds every creation index below
    /// 4.29e9, and it costs 4 bytes a particle (plus 4 of permutation scratch) instead of 8.
    pub id: Vec<u32>,
}

impl<V: Vector> Particles<V> {
    /// No particles.
    pub fn new() -> Self {
        Self::with_capacity(0)
    }

    /// No particles, with room for `capacity` without reallocating.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            position: Vec::with_capacity(capacity),
            velocity: Vec::with_capacity(capacity),
            mass: Vec::with_capacity(capacity),
            density: Vec::with_capacity(capacity),
            pressure: Vec::with_capacity(capacity),
            acceleration: Vec::with_capacity(capacity),
            kind: Vec::with_capacity(capacity),
            id: Vec::with_capacity(capacity),
        }
    }

    /// Adds a particle at rest density `rho0` and zero pressure and acceleration, with the
    /// next [`id`](Self::id): the number of particles before it.
    ///
    /// # Panics
    /// If there are already `u32::MAX + 1` particles (about 4.3e9, far above what the scene
    /// limits and the VTK output allow).
    pub fn push(&mut self, kind: Kind, position: V, velocity: V, mass: f64, rho0: f64) {
        let id = u32::try_from(self.len())
            .unwrap_or_else(|_| panic!("particle ids are u32: at most 2^32 particles"));
        self.id.push(id);
        self.position.push(position);
        self.velocity.push(velocity);
        self.mass.push(mass);
        self.density.push(rho0);
        self.pressure.push(0.0);
        self.acceleration.push(V::ZERO);
        self.kind.push(kind);
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True if there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Number of fluid particles.
    pub fn fluid_count(&self) -> usize {
        self.kind.iter().filter(|&&k| k == Kind::Fluid).count()
    }

    /// Reorders every array so that new particle `k` is old particle `order[k]` (a
    /// permutation of `0..len`), using the caller's scratch buffers so that no allocation
    /// happens once they have grown to size.
    ///
    /// # Panics
    /// If `order.len() != self.len()` (in debug builds also if it is not a permutation).
    pub fn permute(&mut self, order: &[usize], scratch: &mut PermuteScratch<V>) {
        assert_eq!(order.len(), self.len(), "permutation length");
        self.keep_only(order, scratch);
    }

    /// Keeps only the particles `order` lists, old particle `order[k]` becoming particle `k`
    /// (every array moves together, ids included); the others are dropped. With the scratch
    /// buffers grown to size, nothing is allocated.
    ///
    /// # Panics
    /// If an index is out of range (in debug builds also if one is listed twice).
    pub fn keep_only(&mut self, order: &[usize], scratch: &mut PermuteScratch<V>) {
        debug_assert!(
            is_injection(order, self.len(), &mut scratch.seen),
            "order must list distinct particles"
        );
        permute_vec(&mut self.position, order, &mut scratch.vectors);
        permute_vec(&mut self.velocity, order, &mut scratch.vectors);
        permute_vec(&mut self.acceleration, order, &mut scratch.vectors);
        permute_vec(&mut self.mass, order, &mut scratch.scalars);
        permute_vec(&mut self.density, order, &mut scratch.scalars);
        permute_vec(&mut self.pressure, order, &mut scratch.scalars);
        permute_vec(&mut self.kind, order, &mut scratch.kinds);
        permute_vec(&mut self.id, order, &mut scratch.ids);
    }
}

/// Reusable buffers for [`Particles::permute`].
#[derive(Debug, Clone, Default)]
pub struct PermuteScratch<V> {
    vectors: Vec<V>,
    scalars: Vec<f64>,
    kinds: Vec<Kind>,
    ids: Vec<u32>,
    seen: Vec<bool>,
}

fn permute_vec<T: Copy>(values: &mut Vec<T>, order: &[usize], scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.extend(order.iter().map(|&old| values[old]));
    std::mem::swap(values, scratch);
}

fn is_injection(order: &[usize], len: usize, seen: &mut Vec<bool>) -> bool {
    seen.clear();
    seen.resize(len, false);
    order
        .iter()
        .all(|&i| i < seen.len() && !std::mem::replace(&mut seen[i], true))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    #[test]
    fn permute_moves_every_array_together() {
        let mut p = Particles::<DVec2>::new();
        for i in 0..4 {
            let x = i as f64;
            p.push(
                Kind::Fluid,
                DVec2::splat(x),
                DVec2::new(x, -x),
                1.0 + x,
                1000.0,
            );
        }
        p.kind[2] = Kind::Wall;
        let mut scratch = PermuteScratch::default();
        p.permute(&[2, 0, 3, 1], &mut scratch);
        assert_eq!(p.position[0], DVec2::splat(2.0));
        assert_eq!(p.velocity[0], DVec2::new(2.0, -2.0));
        assert_eq!(p.mass, vec![3.0, 1.0, 4.0, 2.0]);
        assert_eq!(p.kind[0], Kind::Wall);
        assert_eq!(p.id, vec![2, 0, 3, 1], "each id moves with its particle");
        assert_eq!(p.fluid_count(), 3);
    }

    #[test]
    fn keep_only_drops_the_unlisted_and_keeps_ids() {
        let mut p = Particles::<DVec2>::new();
        for i in 0..4 {
            p.push(
                Kind::Fluid,
                DVec2::splat(i as f64),
                DVec2::ZERO,
                1.0 + i as f64,
                1000.0,
            );
        }
        let mut scratch = PermuteScratch::default();
        p.keep_only(&[0, 3], &mut scratch);
        assert_eq!(p.len(), 2);
        assert_eq!(p.id, vec![0, 3]);
        assert_eq!(p.mass, vec![1.0, 4.0]);
        assert_eq!(p.position[1], DVec2::splat(3.0));
    }
}
