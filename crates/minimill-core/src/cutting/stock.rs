//! The workpiece as a 2.5D height map: a block `[min, max]` divided into
//! `nx × ny` square-ish cells in XY, each holding the height of its top face.
//!
//! The tool removes material by lowering every cell whose centre lies inside
//! its disk to the tool tip: `top ← max(min(top, z_tip), z_min)`. The removed
//! volume is accumulated exactly for the discretized block (`Σ Δtop · A_cell`),
//! so a straight side-milling pass of width `a_e`, depth `b` and length `L`
//! through the block removes `b·a_e·L` up to the cells cut by the band edges.
//!
//! Heights are `f32` (7.5 nm resolution at 70 mm, far below any cut depth) to
//! keep the map small and cache-friendly; everything else is `f64`.
//!
//! The removal may run behind the cutting tick on a worker thread, with every
//! read of the map the same to the bit as when it runs inline ([`behind`]).

use crate::error::{Error, Result};
use std::ops::Range;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};
use std::sync::Arc;

mod behind;
mod tiles;
use behind::Remote;
pub use tiles::TILE;

/// Most cells a height map may have (64 MB of `f32`).
pub const MAX_CELLS: usize = 16 << 20;

/// Where the stock block sits and how finely it is sampled (machine
/// coordinates, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StockParams {
    /// Lower corner `(x, y, z)`, m.
    pub min_m: [f64; 3],
    /// Upper corner, m (`max > min` on every axis).
    pub max_m: [f64; 3],
    /// Edge length of a height-map cell, m.
    pub cell_m: f64,
}

/// A read-only look at the height map (for reports): cell `(i, j)` covers
/// `x ∈ origin_x + [i, i+1)·cell_x`, `y ∈ origin_y + [j, j+1)·cell_y`, its top at
/// `top_m[j·nx + i]`.
#[derive(Debug, Clone, Copy)]
pub struct HeightMapView<'a> {
    pub nx: usize,
    pub ny: usize,
    /// Lower-left corner `(x, y)` of the block, m.
    pub origin_m: [f64; 2],
    /// Cell size along X and Y, m.
    pub cell_m: [f64; 2],
    /// Cell tops, row-major (`ny` rows of `nx`), m.
    pub top_m: &'a [f32],
}

/// The block's grid: where the cells are (no heights).
#[derive(Debug, Clone, Copy)]
struct Grid {
    x0: f64,
    y0: f64,
    /// Cell size along X and Y (the block is an exact multiple of each).
    cx: f64,
    cy: f64,
    inv_cx: f64,
    inv_cy: f64,
    nx: usize,
    ny: usize,
    z_min: f64,
    z_max: f64,
    /// Tiles of [`TILE`] × [`TILE`] cells along X ([`tiles`]).
    tiles_x: usize,
}

/// The height map.
pub struct Stock {
    g: Grid,
    /// Cell tops (`f32` bits), row-major, then the tiles' upper bounds ([`tiles`]),
    /// row-major; shared with the removal's worker when there is one ([`behind`]).
    cells: Arc<[AtomicU32]>,
    engine: Engine,
    /// The lowest tip (`f32`, as the cells) of the removals handed to the worker whose
    /// end the tick has not seen (`+∞`: none): a probe reading a cell at or below it
    /// reads what the inline removal would have left ([`behind`]).
    pend_min: f32,
    /// The box `[x_lo, x_hi, y_lo, y_hi]` of their centres widened by half a cell (and a
    /// margin) on each side, and the square of their largest radius plus a margin: a
    /// point farther from the box is in a cell that no pending disk covers
    /// ([`Stock::near_pending`]).
    pend_box: [f64; 5],
    /// Volumes of removals done behind, not yet taken, that no worker holds (a copy's
    /// or after the worker stopped; [`Stock::take_removed`] gives them first).
    ready: Vec<(i32, f64)>,
    /// How late the worker takes each batch (0; tests: a worker that falls behind).
    delay: std::time::Duration,
}

/// Who lowers the map.
enum Engine {
    /// The caller's thread, at once (boxed: its span cache is several times the worker's
    /// handle).
    Inline(Box<Remover>),
    /// A worker thread, behind the tick ([`behind`]).
    Behind(Box<Remote>),
}

/// What a removal keeps between calls: the last disk's row spans and the
/// removed volume.
#[derive(Debug, Clone)]
struct Remover {
    spans: SpanCache,
    removed_m3: f64,
    /// Where the tiles' bounds were last lowered: the disk's centre and tip
    /// ([`Remover::lower_tiles`]).
    tiles_from: Option<(f64, f64, f32)>,
}

/// Partial sums of a removal's `Δtop` ([`Lanes`]).
const LANES: usize = 8;

/// The `Δtop` of a removal summed in [`LANES`] interleaved partial sums (cell `k`
/// of each run of eight into sum `k`, a row's last few into sum 0), added
/// pairwise at the end: the cells' additions no longer wait for each other (one
/// chain of 11 000 dependent additions for a whole Ø6 mm disk at 50 µm cells,
/// ≈ 4 cycles each), and the loop vectorises.
///
/// # Error
/// Every ordering of a floating-point sum of `n` terms is within `(n − 1)ε Σ|d|`
/// of the exact sum (`ε = 2⁻⁵³`); the one-chain order of before had the same bound,
/// and the lanes' partial chains are shorter (`n/8 + 3` additions deep), so the
/// bound of this order is `(n/8 + 3)ε Σ|d|`: `1.7·10⁻¹³` relative for a whole disk.
/// Only the removed volume moves (in its last bits); the height map is the same.
#[derive(Debug, Clone, Copy, Default)]
struct Lanes([f64; LANES]);

impl Lanes {
    #[inline(always)]
    fn sum(&self) -> f64 {
        let l = &self.0;
        ((l[0] + l[1]) + (l[2] + l[3])) + ((l[4] + l[5]) + (l[6] + l[7]))
    }
}

/// The empty row span (what a row outside a disk gives the crescent test).
const EMPTY_SPAN: (isize, isize) = (isize::MAX, isize::MIN);

/// The row spans of the last disk removed ([`Remover::remove_disk_after_in`] reads
/// them as the previous disk's instead of computing them again: the same
/// function of the same numbers, so the same spans).
#[derive(Debug, Clone)]
struct SpanCache {
    /// Span of row `j` (valid for `j` in the key's rows).
    rows: Vec<(isize, isize)>,
    /// The spans of the disk being removed, computed before its rows are
    /// lowered (then swapped into `rows`).
    fresh: Vec<(isize, isize)>,
    /// The half-widths `√(r² − (y_j − y)²)` of a disk's rows, computed in a loop of
    /// their own before the spans ([`Remover::spans_into`]).
    half_widths: Vec<f64>,
    /// Centre `(x, y)`, radius and rows `j_lo..=j_hi` of that disk.
    key: Option<(f64, f64, f64, usize, usize)>,
    /// `skipped[tj]`: the rows of tile row `tj` were left out of `rows` (a clear band,
    /// [`Remover::clear_bands`]): their spans there are stale, not to be read.
    skipped: Vec<bool>,
    /// The same for `fresh` (swapped with `skipped` as `fresh` with `rows`).
    fresh_skipped: Vec<bool>,
    /// The tile columns and the tip of the clear bands' test of the disk the key names
    /// ([`Remover::clear_bands`]: the next removal tests only the tiles outside them).
    kept_cols: Range<usize>,
    kept_zf: f32,
}

/// The clear bands of the removal before ([`Remover::clear_bands`]): `skipped[tj]` for
/// the tile rows `bands`, by the bounds of the tiles `cols` against `zf`.
#[derive(Debug, Clone)]
struct Prior<'a> {
    skipped: &'a [bool],
    bands: std::ops::RangeInclusive<usize>,
    cols: Range<usize>,
    zf: f32,
}

impl SpanCache {
    fn new(ny: usize) -> Self {
        SpanCache {
            rows: vec![EMPTY_SPAN; ny],
            fresh: vec![EMPTY_SPAN; ny],
            half_widths: vec![0.0; ny],
            key: None,
            skipped: vec![false; ny.div_ceil(TILE)],
            fresh_skipped: vec![false; ny.div_ceil(TILE)],
            kept_cols: 0..0,
            kept_zf: f32::NAN,
        }
    }

    /// The clear bands of the disk `take_for` named (its rows `lo..=hi`).
    #[inline(always)]
    fn prior(&self, (lo, hi): (usize, usize)) -> Prior<'_> {
        Prior {
            skipped: &self.skipped,
            bands: lo / TILE..=hi / TILE,
            cols: self.kept_cols.clone(),
            zf: self.kept_zf,
        }
    }

    /// The kept span of row `j` of the disk `take_for` named, unless its tile row was
    /// left out.
    #[inline(always)]
    fn row(&self, (lo, hi): (usize, usize), j: usize) -> Option<(isize, isize)> {
        ((lo..=hi).contains(&j) && !self.skipped[j / TILE]).then(|| self.rows[j])
    }

    /// The rows kept for the disk at `(x, y)` of radius `r`, if they are that
    /// disk's; forgets the key either way (the caller overwrites rows).
    #[inline(always)]
    fn take_for(&mut self, x: f64, y: f64, r: f64) -> Option<(usize, usize)> {
        match self.key.take() {
            Some((kx, ky, kr, lo, hi)) if kx == x && ky == y && kr == r => Some((lo, hi)),
            _ => None,
        }
    }

    #[inline(always)]
    fn keep(
        &mut self,
        (x, y, r): (f64, f64, f64),
        (j_lo, j_hi): (usize, usize),
        cols: Range<usize>,
        zf: f32,
    ) {
        self.key = Some((x, y, r, j_lo, j_hi));
        (self.kept_cols, self.kept_zf) = (cols, zf);
    }
}

