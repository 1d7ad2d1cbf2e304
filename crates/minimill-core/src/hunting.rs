//! Servo hunting at standstill, found in a job's recorded signals.
//!
//! An axis whose setpoint holds still between two encoder counts never sees a zero
//! position error: the encoder reads one count on one side or the other. The cascade's
//! velocity integrator therefore always winds, until the motor torque passes the rotor's
//! breakaway friction; the rotor creeps over the count edge, the error changes sign, and
//! the integrator winds back through the whole static band to the breakaway on the other
//! side. The current saw-tooths across the band while the sled does not move
//! (docs/tuning.md, "Hunting at standstill", derives the swing and the period).
//!
//! [`hunts`] finds it over every hold of each axis asked (a run of samples whose setpoint
//! stays still for at least [`Criteria::min_hold_s`]): a current that swings periodically,
//! by far more than its noise, for at least [`Criteria::min_cycles`] cycles, while the
//! encoder reads at most [`Criteria::max_counts`] counts. It is one pass over the recorded
//! setpoints and a few over each long hold, O(n) in the samples: `minimill.hunting` names
//! what it finds in the report's notes. On the six-minute raster pocket's 367 000 samples
//! it takes ≈ 25 ms against numpy's ≈ 54 ms side by side, most of it reading the
//! recording's strided columns from memory (Z holds, and hunts, through the whole job);
//! BENCHMARKS.md, "The servo-hunting analysis in the core".
//!
//! The statistics are numpy's, so the figures are those of the analysis as written in
//! numpy (the test suite keeps that version as its reference): percentiles with linear
//! interpolation between order statistics, medians as the middle element or the mean of
//! the two middle ones, rounding half to even.

/// The detector's thresholds (`minimill.hunting` documents each and passes them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria {
    /// Full cycles a hold must show.
    pub min_cycles: usize,
    /// Counts the encoder may read over the cycles.
    pub max_counts: i64,
    /// Shortest period, recorded samples.
    pub min_period_samples: f64,
    /// Smallest swing worth naming, A.
    pub min_swing_a: f64,
    /// The swing over the current's noise (its standard deviation).
    pub min_swing_over_noise: f64,
    /// Periods of one hold within this fraction of their median: a periodic swing.
    pub period_spread: f64,
    /// The setpoint counts as still when it moves less than this between samples, m.
    pub still_m: f64,
    /// Shortest hold analysed, s.
    pub min_hold_s: f64,
}

/// A row-major `(n, width)` array: sample `i` of column `c` is `data[i * width + c]`.
#[derive(Debug, Clone, Copy)]
pub struct Rows<'a> {
    pub data: &'a [f64],
    pub width: usize,
}

impl Rows<'_> {
    #[inline]
    fn at(&self, i: usize, c: usize) -> f64 {
        self.data[i * self.width + c]
    }

    /// Column `c`'s samples `a..b` into `out` (cleared first).
    fn copy_into(&self, c: usize, a: usize, b: usize, out: &mut Vec<f64>) {
        out.clear();
        out.extend((a..b).map(|i| self.at(i, c)));
    }
}

/// A job's recorded signals: `t` and one row per sample of each array, of equal length.
#[derive(Debug, Clone, Copy)]
pub struct Signals<'a> {
    pub t: &'a [f64],
    pub commanded: Rows<'a>,
    pub current: Rows<'a>,
    pub encoder: Rows<'a>,
    pub actual: Rows<'a>,
}

/// One hold whose current hunts: the axis (column), the samples `start..=end` from the
/// first to the last counted cycle's rising crossing, their instants (s), the typical
/// cycle's current extremes (A), the period (s), the cycles counted, the encoder's span
/// (counts) and the true position's excursion (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hunt {
    pub axis: usize,
    pub start: usize,
    pub end: usize,
    pub start_s: f64,
    pub end_s: f64,
    pub i_min_a: f64,
    pub i_max_a: f64,
    pub period_s: f64,
    pub cycles: usize,
    pub counts: i64,
    pub excursion_m: f64,
}

