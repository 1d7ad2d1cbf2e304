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

use crate::error::{Error, Result};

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

/// The height map.
#[derive(Debug, Clone)]
pub struct Stock {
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
    top: Vec<f32>,
    removed_m3: f64,
    spans: SpanCache,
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

/// The row spans of the last disk removed ([`Stock::remove_disk_after`] reads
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
    /// their own before the spans ([`Stock::spans_into`]).
    half_widths: Vec<f64>,
    /// Centre `(x, y)`, radius and rows `j_lo..=j_hi` of that disk.
    key: Option<(f64, f64, f64, usize, usize)>,
}

impl SpanCache {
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
    fn keep(&mut self, x: f64, y: f64, r: f64, j_lo: usize, j_hi: usize) {
        self.key = Some((x, y, r, j_lo, j_hi));
    }
}

impl Stock {
    /// Validated, full (uncut) block. Errors name `stock.<key>`.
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
        let cx = (p.max_m[0] - p.min_m[0]) / nx as f64;
        let cy = (p.max_m[1] - p.min_m[1]) / ny as f64;
        Ok(Stock {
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
            top: vec![p.max_m[2] as f32; nx * ny],
            removed_m3: 0.0,
            spans: SpanCache {
                rows: vec![EMPTY_SPAN; ny],
                fresh: vec![EMPTY_SPAN; ny],
                half_widths: vec![0.0; ny],
                key: None,
            },
        })
    }

    /// Larger of the two cell sizes, m.
    #[inline]
    pub fn cell(&self) -> f64 {
        self.cx.max(self.cy)
    }

    /// Top of the block before any cut, m.
    #[inline]
    pub fn z_max(&self) -> f64 {
        self.z_max
    }

    /// The height map as it stands: grid, origin, cell sizes and the cell tops.
    pub fn view(&self) -> HeightMapView<'_> {
        HeightMapView {
            nx: self.nx,
            ny: self.ny,
            origin_m: [self.x0, self.y0],
            cell_m: [self.cx, self.cy],
            top_m: &self.top,
        }
    }

    /// Total volume removed so far, m³.
    #[inline]
    pub fn removed_volume_m3(&self) -> f64 {
        self.removed_m3
    }

    /// Height of the material at `(x, y)` (the cell containing it), m;
    /// `−∞` outside the block (no material there).
    #[inline]
    pub fn top_at(&self, x: f64, y: f64) -> f64 {
        let u = (x - self.x0) * self.inv_cx;
        let v = (y - self.y0) * self.inv_cy;
        if u < 0.0 || v < 0.0 {
            return f64::NEG_INFINITY;
        }
        let (i, j) = (u as usize, v as usize);
        if i >= self.nx || j >= self.ny {
            return f64::NEG_INFINITY;
        }
        self.top[j * self.nx + i] as f64
    }

    /// Whether a disk of radius `r` around `(x, y)` with its tip at `z` can
    /// touch material at all (bounding-box test; cheap reject for air moves).
    #[inline]
    pub fn may_touch(&self, x: f64, y: f64, r: f64, z: f64) -> bool {
        z < self.z_max
            && x + r > self.x0
            && x - r < self.x0 + self.nx as f64 * self.cx
            && y + r > self.y0
            && y - r < self.y0 + self.ny as f64 * self.cy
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
    /// [`Stock::row_span`]).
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

    /// [`Stock::row_span`] of rows `j_lo..=j_hi` into `out[j]`: a loop of its own,
    /// whose rows do not depend on each other, so that the processor overlaps
    /// their `sqrt` and conversions (inside the lowering loop each row waited
    /// for its own, about 40 cycles).
    #[inline(always)]
    fn spans_into<const AVX: bool>(
        &mut self,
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
            *w = self.row_w2(j_lo + j, y, r).sqrt();
        }
        for (j, (o, &w)) in out[j_lo..=j_hi]
            .iter_mut()
            .zip(&widths[j_lo..=j_hi])
            .enumerate()
        {
            *o = if self.row_w2(j_lo + j, y, r) <= 0.0 {
                EMPTY_SPAN
            } else {
                self.span_of_width::<AVX>(x, w)
            };
        }
        self.spans.half_widths = widths;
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

    /// Lower the cells `lo..=hi` of row `j` to `zf` (`z_new` in f64), adding
    /// each cell's Δtop to the partial sums `dz` ([`Lanes`]).
    #[inline(always)]
    fn lower(&mut self, j: usize, (lo, hi): (isize, isize), zf: f32, z_new: f64, dz: &mut Lanes) {
        if lo > hi {
            return;
        }
        let row = j * self.nx;
        let cells = &mut self.top[row + lo as usize..=row + hi as usize];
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

    /// [`Stock::remove_disk`] after a removal at `prev` (x, y, z) with the same
    /// radius: when `z ≥ prev.z` the cells of the previous disk are already at
    /// or below `z`, so only the row spans of the new disk outside the old one
    /// (the crescent swept since) are visited. Same result, a fraction of the cost.
    /// The old disk's row spans are those the last removal computed when it was
    /// at `prev` (kept, [`SpanCache`]), so each row's span is computed once.
    pub fn remove_disk_after(&mut self, prev: [f64; 3], x: f64, y: f64, r: f64, z: f64) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.remove_disk_after_avx2(prev, x, y, r, z) };
        }
        self.remove_disk_after_in::<false>(prev, x, y, r, z)
    }

    /// [`Stock::remove_disk_after`] compiled for AVX2: the same operations in the
    /// same order (no fused multiply–add), so the same map and volume to the bit,
    /// with wider vectors for the lowering and one instruction per floor/ceil of
    /// the row spans (`row_span`).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn remove_disk_after_avx2(
        &mut self,
        prev: [f64; 3],
        x: f64,
        y: f64,
        r: f64,
        z: f64,
    ) -> f64 {
        self.remove_disk_after_in::<true>(prev, x, y, r, z)
    }

    /// [`Stock::remove_disk`] compiled for AVX2 (see [`Stock::remove_disk_after_avx2`]).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn remove_disk_avx2(&mut self, x: f64, y: f64, r: f64, z: f64) -> f64 {
        self.remove_disk_in::<true>(x, y, r, z)
    }

    #[inline(always)]
    fn remove_disk_after_in<const AVX: bool>(
        &mut self,
        prev: [f64; 3],
        x: f64,
        y: f64,
        r: f64,
        z: f64,
    ) -> f64 {
        if z < prev[2] || !self.may_touch(x, y, r, z) {
            return self.remove_disk_in::<AVX>(x, y, r, z);
        }
        let cached = self.spans.take_for(prev[0], prev[1], r);
        let Some((j_lo, j_hi)) = self.disk_rows(y, r) else {
            return 0.0;
        };
        let z_new = z.max(self.z_min);
        let zf = z_new as f32;
        let mut dz = Lanes::default();
        let mut fresh = std::mem::take(&mut self.spans.fresh);
        self.spans_into::<AVX>(x, y, r, (j_lo, j_hi), &mut fresh);
        for (j, &(a, b)) in fresh.iter().enumerate().take(j_hi + 1).skip(j_lo) {
            let old = match cached {
                Some((c_lo, c_hi)) if (c_lo..=c_hi).contains(&j) => self.spans.rows[j],
                _ => self.row_span::<AVX>(j, prev[0], prev[1], r),
            };
            if a > b {
                continue;
            }
            let (oa, ob) = old;
            if oa > ob {
                // No old span in this row: the two parts below would be the whole
                // row and then the same cells again, already lowered.
                self.lower(j, (a, b), zf, z_new, &mut dz);
                continue;
            }
            self.lower(j, (a, b.min(oa - 1)), zf, z_new, &mut dz);
            self.lower(j, (a.max(ob + 1), b), zf, z_new, &mut dz);
        }
        // The new disk's spans are the cache now (rows j_lo..=j_hi, as the key says).
        self.spans.fresh = std::mem::replace(&mut self.spans.rows, fresh);
        self.spans.keep(x, y, r, j_lo, j_hi);
        let v = dz.sum() * self.cx * self.cy;
        self.removed_m3 += v;
        v
    }

    /// Lower to `z` every cell whose centre is inside the disk of radius `r`
    /// around `(x, y)`; returns the volume removed by this call, m³.
    ///
    /// Row `j` (centre `y_j`) crosses the disk over `|x − x_c| < √(r² − (y_j − y_c)²)`,
    /// so only the cells of that span are visited: the cost is the disk's
    /// area in cells, with no allocation.
    pub fn remove_disk(&mut self, x: f64, y: f64, r: f64, z: f64) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.remove_disk_avx2(x, y, r, z) };
        }
        self.remove_disk_in::<false>(x, y, r, z)
    }

    #[inline(always)]
    fn remove_disk_in<const AVX: bool>(&mut self, x: f64, y: f64, r: f64, z: f64) -> f64 {
        self.spans.key = None;
        if !self.may_touch(x, y, r, z) {
            return 0.0;
        }
        let Some((j_lo, j_hi)) = self.disk_rows(y, r) else {
            return 0.0;
        };
        let z_new = z.max(self.z_min);
        let zf = z_new as f32;
        let mut dz = Lanes::default();
        let mut rows = std::mem::take(&mut self.spans.rows);
        self.spans_into::<AVX>(x, y, r, (j_lo, j_hi), &mut rows);
        for (j, span) in rows.iter().enumerate().take(j_hi + 1).skip(j_lo) {
            self.lower(j, *span, zf, z_new, &mut dz);
        }
        self.spans.rows = rows;
        self.spans.keep(x, y, r, j_lo, j_hi);
        let v = dz.sum() * self.cx * self.cy;
        self.removed_m3 += v;
        v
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
        assert_eq!(a.top, b.top);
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
        let area = s.cx * s.cy;
        let lost: f64 = s
            .top
            .iter()
            .map(|t| (s.z_max as f32 as f64 - *t as f64) * area)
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
            let (va, vb) = match prev {
                Some(q) => (
                    a.remove_disk_after_in::<false>(q, p[0], p[1], r, p[2]),
                    // SAFETY: the CPU has AVX2, checked above.
                    unsafe { b.remove_disk_after_avx2(q, p[0], p[1], r, p[2]) },
                ),
                None => (
                    a.remove_disk_in::<false>(p[0], p[1], r, p[2]),
                    // SAFETY: as above.
                    unsafe { b.remove_disk_avx2(p[0], p[1], r, p[2]) },
                ),
            };
            assert_eq!(va.to_bits(), vb.to_bits(), "removal {k}");
            prev = Some(p);
        }
        assert!(a.removed_volume_m3() > 1e-7);
        assert_eq!(
            a.removed_volume_m3().to_bits(),
            b.removed_volume_m3().to_bits()
        );
        assert!(a
            .top
            .iter()
            .zip(&b.top)
            .all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}
