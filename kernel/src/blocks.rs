//! Block colouring of the pair lists: the order in which every step, serial or parallel,
//! evaluates contacts and adds their forces.
//!
//! At each neighbour build the cell's `y`–`z` cross-section is cut into bars along `x`
//! ("blocks") at least one neighbour cut-off wide, `S_y × S_z` of them. Each particle belongs
//! to the block holding its position at the build; a pair belongs to the block
//! `(min b_y, min b_z)` of its two particles, so a block's pairs touch only particles of the
//! 2 × 2 blocks starting at it (its footprint). Blocks get one of four colours by the
//! parities of `(b_y, b_z)`; two blocks of one colour have disjoint footprints. The pair
//! lists are stored grouped by colour, then block (then `(i, j)`), and a step walks them in
//! that order: the serial step one block after another, the parallel step one colour at a
//! time with the blocks of a colour on any threads, each adding its forces straight into the
//! particles' accumulators. Every particle therefore receives its pair forces in the same
//! sequence whatever the number of threads, and the serial step is bit-identical to the
//! parallel one without storing any force.
//!
//! Blocks run along the periodic `x` (the shear direction, along which particles travel
//! furthest), and [`crate::ShearCell::reorder_for_locality`] numbers particles with `z`
//! slowest, then `y`: a block's particles are then close in memory. When that gives fewer
//! than [`TARGET_BLOCKS_PER_COLOUR`] blocks per colour (large particles in a small cell, where
//! a few uneven blocks would leave threads idle), the bars are also cut along `x` into an even
//! number `S_x ≥ 4` of blocks, with the minimum taken cyclically, and the colours become eight
//! (parities of `(b_x, b_y, b_z)`).

use core::ops::Range;

use crate::parallel::{self, Schedule, SharedSlice};

use glam::DVec3;

/// Colours of the block colouring (the last four are empty unless `x` is cut).
pub const COLOURS: usize = 8;

/// Blocks per colour below which the bars are also cut along `x`.
pub const TARGET_BLOCKS_PER_COLOUR: usize = 24;

/// The blocks of the last neighbour build.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct BlockLayout {
    /// Blocks along the periodic `x` (1, or even and ≥ 4).
    pub sx: u32,
    /// Blocks per metre along `x`.
    pub inv_x: f64,
    /// Blocks along `y`.
    pub sy: u32,
    /// Blocks along `z`.
    pub sz: u32,
    /// Lower `y` of the first block, m.
    pub y0: f64,
    /// Blocks per metre along `y`.
    pub inv_y: f64,
    /// Lower `z` of the first block, m.
    pub z0: f64,
    /// Blocks per metre along `z`.
    pub inv_z: f64,
}

impl Default for BlockLayout {
    fn default() -> Self {
        Self::SINGLE
    }
}

impl BlockLayout {
    /// One block holding everything (the serial order of a plain pair list).
    pub const SINGLE: BlockLayout = BlockLayout {
        sx: 1,
        inv_x: 0.0,
        sy: 1,
        sz: 1,
        y0: 0.0,
        inv_y: 0.0,
        z0: 0.0,
        inv_z: 0.0,
    };

    /// Blocks at least `cutoff` wide over `[0, lx) × [y0, y1] × [z0, z1]`, at most
    /// `max_blocks`.
    pub fn new(
        lx: f64,
        (y0, y1): (f64, f64),
        (z0, z1): (f64, f64),
        cutoff: f64,
        max_blocks: usize,
    ) -> BlockLayout {
        let finite = y0.is_finite() && y1.is_finite() && z0.is_finite() && z1.is_finite();
        if !(finite && cutoff > 0.0 && y1 >= y0 && z1 >= z0) {
            return Self::SINGLE;
        }
        // A small margin keeps every listed pair (closer than the cut-off) within adjacent
        // blocks despite rounding in the block coordinates.
        let width = cutoff * (1.0 + 1e-9);
        let (ly, lz) = (y1 - y0, z1 - z0);
        let fit = |len: f64| libm::floor(len / width).clamp(1.0, 65536.0) as u32;
        let (mut sy, mut sz) = (fit(ly), fit(lz));
        while (sy as usize) * (sz as usize) > max_blocks.max(1) {
            if sz >= sy {
                sz -= 1;
            } else {
                sy -= 1;
            }
        }
        // Cut along x too when the bars are too few to keep threads busy.
        let mut sx = 1u32;
        let max_x = if lx.is_finite() && lx > 0.0 {
            fit(lx) & !1
        } else {
            0
        };
        let bars = sy as usize * sz as usize;
        if bars / 4 < TARGET_BLOCKS_PER_COLOUR && max_x >= 4 {
            let mut x = 4u32;
            while x < max_x && (x as usize * bars) / 8 < TARGET_BLOCKS_PER_COLOUR {
                x += 2;
            }
            while x >= 4 && x as usize * bars > max_blocks {
                x -= 2;
            }
            if x >= 4 {
                sx = x;
            }
        }
        BlockLayout {
            sx,
            inv_x: if sx > 1 { sx as f64 / lx } else { 0.0 },
            sy,
            sz,
            y0,
            inv_y: if ly > 0.0 { sy as f64 / ly } else { 0.0 },
            z0,
            inv_z: if lz > 0.0 { sz as f64 / lz } else { 0.0 },
        }
    }

