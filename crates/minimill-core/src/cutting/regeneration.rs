//! Regeneration, the seed's eq. (13): the chip a tooth removes is the
//! surface the previous tooth left, so the cutting force depends on where the
//! tool point was one tooth period `T = 60/(N·rpm)` ago.
//!
//! # Chip thickness without the feed double-count
//! Eq. (13) writes `h = f_z sin φ + [x(t) − x(t − T)] sin φ` with `x` the
//! *vibration* about the nominal path. We keep the *total* tool-point
//! position `p` (sled plus tool deflection, machine coordinates) instead, so
//! the nominal feed per tooth is already in `p(t) − p(t − T)`:
//!
//! ```text
//! h = [p(t) − p(t − T)] · n(θ),    n = (cos θ, sin θ),
//! ```
//!
//! which for a straight feed at `f_z` per tooth plus vibration `u` is
//! `f_z sin φ + [u(t) − u(t − T)] · n` — eq. (13), with the feed counted once
//! (DESIGN.md). `h ≤ 0` means the tooth left the cut (force 0).
//!
//! # The delay line
//! `p` is pushed once per sub-step `δ` into a preallocated ring buffer long
//! enough for the longest tooth period of the job; `p(t − T)` is read at the
//! fractional lag `T/δ` with 4-point Lagrange (cubic) interpolation, whose
//! error for a sinusoid sampled `n` times per period is `O((2π/n)⁴)` — at 14
//! samples per period (a 922 Hz mode at 40 sub-steps per 3 ms tooth period)
//! about 0.2 % of the amplitude, where linear interpolation would lose 2.5 %.
//! Before the buffer holds `T/δ` samples the oldest one is used (the first
//! tooth after the start of the job cuts from the start position).

/// Eq. (13): the uncut chip of a tooth whose radial direction is
/// `n = (cos θ, sin θ)`, from the tool point's advance `Δp = p(t) − p(t − T)`
/// (XY, m) since the surface it cuts was left: `h = Δp · n`, m. Negative: the
/// tooth is out of the cut (no force, DESIGN.md). The chatter analysis's
/// 1-DOF cut is the case `Δp = (f_z + x(t) − x(t − τ), 0)`.
#[inline]
pub fn chip_thickness(dp: [f64; 2], cos_t: f64, sin_t: f64) -> f64 {
    dp[0] * cos_t + dp[1] * sin_t
}

/// Ring buffer of past tool-point positions at a fixed sub-step: their X and Y side by
/// side (`xy[2i]`, `xy[2i + 1]`), the only coordinates the chips read. A stencil's four
/// samples are then eight neighbouring numbers (a sub-step's [`History::read`]), and a
/// tick's delayed reads run along the one array ([`History::read_ahead_rows`]).
#[derive(Debug, Clone)]
pub struct History {
    xy: Vec<f64>,
    /// Index of the newest sample.
    head: usize,
    /// Number of valid samples (≤ capacity).
    len: usize,
}

