//! Fixed-capacity storage for a shear cell.
//!
//! A cell never allocates while it steps: every array it uses is handed to it at creation,
//! and its capacity (the slab length) is fixed from then on. Where the memory comes from is
//! the host's choice, expressed by a [`Storage`] type:
//!
//! - [`Borrowed`]: slices the host owns — statically sized arrays on an embedded target
//!   (see [`FixedBuffers`]), or any memory the host manages;
//! - [`Heap`] (feature `alloc`): boxed slices allocated once, at creation, with a capacity
//!   chosen at run time (this is what the C ABI and the CLI use).

use core::ops::DerefMut;

/// A source of fixed-length slabs. `Slab<T>` dereferences to a `[T]` whose length is the
/// capacity.
pub trait Storage {
    /// A fixed-length, mutable run of `T`.
    type Slab<T: 'static>: DerefMut<Target = [T]>;
}

/// Storage in slices borrowed from the host for the lifetime `'a`.
pub struct Borrowed<'a>(core::marker::PhantomData<&'a mut ()>);

impl<'a> Storage for Borrowed<'a> {
    type Slab<T: 'static> = &'a mut [T];
}

/// Storage in boxed slices, allocated once when the cell is created.
#[cfg(feature = "alloc")]
pub struct Heap;

#[cfg(feature = "alloc")]
impl Storage for Heap {
    type Slab<T: 'static> = alloc::boxed::Box<[T]>;
}

/// How many items of each kind a cell can hold. Exceeding any of them is reported as
/// [`crate::Error::CapacityExceeded`] naming the store, and leaves the cell as it was.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C)]
pub struct Capacity {
    /// Particles.
    pub particles: usize,
    /// Neighbour-list entries between two spheres.
    pub sphere_pairs: usize,
    /// Neighbour-list entries involving a polyhedron.
    pub shape_pairs: usize,
    /// Particle–wall candidate entries.
    pub wall_contacts: usize,
    /// Spatial bins of the neighbour search (a smaller number only makes bins coarser).
    pub bins: usize,
    /// Polyhedral shapes in the shape table.
    pub shapes: usize,
}

impl Capacity {
    /// A capacity sized for `particles` spheres in a dense packing with the default skin.
    pub fn spheres(particles: usize) -> Self {
        Capacity {
            particles,
            sphere_pairs: particles.saturating_mul(8).max(64),
            shape_pairs: 0,
            wall_contacts: particles.saturating_mul(2).max(64),
            bins: particles.saturating_mul(2).max(64),
            shapes: 0,
        }
    }

    /// A capacity sized for `particles` of any shape (spheres and rounded polyhedra whose
    /// bounding sphere is up to about twice the volume-equivalent sphere).
    pub fn mixed(particles: usize) -> Self {
        Capacity {
            particles,
            sphere_pairs: particles.saturating_mul(8).max(64),
            shape_pairs: particles.saturating_mul(16).max(64),
            wall_contacts: particles.saturating_mul(3).max(64),
            bins: particles.saturating_mul(2).max(64),
            shapes: 16,
        }
    }

    /// The capacity a sample needs: [`Capacity::mixed`] for the polyhedra mixture,
    /// [`Capacity::spheres`] otherwise, for its particle count.
    pub fn for_sample(sample: &crate::scenario::SampleDef) -> Self {
        if sample.scenario.is_mix() {
            Capacity::mixed(sample.particles)
        } else {
            Capacity::spheres(sample.particles)
        }
    }
}
