//! A small in-place radix-2 FFT with preallocated twiddles, for the
//! sliding-window spectrum of the vibration (no allocation per window).
//!
//! `X_k = Σ_n x_n e^{−2πi kn/N}`, `N` a power of two: bit-reversal
//! permutation, then `log₂ N` stages of butterflies
//! `(a, b) → (a + w b, a − w b)`, `w = e^{−2πi j/len}` (Cooley–Tukey).
//!
//! Every butterfly is the textbook's, with the same twiddle and the same four
//! products and six sums in the same order, so the result is the textbook
//! transform's to the bit (`tests`); only the order in which independent
//! butterflies run differs: the first three stages on 32 points at a time in
//! registers (four blocks of eight, a block a vector lane), the later stages two at
//! a time (each element loaded and stored once for both), and the stages up to
//! [`BLOCK`] points finished block by block inside the L1 cache.

use std::f64::consts::PI;

/// Plan of a size-`N` transform.
#[derive(Debug, Clone)]
pub struct Fft {
    n: usize,
    /// The twiddles of each stage in butterfly order, real and imaginary parts
    /// apart (so that a stage's butterflies vectorise): for the stage of length
    /// `len` (2, 4, …, N), `e^{−2πi j/len} = e^{−2πi j(N/len)/N}`, `j < len/2` —
    /// the same numbers a stage would read from the table of `e^{−2πi k/N}` at
    /// stride `N/len`, laid out contiguously.
    wr: Vec<f64>,
    wi: Vec<f64>,
    /// The pairs `(i, j)`, `i < j`, of the bit-reversal permutation.
    swaps: Vec<(u32, u32)>,
    /// `rev[i]`: the input index whose value the permutation puts at `i`.
    rev: Vec<u32>,
    /// Whether the CPU has AVX2 ([`Fft::forward`] runs the same arithmetic four
    /// lanes wide; no FMA, so every rounding is the portable code's).
    avx2: bool,
}

impl Fft {
    /// Plan for `n` points (a power of two ≥ 2, below 2³²).
    pub fn new(n: usize) -> Self {
        assert!(
            n.is_power_of_two() && (2..=1 << 31).contains(&n),
            "FFT size must be a power of two"
        );
        let twiddle: Vec<(f64, f64)> = (0..n / 2)
            .map(|k| {
                let a = -2.0 * PI * k as f64 / n as f64;
                (a.cos(), a.sin())
            })
            .collect();
        let (mut wr, mut wi) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let mut len = 2;
        while len <= n {
            let stride = n / len;
            for j in 0..len / 2 {
                let (c, s) = twiddle[j * stride];
                wr.push(c);
                wi.push(s);
            }
            len *= 2;
        }
        let bits = n.trailing_zeros();
        let rev: Vec<u32> = (0..n)
            .map(|i| (i.reverse_bits() >> (usize::BITS - bits)) as u32)
            .collect();
        let swaps = (0..n)
            .filter_map(|i| {
                let j = rev[i] as usize;
                (j > i).then_some((i as u32, j as u32))
            })
            .collect();
        #[cfg(target_arch = "x86_64")]
        let avx2 = std::arch::is_x86_feature_detected!("avx2");
        #[cfg(not(target_arch = "x86_64"))]
        let avx2 = false;
        Fft {
            n,
            wr,
            wi,
            swaps,
            rev,
            avx2,
        }
    }

    /// Transform size.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false (a plan has at least two points).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The bit-reversal permutation: [`Fft::forward_bit_reversed`] wants input
    /// `k = bit_reversal()[i]` at index `i`.
    pub fn bit_reversal(&self) -> &[u32] {
        &self.rev
    }

    /// In-place forward transform of `(re, im)` (both of length `N`).
    pub fn forward(&self, re: &mut [f64], im: &mut [f64]) {
        assert!(re.len() == self.n && im.len() == self.n);
        for &(i, j) in &self.swaps {
            re.swap(i as usize, j as usize);
            im.swap(i as usize, j as usize);
        }
        self.forward_bit_reversed(re, im);
    }

