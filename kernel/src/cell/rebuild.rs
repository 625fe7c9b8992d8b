//! The neighbour build of a step: history-carrying pair search ([`crate::neighbour`]), wall
//! candidates, the block order of the new pair lists and the scatter into it
//! ([`crate::blocks`]). The search and the scatter run as work items of the step's schedule.

use super::ShearCell;
#[cfg(feature = "internals")]
use crate::blocks::COLOURS;
use crate::blocks::{self, BlockLayout};
use crate::error::Result;
use crate::neighbour::{self, BuildInput, Lists, OldLists};
use crate::parallel::{self, PARTICLE_CHUNK, Schedule};
use crate::storage::Storage;

impl<S: Storage> ShearCell<S> {
    /// Rebuild the neighbour lists now (also done automatically by [`ShearCell::step`]).
    /// On failure the previous lists and positions are kept.
    pub fn rebuild(&mut self) -> Result<()> {
        self.rebuild_scheduled(&mut Schedule::Serial)
    }

    /// The neighbour build: the same lists whatever the schedule.
    pub(super) fn rebuild_scheduled(&mut self, schedule: &mut Schedule<'_>) -> Result<()> {
        let st = &self.state;
        let n = st.n;
        let (np, nq) = (st.n_sphere_pairs, st.n_shape_pairs);
        let input = BuildInput {
            lx: st.lx,
            skin: st.skin,
            max_radius: st.max_radius,
            law: &st.law,
            walls: &st.walls,
        };
        let b = &mut self.buf;
        if !st.lists_valid {
            // Particles were added, removed, reordered or moved by the host: no gap
            // certificate survives.
            for p in &mut b.shape_pairs[..nq] {
                p.gap_threshold = 0.0;
            }
        }
        // The current pair lists are in block order: index them in (i, j) order for the
        // merge of histories.
        {
            let pairs = &b.sphere_pairs[..np];
            let key = |k: usize| (pairs[k].i, pairs[k].j);
            blocks::sort_by_key(key, np, n, &mut b.particle_scratch, &mut b.sphere_order);
            let pairs = &b.shape_pairs[..nq];
            let key = |k: usize| (pairs[k].i, pairs[k].j);
            blocks::sort_by_key(key, nq, n, &mut b.particle_scratch, &mut b.shape_order);
        }
        let old = OldLists {
            sphere_pairs: &b.sphere_pairs[..np],
            sphere_order: &b.sphere_order[..np],
            rolling: &b.rolling[..np],
            shape_pairs: &b.shape_pairs[..nq],
            shape_order: &b.shape_order[..nq],
            walls: &b.sphere_walls[..st.n_sphere_walls],
            shape_walls: &b.shape_walls[..st.n_shape_walls],
        };
        let mut new = Lists {
            sphere_pairs: &mut b.sphere_pairs_spare,
            rolling: &mut b.rolling_spare,
            shape_pairs: &mut b.shape_pairs_spare,
            walls: &mut b.sphere_walls_spare,
            shape_walls: &mut b.shape_walls_spare,
        };
        let (bodies, props) = (&b.bodies[..n], &b.props[..n]);
        let searched = neighbour::search_all_pairs(
            schedule,
            &input,
            bodies,
            props,
            &mut b.bin_head,
            &mut b.bin_next,
            &old,
            &mut new,
        )?;
        let (n_walls, n_shape_walls) =
            neighbour::wall_candidates(&input, bodies, props, &old, new.walls, new.shape_walls)?;
        // Everything built: commit.
        if searched.on_threads {
            self.parallel_searches += 1;
        }
        core::mem::swap(&mut b.sphere_walls, &mut b.sphere_walls_spare);
        core::mem::swap(&mut b.shape_walls, &mut b.shape_walls_spare);
        let st = &mut self.state;
        st.n_sphere_pairs = searched.sphere_pairs;
        st.n_shape_pairs = searched.shape_pairs;
        st.n_sphere_walls = n_walls;
        st.n_shape_walls = n_shape_walls;
        let (mut y0, mut y1, mut z0, mut z1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (body, r) in b.bodies[..n]
            .iter_mut()
            .zip(b.reference_positions[..n].iter_mut())
        {
            body.position.x = neighbour::wrap_x(body.position.x, st.lx);
            *r = body.position;
            y0 = y0.min(r.y);
            y1 = y1.max(r.y);
            z0 = z0.min(r.z);
            z1 = z1.max(r.z);
        }
        // Block order of the new pair lists (built in (i, j) order into the spare halves).
        let cutoff = 2.0 * st.max_radius + st.skin;
        let mut layout = if n == 0 {
            BlockLayout::SINGLE
        } else {
            BlockLayout::new(st.lx, (y0, y1), (z0, z1), cutoff, b.sphere_block_end.len())
        };
        let refs = &b.reference_positions[..n];
        let (np, nq) = (searched.sphere_pairs, searched.shape_pairs);
        loop {
            let spare = &b.sphere_pairs_spare[..np];
            let ok = blocks::block_order(
                &layout,
                refs,
                |k| (spare[k].i, spare[k].j),
                np,
                &mut b.sphere_block_end,
                &mut b.sphere_order,
            ) && {
                let spare = &b.shape_pairs_spare[..nq];
                blocks::block_order(
                    &layout,
                    refs,
                    |k| (spare[k].i, spare[k].j),
                    nq,
                    &mut b.shape_block_end,
                    &mut b.shape_order,
                )
            };
            if ok {
                break;
            }
            // A pair reaching across more than one block (cannot happen for pairs within
            // the cut-off; kept as a guard): one block is always valid.
            layout = BlockLayout::SINGLE;
        }
        let order = &b.sphere_order[..np];
        blocks::scatter(
            schedule,
            order,
            &b.sphere_pairs_spare[..np],
            &mut b.sphere_pairs[..np],
        );
        blocks::scatter(
            schedule,
            order,
            &b.rolling_spare[..np],
            &mut b.rolling[..np],
        );
        let order = &b.shape_order[..nq];
        blocks::scatter(
            schedule,
            order,
            &b.shape_pairs_spare[..nq],
            &mut b.shape_pairs[..nq],
        );
        st.blocks = layout;
        for (o, w) in st.wall_offsets_at_build.iter_mut().zip(&st.walls) {
            *o = w.plane.offset;
        }
        st.lx_at_build = st.lx;
        st.builds += 1;
        st.lists_valid = true;
        self.index_wall_chunks();
        Ok(())
    }

    /// Record where each particle chunk's entries start in the wall lists (sorted by
    /// particle), for the wall phase of the step.
    fn index_wall_chunks(&mut self) {
        let n = self.state.n;
        let b = &mut self.buf;
        let sphere = &b.sphere_walls[..self.state.n_sphere_walls];
        let shape = &b.shape_walls[..self.state.n_shape_walls];
        for (k, start) in b.wall_chunk_starts[..parallel::chunks(n, PARTICLE_CHUNK)]
            .iter_mut()
            .enumerate()
        {
            let first = k * PARTICLE_CHUNK;
            *start = [
                sphere.partition_point(|c| (c.particle as usize) < first) as u32,
                shape.partition_point(|c| (c.particle as usize) < first) as u32,
            ];
        }
    }

    /// The blocks the pair lists are ordered by since the last build (see `blocks.rs`). A
    /// test and benchmark hook (feature `internals`).
    #[cfg(feature = "internals")]
    pub fn block_layout(&self) -> BlockLayout {
        self.state.blocks
    }

    /// Self-check of the block colouring: the number of particles that two blocks of one
    /// colour would both touch (0 for a valid layout; a non-zero count would be a data race
    /// in the parallel step). A test hook (feature `internals`).
    #[cfg(feature = "internals")]
    pub fn block_colouring_conflicts(&self) -> usize {
        let mut owner = alloc::vec![usize::MAX; self.state.n];
        let mut conflicts = 0;
        for colour in 0..COLOURS {
            owner.fill(usize::MAX);
            for slot in self.state.blocks.colour_slots(colour) {
                let rs = blocks::slot_range(&self.buf.sphere_block_end, slot);
                let rq = blocks::slot_range(&self.buf.shape_block_end, slot);
                let sphere = self.buf.sphere_pairs[rs].iter().map(|p| (p.i, p.j));
                let shape = self.buf.shape_pairs[rq].iter().map(|p| (p.i, p.j));
                for (i, j) in sphere.chain(shape) {
                    for p in [i as usize, j as usize] {
                        if owner[p] != usize::MAX && owner[p] != slot {
                            conflicts += 1;
                        }
                        owner[p] = slot;
                    }
                }
            }
        }
        conflicts
    }

    /// Recount the block ends of the pair lists (stored in block order) from the positions
    /// at the last build, and the wall lists' chunk starts, e.g. after restoring a snapshot.
    pub(crate) fn recount_blocks(&mut self) {
        self.index_wall_chunks();
        let n = self.state.n;
        let b = &mut self.buf;
        let refs = &b.reference_positions[..n];
        let layout = self.state.blocks;
        let valid = layout.is_valid(b.sphere_block_end.len());
        let pairs = &b.sphere_pairs[..self.state.n_sphere_pairs];
        let ok = valid
            && blocks::count_blocks(
                &layout,
                refs,
                |k| (pairs[k].i, pairs[k].j),
                pairs.len(),
                &mut b.sphere_block_end,
            );
        let shapes = &b.shape_pairs[..self.state.n_shape_pairs];
        let ok = ok
            && blocks::count_blocks(
                &layout,
                refs,
                |k| (shapes[k].i, shapes[k].j),
                shapes.len(),
                &mut b.shape_block_end,
            );
        if !ok {
            // Not in block order: rebuild before the next step.
            self.state.lists_valid = false;
            self.state.blocks = BlockLayout::SINGLE;
            b.sphere_block_end[0] = self.state.n_sphere_pairs as u32;
            b.shape_block_end[0] = self.state.n_shape_pairs as u32;
        }
    }
}