/// The cells a removal lowers: the map's own (`Plain`, the only thread that
/// touches it) or shared with a thread that reads it meanwhile (`Shared`, relaxed
/// atomic loads and stores: the same values, in a scalar loop).
trait Cells {
    /// Lower cells `a..=b` (indices into the map) to `zf` (`z_new` in f64), adding
    /// each cell's Δtop to the partial sums `dz` ([`Lanes`]: cell `k` of each run
    /// of eight from `a` into sum `k`, the last few into sum 0).
    fn lower(&mut self, a: usize, b: usize, zf: f32, z_new: f64, dz: &mut Lanes);
    /// Lower the tile bound at index `k` of the map's array to `zf` if above ([`tiles`]).
    fn lower_bound(&mut self, k: usize, zf: f32);
    /// The tile bound at index `k` of the map's array.
    fn bound(&self, k: usize) -> f32;
}

struct Plain<'a>(&'a mut [f32]);

struct Shared<'a>(&'a [AtomicU32]);

impl Cells for Plain<'_> {
    #[inline(always)]
    fn lower(&mut self, a: usize, b: usize, zf: f32, z_new: f64, dz: &mut Lanes) {
        let cells = &mut self.0[a..=b];
        let mut chunks = cells.chunks_exact_mut(LANES);
        for c in &mut chunks {
            for (t, acc) in c.iter_mut().zip(dz.0.iter_mut()) {
                let hit = *t > zf;
                *acc += if hit { *t as f64 - z_new } else { 0.0 };
                *t = if hit { zf } else { *t };
            }
        }
        for t in chunks.into_remainder() {
            if *t > zf {
                dz.0[0] += *t as f64 - z_new;
                *t = zf;
            }
        }
    }

    #[inline(always)]
    fn lower_bound(&mut self, k: usize, zf: f32) {
        if self.0[k] > zf {
            self.0[k] = zf;
        }
    }

    #[inline(always)]
    fn bound(&self, k: usize) -> f32 {
        self.0[k]
    }
}

impl Cells for Shared<'_> {
    #[inline(always)]
    fn lower(&mut self, a: usize, b: usize, zf: f32, z_new: f64, dz: &mut Lanes) {
        // Eight loads, the comparisons and sums on the copies (vectorised as `Plain`'s),
        // then the stores of the cells that were above.
        let mut chunks = self.0[a..=b].chunks_exact(LANES);
        for c in &mut chunks {
            let t: [f32; LANES] = std::array::from_fn(|k| f32::from_bits(c[k].load(Relaxed)));
            let mut any = false;
            for (&t, acc) in t.iter().zip(dz.0.iter_mut()) {
                let hit = t > zf;
                *acc += if hit { t as f64 - z_new } else { 0.0 };
                any |= hit;
            }
            if any {
                for (cell, &t) in c.iter().zip(&t) {
                    if t > zf {
                        cell.store(zf.to_bits(), Relaxed);
                    }
                }
            }
        }
        for c in chunks.remainder() {
            let t = f32::from_bits(c.load(Relaxed));
            if t > zf {
                dz.0[0] += t as f64 - z_new;
                c.store(zf.to_bits(), Relaxed);
            }
        }
    }

    #[inline(always)]
    fn lower_bound(&mut self, k: usize, zf: f32) {
        let c = &self.0[k];
        if f32::from_bits(c.load(Relaxed)) > zf {
            c.store(zf.to_bits(), Relaxed);
        }
    }

    #[inline(always)]
    fn bound(&self, k: usize) -> f32 {
        f32::from_bits(self.0[k].load(Relaxed))
    }
}

impl Grid {
    /// Whether a disk of radius `r` around `(x, y)` with its tip at `z` can
    /// touch material at all (bounding-box test; cheap reject for air moves).
    #[inline(always)]
    fn may_touch(&self, x: f64, y: f64, r: f64, z: f64) -> bool {
        z < self.z_max
            && x + r > self.x0
            && x - r < self.x0 + self.nx as f64 * self.cx
            && y + r > self.y0
            && y - r < self.y0 + self.ny as f64 * self.cy
    }

    /// The cell `(i, j)` containing `(x, y)`, if inside the block.
    #[inline(always)]
    fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let u = (x - self.x0) * self.inv_cx;
        let v = (y - self.y0) * self.inv_cy;
        // Negated, so that a NaN point is outside too (no material: it cuts nothing, as
        // `Stock::clear_below` and the quiet ticks take it, [`tiles`]); it read cell 0.
        if !(u >= 0.0 && v >= 0.0) {
            return None;
        }
        let (i, j) = trunc_pair(u, v);
        (i < self.nx && j < self.ny).then_some((i, j))
    }

    /// The cell span `(lo, hi)` of row `j` of the disk of radius `r` around
    /// `(x, y)` (clamped to the map; `lo > hi` when empty): the cells whose centre
    /// is inside it, `|x_i − x| < √(r² − (y_j − y)²)`.
    ///
    /// `AVX`: the caller is compiled for AVX2 (so SSE4.1's `roundsd`): the floor and
    /// ceiling are then `f64::floor`/`ceil`, one instruction each; otherwise they
    /// would be calls, and [`floor_int`]/[`ceil_int`] give the same integers without.
    #[inline(always)]
    fn row_span<const AVX: bool>(&self, j: usize, x: f64, y: f64, r: f64) -> (isize, isize) {
        let w2 = self.row_w2(j, y, r);
        if w2 <= 0.0 {
            return EMPTY_SPAN;
        }
        self.span_of_width::<AVX>(x, w2.sqrt())
    }

    /// `r² − (y_j − y)²` of row `j` (its centre `y_j`).
    #[inline(always)]
    fn row_w2(&self, j: usize, y: f64, r: f64) -> f64 {
        let yc = self.y0 + (j as f64 + 0.5) * self.cy;
        r * r - (yc - y) * (yc - y)
    }

    /// The cell span of a row whose chord has half-width `w` around `x` (see
    /// [`Grid::row_span`]).
    #[inline(always)]
    fn span_of_width<const AVX: bool>(&self, x: f64, w: f64) -> (isize, isize) {
        let (u_lo, u_hi) = (
            (x - w - self.x0) * self.inv_cx - 0.5,
            (x + w - self.x0) * self.inv_cx - 0.5,
        );
        let (lo, hi) = if AVX {
            (u_lo.ceil() as isize, u_hi.floor() as isize)
        } else {
            (ceil_int(u_lo), floor_int(u_hi))
        };
        (lo.max(0), hi.min(self.nx as isize - 1))
    }

    /// Rows `j_lo..=j_hi` of the disk of radius `r` around `(x, y)`, or `None`
    /// when it misses the map's rows.
    #[inline(always)]
    fn disk_rows(&self, y: f64, r: f64) -> Option<(usize, usize)> {
        let j_lo = ceil((y - r - self.y0) * self.inv_cy - 0.5).max(0.0) as usize;
        let j_hi = floor((y + r - self.y0) * self.inv_cy - 0.5);
        if j_hi < 0.0 {
            return None;
        }
        Some((j_lo, (j_hi as usize).min(self.ny - 1)))
    }

    /// Whether [`Remover::remove_disk_in`] of the disk of radius `r` around `q`
    /// (its tip at `q[2]`) lowers cell `(i, j)` (when the cell is above the tip): the
    /// same tests on the same numbers.
    #[inline(always)]
    fn covers(&self, q: &[f64; 3], r: f64, i: usize, j: usize) -> bool {
        if !self.may_touch(q[0], q[1], r, q[2]) {
            return false;
        }
        match self.disk_rows(q[1], r) {
            Some((lo, hi)) if (lo..=hi).contains(&j) => {
                let (a, b) = self.row_span::<false>(j, q[0], q[1], r);
                (a..=b).contains(&(i as isize))
            }
            _ => false,
        }
    }
}

impl Remover {
    /// [`Grid::row_span`] of rows `j_lo..=j_hi` into `out[j]`: a loop of its own,
    /// whose rows do not depend on each other, so that the processor overlaps
    /// their `sqrt` and conversions (inside the lowering loop each row waited
    /// for its own, about 40 cycles).
    #[inline(always)]
    fn spans_into<const AVX: bool>(
        &mut self,
        g: &Grid,
        x: f64,
        y: f64,
        r: f64,
        (j_lo, j_hi): (usize, usize),
        out: &mut [(isize, isize)],
    ) {
        if j_lo > j_hi {
            return;
        }
        // The square roots first, in a loop without branches (packed `sqrt` when the
        // caller is compiled for AVX2: the same correctly rounded values), then the
        // spans; `w2 ≤ 0` gives the empty span as in `row_span` (its `sqrt`, NaN, unread).
        let mut widths = std::mem::take(&mut self.spans.half_widths);
        for (j, w) in widths[j_lo..=j_hi].iter_mut().enumerate() {
            *w = g.row_w2(j_lo + j, y, r).sqrt();
        }
        for (j, (o, &w)) in out[j_lo..=j_hi]
            .iter_mut()
            .zip(&widths[j_lo..=j_hi])
            .enumerate()
        {
            *o = if g.row_w2(j_lo + j, y, r) <= 0.0 {
                EMPTY_SPAN
            } else {
                g.span_of_width::<AVX>(x, w)
            };
        }
        self.spans.half_widths = widths;
    }