impl History {
    /// Empty buffer that can look back `capacity − 1` samples (≥ 4).
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(4);
        History {
            xy: vec![0.0; 2 * capacity],
            head: capacity - 1,
            len: 0,
        }
    }

    /// Capacity in samples.
    pub fn capacity(&self) -> usize {
        self.xy.len() / 2
    }

    /// Append the newest sample (its Z is not kept).
    #[inline]
    pub fn push(&mut self, p: [f64; 3]) {
        let cap = self.capacity();
        self.head = if self.head + 1 == cap {
            0
        } else {
            self.head + 1
        };
        self.replace_newest(p);
        self.len += usize::from(self.len < cap);
    }

    /// [`History::push`] of `n` samples, each the next that `next` gives (called in
    /// order, once a sample), with one test for the ring's end for the run instead of
    /// one a sample: the samples go in as at most two runs of slots (up to the ring's end,
    /// then from its start) while they fit in the ring. The newest sample's index stays
    /// in a register over the run (after a `push` the compiler reloads it: the sample's
    /// store may have overwritten it as far as it knows).
    #[inline(always)]
    pub fn push_with(&mut self, n: usize, mut next: impl FnMut() -> [f64; 3]) {
        let cap = self.capacity();
        let mut left = n;
        while left > 0 {
            let from = if self.head + 1 == cap {
                0
            } else {
                self.head + 1
            };
            let m = left.min(cap - from);
            for slot in self.xy[2 * from..2 * (from + m)].chunks_exact_mut(2) {
                let p = next();
                slot.copy_from_slice(&[p[0], p[1]]);
            }
            self.head = from + m - 1;
            self.len = (self.len + m).min(cap);
            left -= m;
        }
    }

    /// Overwrite the newest sample (a corrected value for the same instant).
    #[inline]
    pub fn replace_newest(&mut self, p: [f64; 3]) {
        // One bounds check for the pair (`head < capacity`).
        let i = 2 * self.head;
        self.xy[i..i + 2].copy_from_slice(&[p[0], p[1]]);
    }

    /// Ring index of the sample `k` steps back (0 = newest), `k < capacity`.
    #[inline]
    fn index_back(&self, k: usize) -> usize {
        if k <= self.head {
            self.head - k
        } else {
            self.head + self.capacity() - k
        }
    }

    /// Sample `k` steps back (0 = newest), `k < len`.
    #[inline]
    fn back(&self, k: usize) -> [f64; 2] {
        let i = 2 * self.index_back(k);
        [self.xy[i], self.xy[i + 1]]
    }

    /// The position's XY `lag` sub-steps ago (real, ≥ 0), cubic Lagrange through
    /// the four samples around it; clamped to the oldest sample.
    #[inline]
    pub fn delayed(&self, lag: f64) -> [f64; 2] {
        if self.len == 0 {
            return [0.0; 2];
        }
        let oldest = (self.len - 1) as f64;
        let lag = lag.clamp(0.0, oldest);
        if self.len < 4 {
            let k = lag.round() as usize;
            return self.back(k);
        }
        self.read(&Stencil::at(lag, self.len))
    }

    /// The stencil of [`History::delayed`] at `lag` if it stays the same while
    /// samples are pushed (the buffer already reaches past it; the usual case
    /// after the first tooth periods of a job): a tick reads its delays at a
    /// fixed lag, so it computes the stencils once and [`History::read`]s them
    /// at every sub-step, with the same arithmetic as [`History::delayed`].
    #[inline]
    pub fn stencil(&self, lag: f64) -> Option<Stencil> {
        // With len ≥ 4 and lag ≤ len − 1 the clamp of `delayed` leaves lag alone,
        // and with ⌊lag⌋ − 1 ≤ len − 4 the stencil start is not clamped by len:
        // neither changes as len grows.
        let ok = self.len >= 4
            && (0.0..=(self.len - 1) as f64).contains(&lag)
            && lag.floor() - 1.0 <= (self.len - 4) as f64;
        ok.then(|| Stencil::at(lag, self.len))
    }

    /// The interpolated XY at `s` (see [`History::stencil`]).
    #[inline(always)]
    pub fn read(&self, s: &Stencil) -> [f64; 2] {
        let [w0, w1, w2, w3] = s.w;
        // The four samples `m + 3, …, m` back lie side by side in the ring unless
        // they straddle its end: one index and a slice instead of four wrapped lookups.
        let i3 = 2 * self.index_back(s.m + 3);
        match self.xy.get(i3..i3 + 8) {
            Some([dx, dy, cx, cy, bx, by, ax, ay]) => [
                w0 * ax + w1 * bx + w2 * cx + w3 * dx,
                w0 * ay + w1 * by + w2 * cy + w3 * dy,
            ],
            _ => {
                let [a, b, c, d] = [0, 1, 2, 3].map(|q| self.back(s.m + q));
                std::array::from_fn(|k| w0 * a[k] + w1 * b[k] + w2 * c[k] + w3 * d[k])
            }
        }
    }

    /// A box `(lo, hi)` (XY, m) holding every value [`History::read`] of `s` gives now
    /// and after each of the next `n` pushes, whatever those pushes are; `None` unless
    /// the stencil reaches `n` or more samples back (`s.back() ≥ n`: then those reads
    /// take only samples in the buffer already, the `n + 4` from `s.back() + 3` to
    /// `s.back() − n` back) and they are finite.
    ///
    /// A read is `Σ wᵢ sᵢ` with `Σ wᵢ = 1` (Lagrange weights reproduce constants), so
    /// about the centre `c` of the samples' box, of half-width `r`,
    /// `|Σ wᵢ sᵢ − c| = |Σ wᵢ (sᵢ − c)| ≤ Λ r` with `Λ = Σ |wᵢ|` (≤ 1.25 between the
    /// middle nodes: the cubic overshoots its samples by at most a quarter of their
    /// spread). The box is that, widened by `margin` (m) for the rounding of the sums
    /// and of the weights (≈ 10⁻¹⁶ of a coordinate; the caller's margin is far above).
    ///
    /// Not inlined: the quiet test ([`super::quiet`]) needs it in a quarter of the ticks,
    /// and inlined, its setup (the ring's indices, `Λ`) was hoisted ahead of the test into
    /// every tick.
    #[inline(never)]
    pub fn delayed_box(&self, s: &Stencil, n: usize, margin: f64) -> Option<([f64; 2], [f64; 2])> {
        if s.m < n {
            return None;
        }
        let cap = self.capacity();
        let first = self.index_back(s.m + 3);
        let count = n + 4;
        // The samples oldest first: up to the ring's end, then from its start.
        let (tail, wrapped) = if first + count <= cap {
            (&self.xy[2 * first..2 * (first + count)], &self.xy[..0])
        } else {
            (&self.xy[2 * first..], &self.xy[..2 * (first + count - cap)])
        };
        let mut b = SpanBox::default();
        b.add(tail);
        b.add(wrapped);
        let (lo, hi) = b.get()?;
        let lebesgue: f64 = s.w.iter().map(|w| w.abs()).sum();
        let mut out = ([0.0; 2], [0.0; 2]);
        for c in 0..2 {
            let (mid, half) = (0.5 * (lo[c] + hi[c]), 0.5 * (hi[c] - lo[c]));
            let reach = lebesgue * half + margin;
            out.0[c] = mid - reach;
            out.1[c] = mid + reach;
        }
        let finite = out.0.iter().chain(&out.1).all(|v| v.is_finite());
        finite.then_some(out)
    }

    /// What [`History::read`] of `s` gives now and after each of the next `n` pushes,
    /// into column `j` of rows of `J` points: `out[i][j]` is the XY after `i = 0..=n`
    /// pushes (`out` at least `n + 1` rows long), so that a sub-step's `J` delayed points
    /// lie side by side (one copy for the sub-step). Valid when every sample those reads
    /// take is in the buffer already — the stencil reaches `n` or more samples back
    /// (`s.back() ≥ n`): then the pushes do not change what they read (the ring keeps
    /// `capacity − 1 ≥ m + 3` samples behind the newest). The same products and sums in
    /// the same order as `read`, so the same numbers to the bit; one pass along the
    /// array, two rows at a time (four numbers along it, they vectorise).
    #[inline(always)]
    pub fn read_ahead_rows<const J: usize>(
        &self,
        s: &Stencil,
        n: usize,
        out: &mut [[[f64; 2]; J]],
        j: usize,
    ) {
        debug_assert!(s.m >= n && out.len() > n && j < J);
        let [w0, w1, w2, w3] = s.w;
        let i3 = self.index_back(s.m + 3);
        let rows = &mut out[..n + 1];
        if let Some(v) = self.xy.get(2 * i3..2 * i3 + 2 * (n + 1) + 6) {
            // Row `i` reads `v[2i..2i + 8]`: the samples `d, c, b, a` (oldest first).
            let mut pairs = rows.chunks_exact_mut(2);
            let mut k = 0;
            for r in &mut pairs {
                let q: &[f64; 10] = v[k..k + 10].try_into().expect("ten samples");
                let at = |o: usize| -> [f64; 4] { [q[o], q[o + 1], q[o + 2], q[o + 3]] };
                let (a, b, c, d) = (at(6), at(4), at(2), at(0));
                let o = [0, 1, 2, 3].map(|l| w0 * a[l] + w1 * b[l] + w2 * c[l] + w3 * d[l]);
                r[0][j] = [o[0], o[1]];
                r[1][j] = [o[2], o[3]];
                k += 4;
            }
            for r in pairs.into_remainder() {
                let q = &v[k..k + 8];
                r[j] = [
                    w0 * q[6] + w1 * q[4] + w2 * q[2] + w3 * q[0],
                    w0 * q[7] + w1 * q[5] + w2 * q[3] + w3 * q[1],
                ];
            }
        } else {
            // Straddling the ring's end (once per turn of the ring).
            let cap = self.capacity();
            let at = |k: usize, c: usize| {
                let i = i3 + k;
                self.xy[2 * (if i >= cap { i - cap } else { i }) + c]
            };
            for (k, r) in rows.iter_mut().enumerate() {
                r[j] = std::array::from_fn(|c| {
                    w0 * at(k + 3, c) + w1 * at(k + 2, c) + w2 * at(k + 1, c) + w3 * at(k, c)
                });
            }
        }
    }
}

