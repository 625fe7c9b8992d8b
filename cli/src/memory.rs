//! Cell buffers allocated only when the machine has the memory: a capacity it cannot hold
//! is refused with one line naming the need and what the machine has
//! ([`shearcell_pool::memory`]), instead of allocating until the operating system kills the
//! program.

use shearcell_kernel::{Buffers, Capacity, Heap};

/// The buffers of a cell of `capacity` holding `what` (e.g. "5000 particles of
/// spheres-dense"), or the one-line refusal.
pub fn buffers_for(capacity: &Capacity, what: &str) -> Result<Buffers<Heap>, String> {
    let need = Buffers::<Heap>::bytes_needed(capacity);
    shearcell_pool::memory::check_fits(need, &format!("a cell of {what}"))?;
    Ok(Buffers::allocate(capacity))
}
