//! The per-line table a process engineer reads: for every source line the
//! cutting process ran on, the chip, force, power and removal figures
//! accumulated at the sub-step rate (the job's `lines.csv`).
//!
//! # What is accumulated
//! Per servo tick on line `ℓ` (period `Ts`), from the `n` sub-step force
//! evaluations of the tick:
//! - `time_s += Ts`; `cutting_time_s += Ts` when a tooth cut;
//! - chip thickness: the largest `h` of any cutting tooth, and the sum and
//!   count of `h` over the cutting teeth (mean = sum / count);
//! - peak `|F|` per axis of the tooth forces summed over the teeth;
//! - spindle torque `M = Σ_j F_T,j R` (the tangential force of eq. 12 at the
//!   periphery, radius `R`), tick mean `M̄`; the cutting power is
//!   `P = M̄ ω = Σ F_T v_c` (`ω = 2π|rpm|/60`, `v_c = R ω`): peak over the
//!   ticks and the energy `Σ P Ts`;
//! - feed per tooth `f_z = |v_ref| / (N |rpm|/60)` (the commanded feed over
//!   the tooth-passing frequency), averaged over the cutting ticks;
//! - removed volume: what the height map lost during the line's ticks.
//!
//! The chatter column comes from the detector's windows ([`super::monitor`],
//! [`LineWindow`]): the largest non-harmonic RMS of a window centred on the line
//! and whether a window there was flagged. A line with no window centred on it
//! (shorter than the windows' spacing, half a window) takes the windows that span
//! it; a line that no window spans was not looked at, and its chatter is not
//! judged ([`LineStats::chatter_judged`]; the report's column shows "-", never a
//! "no" over vibration nobody analysed).

use super::monitor::LineWindow;

/// One line's figures (SI).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LineStats {
    /// Source line.
    pub line: i32,
    /// Time the job spent on the line, s.
    pub time_s: f64,
    /// Time with at least one tooth cutting, s.
    pub cutting_time_s: f64,
    /// Sum of the commanded feed per tooth over the cutting ticks, m (mean = / cutting ticks).
    pub feed_per_tooth_sum_m: f64,
    /// Cutting ticks.
    pub cutting_ticks: u64,
    /// Largest chip thickness of a cutting tooth, m.
    pub max_chip_m: f64,
    /// Sum of the chip thickness over the cutting teeth and sub-steps, m.
    pub chip_sum_m: f64,
    /// Number of (tooth, sub-step) pairs that cut.
    pub chip_count: u64,
    /// Peak |force on the tool| per axis, N.
    pub peak_force_n: [f64; 3],
    /// Peak tick-mean spindle torque, N·m.
    pub peak_torque_nm: f64,
    /// Peak tick-mean cutting power, W.
    pub peak_power_w: f64,
    /// Cutting energy, J.
    pub energy_j: f64,
    /// Material removed, m³.
    pub removed_volume_m3: f64,
    /// Largest non-harmonic RMS vibration of a detector window centred on the line
    /// (of one spanning it, where none is centred on it), m.
    pub chatter_rms_m: f64,
    /// Whether such a window was flagged as chatter.
    pub chatter: bool,
    /// Windows centred on the line.
    pub chatter_windows_centred: u32,
    /// Windows spanning the line but centred elsewhere, with their largest RMS (m)
    /// and whether one was flagged: the verdict while no window is centred on it.
    pub chatter_windows_spanning: u32,
    pub spanning_rms_m: f64,
    pub spanning_chatter: bool,
    /// Time the tool's end edges cut (drilling, plunges), s.
    pub drilling_time_s: f64,
    /// Thrust of the end edges integrated over that time, N·s (mean = / drilling time).
    pub thrust_impulse_ns: f64,
    /// Lowest |spindle speed| while cutting, rpm (the loaded speed, [`super::spindle`]; 0: no cut).
    pub min_rpm: f64,
}

impl LineStats {
    /// Mean chip thickness of the cutting teeth, m (0 if none cut).
    pub fn mean_chip_m(&self) -> f64 {
        if self.chip_count > 0 {
            self.chip_sum_m / self.chip_count as f64
        } else {
            0.0
        }
    }

    /// Whether a detector window looked at the line (one centred on it or spanning it).
    pub fn chatter_judged(&self) -> bool {
        self.chatter_windows_centred + self.chatter_windows_spanning > 0
    }