/// The holds over which the current hunts, of each axis `(column, one encoder count in m)`
/// of `axes`, in that order and in time order per axis.
///
/// A hold is a run of samples `s..=e` whose setpoint changes by at most
/// [`Criteria::still_m`] from each sample to the next, lasting at least
/// [`Criteria::min_hold_s`]. One pass over the setpoints finds every axis's holds (their
/// columns share the cache lines: the recording is read once, not once per axis); then
/// each long hold is analysed from its own samples. A hold whose current is not finite
/// throughout, or whose time, encoder or position is not finite over its cycles, is not
/// analysed.
///
/// Every array holds at least `t.len()` rows and each axis's column is below its `width`
/// (the binding checks both; an index beyond them panics).
pub fn hunts(sig: &Signals<'_>, axes: &[(usize, f64)], c: &Criteria) -> Vec<Hunt> {
    let n = sig.t.len();
    let mut holds: Vec<Vec<(usize, usize)>> = vec![Vec::new(); axes.len()];
    if n >= 2 {
        // Per axis: the first sample of the current run of still intervals.
        let mut from: Vec<Option<usize>> = vec![None; axes.len()];
        for k in 0..n - 1 {
            for (j, &(col, _)) in axes.iter().enumerate() {
                let still =
                    (sig.commanded.at(k + 1, col) - sig.commanded.at(k, col)).abs() <= c.still_m;
                match (still, from[j]) {
                    (true, None) => from[j] = Some(k),
                    (false, Some(s)) => {
                        holds[j].push((s, k));
                        from[j] = None;
                    }
                    _ => {}
                }
            }
        }
        for (j, f) in from.iter().enumerate() {
            if let Some(s) = *f {
                holds[j].push((s, n - 1));
            }
        }
    }
    let mut out = Vec::new();
    let mut scratch = Scratch::default();
    for (&(col, resolution_m), runs) in axes.iter().zip(&holds) {
        for &(s, e) in runs {
            if sig.t[e] - sig.t[s] >= c.min_hold_s {
                let hold = Hold {
                    sig,
                    col,
                    a0: s,
                    b0: e + 1,
                    resolution_m,
                };
                if let Some(h) = hold.hunt(c, &mut scratch) {
                    out.push(h);
                }
            }
        }
    }
    out
}

/// The samples `a0..b0` (exclusive) of column `col` at one setpoint.
struct Hold<'a, 'b> {
    sig: &'b Signals<'a>,
    col: usize,
    a0: usize,
    b0: usize,
    resolution_m: f64,
}

/// Buffers reused from hold to hold (no allocation per hold once they have grown).
#[derive(Default)]
struct Scratch {
    i: Vec<f64>,
    sorted: Vec<f64>,
    up: Vec<usize>,
    periods: Vec<f64>,
    ok: Vec<bool>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    ok_periods: Vec<f64>,
}