    /// Which tile rows among the disk's rows `j_lo..=j_hi` are *clear*, into `out[tj]`:
    /// every tile under the disk of radius `r` around `x` ([`Grid::disk_tile_cols`])
    /// has its bound at or below the tip `zf` ([`Grid::band_clear`]), so no cell of the
    /// band in the disk is above `zf`. The removal leaves a clear band out whole (its
    /// spans not computed, its cells not visited: in a finishing raster the previous
    /// row has cut most of each disk's rows to the same floor), to the bit the same:
    ///
    /// - the map: `min(top, zf)` of a cell at or below `zf` is the cell;
    /// - the volume: such a cell adds nothing to the partial sums past a run of eight
    ///   ([`Cells::lower`]) and `+0.0` to its lane within one; a lane is never `−0.0`
    ///   (it starts at `+0.0` and adds only drops `t − z_new > 0`: `t > zf` in `f32`
    ///   puts `t` a whole `f32` step above `zf`, and `z_new`, which rounds to `zf`, is
    ///   within half a step of it), and `s + 0.0 = s` for every other `s`, so every lane
    ///   holds the same bits after the band as without it, and the rows after it keep
    ///   their lanes (a row's runs of eight start at its own span);
    /// - the bounds: the band's tiles under the disk are at or below `zf` already, so
    ///   [`Grid::lower_tiles`] would not move them.
    ///
    /// `from_hi`: test each band's tiles from the high-X end first ([`Grid::band_clear`]).
    /// `prior`: the removal before's clear bands, if its tip `≤ zf`: a band clear there
    /// has its tiles of the columns tested then still at or below `zf` (the bounds only
    /// fall), so only the tiles outside those are tested (none but every eighth cell of
    /// travel). Returns the tile columns (for the next removal's `prior`).
    #[inline(always)]
    fn clear_bands<C: Cells>(
        g: &Grid,
        cells: &C,
        (x, r, zf): (f64, f64, f32),
        (j_lo, j_hi): (usize, usize),
        (from_hi, prior): (bool, Option<Prior<'_>>),
        out: &mut [bool],
    ) -> Range<usize> {
        let cols = g.disk_tile_cols(x, r);
        let prior = prior.filter(|p| p.zf <= zf);
        for (tj, o) in out
            .iter_mut()
            .enumerate()
            .take(j_hi / TILE + 1)
            .skip(j_lo / TILE)
        {
            *o = match &prior {
                Some(p) if p.bands.contains(&tj) && p.skipped[tj] => {
                    let left = cols.start..cols.end.min(p.cols.start);
                    let right = cols.start.max(p.cols.end)..cols.end;
                    g.band_clear(cells, tj, left, zf, from_hi)
                        && g.band_clear(cells, tj, right, zf, from_hi)
                }
                _ => g.band_clear(cells, tj, cols.clone(), zf, from_hi),
            };
        }
        cols
    }

    /// The rows `j_lo..=j_hi` outside the clear bands (`skip[tj]`), in order.
    #[inline(always)]
    fn rows_outside(
        skip: &[bool],
        (j_lo, j_hi): (usize, usize),
    ) -> impl Iterator<Item = usize> + '_ {
        (j_lo / TILE..=j_hi / TILE)
            .filter(|&tj| !skip[tj])
            .flat_map(move |tj| (tj * TILE).max(j_lo)..=(tj * TILE + TILE - 1).min(j_hi))
    }

    /// [`Remover::spans_into`] of the rows `j_lo..=j_hi` outside the clear bands
    /// (`skip[tj]`, [`Remover::clear_bands`]), a run of consecutive such rows at a time.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn spans_outside<const AVX: bool>(
        &mut self,
        g: &Grid,
        x: f64,
        y: f64,
        r: f64,
        (j_lo, j_hi): (usize, usize),
        skip: &[bool],
        out: &mut [(isize, isize)],
    ) {
        let mut run = None;
        for (tj, &clear) in skip
            .iter()
            .enumerate()
            .take(j_hi / TILE + 1)
            .skip(j_lo / TILE)
        {
            match (clear, run) {
                (false, None) => run = Some((tj * TILE).max(j_lo)),
                (true, Some(a)) => {
                    self.spans_into::<AVX>(g, x, y, r, (a, tj * TILE - 1), out);
                    run = None;
                }
                _ => {}
            }
        }
        if let Some(a) = run {
            self.spans_into::<AVX>(g, x, y, r, (a, j_hi), out);
        }
    }

    /// The tiles' bounds under the disk just removed at `(x, y)` with its tip at `zf`,
    /// whose row spans are `spans` ([`Grid::lower_tiles`]) — when the disk has moved a
    /// quarter tile since the bounds were last lowered, or goes deeper. Any removal's
    /// disk may lower them (its cells are all at or below its tip after it), so those
    /// in between may be left out: the bounds stay bounds, a little less tight at the
    /// disk's leading edge, and the removal's cost for them falls eightfold at the
    /// tick's quarter-cell removals (≈ 6 % of the rigid tool's raster on the ticking
    /// thread when every removal lowered them, session 13).
    #[inline(always)]
    fn lower_tiles<C: Cells>(
        &mut self,
        g: &Grid,
        cells: &mut C,
        (spans, skip): (&[(isize, isize)], &[bool]),
        rows: (usize, usize),
        (x, y, zf): (f64, f64, f32),
    ) {
        let step = 0.25 * tiles::TILE as f64 * g.cx.min(g.cy);
        let due = match self.tiles_from {
            Some((x0, y0, z0)) => zf < z0 || (x - x0).abs() >= step || (y - y0).abs() >= step,
            None => true,
        };
        if due {
            g.lower_tiles(cells, spans, skip, rows, zf);
            self.tiles_from = Some((x, y, zf));
        }
    }

    /// Lower the cells `lo..=hi` of row `j` ([`Cells::lower`]).
    #[inline(always)]
    fn lower<C: Cells>(
        g: &Grid,
        cells: &mut C,
        j: usize,
        (lo, hi): (isize, isize),
        zf: f32,
        z_new: f64,
        dz: &mut Lanes,
    ) {
        if lo > hi {
            return;
        }
        let row = j * g.nx;
        cells.lower(row + lo as usize, row + hi as usize, zf, z_new, dz);
    }

    /// [`Stock::remove_disk_after`] on `cells`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn remove_disk_after_in<const AVX: bool, C: Cells>(
        &mut self,
        g: &Grid,
        cells: &mut C,
        prev: [f64; 3],
        x: f64,
        y: f64,
        r: f64,
        z: f64,
    ) -> f64 {
        if z < prev[2] || !g.may_touch(x, y, r, z) {
            return self.remove_disk_in::<AVX, C>(g, cells, x, y, r, z);
        }
        let cached = self.spans.take_for(prev[0], prev[1], r);
        let Some((j_lo, j_hi)) = g.disk_rows(y, r) else {
            return 0.0;
        };
        let z_new = z.max(g.z_min);
        let zf = z_new as f32;
        let mut dz = Lanes::default();
        let mut fresh = std::mem::take(&mut self.spans.fresh);
        let mut skip = std::mem::take(&mut self.spans.fresh_skipped);
        let prior = cached.map(|c| self.spans.prior(c));
        let test = (x >= prev[0], prior);
        let cols = Self::clear_bands(g, cells, (x, r, zf), (j_lo, j_hi), test, &mut skip);
        self.spans_outside::<AVX>(g, x, y, r, (j_lo, j_hi), &skip, &mut fresh);
        for j in Self::rows_outside(&skip, (j_lo, j_hi)) {
            let (a, b) = fresh[j];
            let old = match cached.and_then(|c| self.spans.row(c, j)) {
                Some(span) => span,
                None => g.row_span::<AVX>(j, prev[0], prev[1], r),
            };
            if a > b {
                continue;
            }
            let (oa, ob) = old;
            if oa > ob {
                // No old span in this row: the two parts below would be the whole
                // row and then the same cells again, already lowered.
                Self::lower(g, cells, j, (a, b), zf, z_new, &mut dz);
                continue;
            }
            Self::lower(g, cells, j, (a, b.min(oa - 1)), zf, z_new, &mut dz);
            Self::lower(g, cells, j, (a.max(ob + 1), b), zf, z_new, &mut dz);
        }
        self.lower_tiles(g, cells, (&fresh, &skip), (j_lo, j_hi), (x, y, zf));
        // The new disk's spans are the cache now (rows j_lo..=j_hi, as the key says).
        self.spans.fresh = std::mem::replace(&mut self.spans.rows, fresh);
        self.spans.fresh_skipped = std::mem::replace(&mut self.spans.skipped, skip);
        self.spans.keep((x, y, r), (j_lo, j_hi), cols, zf);
        let v = dz.sum() * g.cx * g.cy;
        self.removed_m3 += v;
        v
    }

    /// [`Stock::remove_disk`] on `cells`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn remove_disk_in<const AVX: bool, C: Cells>(
        &mut self,
        g: &Grid,
        cells: &mut C,
        x: f64,
        y: f64,
        r: f64,
        z: f64,
    ) -> f64 {
        self.spans.key = None;
        if !g.may_touch(x, y, r, z) {
            return 0.0;
        }
        let Some((j_lo, j_hi)) = g.disk_rows(y, r) else {
            return 0.0;
        };
        let z_new = z.max(g.z_min);
        let zf = z_new as f32;
        let mut dz = Lanes::default();
        let mut rows = std::mem::take(&mut self.spans.rows);
        let mut skip = std::mem::take(&mut self.spans.skipped);
        let test = (false, None);
        let cols = Self::clear_bands(g, cells, (x, r, zf), (j_lo, j_hi), test, &mut skip);
        self.spans_outside::<AVX>(g, x, y, r, (j_lo, j_hi), &skip, &mut rows);
        for j in Self::rows_outside(&skip, (j_lo, j_hi)) {
            Self::lower(g, cells, j, rows[j], zf, z_new, &mut dz);
        }
        self.lower_tiles(g, cells, (&rows, &skip), (j_lo, j_hi), (x, y, zf));
        self.spans.rows = rows;
        self.spans.skipped = skip;
        self.spans.keep((x, y, r), (j_lo, j_hi), cols, zf);
        let v = dz.sum() * g.cx * g.cy;
        self.removed_m3 += v;
        v
    }

    /// A removal at `q` with radius `r`, after one at `prev` ([`Stock::remove_disk_after`])
    /// or the first ([`Stock::remove_disk`]), compiled for AVX2 where the CPU has it.
    #[inline(always)]
    fn remove<C: Cells>(
        &mut self,
        g: &Grid,
        cells: &mut C,
        prev: Option<[f64; 3]>,
        q: [f64; 3],
        r: f64,
    ) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.remove_avx2(g, cells, prev, q, r) };
        }
        self.remove_in::<false, C>(g, cells, prev, q, r)
    }

    /// [`Remover::remove`] compiled for AVX2: the same operations in the same order
    /// (no fused multiply–add), so the same map and volume to the bit, with wider
    /// vectors for the lowering and one instruction per floor/ceil of the row spans.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn remove_avx2<C: Cells>(
        &mut self,
        g: &Grid,
        cells: &mut C,
        prev: Option<[f64; 3]>,
        q: [f64; 3],
        r: f64,
    ) -> f64 {
        self.remove_in::<true, C>(g, cells, prev, q, r)
    }

    #[inline(always)]
    fn remove_in<const AVX: bool, C: Cells>(
        &mut self,
        g: &Grid,
        cells: &mut C,
        prev: Option<[f64; 3]>,
        q: [f64; 3],
        r: f64,
    ) -> f64 {
        match prev {
            Some(p) => self.remove_disk_after_in::<AVX, C>(g, cells, p, q[0], q[1], r, q[2]),
            None => self.remove_disk_in::<AVX, C>(g, cells, q[0], q[1], r, q[2]),
        }
    }
}

