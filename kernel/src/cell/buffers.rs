//! The cell's arrays ("slabs"), listed once in [`slab_table!`]: that one table generates the
//! heap allocation, the statically sized [`FixedBuffers`], the length checks and the memory a
//! capacity needs, so a new array cannot be forgotten in any of them.
//!
//! Slabs come in groups that share a length (the capacity of one kind of item): per
//! particle, per sphere pair, per sphere–wall candidate, per bin, per polyhedron pair, per
//! polyhedron–wall candidate, per shape. The `*_spare` slabs are the second halves of
//! double-buffered neighbour lists.

use crate::error::{Error, Result};
use crate::neighbour::{RollingState, ShapePair, ShapeWallContact, SpherePair, SphereWallContact};
use crate::parallel;
use crate::particle::{Body, BodyProps, Wrench};
use crate::shape::polyhedron::ConvexPolyhedron;
use crate::storage::{Borrowed, Capacity, Storage};
use crate::wall::WALL_COUNT;
use glam::{DQuat, DVec3};

/// The length of every slab group for a capacity: (particles, sphere pairs, sphere–wall
/// candidates, bins, polyhedron pairs, polyhedron–wall candidates, shapes). Wall candidates
/// are split between spheres and polyhedra when the cell can hold polyhedra.
fn group_lengths(c: &Capacity) -> [usize; 7] {
    let (w, qw) = if c.shapes > 0 && c.shape_pairs > 0 {
        (c.wall_contacts / 2, c.wall_contacts - c.wall_contacts / 2)
    } else {
        (c.wall_contacts, 0)
    };
    [
        c.particles,
        c.sphere_pairs,
        w,
        c.bins.max(3),
        c.shape_pairs,
        qw,
        c.shapes,
    ]
}