/// The box of XY pairs `[x₀, y₀, x₁, y₁, …]` ([`History::delayed_box`]), two pairs at a
/// time: lanes `[x, y, x, y]`, so that the `min`s and `max`es of the pairs side by side
/// do not wait for each other (one chain of 22 dependent `minsd`s before, 4 cycles
/// each) and vectorise; the lanes' box is the pairs' (`min` and `max` are exact, in any
/// order, up to which of a `+0` and a `−0` is kept: [`History::delayed_box`] widens the
/// box by its margin, which makes either the same).
#[derive(Debug, Clone, Copy)]
struct SpanBox {
    lo: [f64; 4],
    hi: [f64; 4],
    /// `Σ 0·v` of the values: 0 while each is finite, a NaN once one is not (a NaN,
    /// which the comparisons below pass over, or an infinity, whose box
    /// [`History::delayed_box`] rules out anyway); unlike a sum of the values, it cannot
    /// overflow.
    nan_probe: [f64; 4],
}

impl Default for SpanBox {
    fn default() -> Self {
        SpanBox {
            lo: [f64::INFINITY; 4],
            hi: [f64::NEG_INFINITY; 4],
            nan_probe: [0.0; 4],
        }
    }
}

impl SpanBox {
    /// Widen the box to the pairs of `xy` (an even count of numbers).
    #[inline(always)]
    fn add(&mut self, xy: &[f64]) {
        let mut quads = xy.chunks_exact(4);
        for q in &mut quads {
            for (k, &v) in q.iter().enumerate() {
                self.widen(k, v);
            }
        }
        for (k, &v) in quads.remainder().iter().enumerate() {
            self.widen(k, v);
        }
    }

