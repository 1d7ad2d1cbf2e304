//! Upper bounds of the height map over tiles of [`TILE`] × [`TILE`] cells: what lets
//! the cutting tick know, from a handful of reads, that no tooth can reach material.
//!
//! # The bound
//! Tile `(ti, tj)` holds a height `M` with `M ≥ top` for each of its cells, at every
//! instant. It starts at the block's top (every cell's height), and the map only
//! ever goes down, so a bound stays a bound however late it is lowered. A removal of
//! the disk `D` with its tip at `z` leaves every cell of `D` at or below `z`: the
//! cells it lowers are set to `z`, and the cells a crescent removal
//! ([`super::Remover::remove_disk_after_in`]) skips are those of the disk before it,
//! which that one left at or below its own tip `≤ z` (the crescent is taken only when
//! the tip did not go down). So a tile whose every cell is in `D` — every row of the
//! tile among the disk's rows, each row's span covering the tile's columns — has
//! `M ← min(M, z)` after the removal; a tile `D` only crosses keeps its `M`
//! (still a bound, only less tight). The removal's worker ([`super::behind`])
//! lowers the bounds after the cells, with relaxed atomics like the cells; a probe
//! on the tick's thread reads the map as the inline removal would have left it
//! ([`super::Stock::top_at`]), which is at or below the cells, so at or below `M`.
//!
//! # The removal's own use
//! A removal reads the bounds before it lowers anything: a tile row whose tiles under
//! the disk all have `M ≤ z` holds no cell above `z` there, so the removal leaves its
//! rows out, spans and cells ([`super::Remover::clear_bands`], the same map, volume and
//! bounds to the bit). In a finishing raster that is most of each disk: the row before
//! cut its band to the same floor.
//!
//! # The query
//! [`super::Stock::clear_below`]: whether every cell containing a point of an XY box
//! is at or below `z` — every tile the box's cell range touches has `M ≤ z`. The
//! cell range is computed as [`super::Grid::cell_of`] computes a point's cell (the
//! same monotone arithmetic, so no point of the box falls in a cell outside it);
//! cells outside the block hold no material.
//!
//! With 50 µm cells a tile is 0.4 mm: the 12° a tooth of a Ø6 mm tool sweeps in a
//! tick at 10 000 rpm and 5 kHz (0.63 mm of arc) reads three to nine of them.

use super::{Cells, Grid};
use std::ops::Range;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

/// Cells per tile edge.
pub const TILE: usize = 8;

/// Tiles along X and Y of a map of `nx × ny` cells.
#[inline]
pub(super) fn tile_counts(nx: usize, ny: usize) -> (usize, usize) {
    (nx.div_ceil(TILE), ny.div_ceil(TILE))
}

impl Grid {
    /// Index of tile `(ti, tj)`'s bound in the map's array (after the `nx·ny` cells).
    #[inline(always)]
    pub(super) fn tile_index(&self, ti: usize, tj: usize) -> usize {
        self.nx * self.ny + tj * self.tiles_x + ti
    }

    /// The cell range `(lo, hi)` along one axis that the coordinates `a ≤ b` (not NaN)
    /// fall in (`u = (a − origin)/cell` as [`Grid::cell_of`]: below 0 or at `n` and
    /// above is outside), clamped to the map; `None` when the whole range is outside.
    #[inline(always)]
    fn axis_cells(a: f64, b: f64, origin: f64, inv: f64, n: usize) -> Option<(usize, usize)> {
        let (u_lo, u_hi) = ((a - origin) * inv, (b - origin) * inv);
        if u_hi < 0.0 || u_lo >= n as f64 {
            return None;
        }
        // Through i64 (one conversion instruction; the saturating one to usize takes
        // more): `u_lo < n` and `u_hi ≥ 0` here, and a `u_hi` past i64 saturates there,
        // past the map as well.
        let lo = if u_lo > 0.0 { u_lo as i64 as usize } else { 0 };
        Some((lo, (u_hi as i64 as usize).min(n - 1)))
    }