    /// [`Fft::forward`] of an input already laid out in bit-reversed order
    /// (index `i` holding input `bit_reversal()[i]`): a caller that fills the
    /// buffers anyway gathers in that order and saves the permutation's swaps,
    /// which on a transform of 8192 points are half its time (random accesses).
    pub fn forward_bit_reversed(&self, re: &mut [f64], im: &mut [f64]) {
        assert!(re.len() == self.n && im.len() == self.n);
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: the CPU has AVX2 (checked when the plan was made).
            unsafe { self.forward_avx2(re, im) };
            return;
        }
        self.forward_in(re, im);
    }

    /// [`Fft::forward`] of the input `(x, y)` (natural order, real and imaginary
    /// parts) written into `(re, im)`: gathered in bit-reversed order straight into
    /// the first three stages (one pass over the buffers fewer than copying and
    /// calling [`Fft::forward`], the same operations).
    #[inline]
    pub fn forward_from(&self, x: &[f64], y: &[f64], re: &mut [f64], im: &mut [f64]) {
        assert!(re.len() == self.n && im.len() == self.n);
        assert!(x.len() == self.n && y.len() == self.n);
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: the CPU has AVX2 (checked when the plan was made).
            unsafe { self.forward_from_avx2(x, y, re, im) };
            return;
        }
        self.forward_from_in(x, y, re, im);
    }

    /// [`Fft::forward_bit_reversed`] compiled for AVX2: the same operations in the same order
    /// per element (Rust never fuses a multiply and an add), four lanes at a time.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn forward_avx2(&self, re: &mut [f64], im: &mut [f64]) {
        self.forward_in(re, im);
    }

    /// [`Fft::forward_from`] compiled for AVX2 (as [`Fft::forward_avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn forward_from_avx2(&self, x: &[f64], y: &[f64], re: &mut [f64], im: &mut [f64]) {
        self.forward_from_in(x, y, re, im);
    }

    /// The butterfly stages on bit-reversed input ([`Fft::forward_from_in`]'s
    /// order, the input read from the buffers).
    #[inline(always)]
    fn forward_in(&self, re: &mut [f64], im: &mut [f64]) {
        let n = self.n;
        if n < 8 {
            self.stages(2, n, re, im);
            return;
        }
        let w = self.first_twiddles();
        let b = n.min(BLOCK);
        for (r, i) in re.chunks_exact_mut(b).zip(im.chunks_exact_mut(b)) {
            first_three_in_place(&w, r, i);
            self.stages(16, b, r, i);
        }
        self.stages(2 * b, n, re, im);
    }

    /// [`Fft::forward_from`]'s body, block by block of [`BLOCK`] points: each
    /// gathered and put through the first three stages in registers
    /// ([`first_three_32`]), then the stages up to the block's length while it is
    /// in the L1 cache; then the longer stages over the whole. Each stage still
    /// sees its input complete (a stage of length `len ≤ BLOCK` reads only the
    /// `len` points of its own block), so every butterfly is the one the
    /// stage-by-stage order computes.
    #[inline(always)]
    fn forward_from_in(&self, x: &[f64], y: &[f64], re: &mut [f64], im: &mut [f64]) {
        let n = self.n;
        if n < 8 {
            for (i, &k) in self.rev.iter().enumerate() {
                (re[i], im[i]) = (x[k as usize], y[k as usize]);
            }
            self.stages(2, n, re, im);
            return;
        }
        let w = self.first_twiddles();
        let b = n.min(BLOCK);
        let blocks = re.chunks_exact_mut(b).zip(im.chunks_exact_mut(b));
        for ((r, i), rev) in blocks.zip(self.rev.chunks_exact(b)) {
            first_three_from(&w, (x, y), rev, r, i);
            self.stages(16, b, r, i);
        }
        self.stages(2 * b, n, re, im);
    }

    /// The twiddles of the stages of lengths 2, 4 and 8 (the first seven of the
    /// table: the stage of length `len` starts at `len/2 − 1`).
    #[inline(always)]
    fn first_twiddles(&self) -> ([f64; 7], [f64; 7]) {
        let mut w = ([0.0; 7], [0.0; 7]);
        w.0.copy_from_slice(&self.wr[..7]);
        w.1.copy_from_slice(&self.wi[..7]);
        w
    }

    /// The stages of lengths `from, 2 from, …, to` on each block of `to` points of
    /// `(re, im)`, their shorter stages done: two at a time where two are left
    /// ([`two_stages`]: each element loaded and stored once for both), the last
    /// one alone if their count is odd.
    #[inline(always)]
    fn stages(&self, from: usize, to: usize, re: &mut [f64], im: &mut [f64]) {
        let mut len = from;
        while len <= to {
            let half = len / 2;
            // The stage of length `len` has its twiddles from `len/2 − 1` on.
            let off = half - 1;
            let (wr, wi) = (&self.wr[off..off + half], &self.wi[off..off + half]);
            if 2 * len <= to && half >= 4 {
                let w2 = (
                    &self.wr[off + half..off + 3 * half],
                    &self.wi[off + half..off + 3 * half],
                );
                let blocks = re
                    .chunks_exact_mut(2 * len)
                    .zip(im.chunks_exact_mut(2 * len));
                // The quarter's length a constant where the monitor's transform (8192
                // points, blocks of 2048) meets it: the four quarters' and three
                // twiddle rows' addresses are then one register each plus constant
                // offsets (a variable one spills them to the stack).
                for (r, i) in blocks {
                    match half {
                        8 => two_stages(r, i, (wr, wi), w2, 8),
                        32 => two_stages(r, i, (wr, wi), w2, 32),
                        128 => two_stages(r, i, (wr, wi), w2, 128),
                        512 => two_stages(r, i, (wr, wi), w2, 512),
                        2048 => two_stages(r, i, (wr, wi), w2, 2048),
                        h => two_stages(r, i, (wr, wi), w2, h),
                    }
                }
                len *= 4;
            } else {
                for (r, i) in re.chunks_exact_mut(len).zip(im.chunks_exact_mut(len)) {
                    let (ar, br) = r.split_at_mut(half);
                    let (ai, bi) = i.split_at_mut(half);
                    butterflies(ar, br, ai, bi, wr, wi);
                }
                len *= 2;
            }
        }
    }
}