    /// Whether the layout is usable with at most `max_blocks` blocks.
    pub fn is_valid(&self, max_blocks: usize) -> bool {
        (self.sx == 1 || (self.sx >= 4 && self.sx.is_multiple_of(2)))
            && self.inv_x.is_finite()
            && self.sy >= 1
            && self.sz >= 1
            && self.count() <= max_blocks
            && self.y0.is_finite()
            && self.inv_y.is_finite()
            && self.z0.is_finite()
            && self.inv_z.is_finite()
    }

    /// Number of blocks.
    #[inline]
    pub fn count(&self) -> usize {
        self.sx as usize * self.sy as usize * self.sz as usize
    }

    /// Block coordinates `(b_x, b_y, b_z)` of a position whose `x` is wrapped into `[0, L_x)`.
    #[inline]
    pub fn coords(&self, p: DVec3) -> (u32, u32, u32) {
        let bx = ((p.x * self.inv_x) as i64).clamp(0, self.sx as i64 - 1) as u32;
        let by = (((p.y - self.y0) * self.inv_y) as i64).clamp(0, self.sy as i64 - 1) as u32;
        let bz = (((p.z - self.z0) * self.inv_z) as i64).clamp(0, self.sz as i64 - 1) as u32;
        (bx, by, bz)
    }

    /// Blocks of `colour` along `x`, `y` and `z` (its parities are bits 2, 0 and 1).
    #[inline]
    fn colour_size(&self, colour: usize) -> (u32, u32, u32) {
        let (py, pz, px) = (
            (colour & 1) as u32,
            ((colour >> 1) & 1) as u32,
            (colour >> 2) as u32,
        );
        (
            (self.sx + 1 - px) / 2,
            (self.sy + 1 - py) / 2,
            (self.sz + 1 - pz) / 2,
        )
    }

    /// Slots (positions in list order) of the blocks of `colour`.
    pub fn colour_slots(&self, colour: usize) -> Range<usize> {
        let size = |c: usize| {
            let (a, b, d) = self.colour_size(c);
            a as usize * b as usize * d as usize
        };
        let start: usize = (0..colour).map(size).sum();
        start..start + size(colour)
    }

    /// Slot of block `(bx, by, bz)`.
    #[inline]
    fn slot(&self, bx: u32, by: u32, bz: u32) -> usize {
        let colour = ((bx & 1) * 4 + (bz & 1) * 2 + (by & 1)) as usize;
        let (nx, ny, _) = self.colour_size(colour);
        let (nx, ny) = (nx as usize, ny as usize);
        self.colour_slots(colour).start
            + ((bz >> 1) as usize * ny + (by >> 1) as usize) * nx
            + (bx >> 1) as usize
    }

    /// Slot of the pair of particles in blocks `a` and `b`, or `None` if they are not
    /// adjacent (then the layout cannot colour the list).
    #[inline]
    pub fn pair_slot(&self, a: (u32, u32, u32), b: (u32, u32, u32)) -> Option<usize> {
        let bx = if a.0 == b.0 || (a.0 + 1) % self.sx == b.0 {
            a.0
        } else if (b.0 + 1) % self.sx == a.0 {
            b.0
        } else {
            return None;
        };
        if a.1.abs_diff(b.1) > 1 || a.2.abs_diff(b.2) > 1 {
            return None;
        }
        Some(self.slot(bx, a.1.min(b.1), a.2.min(b.2)))
    }
}

/// The `k`-th slot's range in a list whose slot ends are `ends`.
#[inline]
pub(crate) fn slot_range(ends: &[u32], k: usize) -> Range<usize> {
    let start = if k == 0 { 0 } else { ends[k - 1] as usize };
    start..ends[k] as usize
}