    /// The tiles `ti_lo..ti_end` along X holding every cell a row span of the disk of
    /// radius `r` around `x` can hold ([`Grid::span_of_width`], clamped to the map).
    ///
    /// A row's chord half-width is `w = √(r² − d²)` rounded, `≤ r` as floats (`√fl(r²)`
    /// rounds to `r` exactly, and the rounding of each operation is monotone; where
    /// `r²` overflows the spans are the whole row, and so is this range), so its span's
    /// `u = (x ∓ w − x₀)/c − ½` lie between those of `r`; a cell of margin each side
    /// besides, and the columns are clamped as the spans are.
    #[inline(always)]
    pub(super) fn disk_tile_cols(&self, x: f64, r: f64) -> Range<usize> {
        let u_lo = (x - r - self.x0) * self.inv_cx - 0.5;
        let u_hi = (x + r - self.x0) * self.inv_cx - 0.5;
        // `as usize` truncates a non-negative value (≤ the floor) and saturates the rest
        // (a NaN, which `may_touch` rules out, to 0).
        let lo = (u_lo - 1.0).max(0.0) as usize;
        let hi = (u_hi + 2.0).min((self.nx - 1) as f64) as usize;
        lo.min(self.nx - 1) / TILE..hi / TILE + 1
    }

    /// Whether every tile `cols` of tile row `tj` has its bound at or below `zf`:
    /// then no cell of those tiles is above `zf`, and a removal to `zf` of cells among
    /// them changes nothing. `from_hi`: the tiles tested from the high end (the side a
    /// crescent moving towards +X has its uncut cells, so that an uncut tile row is
    /// known after one read).
    #[inline(always)]
    pub(super) fn band_clear<C: Cells>(
        &self,
        cells: &C,
        tj: usize,
        cols: Range<usize>,
        zf: f32,
        from_hi: bool,
    ) -> bool {
        let clear = |ti: usize| cells.bound(self.tile_index(ti, tj)) <= zf;
        if from_hi {
            cols.rev().all(clear)
        } else {
            cols.into_iter().all(clear)
        }
    }

    /// After a removal that lowered (or found at or below `zf`) every cell of rows
    /// `j_lo..=j_hi` within `spans[j]` (clamped to the map, `lo > hi`: none), lower the
    /// bound of each tile all of whose cells are among them to `zf`. Tile rows with
    /// `skip[tj]` are left out (their spans were not computed: every tile of theirs
    /// under the disk is at or below `zf` already, [`Grid::band_clear`]).
    #[inline(always)]
    pub(super) fn lower_tiles<C: Cells>(
        &self,
        cells: &mut C,
        spans: &[(isize, isize)],
        skip: &[bool],
        (j_lo, j_hi): (usize, usize),
        zf: f32,
    ) {
        let mut tj = j_lo.div_ceil(TILE);
        loop {
            let r0 = tj * TILE;
            let r1 = (r0 + TILE).min(self.ny) - 1;
            if r0 >= self.ny || r1 > j_hi {
                break;
            }
            if skip[tj] {
                tj += 1;
                continue;
            }
            // The columns every row of the tile row covers.
            let (mut lo, mut hi) = (isize::MIN, isize::MAX);
            for &(a, b) in &spans[r0..=r1] {
                lo = lo.max(a);
                hi = hi.min(b);
            }
            if lo <= hi {
                let first = (lo as usize).div_ceil(TILE);
                // A tile's last column is `min(ti·T + T, nx) − 1`: the map's last tile
                // may be narrower.
                let last = if hi as usize >= self.nx - 1 {
                    self.tiles_x
                } else {
                    (hi as usize + 1) / TILE
                };
                for ti in first..last {
                    cells.lower_bound(self.tile_index(ti, tj), zf);
                }
            }
            tj += 1;
        }
    }
}

/// Whether every cell of `map` (grid `g`) that a point `(x, y)` with
/// `x ∈ [lo[0], hi[0]]`, `y ∈ [lo[1], hi[1]]` falls in is at or below `z`, by the
/// tiles' bounds (see the module documentation; `false` may also mean "not known", as
/// for a NaN corner or height).
#[inline]
pub(super) fn clear_below(g: &Grid, map: &[AtomicU32], lo: [f64; 2], hi: [f64; 2], z: f64) -> bool {
    // Negated, so that a NaN corner or height is not known to be clear.
    if !(lo[0] <= hi[0] && lo[1] <= hi[1]) || z.is_nan() {
        return false;
    }
    let Some((i_lo, i_hi)) = Grid::axis_cells(lo[0], hi[0], g.x0, g.inv_cx, g.nx) else {
        return true;
    };
    let Some((j_lo, j_hi)) = Grid::axis_cells(lo[1], hi[1], g.y0, g.inv_cy, g.ny) else {
        return true;
    };
    for tj in j_lo / TILE..=j_hi / TILE {
        for ti in i_lo / TILE..=i_hi / TILE {
            let m = f32::from_bits(map[g.tile_index(ti, tj)].load(Relaxed));
            // A NaN bound is not known to be clear.
            if m.is_nan() || m as f64 > z {
                return false;
            }
        }
    }
    true
}
