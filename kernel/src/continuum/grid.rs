//! Storage layout of the staggered grid inside one flat `f64` buffer.
//!
//! Cells `(i, j)` (column `i` from 0 at the left, row `j` from 0 at the bottom) hold the
//! cell-centred fields at index `j * columns + i`. Horizontal faces `(i, k)` (face `k` is the
//! bottom of row `k`; `k = rows` is the top of the grid) hold both velocity components at index
//! `k * columns + i`.
//!
//! The buffer is the state (first [`state_len`] values) followed by scratch space used within
//! a step. A failed step touches only the scratch space.

/// Cell-centred state fields.
pub(crate) const STATE_CELL_FIELDS: usize = 7; // η, σxx, σzz, σxz, εxx, εzz, εxz
/// Face state fields.
pub(crate) const STATE_FACE_FIELDS: usize = 2; // u_x, u_z
/// Cell-centred scratch fields.
pub(crate) const SCRATCH_CELL_FIELDS: usize = 18;
/// Face scratch fields.
pub(crate) const SCRATCH_FACE_FIELDS: usize = 8;
/// Per-column work values per face (block-tridiagonal solver: three 2×2 blocks and a
/// 2-vector per face).
pub(crate) const COLUMN_FIELDS: usize = 14;

/// Number of `f64` values a [`super::ContinuumCell`] of `columns × rows` needs in its buffer.
///
/// `usize::MAX` if the size overflows (no buffer can be that large, so creation then fails
/// cleanly). Usable in constant expressions, e.g. `[f64; buffer_len(4, 11)]`.
pub const fn buffer_len(columns: usize, rows: usize) -> usize {
    let cells = columns.saturating_mul(rows);
    let faces = columns.saturating_mul(rows.saturating_add(1));
    let c = cells.saturating_mul(STATE_CELL_FIELDS + SCRATCH_CELL_FIELDS);
    let f = faces.saturating_mul(STATE_FACE_FIELDS + SCRATCH_FACE_FIELDS);
    let w = rows.saturating_add(1).saturating_mul(COLUMN_FIELDS);
    c.saturating_add(f).saturating_add(w)
}

/// Number of leading buffer values that make up the state (the rest is scratch).
pub const fn state_len(columns: usize, rows: usize) -> usize {
    let cells = columns.saturating_mul(rows);
    let faces = columns.saturating_mul(rows.saturating_add(1));
    cells
        .saturating_mul(STATE_CELL_FIELDS)
        .saturating_add(faces.saturating_mul(STATE_FACE_FIELDS))
}

/// Grid dimensions and index helpers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    pub nx: usize,
    pub nz: usize,
}

impl Layout {
    #[inline]
    pub fn cells(&self) -> usize {
        self.nx * self.nz
    }
    #[inline]
    pub fn faces(&self) -> usize {
        self.nx * (self.nz + 1)
    }
    /// Index of cell `(i, j)`.
    #[inline]
    pub fn c(&self, i: usize, j: usize) -> usize {
        j * self.nx + i
    }
    /// Index of face `(i, k)`.
    #[inline]
    pub fn f(&self, i: usize, k: usize) -> usize {
        k * self.nx + i
    }
    /// Periodic right neighbour column.
    #[inline]
    pub fn right(&self, i: usize) -> usize {
        if i + 1 == self.nx { 0 } else { i + 1 }
    }
    /// Periodic left neighbour column.
    #[inline]
    pub fn left(&self, i: usize) -> usize {
        if i == 0 { self.nx - 1 } else { i - 1 }
    }
}

fn take<'b>(rest: &mut &'b mut [f64], n: usize) -> &'b mut [f64] {
    let (head, tail) = core::mem::take(rest).split_at_mut(n);
    *rest = tail;
    head
}

fn take_ref<'b>(rest: &mut &'b [f64], n: usize) -> &'b [f64] {
    let (head, tail) = rest.split_at(n);
    *rest = tail;
    head
}

/// Read-only view of the state.
pub(crate) struct State<'b> {
    pub eta: &'b [f64],
    pub sxx: &'b [f64],
    pub szz: &'b [f64],
    pub sxz: &'b [f64],
    pub exx: &'b [f64],
    pub ezz: &'b [f64],
    pub exz: &'b [f64],
    pub ux: &'b [f64],
    pub uz: &'b [f64],
}