impl Hold<'_, '_> {
    /// The hunt of the hold, or None. The cheap tests come first: most holds of a job
    /// are quiet or too short for three cycles.
    fn hunt(&self, c: &Criteria, w: &mut Scratch) -> Option<Hunt> {
        let (sig, a0, b0, resolution_m) = (self.sig, self.a0, self.b0, self.resolution_m);
        let Scratch {
            i,
            sorted,
            up,
            periods,
            ok,
            lo,
            hi,
            ok_periods,
        } = w;
        sig.current.copy_into(self.col, a0, b0, i);
        if !i.iter().all(|v| v.is_finite()) || ptp(i) < c.min_swing_a {
            return None;
        }
        let t = &sig.t[a0..b0];
        // The band the current spans, without the move's tail at the hold's start or a kick.
        sorted.clear();
        sorted.extend_from_slice(i);
        let lo_i = percentile(sorted, 1.0);
        let hi_i = percentile(sorted, 99.0);
        let band = hi_i - lo_i;
        if band < c.min_swing_a {
            return None;
        }
        // Rising crossings of the mean-removed current through +h after last having been
        // below −h (a Schmitt trigger: one-sample spikes inside the band do not count).
        let mean = mean(i);
        let h = 0.25 * band;
        up.clear();
        let mut last = 0i8;
        for (k, &v) in i.iter().enumerate() {
            let x = v - mean;
            let state = if x > h {
                1
            } else if x < -h {
                -1
            } else {
                0
            };
            if state != 0 {
                if state == 1 && last == -1 {
                    up.push(k);
                }
                last = state;
            }
        }
        if up.len() < c.min_cycles.max(1) + 1 {
            return None;
        }
        // The cycles whose period agrees with the time-weighted median: the hold may start
        // with the move's transient (many short crossings), and now and then a slip stops
        // short of the count edge, so that a cycle lasts 1.5–2 periods. The median over the
        // time is the hunt's period: the sorted period at which their running sum first
        // reaches half the total.
        periods.clear();
        periods.extend(up.windows(2).map(|p| t[p[1]] - t[p[0]]));
        sorted.clear();
        sorted.extend_from_slice(periods);
        sorted.sort_unstable_by(f64::total_cmp);
        // numpy's cumsum is sequential: the total is the last running sum.
        let half = 0.5 * sorted.iter().fold(0.0, |s, &p| s + p);
        let mut run = 0.0;
        // (At least one period: `up` holds at least `min_cycles + 1 ≥ 2` crossings.)
        let mut med = *sorted.last()?;
        for &p in sorted.iter() {
            run += p;
            if run >= half {
                med = p;
                break;
            }
        }
        ok.clear();
        ok.extend(
            periods
                .iter()
                .map(|&p| (p - med).abs() <= c.period_spread * med),
        );
        let cycles = ok.iter().filter(|&&o| o).count();
        if cycles < c.min_cycles {
            return None;
        }
        let first = ok.iter().position(|&o| o)?;
        let last_ok = ok.iter().rposition(|&o| o)? + 1;
        let (a, b) = (up[first], up[last_ok]);
        if med < c.min_period_samples * (t[b] - t[a]) / (b - a) as f64 {
            return None;
        }
        // Well above the noise (a swing of 20σ also clears the trigger's ±¼ of it by 3σ).
        if band < c.min_swing_over_noise * noise_std(&i[a..=b], sorted) {
            return None;
        }
        // The encoder's span in counts (numpy's `ptp(rint(x / q))`) and the true position's
        // excursion, in floats (no integer cast to wrap): a time, a count or a position that
        // is not finite is no standstill to report, and the hold is left alone.
        let mut c_lo = f64::INFINITY;
        let mut c_hi = f64::NEG_INFINITY;
        let mut x_lo = f64::INFINITY;
        let mut x_hi = f64::NEG_INFINITY;
        for k in a0 + a..=a0 + b {
            let count = (sig.encoder.at(k, self.col) / resolution_m).round_ties_even();
            let x = sig.actual.at(k, self.col);
            if !(count.is_finite() && x.is_finite() && sig.t[k].is_finite()) {
                return None;
            }
            c_lo = c_lo.min(count);
            c_hi = c_hi.max(count);
            x_lo = x_lo.min(x);
            x_hi = x_hi.max(x);
        }
        let counts = c_hi - c_lo + 1.0;
        if counts > c.max_counts as f64 {
            return None;
        }
        // The typical cycle's extremes: a count change kicks the difference speed, and so the
        // current, for one tick now and then, beyond the band; the median over cycles ignores
        // it. Cycle k runs from crossing k to crossing k + 1.
        lo.clear();
        hi.clear();
        ok_periods.clear();
        for (k, p) in up.windows(2).enumerate() {
            if ok[k] {
                let cyc = &i[p[0]..p[1]];
                hi.push(cyc.iter().copied().fold(f64::NEG_INFINITY, f64::max));
                lo.push(cyc.iter().copied().fold(f64::INFINITY, f64::min));
                ok_periods.push(periods[k]);
            }
        }
        Some(Hunt {
            axis: self.col,
            start: a0 + a,
            end: a0 + b,
            start_s: t[a],
            end_s: t[b],
            i_min_a: median(lo),
            i_max_a: median(hi),
            period_s: median(ok_periods),
            cycles,
            counts: counts as i64,
            excursion_m: x_hi - x_lo,
        })
    }
}

/// Largest minus smallest.
fn ptp(x: &[f64]) -> f64 {
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    hi - lo
}

/// The arithmetic mean (numpy sums pairwise; the difference is in the last bits).
fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// The `q`-th percentile (0–100) with numpy's default linear interpolation: the virtual
/// index `(n − 1)·q/100` between its two order statistics, `a + (b − a)·γ` for `γ < ½`
/// and `b − (b − a)(1 − γ)` above (numpy's `_lerp`, exact at both ends). Reorders `x`.
fn percentile(x: &mut [f64], q: f64) -> f64 {
    let n = x.len();
    let q = q / 100.0;
    // numpy's method 'linear': the virtual index (n − 1)·q.
    let vi = (n - 1) as f64 * q;
    let below = vi.floor();
    let gamma = vi - below;
    let k = (below.max(0.0) as usize).min(n - 1);
    let a = order_statistic(x, k);
    let b = if k + 1 < n {
        // After the selection, the (k + 1)-th is the smallest of those above k.
        x[k + 1..].iter().copied().fold(f64::INFINITY, f64::min)
    } else {
        a
    };
    let d = b - a;
    if gamma >= 0.5 {
        b - d * (1.0 - gamma)
    } else {
        a + d * gamma
    }
}

/// The `k`-th smallest of `x` (0-based), `x` partitioned around it.
fn order_statistic(x: &mut [f64], k: usize) -> f64 {
    *x.select_nth_unstable_by(k, f64::total_cmp).1
}

/// numpy's median: the middle order statistic, or the mean of the two middle ones.
/// Reorders `x`; NaN for an empty slice is never asked for (every caller has ≥ 1 sample).
fn median(x: &mut [f64]) -> f64 {
    let n = x.len();
    let m = order_statistic(x, n / 2);
    if n % 2 == 1 {
        m
    } else {
        let below = x[..n / 2].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (below + m) / 2.0
    }
}

