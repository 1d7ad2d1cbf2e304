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

/// The largest `f32` at or below `z` (`−∞` below every finite `f32`, `+∞` for
/// `z = +∞`, NaN for a NaN): `z` rounded to the nearest `f32`, one step down if that
/// is above `z`.
///
/// A bound `m` (`f32`) is then at or below `z` (`m as f64 ≤ z`) exactly when `m ≤ z_f`:
/// the widening to `f64` is exact and monotone, so `m ≤ z_f` gives `m ≤ z_f ≤ z`, and
/// an `m ≤ z` is one of the `f32` values `z_f` is the largest of (the rounding to
/// nearest leaves `z` between `z_f` and the `f32` above it). A NaN bound fails both
/// (`NaN ≤ z_f` is false), and no bound is at or below a NaN `z_f`: one `f32` compare
/// a tile, no NaN case of its own.
#[inline(always)]
fn f32_at_or_below(z: f64) -> f32 {
    let near = z as f32;
    if near as f64 > z {
        near.next_down()
    } else {
        near
    }
}

/// Whether every cell of `map` (grid `g`) that a point `(x, y)` with
/// `x ∈ [lo[0], hi[0]]`, `y ∈ [lo[1], hi[1]]` falls in is at or below `z`, by the
/// tiles' bounds (see the module documentation; `false` may also mean "not known", as
/// for a NaN corner or height).
#[inline(always)]
pub(super) fn clear_below(g: &Grid, map: &[AtomicU32], lo: [f64; 2], hi: [f64; 2], z: f64) -> bool {
    // Negated, so that a NaN corner or height is not known to be clear.
    if !(lo[0] <= hi[0] && lo[1] <= hi[1]) || z.is_nan() {
        return false;
    }
    let (u_lo, v_lo) = ((lo[0] - g.x0) * g.inv_cx, (lo[1] - g.y0) * g.inv_cy);
    let (u_hi, v_hi) = ((hi[0] - g.x0) * g.inv_cx, (hi[1] - g.y0) * g.inv_cy);
    // Outside the block on a side: no material there.
    if u_hi < 0.0 || v_hi < 0.0 || u_lo >= g.nx as f64 || v_lo >= g.ny as f64 {
        return true;
    }
    // The cells as [`Grid::cell_of`] takes them (so no point of the box in a cell
    // outside the range), clamped to the map: the low corner to 0 (`0 ≤ u_lo < nx`
    // then, no NaN: the corners are not, and the grid is finite), the high one
    // (2³¹ or more from `trunc_pair` past every map) to the last cell.
    let at_least_0 = |u: f64| if u > 0.0 { u } else { 0.0 };
    let (i_lo, j_lo) = super::trunc_pair(at_least_0(u_lo), at_least_0(v_lo));
    let (i_hi, j_hi) = super::trunc_pair(u_hi, v_hi);
    let (i_hi, j_hi) = (i_hi.min(g.nx - 1), j_hi.min(g.ny - 1));
    let (ti_lo, ti_hi) = (i_lo / TILE, i_hi / TILE);
    let zf = f32_at_or_below(z);
    let tiles = &map[g.nx * g.ny..];
    for tj in j_lo / TILE..j_hi / TILE + 1 {
        let first = tj * g.tiles_x;
        let Some(row) = tiles.get(first + ti_lo..first + ti_hi + 1) else {
            return false;
        };
        // The row's tiles (one to three under a tooth) without a branch each.
        let mut below = true;
        for m in row {
            below &= f32::from_bits(m.load(Relaxed)) <= zf;
        }
        if !below {
            return false;
        }
    }
    true
}