    /// Mean commanded feed per tooth while cutting, m.
    pub fn feed_per_tooth_m(&self) -> f64 {
        if self.cutting_ticks > 0 {
            self.feed_per_tooth_sum_m / self.cutting_ticks as f64
        } else {
            0.0
        }
    }
}

/// What one tick adds to its line.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TickFigures {
    pub cut: bool,
    pub feed_per_tooth_m: f64,
    pub max_chip_m: f64,
    pub chip_sum_m: f64,
    pub chip_count: u64,
    pub peak_force_n: [f64; 3],
    pub torque_nm: f64,
    pub power_w: f64,
    pub removed_m3: f64,
    /// Whether the end edges cut ([`super::drilling`]), and their thrust, N.
    pub drilling: bool,
    pub thrust_n: f64,
    /// |Spindle speed| of the tick, rpm.
    pub rpm: f64,
}

impl TickFigures {
    /// The end edges' cut over the tick: its thrust, and each of the `teeth`
    /// edges' chip in every one of the `n_sub` sub-steps; `fz_total` the
    /// tick's axial force on the tool with it (N).
    #[inline]
    pub fn add_end_cut(
        &mut self,
        e: &super::drilling::EndCut,
        teeth: u32,
        n_sub: usize,
        fz_total: f64,
    ) {
        self.drilling = true;
        self.thrust_n = e.thrust_n;
        self.max_chip_m = self.max_chip_m.max(e.chip_m);
        let n = teeth as u64 * n_sub as u64;
        self.chip_sum_m += e.chip_m * n as f64;
        self.chip_count += n;
        self.peak_force_n[2] = self.peak_force_n[2].max(fz_total.abs());
    }
}

/// Most distinct lines kept (beyond, the figures go to the last row).
pub const MAX_LINES: usize = 1 << 20;

/// The table, one row per line touched, in order of first appearance.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LineTable {
    rows: Vec<LineStats>,
    /// Row of each line number (`usize::MAX`: none yet); lines < 0 share row lookup by scan.
    index: Vec<usize>,
    last: Option<(i32, usize)>,
}

impl LineTable {
    fn row(&mut self, line: i32) -> usize {
        if let Some((l, r)) = self.last {
            if l == line {
                return r;
            }
        }
        let r = if line >= 0 && (line as usize) < MAX_LINES {
            let i = line as usize;
            if i >= self.index.len() {
                self.index.resize(i + 1, usize::MAX);
            }
            if self.index[i] == usize::MAX {
                self.index[i] = self.rows.len();
                self.rows.push(LineStats {
                    line,
                    ..Default::default()
                });
            }
            self.index[i]
        } else {
            match self.rows.iter().position(|s| s.line == line) {
                Some(r) => r,
                None => {
                    self.rows.push(LineStats {
                        line,
                        ..Default::default()
                    });
                    self.rows.len() - 1
                }
            }
        };
        self.last = Some((line, r));
        r
    }

    /// Add a removal's volume `d` (m³) to `line`'s row: the removal worker's answers,
    /// which come back after their tick ([`super::stock`]'s `behind`).
    #[inline]
    pub fn add_removed(&mut self, line: i32, d: f64) {
        self.add(
            line,
            0.0,
            &TickFigures {
                removed_m3: d,
                ..Default::default()
            },
        );
    }

    /// Add one tick of `ts` seconds on `line`.
    #[inline]
    pub fn add(&mut self, line: i32, ts: f64, f: &TickFigures) {
        let r = self.row(line);
        let s = &mut self.rows[r];
        s.time_s += ts;
        s.removed_volume_m3 += f.removed_m3;
        if !f.cut {
            return;
        }
        s.cutting_time_s += ts;
        s.cutting_ticks += 1;
        s.feed_per_tooth_sum_m += f.feed_per_tooth_m;
        s.max_chip_m = s.max_chip_m.max(f.max_chip_m);
        s.chip_sum_m += f.chip_sum_m;
        s.chip_count += f.chip_count;
        for a in 0..3 {
            s.peak_force_n[a] = s.peak_force_n[a].max(f.peak_force_n[a]);
        }
        s.peak_torque_nm = s.peak_torque_nm.max(f.torque_nm);
        s.peak_power_w = s.peak_power_w.max(f.power_w);
        s.energy_j += f.power_w * ts;
        if s.min_rpm == 0.0 || f.rpm < s.min_rpm {
            s.min_rpm = f.rpm;
        }
        if f.drilling {
            s.drilling_time_s += ts;
            s.thrust_impulse_ns += f.thrust_n * ts;
        }
    }