/// Points of the blocks whose stages [`Fft::forward_from_in`] finishes one block
/// at a time: 2048 points are 32 kB of real and imaginary parts, inside the L1
/// data cache (48 kB here), where a stage over all of an 8192-point transform
/// (128 kB) streams from L2 each time.
const BLOCK: usize = 2048;

/// The first three stages of `(r, i)` (bit-reversed, a multiple of 8 points),
/// point `p` read from `(x, y)` at `at[p]`: 32 points at a time through
/// [`first_three_32`], or 8 ([`first_three`]) on a transform of 8 or 16. (Indices,
/// not a closure: a closure is not inlined into the AVX2 copy.)
#[inline(always)]
fn first_three_from(
    w: &([f64; 7], [f64; 7]),
    (x, y): (&[f64], &[f64]),
    at: &[u32],
    r: &mut [f64],
    i: &mut [f64],
) {
    let at = &at[..r.len()];
    if r.len().is_multiple_of(32) {
        for (c, (r, i)) in r
            .chunks_exact_mut(32)
            .zip(i.chunks_exact_mut(32))
            .enumerate()
        {
            // `q[e]`: point `e` of each of the four blocks of eight.
            let mut q = [([0.0; 4], [0.0; 4]); 8];
            for l in 0..4 {
                for (e, q) in q.iter_mut().enumerate() {
                    let k = at[32 * c + 8 * l + e] as usize;
                    (q.0[l], q.1[l]) = (x[k], y[k]);
                }
            }
            first_three_32(w, &mut q);
            for (e, q) in q.iter().enumerate() {
                for l in 0..4 {
                    (r[8 * l + e], i[8 * l + e]) = (q.0[l], q.1[l]);
                }
            }
        }
    } else {
        for (c, (r, i)) in r.chunks_exact_mut(8).zip(i.chunks_exact_mut(8)).enumerate() {
            let (mut br, mut bi) = ([0.0; 8], [0.0; 8]);
            for e in 0..8 {
                let k = at[8 * c + e] as usize;
                (br[e], bi[e]) = (x[k], y[k]);
            }
            first_three(w, &mut br, &mut bi);
            r.copy_from_slice(&br);
            i.copy_from_slice(&bi);
        }
    }
}

/// [`first_three_from`] on the buffers' own (bit-reversed) points.
#[inline(always)]
fn first_three_in_place(w: &([f64; 7], [f64; 7]), r: &mut [f64], i: &mut [f64]) {
    let c = if r.len().is_multiple_of(32) { 32 } else { 8 };
    for (r, i) in r.chunks_exact_mut(c).zip(i.chunks_exact_mut(c)) {
        let (mut br, mut bi) = ([0.0; 32], [0.0; 32]);
        br[..c].copy_from_slice(r);
        bi[..c].copy_from_slice(i);
        first_three_from(w, (&br, &bi), &IN_ORDER, r, i);
    }
}