/// The map's cells as `f32`, exclusively.
fn plain(cells: &mut [AtomicU32]) -> &mut [f32] {
    // SAFETY: `AtomicU32` has the size and bit validity of `u32` (so of `f32`) and
    // at least its alignment; the exclusive borrow means no other access meanwhile.
    unsafe { std::slice::from_raw_parts_mut(cells.as_mut_ptr().cast::<f32>(), cells.len()) }
}

impl Stock {
    /// Validated, full (uncut) block, its removal inline. Errors name `stock.<key>`.
    pub fn new(p: &StockParams) -> Result<Self> {
        const AXES: [&str; 3] = ["x", "y", "z"];
        for (k, axis) in AXES.iter().enumerate() {
            for (name, v) in [("min_m", p.min_m[k]), ("max_m", p.max_m[k])] {
                if !v.is_finite() {
                    return Err(Error::param(
                        format!("stock.{}_{name}", axis),
                        format!("must be finite, got {v}"),
                    ));
                }
            }
            if p.max_m[k] <= p.min_m[k] {
                return Err(Error::param(
                    format!("stock.{}_max_m", axis),
                    format!(
                        "must be > stock.{}_min_m = {}, got {}",
                        axis, p.min_m[k], p.max_m[k]
                    ),
                ));
            }
        }
        if !(p.cell_m.is_finite() && p.cell_m > 0.0) {
            return Err(Error::param(
                "stock.cell_m",
                format!("must be > 0, got {}", p.cell_m),
            ));
        }
        let nx = ((p.max_m[0] - p.min_m[0]) / p.cell_m).round().max(1.0);
        let ny = ((p.max_m[1] - p.min_m[1]) / p.cell_m).round().max(1.0);
        if nx * ny > MAX_CELLS as f64 {
            return Err(Error::param(
                "stock.cell_m",
                format!("gives {nx} × {ny} cells, more than {MAX_CELLS}: use larger cells or a smaller block"),
            ));
        }
        let (nx, ny) = (nx as usize, ny as usize);
        let (tiles_x, tiles_y) = tiles::tile_counts(nx, ny);
        let cx = (p.max_m[0] - p.min_m[0]) / nx as f64;
        let cy = (p.max_m[1] - p.min_m[1]) / ny as f64;
        let top = (p.max_m[2] as f32).to_bits();
        Ok(Stock {
            g: Grid {
                x0: p.min_m[0],
                y0: p.min_m[1],
                cx,
                cy,
                inv_cx: 1.0 / cx,
                inv_cy: 1.0 / cy,
                nx,
                ny,
                z_min: p.min_m[2],
                z_max: p.max_m[2],
                tiles_x,
            },
            // The cells and the tiles' bounds, all at the block's top.
            cells: (0..nx * ny + tiles_x * tiles_y)
                .map(|_| AtomicU32::new(top))
                .collect(),
            engine: Engine::Inline(Box::new(Remover {
                spans: SpanCache::new(ny),
                removed_m3: 0.0,
                tiles_from: None,
            })),
            pend_min: f32::INFINITY,
            pend_box: [0.0; 5],
            ready: Vec::new(),
            delay: std::time::Duration::ZERO,
        })
    }

    /// Larger of the two cell sizes, m.
    #[inline]
    pub fn cell(&self) -> f64 {
        self.g.cx.max(self.g.cy)
    }

    /// Top of the block before any cut, m.
    #[inline]
    pub fn z_max(&self) -> f64 {
        self.g.z_max
    }