/// Mutable view of the state and scratch space.
pub(crate) struct Fields<'b> {
    // state
    pub eta: &'b mut [f64],
    pub sxx: &'b mut [f64],
    pub szz: &'b mut [f64],
    pub sxz: &'b mut [f64],
    pub exx: &'b mut [f64],
    pub ezz: &'b mut [f64],
    pub exz: &'b mut [f64],
    pub ux: &'b mut [f64],
    pub uz: &'b mut [f64],
    // cell scratch
    pub eta_new: &'b mut [f64],
    pub eta_mid: &'b mut [f64],
    pub sxx_new: &'b mut [f64],
    pub szz_new: &'b mut [f64],
    pub sxz_new: &'b mut [f64],
    pub dxx: &'b mut [f64],
    pub dzz: &'b mut [f64],
    pub dxz: &'b mut [f64],
    pub rxx: &'b mut [f64],
    pub rzz: &'b mut [f64],
    pub rxz: &'b mut [f64],
    /// Per-cell 2×2 tangent `A` (row-major: zz-zz, zz-xz, xz-zz, xz-xz), see `step::correct`.
    pub a_zz_zz: &'b mut [f64],
    pub a_zz_xz: &'b mut [f64],
    pub a_xz_zz: &'b mut [f64],
    pub a_xz_xz: &'b mut [f64],
    pub mxx: &'b mut [f64],
    pub mzz: &'b mut [f64],
    pub mxz: &'b mut [f64],
    // face scratch
    pub ux_new: &'b mut [f64],
    pub uz_new: &'b mut [f64],
    pub res_x: &'b mut [f64],
    pub res_z: &'b mut [f64],
    /// Iterate before the last correction, and the correction (line search).
    pub ux_prev: &'b mut [f64],
    pub uz_prev: &'b mut [f64],
    pub ux_step: &'b mut [f64],
    pub uz_step: &'b mut [f64],
    // column work
    pub lower: &'b mut [f64],
    pub diag: &'b mut [f64],
    pub upper: &'b mut [f64],
    pub rhs: &'b mut [f64],
}

impl Layout {
    /// Split `buf` (at least [`buffer_len`] long) into the named fields.
    pub fn split<'b>(&self, buf: &'b mut [f64]) -> Fields<'b> {
        let (nc, nf, nw) = (self.cells(), self.faces(), self.nz + 1);
        let mut r = buf;
        Fields {
            eta: take(&mut r, nc),
            sxx: take(&mut r, nc),
            szz: take(&mut r, nc),
            sxz: take(&mut r, nc),
            exx: take(&mut r, nc),
            ezz: take(&mut r, nc),
            exz: take(&mut r, nc),
            ux: take(&mut r, nf),
            uz: take(&mut r, nf),
            eta_new: take(&mut r, nc),
            eta_mid: take(&mut r, nc),
            sxx_new: take(&mut r, nc),
            szz_new: take(&mut r, nc),
            sxz_new: take(&mut r, nc),
            dxx: take(&mut r, nc),
            dzz: take(&mut r, nc),
            dxz: take(&mut r, nc),
            rxx: take(&mut r, nc),
            rzz: take(&mut r, nc),
            rxz: take(&mut r, nc),
            a_zz_zz: take(&mut r, nc),
            a_zz_xz: take(&mut r, nc),
            a_xz_zz: take(&mut r, nc),
            a_xz_xz: take(&mut r, nc),
            mxx: take(&mut r, nc),
            mzz: take(&mut r, nc),
            mxz: take(&mut r, nc),
            ux_new: take(&mut r, nf),
            uz_new: take(&mut r, nf),
            res_x: take(&mut r, nf),
            res_z: take(&mut r, nf),
            ux_prev: take(&mut r, nf),
            uz_prev: take(&mut r, nf),
            ux_step: take(&mut r, nf),
            uz_step: take(&mut r, nf),
            lower: take(&mut r, 4 * nw),
            diag: take(&mut r, 4 * nw),
            upper: take(&mut r, 4 * nw),
            rhs: take(&mut r, 2 * nw),
        }
    }

    /// Read-only view of the state part of `buf`.
    pub fn state<'b>(&self, buf: &'b [f64]) -> State<'b> {
        let (nc, nf) = (self.cells(), self.faces());
        let mut r = buf;
        State {
            eta: take_ref(&mut r, nc),
            sxx: take_ref(&mut r, nc),
            szz: take_ref(&mut r, nc),
            sxz: take_ref(&mut r, nc),
            exx: take_ref(&mut r, nc),
            ezz: take_ref(&mut r, nc),
            exz: take_ref(&mut r, nc),
            ux: take_ref(&mut r, nf),
            uz: take_ref(&mut r, nf),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_uses_exactly_the_buffer() {
        let l = Layout { nx: 3, nz: 5 };
        let n = buffer_len(3, 5);
        let mut buf = [0.0f64; buffer_len(3, 5)];
        assert_eq!(buf.len(), n);
        let f = l.split(&mut buf);
        assert_eq!(f.upper.len(), 24);
        assert_eq!(f.rhs.len(), 12);
        assert_eq!(f.uz.len(), 18);
        assert_eq!(
            state_len(3, 5),
            15 * STATE_CELL_FIELDS + 18 * STATE_FACE_FIELDS
        );
        assert_eq!(buffer_len(usize::MAX, 2), usize::MAX);
        assert_eq!(l.left(0), 2);
        assert_eq!(l.right(2), 0);
    }
}