    #[inline(always)]
    fn widen(&mut self, k: usize, v: f64) {
        // One `minpd`/`maxpd` a lane (`f64::min` adds the NaN handling).
        self.lo[k] = if v < self.lo[k] { v } else { self.lo[k] };
        self.hi[k] = if v > self.hi[k] { v } else { self.hi[k] };
        self.nan_probe[k] += v * 0.0;
    }

    /// The box `(lo, hi)` of the pairs, `None` if a value was a NaN or an infinity.
    #[inline(always)]
    fn get(&self) -> Option<([f64; 2], [f64; 2])> {
        let p = &self.nan_probe;
        let s = (p[0] + p[1]) + (p[2] + p[3]);
        let min = |a: f64, b: f64| if a < b { a } else { b };
        let max = |a: f64, b: f64| if a > b { a } else { b };
        (!s.is_nan()).then(|| {
            (
                [min(self.lo[0], self.lo[2]), min(self.lo[1], self.lo[3])],
                [max(self.hi[0], self.hi[2]), max(self.hi[1], self.hi[3])],
            )
        })
    }
}

/// The cubic Lagrange stencil of [`History::delayed`]: samples `m .. m+3`
/// back and their weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stencil {
    m: usize,
    w: [f64; 4],
}

impl Stencil {
    /// How many samples back its newest sample lies (`m`).
    #[inline]
    pub fn back(&self) -> usize {
        self.m
    }