/// The current's noise, its standard deviation: the second difference removes the ramps
/// of the saw-tooth (a white noise of standard deviation σ gives one of √6·σ), the median
/// of its magnitude its corners (1.4826 × the median absolute value of a normal is σ).
fn noise_std(i: &[f64], buf: &mut Vec<f64>) -> f64 {
    if i.len() < 3 {
        return 0.0;
    }
    buf.clear();
    buf.extend(i.windows(3).map(|w| ((w[2] - w[1]) - (w[1] - w[0])).abs()));
    1.4826 * median(buf) / 6f64.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    const CRITERIA: Criteria = Criteria {
        min_cycles: 3,
        max_counts: 3,
        min_period_samples: 20.0,
        min_swing_a: 0.02,
        min_swing_over_noise: 20.0,
        period_spread: 0.3,
        still_m: 1e-12,
        min_hold_s: 1.0,
    };

    #[test]
    fn percentiles_and_medians_are_numpys() {
        // numpy: np.percentile(np.arange(10.0), [1, 99]) = [0.09, 8.91];
        // np.median([3, 1, 2, 4]) = 2.5, np.median([5, 1, 3]) = 3.
        let mut x: Vec<f64> = (0..10).rev().map(f64::from).collect();
        assert!((percentile(&mut x, 1.0) - 0.09).abs() < 1e-12);
        assert!((percentile(&mut x, 99.0) - 8.91).abs() < 1e-12);
        assert_eq!(median(&mut [3.0, 1.0, 2.0, 4.0]), 2.5);
        assert_eq!(median(&mut [5.0, 1.0, 3.0]), 3.0);
    }

    /// A 1 kHz recording of one axis, as columns `[t, commanded, current, encoder, actual]`:
    /// a hold of 8 s at one setpoint whose current is a triangle of `swing` A peak to peak
    /// and `period` s, the encoder on two counts of 0.1 µm.
    fn triangle(swing: f64, period: f64) -> [Vec<f64>; 5] {
        let t: Vec<f64> = (0..8000).map(|k| k as f64 * 1e-3).collect();
        let ph = |tk: f64| (tk / period).fract();
        let tri = |tk: f64| {
            let p = ph(tk);
            if p < 0.5 {
                4.0 * p - 1.0
            } else {
                3.0 - 4.0 * p
            }
        };
        [
            t.clone(),
            vec![0.0; t.len()],
            t.iter().map(|&tk| 0.5 * swing * tri(tk)).collect(),
            t.iter()
                .map(|&tk| if ph(tk) < 0.5 { 0.0 } else { 1e-7 })
                .collect(),
            t.iter().map(|&tk| 1e-8 * tri(tk)).collect(),
        ]
    }

    fn found(cols: &[Vec<f64>; 5], c: &Criteria) -> Vec<Hunt> {
        let rows = |k: usize| Rows {
            data: &cols[k],
            width: 1,
        };
        let sig = Signals {
            t: &cols[0],
            commanded: rows(1),
            current: rows(2),
            encoder: rows(3),
            actual: rows(4),
        };
        hunts(&sig, &[(0, 1e-7)], c)
    }

    #[test]
    fn a_triangle_reads_its_own_swing_and_period() {
        let all = found(&triangle(0.3, 0.4), &CRITERIA);
        assert_eq!(all.len(), 1);
        let h = all[0];
        assert!((h.i_max_a - h.i_min_a - 0.3).abs() < 0.3 * 0.01, "{h:?}");
        assert!((h.period_s - 0.4).abs() < 1.5e-3, "{h:?}");
        assert_eq!(h.counts, 2);
        assert!(h.cycles >= 18, "{h:?}");
        assert!((h.excursion_m - 2e-8).abs() < 1e-10, "{h:?}");
    }

    #[test]
    fn no_hunt_in_a_short_hold_a_moving_setpoint_or_a_small_swing() {
        let cols = triangle(0.3, 0.4);
        let short = Criteria {
            min_hold_s: 9.0,
            ..CRITERIA
        };
        assert!(found(&cols, &short).is_empty());
        let mut moving = cols.clone();
        moving[1] = (0..8000).map(|k| k as f64 * 1e-6).collect();
        assert!(found(&moving, &CRITERIA).is_empty());
        assert!(found(&triangle(0.01, 0.4), &CRITERIA).is_empty());
        // The encoder walking over many counts: the axis moves, it does not hunt.
        let mut walking = cols.clone();
        walking[3] = (0..8000).map(|k| k as f64 * 1e-7).collect();
        assert!(found(&walking, &CRITERIA).is_empty());
    }

    #[test]
    fn a_hold_with_a_non_finite_current_is_left_alone() {
        let mut cols = triangle(0.3, 0.4);
        cols[2][100] = f64::NAN;
        assert!(found(&cols, &CRITERIA).is_empty());
    }
}
