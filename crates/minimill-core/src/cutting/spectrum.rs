//! A small in-place radix-2 FFT with preallocated twiddles, for the
//! sliding-window spectrum of the vibration (no allocation per window).
//!
//! `X_k = Σ_n x_n e^{−2πi kn/N}`, `N` a power of two: bit-reversal
//! permutation, then `log₂ N` stages of butterflies
//! `(a, b) → (a + w b, a − w b)`, `w = e^{−2πi j/len}` (Cooley–Tukey).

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

    /// [`Fft::forward_bit_reversed`] compiled for AVX2: the same operations in the same order
    /// per element (Rust never fuses a multiply and an add), four lanes at a time.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn forward_avx2(&self, re: &mut [f64], im: &mut [f64]) {
        self.forward_in(re, im);
    }

    /// The butterfly stages on bit-reversed input.
    #[inline(always)]
    fn forward_in(&self, re: &mut [f64], im: &mut [f64]) {
        let n = self.n;
        let mut len = 2;
        let mut off = 0;
        while len <= n {
            let half = len / 2;
            let (wr, wi) = (&self.wr[off..off + half], &self.wi[off..off + half]);
            off += half;
            for (re, im) in re.chunks_exact_mut(len).zip(im.chunks_exact_mut(len)) {
                let (ar, br) = re.split_at_mut(half);
                let (ai, bi) = im.split_at_mut(half);
                butterflies(ar, br, ai, bi, wr, wi);
            }
            len *= 2;
        }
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
mod tests {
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
}