/// Writes, from one table of slabs grouped by length, the [`Buffers`] struct, its length
/// checks, its heap allocation, the memory it needs and [`FixedBuffers`].
macro_rules! slab_table {
    ($(
        $group:literal [$index:literal, $len:ident] {
            $( $(#[doc = $doc:literal])* $field:ident : $ty:ty = $init:expr ),+ $(,)?
        }
    )+) => {
        /// Every array a cell uses, in fixed-length slabs whose lengths are the capacities.
        /// Build it with [`Buffers::allocate`] (heap, feature `alloc`) or
        /// [`FixedBuffers::buffers`] (static arrays).
        pub struct Buffers<S: Storage> {
            $( $( $(#[doc = $doc])* pub(crate) $field: S::Slab<$ty>, )+ )+
            /// Result slots of the parallel step (`None`: the cell steps on one thread only).
            pub(crate) parallel: Option<ParallelBuffers<S>>,
        }

        impl<S: Storage> Buffers<S> {
            /// The length of each slab group; errors when slabs of one group disagree.
            fn group_lengths(&self) -> Result<[usize; 7]> {
                let mut lengths = [usize::MAX; 7];
                $( $(
                    let len = self.$field.len();
                    if lengths[$index] == usize::MAX {
                        lengths[$index] = len;
                    } else if lengths[$index] != len {
                        return Err(Error::BufferSize {
                            what: concat!(stringify!($field), " (every ", $group,
                                " slab must have the same length)"),
                            needed: lengths[$index],
                            given: len,
                        });
                    }
                )+ )+
                Ok(lengths)
            }
        }

        /// Bytes of the slabs of a capacity (without the parallel step's result slots);
        /// `None` when the count overflows.
        fn slab_bytes(c: &Capacity) -> Option<usize> {
            let lengths = group_lengths(c);
            let mut total = 0usize;
            $( $(
                total = total.checked_add(
                    core::mem::size_of::<$ty>().checked_mul(lengths[$index])?,
                )?;
            )+ )+
            Some(total)
        }

        #[cfg(feature = "alloc")]
        impl Buffers<crate::storage::Heap> {
            /// Allocate buffers of the given capacity (the only allocation a cell ever
            /// makes). Aborts like any allocation when memory runs out: check
            /// [`Buffers::bytes_needed`] first.
            pub fn allocate(capacity: &Capacity) -> Self {
                let lengths = group_lengths(capacity);
                Buffers {
                    $( $( $field: alloc::vec![$init; lengths[$index]].into_boxed_slice(), )+ )+
                    parallel: Some(ParallelBuffers {
                        chunk_stats: alloc::vec![
                            ChunkStats::default();
                            ParallelBuffers::<crate::storage::Heap>::chunk_capacity(capacity)
                        ]
                        .into_boxed_slice(),
                    }),
                }
            }
        }

        /// Statically sized storage for a cell of up to `N` particles, `P` sphere pairs,
        /// `W` sphere–wall candidates, `B` bins, `Q` polyhedron pairs, `QW` polyhedron–wall
        /// candidates and `K` shapes, for targets without a heap (`Q = QW = K = 0` for
        /// spheres only). Place it in a `static` (or on a large enough stack) and hand
        /// [`FixedBuffers::buffers`] to [`crate::ShearCell::new`]. Such a cell steps on one
        /// thread.
        pub struct FixedBuffers<
            const N: usize,
            const P: usize,
            const W: usize,
            const B: usize,
            const Q: usize = 0,
            const QW: usize = 0,
            const K: usize = 0,
        > {
            $( $( $field: [$ty; $len], )+ )+
        }

        impl<
            const N: usize,
            const P: usize,
            const W: usize,
            const B: usize,
            const Q: usize,
            const QW: usize,
            const K: usize,
        > Default for FixedBuffers<N, P, W, B, Q, QW, K>
        {
            fn default() -> Self {
                FixedBuffers {
                    $( $( $field: core::array::from_fn(|_| $init), )+ )+
                }
            }
        }

        impl<
            const N: usize,
            const P: usize,
            const W: usize,
            const B: usize,
            const Q: usize,
            const QW: usize,
            const K: usize,
        > FixedBuffers<N, P, W, B, Q, QW, K>
        {
            /// Borrow the arrays as cell buffers.
            pub fn buffers(&mut self) -> Buffers<Borrowed<'_>> {
                Buffers {
                    $( $( $field: &mut self.$field, )+ )+
                    parallel: None,
                }
            }
        }
    };
}

slab_table! {
    "per-particle" [0, N] {
        /// Kinematic state.
        bodies: Body = Body::default(),
        /// Mass properties.
        props: BodyProps = BodyProps::default(),
        /// Orientations (body to world).
        orientations: DQuat = DQuat::IDENTITY,
        /// Force and torque accumulators.
        wrenches: Wrench = Wrench::default(),
        /// Positions at the last neighbour build.
        reference_positions: DVec3 = DVec3::ZERO,
        /// Running motion sum of each particle in a cell with polyhedra, m: the distance any
        /// point of it can have moved since creation (see
        /// [`crate::neighbour::ShapePair::gap_threshold`]); zero in a cell of spheres.
        travel: f64 = 0.0,
        /// Bin chains of the neighbour search.
        bin_next: u32 = 0,
        /// Scratch of a neighbour build.
        particle_scratch: u32 = 0,
        /// Where each particle chunk's entries start in the sphere–wall and polyhedron–wall
        /// lists (the first `chunks(n)` entries; set at each neighbour build).
        wall_chunk_starts: [u32; 2] = [0; 2],
    }
    "sphere-pair" [1, P] {
        /// Sphere-pair neighbour list (block order).
        sphere_pairs: SpherePair = SpherePair::default(),
        /// Its spare half.
        sphere_pairs_spare: SpherePair = SpherePair::default(),
        /// Rolling state of each sphere pair.
        rolling: RollingState = RollingState::default(),
        /// Its spare half.
        rolling_spare: RollingState = RollingState::default(),
        /// Scratch of a neighbour build.
        sphere_order: u32 = 0,
    }
    "sphere-wall" [2, W] {
        /// Sphere–wall candidates, sorted by (particle, wall).
        sphere_walls: SphereWallContact = SphereWallContact::default(),
        /// Their spare half.
        sphere_walls_spare: SphereWallContact = SphereWallContact::default(),
    }
    "per-bin" [3, B] {
        /// Bin heads of the neighbour search.
        bin_head: u32 = 0,
        /// End of each block's sphere pairs (see [`crate::blocks`]).
        sphere_block_end: u32 = 0,
        /// End of each block's polyhedron pairs.
        shape_block_end: u32 = 0,
    }
    "polyhedron-pair" [4, Q] {
        /// Neighbour-list entries involving a polyhedron (block order).
        shape_pairs: ShapePair = ShapePair::default(),
        /// Their spare half.
        shape_pairs_spare: ShapePair = ShapePair::default(),
        /// Scratch of a neighbour build.
        shape_order: u32 = 0,
    }
    "polyhedron-wall" [5, QW] {
        /// Polyhedron–wall candidates, sorted by (particle, wall).
        shape_walls: ShapeWallContact = ShapeWallContact::default(),
        /// Their spare half.
        shape_walls_spare: ShapeWallContact = ShapeWallContact::default(),
    }
    "shape" [6, K] {
        /// The shape table (`None` = free slot; shape id = index + 1).
        shapes: Option<ConvexPolyhedron> = None,
    }
}

impl<S: Storage> Buffers<S> {
    /// The capacity these buffers provide; errors if slabs of one group disagree in length
    /// or the parallel result slots are too few.
    pub fn capacity(&self) -> Result<Capacity> {
        let [n, p, w, bins, q, qw, k] = self.group_lengths()?;
        if bins < 3 {
            return Err(Error::BufferSize {
                what: "bin_head",
                needed: 3,
                given: bins,
            });
        }
        if let Some(par) = &self.parallel {
            let need = chunk_capacity(n, bins);
            if par.chunk_stats.len() < need {
                return Err(Error::BufferSize {
                    what: "parallel chunk_stats",
                    needed: need,
                    given: par.chunk_stats.len(),
                });
            }
        }
        Ok(Capacity {
            particles: n,
            sphere_pairs: p,
            shape_pairs: q,
            wall_contacts: w + qw,
            bins,
            shapes: k,
        })
    }

    /// Bytes that buffers of `capacity` take on the heap (all slabs and the parallel
    /// step's result slots); `None` when the count overflows `usize`. Lets a host refuse a
    /// capacity the machine cannot hold before allocating anything.
    pub fn bytes_needed(capacity: &Capacity) -> Option<usize> {
        let slots = ParallelBuffers::<S>::chunk_capacity(capacity);
        slab_bytes(capacity)?.checked_add(core::mem::size_of::<ChunkStats>().checked_mul(slots)?)
    }
}

/// Per-task results of a parallel phase.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct ChunkStats {
    /// Contacts counted by the task.
    pub contacts: usize,
    /// A maximum (displacement, overlap) or flag of the task.
    pub max: f64,
    /// Forces the task's contacts exert on each wall, N.
    pub wall_force: [DVec3; WALL_COUNT],
    /// Two counts or ranges of the task (entries written, list ranges worked on).
    pub entries: [u32; 4],
}

/// What the parallel step needs besides the serial buffers: one result slot per task of a
/// phase.
pub(crate) struct ParallelBuffers<S: Storage> {
    /// Per-task results.
    pub chunk_stats: S::Slab<ChunkStats>,
}

/// Tasks a phase can need: particle chunks or pair blocks, whichever is more.
fn chunk_capacity(particles: usize, bins: usize) -> usize {
    parallel::chunks(particles, parallel::PARTICLE_CHUNK).max(bins.max(3)) + 4
}

impl<S: Storage> ParallelBuffers<S> {
    /// Result slots a phase can need for the given capacity.
    pub(crate) fn chunk_capacity(c: &Capacity) -> usize {
        chunk_capacity(c.particles, c.bins)
    }
}