    /// For `lag ∈ [0, len − 1]` in a buffer of `len ≥ 4` samples.
    #[inline]
    fn at(lag: f64, len: usize) -> Self {
        // Stencil lags m .. m+3 around `lag`, kept inside the buffer.
        let m = ((lag.floor() as isize) - 1).clamp(0, len as isize - 4) as usize;
        let u = lag - m as f64; // in [0, 3]
                                // Lagrange basis on nodes 0, 1, 2, 3.
        let w0 = -(u - 1.0) * (u - 2.0) * (u - 3.0) / 6.0;
        let w1 = u * (u - 2.0) * (u - 3.0) / 2.0;
        let w2 = -u * (u - 1.0) * (u - 3.0) / 2.0;
        let w3 = u * (u - 1.0) * (u - 2.0) / 6.0;
        Stencil {
            m,
            w: [w0, w1, w2, w3],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 922 Hz sinusoid pushed at 75 µs steps (14.5 samples per period)
    /// read back at a fractional lag: within the cubic interpolation bound
    /// `(2π/n)⁴/24 ×` a few of the amplitude.
    #[test]
    fn delayed_sinusoid_within_cubic_bound() {
        let (f, dt) = (922.0, 75e-6);
        let w = 2.0 * std::f64::consts::PI * f;
        let (mut h, mut line) = (History::new(200), History::new(200));
        let n = 500;
        for k in 0..n {
            let t = k as f64 * dt;
            h.push([(w * t).sin(), (w * t).cos(), 0.0]);
            line.push([t, 1.0 - 2.0 * t, 0.0]);
        }
        let t_now = (n - 1) as f64 * dt;
        let bound = 4.0 * (w * dt).powi(4) / 24.0;
        for lag in [0.0, 0.3, 1.0, 7.25, 40.7, 150.5] {
            let p = h.delayed(lag);
            let t = t_now - lag * dt;
            assert!(
                (p[0] - (w * t).sin()).abs() < bound,
                "lag {lag}: {} vs {}",
                p[0],
                (w * t).sin()
            );
            assert!((p[1] - (w * t).cos()).abs() < bound);
            // Linear functions are reproduced exactly.
            let l = line.delayed(lag);
            assert!((l[0] - t).abs() < 1e-15 && (l[1] - (1.0 - 2.0 * t)).abs() < 1e-15);
        }
        // Beyond the buffer: the oldest sample.
        assert_eq!(line.delayed(1e9)[0], line.delayed(199.0)[0]);
    }

    /// A stencil taken once reads what `delayed` interpolates afresh, to the
    /// bit, while samples keep coming; none is given where the clamps to the
    /// buffer's length would still move it.
    #[test]
    fn stencil_reads_equal_delayed_to_the_bit() {
        let mut h = History::new(64);
        let sample = |k: usize| {
            let t = k as f64 * 1e-4;
            [(700.0 * t).sin(), (300.0 * t).cos(), t * t]
        };
        for k in 0..10 {
            h.push(sample(k));
        }
        assert!(h.stencil(9.5).is_none() && h.stencil(8.2).is_none());
        let lags = [0.0, 0.4, 1.0, 2.7, 6.0, 7.9];
        let stencils: Vec<Stencil> = lags.iter().map(|l| h.stencil(*l).unwrap()).collect();
        for k in 10..200 {
            h.push(sample(k));
            for (lag, s) in lags.iter().zip(&stencils) {
                let (a, b) = (h.read(s), h.delayed(*lag));
                assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "lag {lag} at {k}");
            }
        }
    }

    /// `push_with` leaves the ring as the samples' `push` one at a time does (its
    /// numbers, newest and length), for runs shorter and longer than the ring, across
    /// its end and before it is full, and asks for the samples in order.
    #[test]
    fn push_with_equals_one_push_at_a_time() {
        let sample = |k: usize| [k as f64 * 0.5 - 3.0, -(k as f64) * 0.25, k as f64];
        for cap in [4, 7, 50] {
            for run in [1, 3, 6, 7, 18, 51, 120] {
                let (mut one, mut with) = (History::new(cap), History::new(cap));
                let mut k = 0;
                for _ in 0..12 {
                    for i in k..k + run {
                        one.push(sample(i));
                    }
                    with.push_with(run, || {
                        k += 1;
                        sample(k - 1)
                    });
                    let bits = |h: &History| h.xy.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&one), bits(&with), "cap {cap} run {run} at {k}");
                    assert_eq!((one.head, one.len), (with.head, with.len));
                }
            }
        }
    }

    /// `read_ahead_rows` (at an odd and an even number of rows, in every column) gives
    /// what `read` gives after each of the next `n` pushes, to the bit, for stencils
    /// reaching `n` samples back or more, with and without the samples straddling the
    /// ring's end.
    #[test]
    fn read_ahead_equals_read_after_the_pushes() {
        let sample = |k: usize| {
            let t = k as f64 * 1e-4;
            [(700.0 * t).sin(), (300.0 * t).cos(), t * t]
        };
        let mut checked = 0;
        for n in [5, 6] {
            let mut h = History::new(50);
            let mut k = 0;
            for start in 0..120 {
                while k < start {
                    h.push(sample(k));
                    k += 1;
                }
                for lag in [7.0, 7.5, 20.25, 45.9] {
                    let Some(s) = h.stencil(lag) else { continue };
                    if s.back() < n {
                        continue;
                    }
                    // Each column of the rows' layout: what `read` gives after each push.
                    for j in 0..3 {
                        let mut rows = [[[f64::NAN; 2]; 3]; 7];
                        h.read_ahead_rows(&s, n, &mut rows, j);
                        let mut g = h.clone();
                        for (i, r) in rows[..=n].iter().enumerate() {
                            let want = g.read(&s);
                            assert_eq!(
                                (r[j][0].to_bits(), r[j][1].to_bits()),
                                (want[0].to_bits(), want[1].to_bits()),
                                "lag {lag}, n {n}, column {j}, after {i} pushes"
                            );
                            g.push(sample(1000 + i));
                        }
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 600);
    }
    /// Every read of a stencil now and after each of the next `n` pushes lies in
    /// `delayed_box` (whatever is pushed: the reads take older samples), on a
    /// rough signal whose cubic interpolation overshoots its samples, at lags whose
    /// samples straddle the ring's end, with a margin for the rounding; and the box is
    /// not needlessly wide (the Lebesgue constant 1.25 times the samples' spread, and
    /// the margin). None where the reads would
    /// take samples yet to come, or a sample is not a number.
    #[test]
    fn delayed_reads_stay_in_their_box() {
        // The caller's margin for the rounding (quiet::DELAY_MARGIN_M).
        const MARGIN: f64 = 1e-12;
        let mut rng = crate::rng::Rng::new(11);
        let mut h = History::new(40);
        let mut checked = 0;
        for k in 0..400 {
            // Steps and spikes: the worst case for a cubic's overshoot.
            let v = [
                rng.uniform_open() - 0.5,
                if k % 7 == 0 {
                    3.0
                } else {
                    0.1 * rng.uniform_open()
                },
            ];
            h.push([v[0], v[1], 0.0]);
            for lag in [6.0, 9.5, 17.25, 30.9] {
                let Some(s) = h.stencil(lag) else { continue };
                for n in [0, 3, 6] {
                    let Some((lo, hi)) = h.delayed_box(&s, n, MARGIN) else {
                        assert!(s.back() < n, "lag {lag}, n {n}");
                        continue;
                    };
                    let mut g = h.clone();
                    for i in 0..=n {
                        let r = g.read(&s);
                        for c in 0..2 {
                            assert!(lo[c] <= r[c] && r[c] <= hi[c], "lag {lag}, n {n}, push {i}");
                        }
                        g.push([1e3, -1e3, 0.0]);
                    }
                    // Not needlessly wide: the samples' spread times at most Λ = 1.25
                    // (the stencil's lag lies between its middle nodes).
                    for c in 0..2 {
                        let samples = (s.back() - n..=s.back() + 3).map(|b| h.back(b)[c]);
                        let (a, b) = samples
                            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                                (a.min(v), b.max(v))
                            });
                        assert!(
                            hi[c] - lo[c] <= 1.25 * (b - a) + 2.5 * MARGIN,
                            "lag {lag}, n {n}"
                        );
                        // And it is that box to the bit: the samples' extremes, found
                        // one sample at a time here.
                        let lebesgue: f64 = s.w.iter().map(|w| w.abs()).sum();
                        let reach = lebesgue * (0.5 * (b - a)) + MARGIN;
                        let mid = 0.5 * (a + b);
                        assert_eq!(
                            (lo[c], hi[c]),
                            (mid - reach, mid + reach),
                            "lag {lag}, n {n}"
                        );
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 2000, "{checked}");
        // A stencil reaching fewer than `n` samples back, and a NaN among the samples.
        let s = h.stencil(4.5).unwrap();
        assert!(h.delayed_box(&s, s.back() + 1, 0.0).is_none());
        assert!(h.delayed_box(&s, s.back(), 0.0).is_some());
        h.push([f64::NAN, 0.0, 0.0]);
        let s = h.stencil(1.5).unwrap();
        assert!(h.delayed_box(&s, 0, 0.0).is_none());
        // A NaN in Y, as the newest sample of those a box takes (its last pair) and as
        // the oldest (its first).
        for _ in 0..8 {
            h.push([0.0, 0.0, 0.0]);
        }
        h.push([0.0, f64::NAN, 0.0]);
        let s = h.stencil(5.5).unwrap();
        assert!(h.delayed_box(&s, 0, 0.0).is_some());
        assert!(h.delayed_box(&s, s.back(), 0.0).is_none());
        let s = h.stencil(1.5).unwrap();
        assert!(h.delayed_box(&s, 0, 0.0).is_none());
        // Finite samples whose sums would overflow both ways (±1.7e307 in turn): a finite
        // box, ±Λ·1.7e307 about 0; an infinity among them: none.
        let mut h = History::new(64);
        for k in 0..40 {
            let v = if k % 2 == 0 { 1.7e307 } else { -1.7e307 };
            h.push([v, -v, 0.0]);
        }
        let s = h.stencil(20.5).unwrap();
        let (lo, hi) = h.delayed_box(&s, 10, 0.0).expect("a finite box");
        let reach = s.w.iter().map(|w| w.abs()).sum::<f64>() * 1.7e307;
        assert_eq!((lo, hi), ([-reach; 2], [reach; 2]));
        h.push([f64::INFINITY, 0.0, 0.0]);
        let s = h.stencil(1.5).unwrap();
        assert!(h.delayed_box(&s, 0, 0.0).is_none());
    }
}