    /// The height map as it stands (every removal so far done): grid, origin,
    /// cell sizes and the cell tops.
    pub fn view(&self) -> HeightMapView<'_> {
        self.settle_shared();
        // SAFETY: as `plain`'s; no thread writes the cells while the view lives: the
        // worker has done every removal handed to it (`settle_shared`, whose answers
        // order its writes before this), and a new one needs `&mut self`.
        let top_m = unsafe {
            std::slice::from_raw_parts(self.cells.as_ptr().cast::<f32>(), self.g.nx * self.g.ny)
        };
        HeightMapView {
            nx: self.g.nx,
            ny: self.g.ny,
            origin_m: [self.g.x0, self.g.y0],
            cell_m: [self.g.cx, self.g.cy],
            top_m,
        }
    }

    /// Total volume removed so far (every removal done), m³.
    pub fn removed_volume_m3(&self) -> f64 {
        match &self.engine {
            Engine::Inline(r) => r.removed_m3,
            Engine::Behind(w) => w.removed_m3(),
        }
    }

    /// Height of the material at `(x, y)` (the cell containing it), m;
    /// `−∞` outside the block (no material there). With removals behind the tick,
    /// what the map holds once they are done ([`behind`]).
    #[inline(always)]
    pub fn top_at(&self, x: f64, y: f64) -> f64 {
        let Some((i, j)) = self.g.cell_of(x, y) else {
            return f64::NEG_INFINITY;
        };
        let t = f32::from_bits(self.cells[j * self.g.nx + i].load(Relaxed));
        if t > self.pend_min && self.near_pending(x, y) {
            return self.pending_top(i, j, t) as f64;
        }
        t as f64
    }

    /// Whether the point `(x, y)` is within the largest pending radius (and a margin) of
    /// the box of the pending disks' centres widened by half a cell ([`behind`]): if not,
    /// no pending disk covers the cell the point falls in.
    ///
    /// Why: a pending disk `k` covers a cell ([`Grid::covers`]) only if the cell's centre
    /// `c` is within `r_k` of its centre `q_k` (up to the rounding of its row spans,
    /// ≈ 10⁻¹⁷ m), so within `r_max` of the centres' box `B`. The point is within half a
    /// cell of `c` on each axis (up to the rounding of [`Grid::cell_of`]'s two operations
    /// and of the centre's, a few units in the last place of the offset from the block's
    /// corner: below 10⁻¹⁵ m in a block under a metre), and on each axis the distance to
    /// `B` widened by `h` is
    /// `max(dist(·, B) − h, 0)`: at most the centre's distance to `B` when the point is
    /// within `h` of it. So the point's distance to the widened box is at most `c`'s
    /// distance to `B`, at most `r_max`; the margins (1e-7 m, in the widening and the
    /// radius) are far above every rounding here and far below a cell. Testing the point
    /// instead of the cell's centre spares the centre's computation (a conversion, an
    /// addition and a multiplication an axis, after the index); the filter only decides
    /// whether the disks are scanned, so the value read is the same either way.
    #[inline(always)]
    fn near_pending(&self, x: f64, y: f64) -> bool {
        let b = &self.pend_box;
        let dx = (b[0] - x).max(x - b[1]).max(0.0);
        let dy = (b[2] - y).max(y - b[3]).max(0.0);
        dx * dx + dy * dy <= b[4]
    }

    /// [`Stock::top_at`] of cell `(i, j)` read as `t` above the lowest pending tip.
    #[inline(never)]
    fn pending_top(&self, i: usize, j: usize, t: f32) -> f32 {
        match &self.engine {
            Engine::Behind(w) => w.top(&self.g, i, j, t),
            Engine::Inline(_) => t,
        }
    }

    /// Whether every cell that a point of the box `x ∈ [lo[0], hi[0]]`,
    /// `y ∈ [lo[1], hi[1]]` falls in is at or below `z` (m), so [`Stock::top_at`] is
    /// there: by the bounds of the map's tiles ([`tiles`], a few reads; `false` also
    /// when not known, as for a NaN).
    #[inline]
    pub fn clear_below(&self, lo: [f64; 2], hi: [f64; 2], z: f64) -> bool {
        tiles::clear_below(&self.g, &self.cells, lo, hi, z)
    }

    /// The height (m) at or above [`Stock::top_at`] of every cell that a point of the box
    /// `x ∈ [lo[0], hi[0]]`, `y ∈ [lo[1], hi[1]]` falls in, now and from now on: the
    /// highest of the tiles' bounds there ([`tiles`]; `−∞` outside the block, NaN when
    /// not known). `clear_below(lo, hi, z)` is `highest_bound(lo, hi) ≤ z`.
    #[inline]
    pub fn highest_bound(&self, lo: [f64; 2], hi: [f64; 2]) -> f64 {
        tiles::highest_bound(&self.g, &self.cells, lo, hi)
    }

    /// Whether a disk of radius `r` around `(x, y)` with its tip at `z` can
    /// touch material at all (bounding-box test; cheap reject for air moves).
    #[inline]
    pub fn may_touch(&self, x: f64, y: f64, r: f64, z: f64) -> bool {
        self.g.may_touch(x, y, r, z)
    }

    /// [`Stock::remove_disk`] after a removal at `prev` (x, y, z) with the same
    /// radius: when `z ≥ prev.z` the cells of the previous disk are already at
    /// or below `z`, so only the row spans of the new disk outside the old one
    /// (the crescent swept since) are visited. Same result, a fraction of the cost.
    /// The old disk's row spans are those the last removal computed when it was
    /// at `prev` (kept, [`SpanCache`]), so each row's span is computed once.
    /// At once, after what the worker has (if any).
    pub fn remove_disk_after(&mut self, prev: [f64; 3], x: f64, y: f64, r: f64, z: f64) -> f64 {
        self.remove_now(Some(prev), [x, y, z], r)
    }

    /// Lower to `z` every cell whose centre is inside the disk of radius `r`
    /// around `(x, y)`; returns the volume removed by this call, m³.
    ///
    /// Row `j` (centre `y_j`) crosses the disk over `|x − x_c| < √(r² − (y_j − y_c)²)`,
    /// so only the cells of that span are visited: the cost is the disk's
    /// area in cells, with no allocation. At once, after what the worker has (if any).
    pub fn remove_disk(&mut self, x: f64, y: f64, r: f64, z: f64) -> f64 {
        self.remove_now(None, [x, y, z], r)
    }

    fn remove_now(&mut self, prev: Option<[f64; 3]>, q: [f64; 3], r: f64) -> f64 {
        let g = self.g;
        match &mut self.engine {
            Engine::Inline(rem) => match Arc::get_mut(&mut self.cells) {
                Some(cells) => rem.remove(&g, &mut Plain(plain(cells)), prev, q, r),
                None => rem.remove(&g, &mut Shared(&self.cells), prev, q, r),
            },
            Engine::Behind(w) => {
                let v = w.remove_now(&g, &self.cells, prev, q, r);
                self.pend_min = f32::INFINITY;
                v
            }
        }
    }

    /// Whether removals go to a worker ([`Stock::queue_removal`]).
    #[inline]
    pub fn is_behind(&self) -> bool {
        matches!(self.engine, Engine::Behind(_))
    }

    /// Removals on a worker thread from now on (`true`, [`behind`]) or inline; `false`
    /// when no thread can be had. The map and volume are the same either way.
    pub fn set_behind(&mut self, on: bool) -> bool {
        match (on, &mut self.engine) {
            (true, Engine::Inline(rem)) => {
                if let Some(w) = Remote::start(self.g, (**rem).clone(), &self.cells, self.delay) {
                    self.engine = Engine::Behind(Box::new(w));
                }
            }
            (false, Engine::Behind(w)) => {
                let (rem, results) = w.stop();
                self.ready.extend(results);
                self.engine = Engine::Inline(Box::new(rem));
                self.pend_min = f32::INFINITY;
            }
            _ => {}
        }
        self.is_behind()
    }

    /// [`Stock::set_behind`] with a worker that takes each batch `delay` late (tests:
    /// many removals pending while the map is read).
    #[cfg(test)]
    pub(crate) fn set_behind_late(&mut self, delay: std::time::Duration) -> bool {
        self.set_behind(false);
        self.delay = delay;
        self.set_behind(true)
    }

    /// The removal of [`Stock::remove_disk_after`] (`prev`) or [`Stock::remove_disk`]
    /// (`None`) at `q` with radius `r`, handed to the worker ([`behind`]); its volume
    /// comes back with `tag` through [`Stock::take_removed`]. Inline (no worker): done
    /// now, and its volume is returned.
    #[inline]
    pub fn queue_removal(
        &mut self,
        prev: Option<[f64; 3]>,
        q: [f64; 3],
        r: f64,
        tag: i32,
    ) -> Option<f64> {
        match &mut self.engine {
            Engine::Inline(_) => Some(self.remove_now(prev, q, r)),
            Engine::Behind(w) => {
                let zf = q[2].max(self.g.z_min) as f32;
                w.queue(prev, q, r, tag, zf);
                (self.pend_min, self.pend_box) = w.pending_bounds(&self.g);
                None
            }
        }
    }

    /// The volumes of the removals done behind since the last call, in order, with
    /// their tags: each the total removed after it minus the total before it, m³.
    #[inline]
    pub fn take_removed(&mut self, mut f: impl FnMut(i32, f64)) {
        for (tag, d) in self.ready.drain(..) {
            f(tag, d);
        }
        if let Engine::Behind(w) = &mut self.engine {
            w.take(f);
            (self.pend_min, self.pend_box) = w.pending_bounds(&self.g);
        }
    }

    /// Every removal handed over done; then what [`Stock::take_removed`] would give,
    /// without taking it (for a summary through `&self`).
    pub fn peek_removed(&self, mut f: impl FnMut(i32, f64)) {
        for &(tag, d) in &self.ready {
            f(tag, d);
        }
        if let Engine::Behind(w) = &self.engine {
            w.peek(f);
        }
    }

    /// Wait until the worker has done every removal handed to it; their volumes are
    /// then all there for [`Stock::take_removed`].
    pub fn settle(&mut self) {
        self.settle_shared();
    }

    /// Wait until the worker has done every removal handed to it (through `&self`).
    fn settle_shared(&self) {
        if let Engine::Behind(w) = &self.engine {
            w.settle_shared();
        }
    }
}

impl Clone for Stock {
    /// A copy of the map as it stands (every removal done), with a worker of its own
    /// if this one has one, and the volumes this one has not given yet.
    fn clone(&self) -> Self {
        self.settle_shared();
        let cells: Arc<[AtomicU32]> = self
            .cells
            .iter()
            .map(|c| AtomicU32::new(c.load(Relaxed)))
            .collect();
        let mut ready = self.ready.clone();
        let engine = match &self.engine {
            Engine::Inline(r) => Engine::Inline(r.clone()),
            Engine::Behind(w) => {
                let (rem, results) = w.snapshot();
                ready.extend(results);
                match Remote::start(self.g, rem.clone(), &cells, self.delay) {
                    Some(c) => Engine::Behind(Box::new(c)),
                    None => Engine::Inline(Box::new(rem)),
                }
            }
        };
        Stock {
            g: self.g,
            cells,
            engine,
            pend_min: f32::INFINITY,
            pend_box: [0.0; 5],
            ready,
            delay: self.delay,
        }
    }
}

impl std::fmt::Debug for Stock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Stock")
            .field("grid", &self.g)
            .field("behind", &self.is_behind())
            .field("removed_m3", &self.removed_volume_m3())
            .finish()
    }
}

/// `(⌊u⌋, ⌊v⌋)` of `u, v ≥ 0` (not NaN) below 2³¹, and 2³¹ or more for the others
/// (past every map: a side has at most [`MAX_CELLS`] < 2³¹ cells), so the same cells as
/// `u as i64 as usize` (one conversion instruction and its saturation each). On x86-64
/// both in one packed conversion (SSE2's `cvttpd2dq`, which gives `i32::MIN`, `2³¹` as a
/// `u32`, for a value out of range): one instruction, no saturation to fix up.
#[inline(always)]
fn trunc_pair(u: f64, v: f64) -> (usize, usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            _mm_cvtsi128_si32, _mm_cvttpd_epi32, _mm_set_pd, _mm_shuffle_epi32,
        };
        // SAFETY: SSE2 is part of the x86-64 baseline, so every x86-64 CPU has it.
        let (i, j) = unsafe {
            let p = _mm_cvttpd_epi32(_mm_set_pd(v, u));
            let i = _mm_cvtsi128_si32(p) as u32;
            let j = _mm_cvtsi128_si32(_mm_shuffle_epi32::<1>(p)) as u32;
            (i, j)
        };
        (i as usize, j as usize)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        (u as i64 as usize, v as i64 as usize)
    }
}

/// `x.floor()` without the call: on x86-64 without SSE4.1 `f64::floor` is a
/// call into the software floor; below 2⁵² in magnitude truncation to an
/// integer is exact and differs from the floor by one for negative non-integers.
/// (−0.0 gives +0.0; every caller casts to an integer.)
#[inline(always)]
fn floor(x: f64) -> f64 {
    if x.abs() < 4_503_599_627_370_496.0 {
        let t = (x as i64) as f64;
        if t > x {
            t - 1.0
        } else {
            t
        }
    } else {
        x.floor()
    }
}

/// `x.ceil()` as [`floor`] does it.
#[inline(always)]
fn ceil(x: f64) -> f64 {
    if x.abs() < 4_503_599_627_370_496.0 {
        let t = (x as i64) as f64;
        if t < x {
            t + 1.0
        } else {
            t
        }
    } else {
        x.ceil()
    }
}