/// Indices of a pair list in `(i, j)` order: `order[k]` is the entry with the `k`-th smallest
/// key. `counts` is scratch of one entry per particle (`n`); keys have `i < n`.
pub(crate) fn sort_by_key(
    keys: impl Fn(usize) -> (u32, u32),
    len: usize,
    n: usize,
    counts: &mut [u32],
    order: &mut [u32],
) {
    let counts = &mut counts[..n];
    counts.fill(0);
    for k in 0..len {
        counts[keys(k).0 as usize] += 1;
    }
    let mut start = 0u32;
    for c in counts.iter_mut() {
        let size = *c;
        *c = start;
        start += size;
    }
    for k in 0..len {
        let slot = &mut counts[keys(k).0 as usize];
        order[*slot as usize] = k as u32;
        *slot += 1;
    }
    // Each row (equal `i`) is short and made of a few sorted runs: insertion sort by `j`.
    let order = &mut order[..len];
    let mut row = 0usize;
    while row < len {
        let i = keys(order[row] as usize).0;
        let mut end = row + 1;
        while end < len && keys(order[end] as usize).0 == i {
            end += 1;
        }
        for a in row + 1..end {
            let mut b = a;
            while b > row && keys(order[b - 1] as usize).1 > keys(order[b] as usize).1 {
                order.swap(b - 1, b);
                b -= 1;
            }
        }
        row = end;
    }
}

/// Block order of a pair list given in `(i, j)` order: `dest[k]` receives the position of
/// entry `k` in block order and `ends` the end of each block's run. `refs` are the particle
/// positions of the build. `false` when a pair is not within adjacent blocks.
pub(crate) fn block_order(
    layout: &BlockLayout,
    refs: &[DVec3],
    keys: impl Fn(usize) -> (u32, u32),
    len: usize,
    ends: &mut [u32],
    dest: &mut [u32],
) -> bool {
    let ends = &mut ends[..layout.count()];
    ends.fill(0);
    for (k, d) in dest[..len].iter_mut().enumerate() {
        let (i, j) = keys(k);
        let a = layout.coords(refs[i as usize]);
        let b = layout.coords(refs[j as usize]);
        let Some(slot) = layout.pair_slot(a, b) else {
            return false;
        };
        ends[slot] += 1;
        *d = slot as u32;
    }
    let mut start = 0u32;
    for e in ends.iter_mut() {
        let size = *e;
        *e = start;
        start += size;
    }
    for d in &mut dest[..len] {
        let slot = &mut ends[*d as usize];
        *d = *slot;
        *slot += 1;
    }
    true
}

/// Block ends of a list already in block order; `false` when it is not.
pub(crate) fn count_blocks(
    layout: &BlockLayout,
    refs: &[DVec3],
    keys: impl Fn(usize) -> (u32, u32),
    len: usize,
    ends: &mut [u32],
) -> bool {
    let ends = &mut ends[..layout.count()];
    ends.fill(0);
    let mut last = 0usize;
    for k in 0..len {
        let (i, j) = keys(k);
        if i as usize >= refs.len() || j as usize >= refs.len() {
            return false;
        }
        let a = layout.coords(refs[i as usize]);
        let b = layout.coords(refs[j as usize]);
        match layout.pair_slot(a, b) {
            Some(slot) if slot >= last => {
                ends[slot] += 1;
                last = slot;
            }
            _ => return false,
        }
    }
    let mut end = 0u32;
    for e in ends.iter_mut() {
        end += *e;
        *e = end;
    }
    true
}

/// Pair entries per work item of [`scatter`].
const SCATTER_CHUNK: usize = 2048;