/// The indices `0..32`, for [`first_three_in_place`]'s copies.
const IN_ORDER: [u32; 32] = {
    let mut a = [0; 32];
    let mut k = 0;
    while k < 32 {
        a[k] = k as u32;
        k += 1;
    }
    a
};

/// One butterfly `(a, b) → (a + w b, a − w b)`, `t = w b` as
/// `(w_r b_r − w_i b_i, w_r b_i + w_i b_r)`: the one formula every stage uses.
#[inline(always)]
fn butterfly(a: (f64, f64), b: (f64, f64), w: (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let tr = w.0 * b.0 - w.1 * b.1;
    let ti = w.0 * b.1 + w.1 * b.0;
    ((a.0 + tr, a.1 + ti), (a.0 - tr, a.1 - ti))
}

/// The stages of lengths 2, 4 and 8 on one block of eight (bit-reversed) points,
/// `w` their twiddles ([`Fft::first_twiddles`]): stage 2 pairs `(e, e+1)` with
/// `w[0]`, stage 4 `(e, e+2)` with `w[1 + e mod 2]`, stage 8 `(e, e+4)` with `w[3 + e]`.
#[inline(always)]
fn first_three(w: &([f64; 7], [f64; 7]), r: &mut [f64; 8], i: &mut [f64; 8]) {
    let mut pair = |a: usize, b: usize, j: usize| {
        let (x, y) = butterfly((r[a], i[a]), (r[b], i[b]), (w.0[j], w.1[j]));
        (r[a], i[a]) = x;
        (r[b], i[b]) = y;
    };
    for e in [0, 2, 4, 6] {
        pair(e, e + 1, 0);
    }
    for e in [0, 1, 4, 5] {
        pair(e, e + 2, 1 + e % 2);
    }
    for e in 0..4 {
        pair(e, e + 4, 3 + e);
    }
}

/// [`first_three`] on four blocks of eight at once, `q[e]` point `e` of each
/// (lane `l` block `l`), so that each butterfly of the three stages is one
/// four-lane [`butterfly4`] with the stage's twiddle in every lane (the
/// operations per point [`first_three`]'s).
#[inline(always)]
fn first_three_32(w: &([f64; 7], [f64; 7]), q: &mut [Quad; 8]) {
    let mut pair = |a: usize, b: usize, j: usize| {
        (q[a], q[b]) = butterfly4(q[a], q[b], ([w.0[j]; 4], [w.1[j]; 4]));
    };
    for e in [0, 2, 4, 6] {
        pair(e, e + 1, 0);
    }
    for e in [0, 1, 4, 5] {
        pair(e, e + 2, 1 + e % 2);
    }
    for e in 0..4 {
        pair(e, e + 4, 3 + e);
    }
}

/// Four lanes of complex numbers, real and imaginary parts apart.
type Quad = ([f64; 4], [f64; 4]);

/// Lanes `j..j + 4` of `(r, i)`.
#[inline(always)]
fn load(r: &[f64], i: &[f64], j: usize) -> Quad {
    let get = |s: &[f64]| <[f64; 4]>::try_from(&s[j..j + 4]).expect("four lanes");
    (get(r), get(i))
}

/// Store `q` into lanes `j..j + 4` of `(r, i)`.
#[inline(always)]
fn store(r: &mut [f64], i: &mut [f64], j: usize, q: Quad) {
    r[j..j + 4].copy_from_slice(&q.0);
    i[j..j + 4].copy_from_slice(&q.1);
}

/// [`butterfly`] in each of four lanes (written so that it compiles to vector
/// instructions, the operations per lane [`butterfly`]'s).
#[inline(always)]
fn butterfly4(a: Quad, b: Quad, w: Quad) -> (Quad, Quad) {
    let (mut x, mut y) = (a, a);
    for l in 0..4 {
        let tr = w.0[l] * b.0[l] - w.1[l] * b.1[l];
        let ti = w.0[l] * b.1[l] + w.1[l] * b.0[l];
        x.0[l] = a.0[l] + tr;
        x.1[l] = a.1[l] + ti;
        y.0[l] = a.0[l] - tr;
        y.1[l] = a.1[l] - ti;
    }
    (x, y)
}

/// Two stages at once on one block of `4h` points (`h`, the first stage's half
/// length, a multiple of 4): quarters `q0..q3`; the first stage pairs `(q0, q1)`
/// and `(q2, q3)` with `w1[j]`, the second `(q0, q2)` with `w2[j]` and `(q1, q3)`
/// with `w2[h + j]` — per element the operations of the two stages done one after
/// the other, each element loaded and stored once for both.
#[inline(always)]
fn two_stages(r: &mut [f64], i: &mut [f64], w1: (&[f64], &[f64]), w2: (&[f64], &[f64]), h: usize) {
    let (r, i) = (&mut r[..4 * h], &mut i[..4 * h]);
    let (w1, w2) = ((&w1.0[..h], &w1.1[..h]), (&w2.0[..2 * h], &w2.1[..2 * h]));
    for j in (0..h).step_by(4) {
        let w1 = load(w1.0, w1.1, j);
        let (a0, a1) = butterfly4(load(r, i, j), load(r, i, h + j), w1);
        let (a2, a3) = butterfly4(load(r, i, 2 * h + j), load(r, i, 3 * h + j), w1);
        let (b0, b2) = butterfly4(a0, a2, load(w2.0, w2.1, j));
        let (b1, b3) = butterfly4(a1, a3, load(w2.0, w2.1, h + j));
        store(r, i, j, b0);
        store(r, i, h + j, b1);
        store(r, i, 2 * h + j, b2);
        store(r, i, 3 * h + j, b3);
    }
}

/// `(a, b) → (a + w b, a − w b)` over one block of a stage (all slices of one length).
#[inline(always)]
fn butterflies(
    ar: &mut [f64],
    br: &mut [f64],
    ai: &mut [f64],
    bi: &mut [f64],
    wr: &[f64],
    wi: &[f64],
) {
    let h = ar.len();
    let (br, ai, bi, wr, wi) = (&mut br[..h], &mut ai[..h], &mut bi[..h], &wr[..h], &wi[..h]);
    for j in 0..h {
        let (xr, xi) = (br[j], bi[j]);
        let tr = wr[j] * xr - wi[j] * xi;
        let ti = wr[j] * xi + wi[j] * xr;
        br[j] = ar[j] - tr;
        bi[j] = ai[j] - ti;
        ar[j] += tr;
        ai[j] += ti;
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// Against the DFT sum written out directly, on a random-ish signal.
    #[test]
    fn matches_direct_dft() {
        let n = 64;
        let x: Vec<f64> = (0..n)
            .map(|k| ((k * 37 % 11) as f64 - 5.0) * 0.3 + (k as f64 * 0.7).sin())
            .collect();
        let (mut re, mut im) = (x.clone(), vec![0.0; n]);
        Fft::new(n).forward(&mut re, &mut im);
        for k in 0..n {
            let (mut sr, mut si) = (0.0, 0.0);
            for (j, v) in x.iter().enumerate() {
                let a = -2.0 * PI * (k * j) as f64 / n as f64;
                sr += v * a.cos();
                si += v * a.sin();
            }
            assert!(
                (re[k] - sr).abs() < 1e-10 && (im[k] - si).abs() < 1e-10,
                "bin {k}"
            );
        }
    }

    /// A cosine on bin 5 puts N/2 in bins 5 and N−5 and nothing elsewhere.
    #[test]
    fn pure_tone_lands_in_its_bin() {
        let n = 256;
        let mut re: Vec<f64> = (0..n)
            .map(|k| (2.0 * PI * 5.0 * k as f64 / n as f64).cos())
            .collect();
        let mut im = vec![0.0; n];
        Fft::new(n).forward(&mut re, &mut im);
        for k in 0..n {
            let mag = (re[k] * re[k] + im[k] * im[k]).sqrt();
            let expect = if k == 5 || k == n - 5 {
                n as f64 / 2.0
            } else {
                0.0
            };
            assert!((mag - expect).abs() < 1e-9, "bin {k}: {mag}");
        }
    }

    /// The AVX2 copy computes the portable transform to the bit.
    #[test]
    fn avx2_transform_equals_the_portable_one_to_the_bit() {
        let n = 1 << 13;
        let x: Vec<f64> = (0..n)
            .map(|k| (k as f64 * 0.37).sin() + ((k * 7919) % 13) as f64)
            .collect();
        let y: Vec<f64> = (0..n).map(|k| (k as f64 * 1.1).cos() * 1e-6).collect();
        let fft = Fft::new(n);
        let (mut r1, mut i1) = (x.clone(), y.clone());
        fft.forward(&mut r1, &mut i1);
        // Gathered in bit-reversed order, through the portable stages.
        let rev = fft.bit_reversal();
        let mut r2: Vec<f64> = rev.iter().map(|&k| x[k as usize]).collect();
        let mut i2: Vec<f64> = rev.iter().map(|&k| y[k as usize]).collect();
        fft.forward_in(&mut r2, &mut i2);
        assert!(r1.iter().zip(&r2).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert!(i1.iter().zip(&i2).all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    /// The textbook iterative radix-2 transform (bit-reversed copy, then for each
    /// stage of length `len` and each block, butterflies `j < len/2` with the
    /// table's `e^{−2πi j(N/len)/N}`), written plainly: the reference the plan's
    /// reordered stages must meet to the bit (and the monitor's tests' transform).
    pub(in crate::cutting) fn textbook(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = x.len();
        let bits = n.trailing_zeros();
        let (mut re, mut im) = (vec![0.0; n], vec![0.0; n]);
        for k in 0..n {
            let r = if bits == 0 {
                0
            } else {
                k.reverse_bits() >> (usize::BITS - bits)
            };
            re[r] = x[k];
            im[r] = y[k];
        }
        let mut len = 2;
        while len <= n {
            for start in (0..n).step_by(len) {
                for j in 0..len / 2 {
                    let a = -2.0 * PI * (j * (n / len)) as f64 / n as f64;
                    let (wr, wi) = (a.cos(), a.sin());
                    let (p, q) = (start + j, start + j + len / 2);
                    let tr = wr * re[q] - wi * im[q];
                    let ti = wr * im[q] + wi * re[q];
                    re[q] = re[p] - tr;
                    im[q] = im[p] - ti;
                    re[p] += tr;
                    im[p] += ti;
                }
            }
            len *= 2;
        }
        (re, im)
    }

    /// Every entry point ([`Fft::forward`], [`Fft::forward_bit_reversed`],
    /// [`Fft::forward_from`], AVX2 or portable) equals [`textbook`] to the bit, for
    /// every size from 2 to 2^14 (the first-three-stage pass, the paired stages and
    /// a lone last stage all met).
    #[test]
    fn every_entry_point_equals_the_textbook_transform_to_the_bit() {
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(p, q)| p.to_bits() == q.to_bits());
        for bits in 1..=14 {
            let n = 1usize << bits;
            let x: Vec<f64> = (0..n)
                .map(|k| ((k * 7919 + 13) % 101) as f64 * 0.013 - (k as f64 * 0.31).sin())
                .collect();
            let y: Vec<f64> = (0..n).map(|k| (k as f64 * 1.7).cos() * 3e-6).collect();
            let (er, ei) = textbook(&x, &y);
            let fft = Fft::new(n);
            let (mut r, mut i) = (x.clone(), y.clone());
            fft.forward(&mut r, &mut i);
            assert!(same(&r, &er) && same(&i, &ei), "forward, n = {n}");
            let rev = fft.bit_reversal();
            let mut r: Vec<f64> = rev.iter().map(|&k| x[k as usize]).collect();
            let mut i: Vec<f64> = rev.iter().map(|&k| y[k as usize]).collect();
            let (mut r2, mut i2) = (r.clone(), i.clone());
            fft.forward_bit_reversed(&mut r, &mut i);
            assert!(same(&r, &er) && same(&i, &ei), "bit-reversed, n = {n}");
            fft.forward_in(&mut r2, &mut i2);
            assert!(same(&r2, &er) && same(&i2, &ei), "portable, n = {n}");
            let (mut r, mut i) = (vec![0.0; n], vec![0.0; n]);
            fft.forward_from(&x, &y, &mut r, &mut i);
            assert!(same(&r, &er) && same(&i, &ei), "from, n = {n}");
            let (mut r, mut i) = (vec![0.0; n], vec![0.0; n]);
            fft.forward_from_in(&x, &y, &mut r, &mut i);
            assert!(same(&r, &er) && same(&i, &ei), "from portable, n = {n}");
        }
    }
}