/// `x.floor() as isize` without a branch on the data (the sign of the
/// fraction is random along a disk's rows, so a branch there mispredicts):
/// truncation toward zero is the floor except for negative non-integers, where
/// it is one more. Truncation saturates as `as` does, and so does the
/// correction (NaN gives 0, as `NaN.floor() as isize`).
#[inline(always)]
fn floor_int(x: f64) -> isize {
    let t = x as i64;
    t.saturating_sub(i64::from((t as f64) > x)) as isize
}

/// `x.ceil() as isize` as [`floor_int`] does it.
#[inline(always)]
fn ceil_int(x: f64) -> isize {
    let t = x as i64;
    t.saturating_add(i64::from((t as f64) < x)) as isize
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inline floor and ceil equal `f64::floor`/`ceil` (as integers: the
    /// sign of a zero aside) over integers, halves, tiny and huge values, and
    /// the integer ones `floor() as isize` / `ceil() as isize` over those, the
    /// saturating ends, the infinities and NaN.
    #[test]
    fn inline_floor_and_ceil_match_std() {
        let mut xs = vec![
            0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 1e-300, -1e-300, 4.5e15, -4.5e15,
        ];
        xs.extend([
            2f64.powi(52) - 0.5,
            -(2f64.powi(52) - 0.5),
            2f64.powi(53),
            1e300,
            -1e300,
        ]);
        for k in -2000..2000 {
            let x = k as f64 * 0.37 + 0.013;
            xs.extend([
                x,
                x.next_up(),
                x.next_down(),
                k as f64,
                (k as f64).next_up(),
                (k as f64).next_down(),
            ]);
        }
        xs.extend([1e19, -1e19, f64::INFINITY, f64::NEG_INFINITY, f64::NAN]);
        for x in xs {
            if x.is_finite() {
                assert_eq!(floor(x), x.floor(), "floor {x}");
                assert_eq!(ceil(x), x.ceil(), "ceil {x}");
            }
            assert_eq!(floor_int(x), x.floor() as isize, "floor_int {x}");
            assert_eq!(ceil_int(x), x.ceil() as isize, "ceil_int {x}");
        }
        assert!(floor(f64::NAN).is_nan() && ceil(f64::NAN).is_nan());
    }

    /// [`Grid::cell_of`] (one packed conversion, [`trunc_pair`]) against the scalar one it
    /// replaced (`u as i64 as usize` an axis, then the map's bounds): the same cell or
    /// none at every point of a grid over the block and beyond its faces, at the cells'
    /// edges and one step either side, and at huge, infinite and NaN coordinates; and
    /// `trunc_pair` itself against the scalar truncation up to 2³¹, at or past 2³¹ beyond.
    #[test]
    fn the_packed_cell_index_equals_the_scalar_one() {
        let s = block();
        let g = s.g;
        let scalar = |x: f64, y: f64| {
            let (u, v) = ((x - g.x0) * g.inv_cx, (y - g.y0) * g.inv_cy);
            if !(u >= 0.0 && v >= 0.0) {
                return None;
            }
            let (i, j) = (u as i64 as usize, v as i64 as usize);
            (i < g.nx && j < g.ny).then_some((i, j))
        };
        let mut xs = vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            -1e300,
            0.0,
            -0.0,
        ];
        for k in -20..=420 {
            let x = k as f64 * 1e-4;
            xs.extend([x, x.next_up(), x.next_down(), x + 3.7e-5]);
        }
        let (mut inside, mut outside) = (0, 0);
        for &x in &xs {
            for &y in xs.iter().step_by(7) {
                let c = g.cell_of(x, y);
                assert_eq!(c, scalar(x, y), "({x}, {y})");
                if c.is_some() {
                    inside += 1;
                } else {
                    outside += 1;
                }
            }
        }
        assert!(
            inside > 10_000 && outside > 10_000,
            "{inside} in, {outside} out"
        );
        let big = 2f64.powi(31);
        for u in [
            0.0,
            0.5,
            1.0 - 1e-16,
            7.0,
            1e9,
            big - 1.0,
            big - 0.5,
            big,
            big + 1.0,
            1e19,
        ] {
            for w in [u, u.next_up(), u.next_down().max(0.0)] {
                let (i, j) = trunc_pair(w, 3.0);
                assert_eq!(j, 3);
                if w < big {
                    assert_eq!(i, w as i64 as usize, "{w}");
                } else {
                    assert!(i >= 1 << 31, "{w}: {i}");
                }
            }
        }
        assert!(trunc_pair(f64::INFINITY, 0.0).0 >= 1 << 31);
    }

    fn block() -> Stock {
        Stock::new(&StockParams {
            min_m: [0.0, 0.0, 0.0],
            max_m: [0.04, 0.02, 0.01],
            cell_m: 1e-4,
        })
        .unwrap()
    }

    /// A side-milling pass of a Ø6 mm tool whose edge runs `a_e` inside the
    /// block's Y face, depth `b`, straight through the block in X (tool
    /// entering and leaving outside): the removed volume is `b·a_e·L`
    /// (band edges chosen between cell centres, so the count is exact).
    #[test]
    fn side_pass_removes_b_ae_l() {
        let mut s = block();
        let (r, a_e, b) = (3e-3, 1.5e-3, 2e-3);
        let yc = 0.02 - a_e + r; // tool centre: edge at y = 0.02 − a_e
        let z = 0.01 - b;
        let mut x = -r - 1e-3;
        while x < 0.04 + r + 1e-3 {
            s.remove_disk(x, yc, r, z);
            x += 2e-5;
        }
        let expect = b * a_e * 0.04;
        assert!(
            (s.removed_volume_m3() - expect).abs() < 1e-6 * expect,
            "{} vs {expect}",
            s.removed_volume_m3()
        );
        // The floor of the band is at z and the rest untouched.
        assert!((s.top_at(0.02, 0.0195) - z).abs() < 1e-8);
        assert!((s.top_at(0.02, 0.0180) - 0.01).abs() < 1e-8);
    }

    /// A plunge removes the disk's area (in cells) times the depth: πR²·b up
    /// to the pixelation of the circle (|error| ≲ perimeter × cell).
    #[test]
    fn plunge_removes_a_cylinder() {
        let mut s = block();
        let (r, b) = (3e-3, 1e-3);
        for k in 1..=100 {
            s.remove_disk(0.02, 0.01, r, 0.01 - b * k as f64 / 100.0);
        }
        let expect = std::f64::consts::PI * r * r * b;
        let bound = 2.0 * std::f64::consts::PI * r * 1e-4 * b;
        assert!(
            (s.removed_volume_m3() - expect).abs() < bound,
            "{} vs {expect}",
            s.removed_volume_m3()
        );
        // Through the bottom: nothing below z_min is removed.
        let before = s.removed_volume_m3();
        s.remove_disk(0.02, 0.01, r, -1.0);
        let extra = s.removed_volume_m3() - before;
        assert!((extra - std::f64::consts::PI * r * r * (0.01 - b)).abs() < bound * 10.0);
    }

    /// The crescent-only removal leaves the same map and volume as full disks.
    #[test]
    fn incremental_removal_equals_full_disks() {
        let (mut a, mut b) = (block(), block());
        let r = 3e-3;
        let mut prev = [0.0, 0.005, 0.009];
        a.remove_disk(prev[0], prev[1], r, prev[2]);
        b.remove_disk(prev[0], prev[1], r, prev[2]);
        for k in 1..2000 {
            let s = k as f64 * 2e-5;
            let p = [
                s,
                0.005 + 0.004 * (s * 300.0).sin(),
                0.009 + 0.0005 * (s * 120.0).cos().max(0.0),
            ];
            a.remove_disk(p[0], p[1], r, p[2]);
            b.remove_disk_after(prev, p[0], p[1], r, p[2]);
            prev = p;
        }
        assert_eq!(a.view().top_m, b.view().top_m);
        assert!((a.removed_volume_m3() - b.removed_volume_m3()).abs() < 1e-15);
    }

    /// The removed volume equals the volume the map lost, `Σ (top₀ − top) A_cell`
    /// summed here over every cell, over full disks and crescents, tips going down
    /// (the full-disk path) and up: with tips on multiples of 2⁻¹⁴ m (exact in f32)
    /// the two differ only by rounding, `≲ nε` relative ([`Lanes`]); a cell
    /// dropped or counted twice would be ≥ 1e-6 relative.
    #[test]
    fn removed_volume_is_what_the_map_lost() {
        let mut s = block();
        let r = 3e-3;
        let q = 2f64.powi(-14);
        let mut prev = [0.004, 0.01, 160.0 * q];
        s.remove_disk(prev[0], prev[1], r, prev[2]);
        for k in 1..1500 {
            let x = 0.004 + k as f64 * 2.1e-5;
            let y = 0.01 + 0.003 * (k as f64 * 0.01).sin();
            let z = (160.0 - ((k as f64 * 0.05).sin() * 4.0).round() - (k / 300) as f64) * q;
            let p = [x, y, z];
            if k % 7 == 0 {
                s.remove_disk(p[0], p[1], r, p[2]);
            } else {
                s.remove_disk_after(prev, p[0], p[1], r, p[2]);
            }
            prev = p;
        }
        let area = s.g.cx * s.g.cy;
        let lost: f64 = s
            .view()
            .top_m
            .iter()
            .map(|t| (s.g.z_max as f32 as f64 - *t as f64) * area)
            .sum();
        let v = s.removed_volume_m3();
        assert!(lost > 1e-7, "{lost}");
        assert!((v - lost).abs() <= 1e-12 * lost, "{v} vs {lost}");
    }

    #[test]
    fn outside_is_air_and_bad_blocks_are_named() {
        let s = block();
        assert_eq!(s.top_at(-1e-3, 0.01), f64::NEG_INFINITY);
        assert_eq!(s.top_at(0.05, 0.01), f64::NEG_INFINITY);
        let e = Stock::new(&StockParams {
            min_m: [0.0, 0.0, 0.0],
            max_m: [0.04, 0.0, 0.01],
            cell_m: 1e-4,
        })
        .unwrap_err();
        assert!(e.to_string().starts_with("stock.y_max_m: must be >"), "{e}");
        let e = Stock::new(&StockParams {
            min_m: [0.0; 3],
            max_m: [1.0; 3],
            cell_m: 1e-5,
        })
        .unwrap_err();
        assert!(e.to_string().starts_with("stock.cell_m"), "{e}");
    }

    /// The removal compiled for AVX2 (what the job runs on this machine) lowers the
    /// same cells to the same heights and sums the same volume, to the bit, as the
    /// portable one: a wandering tool path of crescents (the tip rising and dipping
    /// by micrometres, so some removals fall back to the whole disk), partly off the
    /// block's edges.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_removal_equals_the_portable_removal_to_the_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let (mut a, mut b) = (block(), block());
        let r = 3e-3;
        let mut prev: Option<[f64; 3]> = None;
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            let p = [
                -2e-3 + 1.5e-2 * t + 1e-5 * (37.0 * t).sin(),
                5e-3 + 4e-3 * (1.3 * t).sin(),
                8e-3 - 1e-4 * t + 2e-6 * (91.0 * t).cos(),
            ];
            let g = a.g;
            let (Engine::Inline(ra), Engine::Inline(rb)) = (&mut a.engine, &mut b.engine) else {
                unreachable!("a new stock removes inline")
            };
            let ca = Arc::get_mut(&mut a.cells).unwrap();
            let cb = Arc::get_mut(&mut b.cells).unwrap();
            let va = ra.remove_in::<false, _>(&g, &mut Plain(plain(ca)), prev, p, r);
            // SAFETY: the CPU has AVX2, checked above.
            let vb = unsafe { rb.remove_avx2(&g, &mut Plain(plain(cb)), prev, p, r) };
            assert_eq!(va.to_bits(), vb.to_bits(), "removal {k}");
            prev = Some(p);
        }
        assert!(a.removed_volume_m3() > 1e-7);
        assert_eq!(
            a.removed_volume_m3().to_bits(),
            b.removed_volume_m3().to_bits()
        );
        assert!(a
            .view()
            .top_m
            .iter()
            .zip(b.view().top_m)
            .all(|(x, y)| x.to_bits() == y.to_bits()));
    }
    /// The raw cell under `(x, y)` (what the worker has done so far), if inside.
    fn raw(s: &Stock, x: f64, y: f64) -> Option<f32> {
        let (i, j) = s.g.cell_of(x, y)?;
        Some(f32::from_bits(s.cells[j * s.g.nx + i].load(Relaxed)))
    }

    /// Removals behind the caller on a worker that falls behind (each batch 0.4 ms
    /// late, so dozens pend): at every step, every read of the map (`top_at` at points
    /// around the newest disk, inside the pending disks, on their rims and outside)
    /// gives the bits the inline removal leaves, although the cells themselves are
    /// not yet lowered (counted: the test is not vacuous); after the last, the same map,
    /// total volume and per-removal volumes `total after − total before`. The path:
    /// side milling with the tip wandering by micrometres (crescents and whole disks),
    /// a ramp down and up, a plunge in place, a jump, a second tool's radius.
    #[test]
    fn removal_behind_reads_as_inline_to_the_bit() {
        let (mut a, mut b) = (block(), block());
        assert!(b.set_behind_late(std::time::Duration::from_micros(400)));
        let mut path = Vec::new();
        for k in 0..600 {
            let t = k as f64;
            let x = 2e-3 + 1.25e-5 * t;
            let y = 6e-3 + 1e-6 * (0.7 * t).sin();
            let z = 8e-3 + 1e-6 * (1.3 * t).cos() - if k > 300 { 4e-6 * (t - 300.0) } else { 0.0 };
            path.push(([x, y, z], 3e-3, k == 0));
        }
        let last = path.last().unwrap().0;
        for k in 0..200 {
            // Ramp back up along Y, then a plunge in place.
            let t = k as f64;
            path.push((
                [last[0], last[1] + 1.25e-5 * t, last[2] + 2e-6 * t],
                3e-3,
                false,
            ));
        }
        let last = path.last().unwrap().0;
        for k in 0..100 {
            path.push(([last[0], last[1], last[2] - 2e-5 * k as f64], 3e-3, false));
        }
        for k in 0..300 {
            // Another tool (a whole disk first), across the earlier cuts.
            let t = k as f64;
            let p = [
                0.03 - 5e-5 * t,
                4e-3 + 3e-5 * t,
                7.5e-3 + 1e-6 * (0.3 * t).sin(),
            ];
            path.push((p, 2e-3, k == 0));
        }
        let (mut prev, mut volumes, mut seed) = (None, Vec::new(), 7u64);
        let mut corrected = 0;
        for (k, &(q, r, first)) in path.iter().enumerate() {
            if first {
                prev = None;
            }
            let before = a.removed_volume_m3();
            match prev {
                Some(p) => a.remove_disk_after(p, q[0], q[1], r, q[2]),
                None => a.remove_disk(q[0], q[1], r, q[2]),
            };
            volumes.push((k as i32, a.removed_volume_m3() - before));
            assert_eq!(b.queue_removal(prev, q, r, k as i32), None);
            prev = Some(q);
            for _ in 0..64 {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
                let w = (seed.rotate_left(29) >> 11) as f64 / (1u64 << 53) as f64;
                let (x, y) = (q[0] + (u - 0.6) * 4.0 * r, q[1] + (w - 0.5) * 3.0 * r);
                let (ta, tb) = (a.top_at(x, y), b.top_at(x, y));
                assert_eq!(ta.to_bits(), tb.to_bits(), "removal {k} at ({x}, {y})");
                if raw(&b, x, y).is_some_and(|t| (t as f64) > tb) {
                    corrected += 1;
                }
            }
        }
        assert!(corrected > 1000, "{corrected} reads corrected");
        let mut got = Vec::new();
        b.settle();
        b.take_removed(|tag, d| got.push((tag, d)));
        assert_eq!(got.len(), volumes.len());
        for (g, v) in got.iter().zip(&volumes) {
            assert_eq!(
                (g.0, g.1.to_bits()),
                (v.0, v.1.to_bits()),
                "volume of removal {}",
                v.0
            );
        }
        assert!(a.removed_volume_m3() > 1e-8);
        assert_eq!(
            a.removed_volume_m3().to_bits(),
            b.removed_volume_m3().to_bits()
        );
        let same = a
            .view()
            .top_m
            .iter()
            .zip(b.view().top_m)
            .all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same, "the maps differ");
        // A copy goes on as the original, and back inline.
        let mut c = b.clone();
        assert!(c.is_behind());
        assert!(!c.set_behind(false));
        for s in [&mut a, &mut b, &mut c] {
            s.remove_disk_after(path.last().unwrap().0, 0.02, 0.01, 2e-3, 7e-3);
        }
        assert_eq!(a.view().top_m, c.view().top_m);
        assert_eq!(b.view().top_m, c.view().top_m);
        assert_eq!(
            a.removed_volume_m3().to_bits(),
            c.removed_volume_m3().to_bits()
        );
    }

    /// The tiles' bounds ([`tiles`]) after a raster of crescent removals, plunges (full
    /// disks below the last) and ramps, inline and behind: every tile's bound is at or
    /// above each of its cells, a tile the last disk covers whole is at or below that
    /// disk's tip (the bound falls where the tool has passed), and `clear_below` agrees
    /// with a scan of the cells of its box wherever it says clear.
    #[test]
    fn tile_bounds_hold_every_cell_and_fall_where_the_tool_passed() {
        for behind in [false, true] {
            let mut s = Stock::new(&StockParams {
                min_m: [0.0, 0.0, 0.0],
                max_m: [0.0203, 0.0101, 0.01],
                cell_m: 5e-5,
            })
            .unwrap();
            s.set_behind(behind);
            let r = 3e-3;
            let mut prev: Option<[f64; 3]> = None;
            let mut q = [0.0; 3];
            for k in 0..4000 {
                // Rows along X at 0.5 mm step-over; the tip wanders by ±2 µm, and
                // every 500th removal plunges 0.1 mm deeper.
                let row = k / 800;
                let x = 0.001 + 1.25e-5 * (k % 800) as f64;
                let x = if row % 2 == 0 { x } else { 0.0111 - x };
                let z = 0.0097 - 1e-4 * (k / 500) as f64 + 2e-6 * (k as f64 * 0.37).sin();
                q = [x, 0.003 + 5e-4 * row as f64, z];
                s.queue_removal(prev, q, r, 0);
                prev = Some(q);
            }
            // The last removal 10 µm deeper: its tiles are lowered (a removal between
            // two that lower them may leave them, `Remover::lower_tiles`).
            q[2] -= 1e-5;
            s.queue_removal(prev, q, r, 0);
            s.settle();
            let g = s.g;
            let cell = |i: usize, j: usize| f32::from_bits(s.cells[j * g.nx + i].load(Relaxed));
            let (tx, ty) = tiles::tile_counts(g.nx, g.ny);
            let mut tight = 0;
            for tj in 0..ty {
                for ti in 0..tx {
                    let m = f32::from_bits(s.cells[g.tile_index(ti, tj)].load(Relaxed));
                    let (i0, j0) = (ti * TILE, tj * TILE);
                    let (i1, j1) = ((i0 + TILE).min(g.nx), (j0 + TILE).min(g.ny));
                    let mut top = f32::NEG_INFINITY;
                    let mut all_in = true;
                    for j in j0..j1 {
                        for i in i0..i1 {
                            top = top.max(cell(i, j));
                            all_in &= g.covers(&q, r, i, j);
                        }
                    }
                    assert!(
                        m >= top,
                        "tile ({ti}, {tj}): bound {m} below a cell at {top}"
                    );
                    if all_in {
                        assert!(
                            m <= q[2] as f32,
                            "tile ({ti}, {tj}) under the last disk: {m}"
                        );
                        tight += 1;
                    }
                }
            }
            assert!(tight > 100, "{tight} tiles under the last disk");
            // clear_below against the cells of its box, on boxes across the map.
            let mut clear = 0;
            for k in 0..2000 {
                let (x, y) = (1e-5 * (k * 97 % 2030) as f64, 1e-5 * (k * 61 % 1010) as f64);
                let (w, h) = (1e-5 * (k % 70) as f64, 1e-5 * (k % 45) as f64);
                let z = 0.0093 + 1e-5 * (k % 40) as f64;
                if s.clear_below([x, y], [x + w, y + h], z) {
                    clear += 1;
                    let mut yy = y;
                    while yy <= y + h {
                        let mut xx = x;
                        while xx <= x + w {
                            assert!(s.top_at(xx, yy) <= z, "({xx}, {yy}) above {z}");
                            xx += 1e-5;
                        }
                        yy += 1e-5;
                    }
                }
            }
            assert!(clear > 200, "{clear} boxes clear");
            assert!(!s.clear_below([f64::NAN, 0.0], [0.001, 0.001], 1.0));
            assert!(
                s.clear_below([-0.01, 0.0], [-0.005, 0.001], -1.0),
                "outside the block"
            );
        }
    }

    /// A plain per-cell reference of the removal: every cell whose centre is inside the
    /// disk of radius `r` around `(q[0], q[1])` goes to `min(top, zf)` (`zf` the tip
    /// `max(q[2], z_min)` as the cells hold it); returns the sum of the drops to the tip
    /// times the cell's area. Panics if a cell centre lies within a relative
    /// 1e-9 of the circle (where the rounding of the two computations may differ: the
    /// test's random centres keep away from that).
    fn reference_removal(g: &Grid, map: &mut [f32], q: [f64; 3], r: f64) -> f64 {
        let z = q[2].max(g.z_min);
        let zf = z as f32;
        let mut drops = 0.0;
        for j in 0..g.ny {
            for i in 0..g.nx {
                let xc = g.x0 + (i as f64 + 0.5) * g.cx;
                let yc = g.y0 + (j as f64 + 0.5) * g.cy;
                let d2 = (xc - q[0]).powi(2) + (yc - q[1]).powi(2);
                assert!(
                    (d2 - r * r).abs() > 1e-9 * r * r,
                    "cell ({i}, {j}) on the rim"
                );
                let t = &mut map[j * g.nx + i];
                if d2 < r * r && *t > zf {
                    // Down to the tip itself (the f64 one the cell's f32 rounds).
                    drops += *t as f64 - z;
                    *t = zf;
                }
            }
        }
        drops * g.cx * g.cy
    }

    /// Overwrite the kept spans of the rows of clear bands ([`SpanCache::skipped`], not
    /// computed, not to be read) with the whole row: a removal that read one as the old
    /// disk's would leave the row's new cells uncut.
    fn poison_skipped_rows(c: &mut SpanCache, nx: usize) {
        for (spans, skipped) in [(&mut c.rows, &c.skipped), (&mut c.fresh, &c.fresh_skipped)] {
            for (j, span) in spans.iter_mut().enumerate() {
                if skipped[j / TILE] {
                    *span = (0, nx as isize - 1);
                }
            }
        }
    }

    /// The removal with clear bands left out ([`Remover::clear_bands`]) against the plain
    /// per-cell reference: a raster finish of crescents at a quarter cell (rows at
    /// 0.5 mm step-over over the floor the row before cut, so most of each disk's tile
    /// rows are clear), rows across the block's edges (disks straddling every side),
    /// rows whose tip is micrometres below the floor (bounds above the tip: nothing
    /// clear, the whole-disk path) and above it, jitter of the tip (whole disks at a
    /// lower tip mixed with crescents), a move in −X, a jump from the cut floor into uncut
    /// material (the last disk's spans there not kept), a plunge; inline (the kept spans of
    /// the clear bands' rows poisoned before each removal) and behind. At
    /// every removal the same map to the bit and the volume within rounding; after the
    /// last, every tile's bound at or above its cells. Counts the removals with a clear
    /// band (from the bounds, read here) so the test is not vacuous.
    #[test]
    fn removal_with_clear_bands_equals_a_per_cell_reference() {
        for behind in [false, true] {
            let mut s = Stock::new(&StockParams {
                min_m: [0.0, 0.0, 0.0],
                max_m: [0.0203, 0.0101, 0.01],
                cell_m: 1e-4,
            })
            .unwrap();
            s.set_behind(behind);
            let g = s.g;
            let mut map = vec![g.z_max as f32; g.nx * g.ny];
            let r = 3e-3;
            let mut rng = crate::rng::Rng::new(11);
            let mut rand = || rng.uniform_open();
            // The path: rows along X (the upper ones short of the block's right part,
            // left uncut), then a jump from the cut floor into that part.
            let mut path = Vec::new();
            for row in 0..26 {
                // Rows from below the block's lower Y edge to above its upper one.
                let y = -2e-3 + 5e-4 * row as f64 + 1e-6 * rand();
                let z = match row % 6 {
                    3 => 0.0097 - 2e-6, // below the floor: bounds above the tip
                    5 => 0.0097 + 3e-6, // above it
                    _ => 0.0097,
                };
                let jitter = if row % 4 == 1 { 2e-6 } else { 0.0 };
                let (back, len) = (row % 3 == 2, if row < 13 { 900 } else { 500 });
                for k in 0..len {
                    let t = 2.5e-5 * k as f64 + 1e-7 * rand();
                    let x = if back { 2.5e-5 * len as f64 - t } else { t } - 3.5e-3;
                    path.push([x, y + 2e-7 * rand(), z + jitter * (rand() - 0.5)]);
                }
            }
            // From the cut floor (its tile rows clear, so their spans not kept) to the
            // uncut part at the same height: the rows there are this disk's crescent
            // against the last one's, whose spans have to be computed afresh.
            let z = 0.0097 + 4e-6;
            path.push([5e-3, 8e-3, z]);
            for k in 0..40 {
                path.push([0.016 + 2.5e-5 * k as f64, 8e-3, z]);
            }
            let (mut prev, mut with_clear): (Option<[f64; 3]>, usize) = (None, 0);
            for (k, &q) in path.iter().enumerate() {
                let zf = q[2].max(g.z_min) as f32;
                // A clear tile row under the disk, by the bounds before the removal.
                let (cols, rows) = (g.disk_tile_cols(q[0], r), g.disk_rows(q[1], r));
                if let Some((j_lo, j_hi)) = rows.filter(|_| g.may_touch(q[0], q[1], r, q[2])) {
                    let clear = (j_lo / TILE..=j_hi / TILE).any(|tj| {
                        cols.clone().all(|ti| {
                            f32::from_bits(s.cells[g.tile_index(ti, tj)].load(Relaxed)) <= zf
                        })
                    });
                    with_clear += usize::from(clear);
                }
                if let Engine::Inline(rem) = &mut s.engine {
                    poison_skipped_rows(&mut rem.spans, g.nx);
                }
                let want = reference_removal(&g, &mut map, q, r);
                let before = s.removed_volume_m3();
                match prev {
                    Some(p) => s.remove_disk_after(p, q[0], q[1], r, q[2]),
                    None => s.remove_disk(q[0], q[1], r, q[2]),
                };
                let got = s.removed_volume_m3() - before;
                assert!(
                    (got - want).abs() <= 1e-12 * want + 1e-22,
                    "behind {behind}, removal {k}: {got} vs {want}"
                );
                prev = Some(q);
                if k % 300 == 0 || k + 100 > path.len() {
                    let top = s.view().top_m;
                    let same = top
                        .iter()
                        .zip(&map)
                        .all(|(a, b)| a.to_bits() == b.to_bits());
                    assert!(same, "behind {behind}, removal {k}: the maps differ");
                }
            }
            let n = path.len();
            // A plunge in place, below everything: the whole disk, nothing clear.
            let p = prev.unwrap();
            let q = [p[0], p[1], 0.009];
            let want = reference_removal(&g, &mut map, q, r);
            let got = s.remove_disk_after(p, q[0], q[1], r, q[2]);
            assert!(
                (got - want).abs() <= 1e-12 * want,
                "plunge: {got} vs {want}"
            );
            assert!(want > 0.0);
            assert_eq!(s.view().top_m, &map[..]);
            let (tx, ty) = tiles::tile_counts(g.nx, g.ny);
            for tj in 0..ty {
                for ti in 0..tx {
                    let m = f32::from_bits(s.cells[g.tile_index(ti, tj)].load(Relaxed));
                    for j in tj * TILE..((tj + 1) * TILE).min(g.ny) {
                        for i in ti * TILE..((ti + 1) * TILE).min(g.nx) {
                            assert!(m >= map[j * g.nx + i], "tile ({ti}, {tj}) below a cell");
                        }
                    }
                }
            }
            assert!(
                with_clear > n / 2,
                "{with_clear} of {n} removals with a clear band"
            );
        }
    }
}