/// `to[order[k]] = from[k]` for every `k`, by work items of the schedule. `order` must be a
/// permutation of `0..from.len()` (as [`block_order`] gives), so no two items write the
/// same entry.
pub(crate) fn scatter<T: Copy + Send + Sync>(
    schedule: &mut Schedule<'_>,
    order: &[u32],
    from: &[T],
    to: &mut [T],
) {
    let len = from.len();
    assert!(order.len() == len && to.len() == len);
    let to = SharedSlice::new(to);
    schedule.run(
        parallel::chunks(len, SCATTER_CHUNK),
        &|t| {
            for k in parallel::chunk_range(t, len, SCATTER_CHUNK) {
                let at = order[k] as usize;
                assert!(at < len);
                // SAFETY: in bounds; `order` is a permutation, so no two items write the
                // same entry.
                unsafe { to.range(at..at + 1)[0] = from[k] };
            }
            Default::default()
        },
        |_| {},
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(sx: u32, sy: u32, sz: u32) -> BlockLayout {
        BlockLayout {
            sx,
            inv_x: 1.0,
            sy,
            sz,
            y0: 0.0,
            inv_y: 1.0,
            z0: 0.0,
            inv_z: 1.0,
        }
    }

    #[test]
    fn colours_partition_the_blocks_and_footprints_are_disjoint() {
        for (sx, sy, sz) in [
            (1u32, 1u32, 1u32),
            (1, 1, 5),
            (1, 4, 1),
            (1, 6, 7),
            (4, 3, 3),
            (6, 5, 4),
            (8, 1, 3),
        ] {
            let l = layout(sx, sy, sz);
            let mut seen = std::vec![false; l.count()];
            let colour_of =
                |bx: u32, by: u32, bz: u32| ((bx & 1) * 4 + (bz & 1) * 2 + (by & 1)) as usize;
            for bx in 0..sx {
                for by in 0..sy {
                    for bz in 0..sz {
                        let s = l.slot(bx, by, bz);
                        assert!(!seen[s], "slot {s} twice");
                        seen[s] = true;
                        assert!(l.colour_slots(colour_of(bx, by, bz)).contains(&s));
                    }
                }
            }
            assert!(seen.iter().all(|&x| x));
            // Footprints of distinct blocks of one colour never share a block.
            for colour in 0..COLOURS {
                let mut owner = std::vec![usize::MAX; l.count()];
                for bx in 0..sx {
                    for by in 0..sy {
                        for bz in 0..sz {
                            if colour_of(bx, by, bz) != colour {
                                continue;
                            }
                            let me = l.slot(bx, by, bz);
                            for dx in 0..2.min(sx) {
                                for dy in 0..2.min(sy - by) {
                                    for dz in 0..2.min(sz - bz) {
                                        let x = (bx + dx) % sx;
                                        let f = (((bz + dz) * sy + by + dy) * sx + x) as usize;
                                        assert!(owner[f] == usize::MAX || owner[f] == me);
                                        owner[f] = me;
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn pair_slots_take_the_minimum_block_cyclically_in_x() {
        let l = layout(6, 6, 4);
        assert_eq!(l.pair_slot((0, 5, 1), (0, 4, 2)), Some(l.slot(0, 4, 1)));
        assert_eq!(l.pair_slot((0, 4, 2), (0, 5, 1)), Some(l.slot(0, 4, 1)));
        assert_eq!(l.pair_slot((5, 2, 0), (0, 3, 0)), Some(l.slot(5, 2, 0)));
        assert_eq!(l.pair_slot((0, 3, 0), (5, 2, 0)), Some(l.slot(5, 2, 0)));
        assert_eq!(l.pair_slot((1, 2, 0), (3, 2, 0)), None);
        assert_eq!(l.pair_slot((0, 2, 0), (0, 4, 0)), None);
        assert_eq!(l.pair_slot((0, 2, 0), (0, 2, 2)), None);
    }

    #[test]
    fn layouts_respect_the_cut_off_and_the_capacity() {
        // Many bars: no cut along x.
        let l = BlockLayout::new(0.085, (0.0, 0.085), (0.0, 0.08), 0.0055, 10_000);
        assert_eq!((l.sx, l.sy, l.sz), (1, 15, 14));
        assert!(0.085 / l.sy as f64 >= 0.0055 && 0.08 / l.sz as f64 >= 0.0055);
        // Few bars: cut along x into an even number of blocks at least the cut-off long.
        let l = BlockLayout::new(0.0626, (0.0, 0.06), (0.0, 0.042), 0.0099, 10_000);
        assert_eq!((l.sy, l.sz), (6, 4));
        assert_eq!(l.sx, 6);
        assert!(0.0626 / l.sx as f64 >= 0.0099);
        let l = BlockLayout::new(0.085, (0.0, 0.085), (0.0, 0.08), 0.0055, 50);
        assert!(l.count() <= 50 && l.count() >= 40);
        let l = BlockLayout::new(0.02, (0.0, 0.004), (0.0, 0.004), 0.0055, 10_000);
        assert_eq!(l.count(), 1);
        assert_eq!(
            BlockLayout::new(0.1, (0.0, f64::NAN), (0.0, 1.0), 0.1, 100),
            BlockLayout::SINGLE
        );
        for l in [
            BlockLayout::new(0.05, (0.0, 0.03), (0.0, 0.03), 0.006, 10_000),
            BlockLayout::new(0.05, (0.0, 0.03), (0.0, 0.03), 0.006, 40),
        ] {
            assert!(l.is_valid(10_000), "{l:?}");
        }
    }

    #[test]
    fn sort_by_key_orders_rows_of_runs() {
        let keys = [(2u32, 5u32), (0, 3), (2, 3), (1, 2), (0, 1), (2, 4)];
        let mut counts = [0u32; 3];
        let mut order = [0u32; 6];
        sort_by_key(|k| keys[k], keys.len(), 3, &mut counts, &mut order);
        let sorted: std::vec::Vec<_> = order.iter().map(|&k| keys[k as usize]).collect();
        assert_eq!(sorted, [(0, 1), (0, 3), (1, 2), (2, 3), (2, 4), (2, 5)]);
    }
}