    /// A detector window's verdict on a line it spans ([`LineWindow`]): windows
    /// centred on the line decide its chatter column; until one does, the windows
    /// that span it.
    pub fn add_window(&mut self, w: &LineWindow) {
        let r = self.row(w.line);
        let s = &mut self.rows[r];
        if w.centred {
            if s.chatter_windows_centred == 0 {
                (s.chatter_rms_m, s.chatter) = (0.0, false);
            }
            s.chatter_windows_centred += 1;
            s.chatter_rms_m = s.chatter_rms_m.max(w.rms_m);
            s.chatter |= w.flagged;
        } else {
            s.chatter_windows_spanning += 1;
            s.spanning_rms_m = s.spanning_rms_m.max(w.rms_m);
            s.spanning_chatter |= w.flagged;
            if s.chatter_windows_centred == 0 {
                (s.chatter_rms_m, s.chatter) = (s.spanning_rms_m, s.spanning_chatter);
            }
        }
    }

    /// The rows, in order of first appearance.
    pub fn rows(&self) -> &[LineStats] {
        &self.rows
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window(line: i32, rms_m: f64, flagged: bool, centred: bool) -> LineWindow {
        LineWindow {
            line,
            rms_m,
            flagged,
            centred,
        }
    }

    #[test]
    fn centred_windows_decide_and_spanning_ones_fill_in() {
        let mut t = LineTable::default();
        for l in [1, 2, 3] {
            t.add(l, 2e-4, &TickFigures::default());
        }
        // Line 1: spanned by a flagged window, then a quiet one is centred on it.
        t.add_window(&window(1, 5e-6, true, false));
        t.add_window(&window(1, 1e-6, false, true));
        // Line 2: only spanned (shorter than the windows' spacing).
        t.add_window(&window(2, 3e-6, true, false));
        t.add_window(&window(2, 2e-6, false, false));
        let r = t.rows();
        assert!(!r[0].chatter && r[0].chatter_rms_m == 1e-6 && r[0].chatter_judged());
        assert!(r[1].chatter && r[1].chatter_rms_m == 3e-6 && r[1].chatter_judged());
        // Line 3: no window looked at it.
        assert!(!r[2].chatter_judged() && !r[2].chatter && r[2].chatter_rms_m == 0.0);
    }

    #[test]
    fn ticks_accumulate_per_line() {
        let mut t = LineTable::default();
        let f = TickFigures {
            cut: true,
            feed_per_tooth_m: 5e-5,
            max_chip_m: 4e-5,
            chip_sum_m: 6e-5,
            chip_count: 2,
            peak_force_n: [10.0, -3.0_f64.abs(), 0.0],
            torque_nm: 0.2,
            power_w: 100.0,
            removed_m3: 1e-9,
            drilling: true,
            thrust_n: 50.0,
            rpm: 9000.0,
        };
        for _ in 0..10 {
            t.add(7, 2e-4, &f);
        }
        t.add(3, 2e-4, &TickFigures::default());
        t.add(7, 2e-4, &TickFigures::default());
        t.add_window(&window(7, 1e-6, true, true));
        let r = t.rows();
        assert_eq!(r.len(), 2);
        assert_eq!((r[0].line, r[1].line), (7, 3));
        assert!((r[0].time_s - 11.0 * 2e-4).abs() < 1e-15);
        assert!((r[0].cutting_time_s - 10.0 * 2e-4).abs() < 1e-15);
        assert!((r[0].energy_j - 100.0 * 10.0 * 2e-4).abs() < 1e-12);
        assert!((r[0].mean_chip_m() - 3e-5).abs() < 1e-18);
        assert!((r[0].feed_per_tooth_m() - 5e-5).abs() < 1e-18);
        assert!(r[0].chatter && !r[1].chatter);
        assert!((r[0].drilling_time_s - 10.0 * 2e-4).abs() < 1e-15);
        assert_eq!((r[0].min_rpm, r[1].min_rpm), (9000.0, 0.0));
        assert!((r[0].thrust_impulse_ns - 50.0 * 10.0 * 2e-4).abs() < 1e-12);
        assert_eq!(r[1].cutting_time_s, 0.0);
    }
}