/// The highest tile bound over every cell of `map` (grid `g`) that a point of the box
/// `x ∈ [lo[0], hi[0]]`, `y ∈ [lo[1], hi[1]]` falls in, widened to `f64` (exactly): every
/// such cell is at or below it, now and later (bounds only go down). `−∞` for a box
/// outside the block (no material there); NaN when not known (a NaN corner, a box
/// not ordered, a NaN bound). The same cell range as [`clear_below`], so
/// `clear_below(lo, hi, z)` is `highest_bound(lo, hi) ≤ z` ([`f32_at_or_below`]).
#[inline]
pub(super) fn highest_bound(g: &Grid, map: &[AtomicU32], lo: [f64; 2], hi: [f64; 2]) -> f64 {
    if !(lo[0] <= hi[0] && lo[1] <= hi[1]) {
        return f64::NAN;
    }
    let (u_lo, v_lo) = ((lo[0] - g.x0) * g.inv_cx, (lo[1] - g.y0) * g.inv_cy);
    let (u_hi, v_hi) = ((hi[0] - g.x0) * g.inv_cx, (hi[1] - g.y0) * g.inv_cy);
    if u_hi < 0.0 || v_hi < 0.0 || u_lo >= g.nx as f64 || v_lo >= g.ny as f64 {
        return f64::NEG_INFINITY;
    }
    // The cells as in [`clear_below`].
    let at_least_0 = |u: f64| if u > 0.0 { u } else { 0.0 };
    let (i_lo, j_lo) = super::trunc_pair(at_least_0(u_lo), at_least_0(v_lo));
    let (i_hi, j_hi) = super::trunc_pair(u_hi, v_hi);
    let (i_hi, j_hi) = (i_hi.min(g.nx - 1), j_hi.min(g.ny - 1));
    let (ti_lo, ti_hi) = (i_lo / TILE, i_hi / TILE);
    let tiles = &map[g.nx * g.ny..];
    let (mut top, mut nan) = (f32::NEG_INFINITY, false);
    for tj in j_lo / TILE..j_hi / TILE + 1 {
        let first = tj * g.tiles_x;
        let Some(row) = tiles.get(first + ti_lo..first + ti_hi + 1) else {
            return f64::NAN;
        };
        for m in row {
            let m = f32::from_bits(m.load(Relaxed));
            top = top.max(m);
            nan |= m.is_nan();
        }
    }
    if nan {
        f64::NAN
    } else {
        top as f64
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Stock, StockParams};
    use super::*;

    /// The query as it was before the `f32` threshold and the packed conversions: the
    /// bounds widened to `f64` and compared with `z`, a NaN case a tile.
    fn clear_below_widened(
        g: &Grid,
        map: &[AtomicU32],
        lo: [f64; 2],
        hi: [f64; 2],
        z: f64,
    ) -> bool {
        if !(lo[0] <= hi[0] && lo[1] <= hi[1]) || z.is_nan() {
            return false;
        }
        let axis = |a: f64, b: f64, origin: f64, inv: f64, n: usize| {
            let (u_lo, u_hi) = ((a - origin) * inv, (b - origin) * inv);
            if u_hi < 0.0 || u_lo >= n as f64 {
                return None;
            }
            let lo = if u_lo > 0.0 { u_lo as i64 as usize } else { 0 };
            Some((lo, (u_hi as i64 as usize).min(n - 1)))
        };
        let Some((i_lo, i_hi)) = axis(lo[0], hi[0], g.x0, g.inv_cx, g.nx) else {
            return true;
        };
        let Some((j_lo, j_hi)) = axis(lo[1], hi[1], g.y0, g.inv_cy, g.ny) else {
            return true;
        };
        for tj in j_lo / TILE..=j_hi / TILE {
            for ti in i_lo / TILE..=i_hi / TILE {
                let m = f32::from_bits(map[g.tile_index(ti, tj)].load(Relaxed));
                if m.is_nan() || m as f64 > z {
                    return false;
                }
            }
        }
        true
    }

    /// `f32_at_or_below` against its definition, the largest `f32` whose widening is at
    /// or below `z`, on heights at, between and beside `f32` values and at the ends.
    #[test]
    fn the_threshold_is_the_largest_f32_at_or_below() {
        let mut zs = vec![
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            -f64::MAX,
        ];
        zs.extend([
            f32::MAX as f64,
            -(f32::MAX as f64),
            f32::MIN_POSITIVE as f64,
        ]);
        for k in 0..2000 {
            let v = (k as f32 * 0.731).sin() * 0.02 - 1e-4 * k as f32;
            let w = v as f64;
            zs.extend([
                w,
                w.next_up(),
                w.next_down(),
                (w + v.next_up() as f64) * 0.5,
            ]);
            zs.extend([
                (v.next_up() as f64).next_down(),
                (v.next_down() as f64).next_up(),
            ]);
        }
        zs.push((f32::MAX as f64).next_up());
        zs.push((-(f32::MAX as f64)).next_down());
        for z in zs {
            let zf = f32_at_or_below(z);
            assert!(zf as f64 <= z, "{z:e}: {zf:e} above");
            let up = zf.next_up();
            assert!(
                zf == f32::INFINITY || up as f64 > z,
                "{z:e}: {up:e} also at or below"
            );
        }
        assert!(f32_at_or_below(f64::NAN).is_nan());
    }

    /// The query against the widened one, on a map cut by a few removals: boxes across
    /// the map and beyond it, heights at and beside the bounds of the tiles the boxes
    /// read, NaN corners and heights; and both say clear often and not clear often. And
    /// the highest bound ([`highest_bound`]) at or below the height exactly then.
    #[test]
    fn the_query_is_the_widened_one() {
        let mut s = Stock::new(&StockParams {
            min_m: [-0.003, 0.001, -0.01],
            max_m: [0.0173, 0.0111, 0.0],
            cell_m: 5e-5,
        })
        .unwrap();
        let mut prev = None;
        for k in 0..3000 {
            let row = k / 600;
            let q = [
                -0.001 + 2.5e-5 * (k % 600) as f64,
                0.003 + 5e-4 * row as f64,
                -3e-4 + 2e-6 * (k as f64 * 0.37).sin() - 1e-4 * (k / 1000) as f64,
            ];
            s.queue_removal(prev, q, 3e-3, 0);
            prev = Some(q);
        }
        s.settle();
        let (g, map) = (&s.g, &s.cells[..]);
        let (mut clear, mut not) = (0, 0);
        for k in 0..20000u64 {
            let f = |m: u64, d: f64| (k.wrapping_mul(m) % 1000) as f64 * d;
            let (x, y) = (-0.005 + f(7919, 2.3e-5), -0.001 + f(104729, 1.4e-5));
            let (w, h) = (f(31, 1e-6), f(17, 7e-7));
            // A bound of a tile the box reads (its low corner's, clamped to the map).
            let cell =
                |v: f64, o: f64, inv: f64, n: usize| (((v - o) * inv).max(0.0) as usize).min(n - 1);
            let (i, j) = (cell(x, g.x0, g.inv_cx, g.nx), cell(y, g.y0, g.inv_cy, g.ny));
            let bound = &map[g.tile_index(i / TILE, j / TILE)];
            let m = f32::from_bits(bound.load(Relaxed)) as f64;
            let z = match k % 5 {
                0 => m,
                1 => m.next_down(),
                2 => m.next_up(),
                3 => -3e-4 + f(13, 1e-7),
                _ => -1e-4 - f(11, 1e-6),
            };
            let (lo, hi) = ([x, y], [x + w, y + h]);
            let verdict = clear_below(g, map, lo, hi, z);
            assert_eq!(
                verdict,
                clear_below_widened(g, map, lo, hi, z),
                "{lo:?} {hi:?} {z:e}"
            );
            // The highest bound says the same at every height.
            assert_eq!(verdict, highest_bound(g, map, lo, hi) <= z, "{lo:?} {hi:?}");
            if verdict {
                clear += 1;
            } else {
                not += 1;
            }
        }
        assert!(clear > 2000 && not > 2000, "{clear} clear, {not} not");
        for (lo, hi, z) in [
            ([f64::NAN, 0.002], [0.003, 0.004], 1.0),
            ([0.002, 0.002], [0.003, f64::NAN], 1.0),
            ([0.002, 0.002], [0.003, 0.004], f64::NAN),
            ([-0.01, 0.0], [-0.005, 0.001], f64::NAN),
            ([-0.01, 0.0], [-0.005, 0.001], -1.0),
            ([f64::NEG_INFINITY, 0.002], [f64::INFINITY, 0.004], 1.0),
            ([f64::NEG_INFINITY, 0.002], [f64::INFINITY, 0.004], -1.0),
        ] {
            assert_eq!(
                clear_below(g, map, lo, hi, z),
                clear_below_widened(g, map, lo, hi, z)
            );
            assert_eq!(
                clear_below(g, map, lo, hi, z),
                highest_bound(g, map, lo, hi) <= z
            );
        }
    }
}
