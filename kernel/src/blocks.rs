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
//! slowest, then `y`: a block's particles are then close in memory.

use core::ops::Range;

use glam::DVec3;

/// Colours of the block colouring.
pub const COLOURS: usize = 4;

/// The blocks of the last neighbour build.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct BlockLayout {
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
        sy: 1,
        sz: 1,
        y0: 0.0,
        inv_y: 0.0,
        z0: 0.0,
        inv_z: 0.0,
    };

    /// Blocks at least `cutoff` wide over `[y0, y1] × [z0, z1]`, at most `max_blocks`.
    pub fn new(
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
        BlockLayout {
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
        self.sy >= 1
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
        self.sy as usize * self.sz as usize
    }

    /// Block coordinates `(b_y, b_z)` of a position.
    #[inline]
    pub fn coords(&self, p: DVec3) -> (u32, u32) {
        let by = (((p.y - self.y0) * self.inv_y) as i64).clamp(0, self.sy as i64 - 1) as u32;
        let bz = (((p.z - self.z0) * self.inv_z) as i64).clamp(0, self.sz as i64 - 1) as u32;
        (by, bz)
    }

    /// Blocks of `colour` along `y` and `z` (its parities are `colour & 1`, `colour >> 1`).
    #[inline]
    fn colour_size(&self, colour: usize) -> (u32, u32) {
        let (py, pz) = ((colour & 1) as u32, (colour >> 1) as u32);
        ((self.sy + 1 - py) / 2, (self.sz + 1 - pz) / 2)
    }

    /// Slots (positions in list order) of the blocks of `colour`.
    pub fn colour_slots(&self, colour: usize) -> Range<usize> {
        let mut start = 0usize;
        for c in 0..colour {
            let (a, b) = self.colour_size(c);
            start += a as usize * b as usize;
        }
        let (a, b) = self.colour_size(colour);
        start..start + a as usize * b as usize
    }

    /// Slot of block `(by, bz)`.
    #[inline]
    fn slot(&self, by: u32, bz: u32) -> usize {
        let colour = ((bz & 1) * 2 + (by & 1)) as usize;
        let (ny, _) = self.colour_size(colour);
        self.colour_slots(colour).start + (bz >> 1) as usize * ny as usize + (by >> 1) as usize
    }

    /// Slot of the pair of particles in blocks `a` and `b`, or `None` if they are not
    /// adjacent (then the layout cannot colour the list).
    #[inline]
    pub fn pair_slot(&self, a: (u32, u32), b: (u32, u32)) -> Option<usize> {
        if a.0.abs_diff(b.0) > 1 || a.1.abs_diff(b.1) > 1 {
            return None;
        }
        Some(self.slot(a.0.min(b.0), a.1.min(b.1)))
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

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(sy: u32, sz: u32) -> BlockLayout {
        BlockLayout {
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
        for (sy, sz) in [(1u32, 1u32), (1, 5), (4, 1), (6, 7), (8, 8), (3, 14)] {
            let l = layout(sy, sz);
            let mut seen = std::vec![false; l.count()];
            for by in 0..sy {
                for bz in 0..sz {
                    let s = l.slot(by, bz);
                    assert!(!seen[s], "slot {s} twice");
                    seen[s] = true;
                    let colour = ((bz & 1) * 2 + (by & 1)) as usize;
                    assert!(l.colour_slots(colour).contains(&s));
                }
            }
            assert!(seen.iter().all(|&x| x));
            // Footprints of distinct blocks of one colour never share a block.
            for colour in 0..COLOURS {
                let mut owner = std::vec![usize::MAX; l.count()];
                for by in 0..sy {
                    for bz in 0..sz {
                        if ((bz & 1) * 2 + (by & 1)) as usize != colour {
                            continue;
                        }
                        let me = l.slot(by, bz);
                        for dy in 0..2.min(sy - by) {
                            for dz in 0..2.min(sz - bz) {
                                let f = ((bz + dz) * sy + by + dy) as usize;
                                assert!(owner[f] == usize::MAX || owner[f] == me);
                                owner[f] = me;
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn pair_slots_take_the_minimum_block() {
        let l = layout(6, 4);
        assert_eq!(l.pair_slot((5, 1), (4, 2)), Some(l.slot(4, 1)));
        assert_eq!(l.pair_slot((4, 2), (5, 1)), Some(l.slot(4, 1)));
        assert_eq!(l.pair_slot((2, 0), (3, 0)), Some(l.slot(2, 0)));
        assert_eq!(l.pair_slot((2, 0), (4, 0)), None);
        assert_eq!(l.pair_slot((2, 0), (2, 2)), None);
    }

    #[test]
    fn layouts_respect_the_cut_off_and_the_capacity() {
        let l = BlockLayout::new((0.0, 0.085), (0.0, 0.08), 0.0055, 10_000);
        assert_eq!((l.sy, l.sz), (15, 14));
        assert!(0.085 / l.sy as f64 >= 0.0055 && 0.08 / l.sz as f64 >= 0.0055);
        let l = BlockLayout::new((0.0, 0.085), (0.0, 0.08), 0.0055, 50);
        assert!(l.count() <= 50 && l.count() >= 40);
        let l = BlockLayout::new((0.0, 0.004), (0.0, 0.004), 0.0055, 10_000);
        assert_eq!(l.count(), 1);
        assert_eq!(
            BlockLayout::new((0.0, f64::NAN), (0.0, 1.0), 0.1, 100),
            BlockLayout::SINGLE
        );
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
