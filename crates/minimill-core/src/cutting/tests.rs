//! Tests of the whole cutting process against closed forms: Altintas'
//! mean slotting forces, and the exact stability boundary of the
//! regenerative delay equation (Tlusty) for a four-tooth slot.

use super::*;
use crate::params::{ComplianceModel, ComplianceParams};
use std::f64::consts::PI;

const SERVO: f64 = 5000.0;

fn rigid() -> ComplianceParams {
    ComplianceParams {
        model: ComplianceModel::None,
        stiffness_n_per_m: 0.0,
        damping_n_s_per_m: 0.0,
        mass_kg: 0.0,
    }
}

fn params(teeth: i64, material: Material, substeps: u32) -> CuttingParams {
    CuttingParams {
        tool: Tool::new(6e-3, teeth, 0.02).unwrap(),
        material,
        stock: StockParams {
            min_m: [0.0, -0.01, 0.0],
            max_m: [0.06, 0.01, 0.01],
            cell_m: 5e-5,
        },
        substeps_per_tooth: substeps,
        strength: crate::params::fixtures::carbide_strength(),
        axial_force: false,
        min_chip_m: 0.0,
        // The default machine's level (cutting.chatter_level_of_feed), so the
        // lobe-agreement tests hold the detector users get.
        monitor: crate::params::fixtures::monitor(0.125),
        drilling: None,
        spindle: None,
    }
}

/// The default machine's aluminium (shear and edge terms, axial force on) with its
/// 1 µm minimum chip, on the two-flute tool of [`params`].
/// A tick of `c` with the sleds exactly on the reference (position `p`, velocity `v`):
/// the tests' tool feeds as commanded, so the reference arguments repeat the sled's.
fn tick_on_path(
    c: &mut CuttingProcess,
    t: f64,
    line: i32,
    rpm: f64,
    p: &[f64; 3],
    v: &[f64; 3],
) -> [f64; 3] {
    c.tick(t, line, rpm, p, v, p, v)
}

fn aluminium_job() -> CuttingParams {
    let aluminium = Material {
        kt_n_per_m2: 767e6,
        kr_n_per_m2: 168.8e6,
        ka_n_per_m2: 222e6,
        edge_kte_n_per_m: 27.7e3,
        edge_kre_n_per_m: 26.6e3,
        edge_kae_n_per_m: 700.0,
        process_damping_n_per_m: 0.0,
    };
    let mut p = params(2, aluminium, 40);
    p.axial_force = true;
    p.min_chip_m = 1e-6;
    p
}

/// The removal behind the tick on a worker that takes each batch 0.3 ms late (so many
/// removals pend while the teeth probe the map), or inline.
fn removal_behind_late(c: &mut CuttingProcess, behind: bool) {
    if behind {
        assert!(c
            .stock
            .set_behind_late(std::time::Duration::from_micros(300)));
    } else {
        assert!(!c.set_removal_thread(false));
    }
}

fn shear_only(kt: f64, kr: f64) -> Material {
    Material {
        kt_n_per_m2: kt,
        kr_n_per_m2: kr,
        ka_n_per_m2: 0.0,
        edge_kte_n_per_m: 0.0,
        edge_kre_n_per_m: 0.0,
        edge_kae_n_per_m: 0.0,
        process_damping_n_per_m: 0.0,
    }
}

/// Drive the tool along +X at `v` through the block's centre line (a slot
/// of depth `b`), sleds prescribed (no servo). Returns (t, x, force) per tick.
fn slot_run(
    p: &CuttingParams,
    comp: [&ComplianceParams; 3],
    rpm: f64,
    v: f64,
    b: f64,
    secs: f64,
) -> (CuttingProcess, Vec<(f64, f64, [f64; 3])>) {
    let n = (secs * SERVO) as usize;
    let x0 = -0.004;
    let z = 0.01 - b;
    let mut c = CuttingProcess::new(p, comp, SERVO, &vec![rpm; n], [x0, 0.0, z]).unwrap();
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 / SERVO;
        let x = x0 + v * t;
        let f = tick_on_path(&mut c, t, 7, rpm, &[x, 0.0, z], &[v, 0.0, 0.0]);
        out.push((t, x, f));
    }
    (c, out)
}

/// Mean force over ticks whose tool centre lies in [x_a, x_a + an integer
/// number of revolutions of travel).
fn mean_force(run: &[(f64, f64, [f64; 3])], x_a: f64, ticks: usize) -> [f64; 3] {
    let start = run.iter().position(|r| r.1 >= x_a).unwrap();
    let mut m = [0.0; 3];
    for r in &run[start..start + ticks] {
        for (mi, fi) in m.iter_mut().zip(&r.2) {
            *mi += fi / ticks as f64;
        }
    }
    m
}

/// Altintas (Manufacturing Automation, eq. 2.30): over a revolution of a
/// full-immersion slot (φ_st = 0, φ_ex = π) fed along +X,
/// F̄x = −N b f_z K_R / 4 − N b K_Re / π, F̄y = N b f_z K_T / 4 + N b K_Te / π.
#[test]
fn mean_slot_force_matches_altintas() {
    let (kt, kr) = (796e6, 168e6);
    let (rpm, fz, b) = (6000.0, 5e-5, 1e-3);
    for teeth in [2i64, 3] {
        let p = params(teeth, shear_only(kt, kr), 200);
        let n = teeth as f64;
        let v = fz * n * rpm / 60.0;
        let rigid = rigid();
        let (_, run) = slot_run(&p, [&rigid; 3], rpm, v, b, 1.2);
        // 6000 rpm = 100 rev/s: 10 revolutions are 500 ticks.
        let m = mean_force(&run, 0.004, 500);
        let fx = -n * b * fz * kr / 4.0;
        let fy = n * b * fz * kt / 4.0;
        assert!(
            (m[0] - fx).abs() < 1e-3 * fx.abs(),
            "N={teeth}: Fx {} vs {fx}",
            m[0]
        );
        assert!(
            (m[1] - fy).abs() < 1e-3 * fy.abs(),
            "N={teeth}: Fy {} vs {fy}",
            m[1]
        );
        assert_eq!(m[2], 0.0);
    }
}

#[test]
fn mean_slot_edge_force_matches_altintas() {
    let (kte, kre) = (27.7e3, 29.2e3);
    let mat = Material {
        edge_kte_n_per_m: kte,
        edge_kre_n_per_m: kre,
        ..shear_only(796e6, 168e6)
    };
    let (rpm, fz, b, teeth) = (6000.0, 5e-5, 1e-3, 2i64);
    let substeps = 400;
    let p = params(teeth, mat, substeps);
    let n = teeth as f64;
    let v = fz * n * rpm / 60.0;
    let rigid = rigid();
    let (_, run) = slot_run(&p, [&rigid; 3], rpm, v, b, 1.2);
    let m = mean_force(&run, 0.004, 500);
    let fx = -n * b * fz * 168e6 / 4.0 - n * b * kre / PI;
    let fy = n * b * fz * 796e6 / 4.0 + n * b * kte / PI;
    // The edge force jumps by K_e b at entry and exit; sampling each jump at
    // sub-step resolution shifts the mean by at most K_e b/(N·substeps)·N/1
    // per jump and tooth period.
    let tol = 2.0 * (kte + kre) * b / substeps as f64 + 1e-3 * fy.abs();
    assert!((m[0] - fx).abs() < tol, "Fx {} vs {fx} (tol {tol})", m[0]);
    assert!((m[1] - fy).abs() < tol, "Fy {} vs {fy} (tol {tol})", m[1]);
}

/// Four teeth in a slot: two cut at a time and Σ sin φ (K_T cos φ + K_R sin φ)
/// = K_R, so with a flexible mode in X only the regenerative dynamics is the
/// autonomous delay equation `m q̈ + c q̇ + k q = −b K_R (f_z + q − q(t − T))`,
/// whose characteristic equation `m s² + c s + k + b K_R (1 − e^{−sT}) = 0`
/// has, on the imaginary axis (Tlusty), `b_lim = −1/(2 K_R Re G(iω))` and
/// `cos ωT = 1 − 2 Re²G/|G|²`, `sin ωT = −2 Re G Im G/|G|²`, G = 1/(k − mω² + icω).
/// At the ω that minimises b_lim no crossing at that T has a smaller depth,
/// so 0.8 b_lim is stable (vibration decays) and 1.25 b_lim unstable (grows).
#[test]
fn regenerative_slot_follows_tlusty_boundary() {
    let (m, fn_hz, zeta) = (0.03993, 922.0, 0.011);
    let wn = 2.0 * PI * fn_hz;
    let (k, c) = (m * wn * wn, 2.0 * zeta * m * wn);
    let (kt, kr) = (6e8, 2e8);
    let g = |w: f64| {
        let (re, im) = (k - m * w * w, c * w);
        let d = re * re + im * im;
        (re / d, -im / d)
    };
    // ω minimising −Re G (fine scan above ω_n).
    let mut w_best = wn;
    let mut re_best = 0.0;
    for i in 0..200_000 {
        let w = wn * (1.0 + i as f64 * 1e-6);
        let (re, _) = g(w);
        if re < re_best {
            re_best = re;
            w_best = w;
        }
    }
    let (re, im) = g(w_best);
    let mag2 = re * re + im * im;
    let b_lim = -1.0 / (2.0 * kr * re);
    let ang = (-2.0 * re * im / mag2)
        .atan2(1.0 - 2.0 * re * re / mag2)
        .rem_euclid(2.0 * PI);
    let tau = (ang + 2.0 * PI * 2.0) / w_best; // third lobe
    let teeth = 4;
    let rpm = 60.0 / (teeth as f64 * tau);
    let fz = 1e-4;
    let v = fz * teeth as f64 * rpm / 60.0;
    let modal = ComplianceParams {
        model: ComplianceModel::Modal,
        stiffness_n_per_m: k,
        damping_n_s_per_m: c,
        mass_kg: m,
    };
    let rigid = rigid();
    let mut p = params(teeth, shear_only(kt, kr), 60);
    p.stock.max_m[0] = 0.2;
    let growth = |b: f64| {
        let secs = 1.0;
        let n = (secs * SERVO) as usize;
        let (x0, z) = (-0.004, 0.01 - b);
        let mut cp = CuttingProcess::new(
            &p,
            [&modal, &rigid, &rigid],
            SERVO,
            &vec![rpm; n],
            [x0, 0.0, z],
        )
        .unwrap();
        let mut q = Vec::with_capacity(n);
        for i in 0..n {
            let t = i as f64 / SERVO;
            let x = x0 + v * t;
            tick_on_path(&mut cp, t, 3, rpm, &[x, 0.0, z], &[v, 0.0, 0.0]);
            q.push((x, cp.deflection()[0]));
        }
        // Full slot from x = R; the static deflection is −b K_R f_z / k.
        let q_static = -b * kr * fz / k;
        let start = q.iter().position(|s| s.0 > 0.0035).unwrap();
        let env = |a: usize| {
            q[a..a + 250]
                .iter()
                .map(|s| (s.1 - q_static).abs())
                .fold(0.0, f64::max)
        };
        let early = env(start + 250);
        let late = env(start + 1750);
        (late / early, late, cp.summary().chatter)
    };
    let (stable, _, ch_stable) = growth(0.8 * b_lim);
    let (unstable, amp, ch_unstable) = growth(1.25 * b_lim);
    // Stable: the entry transient dies out. Unstable: the vibration does not
    // decay and has grown to the order of the feed per tooth, where the
    // teeth start leaving the cut (h clipped at 0 bounds the growth).
    assert!(stable < 0.5, "0.8 b_lim: envelope ratio {stable}");
    assert!(
        unstable > 0.8 && amp > 0.1 * fz,
        "1.25 b_lim: envelope ratio {unstable}, amplitude {amp}"
    );
    assert!(!ch_stable.detected, "{ch_stable:?}");
    assert!(ch_unstable.detected, "{ch_unstable:?}");
    // The chatter frequency is the crossing frequency ω/2π (within a bin).
    let f = ch_unstable.dominant_frequency_hz.unwrap();
    assert!(
        (f - w_best / (2.0 * PI)).abs() < 2.0 * SERVO / 512.0,
        "dominant {f} vs {}",
        w_best / (2.0 * PI)
    );
}

#[test]
fn stopped_spindle_in_the_stock_is_a_crash_fault() {
    let p = params(2, shear_only(796e6, 168e6), 40);
    let rigid = rigid();
    let (c, run) = slot_run(&p, [&rigid; 3], 0.0, 0.01, 1e-3, 0.8);
    let s = c.summary();
    assert_eq!(s.faults.len(), 1, "{:?}", s.faults);
    let f = &s.faults[0];
    assert_eq!(f.kind, "spindle_off_in_cut");
    assert_eq!(f.line, 7);
    // The tool's disk reaches the block (x = 0) when its centre is at −R;
    // the removal lags by LAG_CELLS cells and takes the first cell once its
    // centre (half a cell in) is covered: within a cell of travel of that.
    let c = 5e-5;
    let expect = (0.004 - 0.003 + engagement::LAG_CELLS * c + 0.5 * c) / 0.01;
    assert!(
        (f.time_s - expect).abs() < c / 0.01,
        "{} vs {expect}",
        f.time_s
    );
    assert!(run.iter().all(|r| r.2 == [0.0; 3]));
    assert!(s.peak_force_n.iter().all(|v| v.is_finite()));
}

#[test]
fn bad_cutting_keys_are_named() {
    let mut p = params(2, shear_only(796e6, 168e6), 40);
    p.substeps_per_tooth = 0;
    assert!(p
        .validate()
        .unwrap_err()
        .to_string()
        .starts_with("cutting.substeps_per_tooth"));
    let mut p = params(2, shear_only(796e6, 168e6), 40);
    p.material.kr_n_per_m2 = f64::NAN;
    assert!(p
        .validate()
        .unwrap_err()
        .to_string()
        .starts_with("material.kr_n_per_m2: must be finite"));
    let p = params(2, shear_only(796e6, 168e6), 40);
    let r = rigid();
    let e = CuttingProcess::new(&p, [&r; 3], SERVO, &[1000.0, f64::NAN], [0.0; 3]).unwrap_err();
    assert!(e.to_string().starts_with("spindle_rpm: sample 1"), "{e}");
}

/// Altintas' mean force (his eq. 2.30, shear terms) between φ_st and φ_ex.
fn altintas(n: f64, b: f64, fz: f64, kt: f64, kr: f64, st: f64, ex: f64) -> [f64; 2] {
    let fx = |p: f64| {
        n * b * fz / (8.0 * PI) * (kt * (2.0 * p).cos() - kr * (2.0 * p - (2.0 * p).sin()))
    };
    let fy = |p: f64| {
        n * b * fz / (8.0 * PI) * (kt * (2.0 * p - (2.0 * p).sin()) + kr * (2.0 * p).cos())
    };
    [fx(ex) - fx(st), fy(ex) - fy(st)]
}

/// Side milling a quarter of the diameter on either face of the block:
/// up milling engages φ ∈ [0, arccos(1 − 2a_e/D)], down milling
/// [π − arccos(1 − 2a_e/D), π]; the mean forces follow.
#[test]
fn mean_side_milling_force_matches_altintas() {
    let (kt, kr) = (796e6, 168e6);
    let (rpm, fz, b, teeth) = (6000.0, 5e-5, 1e-3, 2i64);
    let p = params(teeth, shear_only(kt, kr), 200);
    let v = fz * 2.0 * rpm / 60.0;
    let rigid = rigid();
    let (r, a_e): (f64, f64) = (3e-3, 1.5e-3);
    let ang = (1.0 - 2.0 * a_e / (2.0 * r)).acos();
    for (yc, st, ex) in [(-0.01 - r + a_e, 0.0, ang), (0.01 + r - a_e, PI - ang, PI)] {
        let n = (1.2 * SERVO) as usize;
        let (x0, z) = (-0.004, 0.01 - b);
        let mut c =
            CuttingProcess::new(&p, [&rigid; 3], SERVO, &vec![rpm; n], [x0, yc, z]).unwrap();
        let mut run = Vec::with_capacity(n);
        for k in 0..n {
            let t = k as f64 / SERVO;
            let x = x0 + v * t;
            let f = tick_on_path(&mut c, t, 1, rpm, &[x, yc, z], &[v, 0.0, 0.0]);
            run.push((t, x, f));
        }
        let m = mean_force(&run, 0.004, 500);
        let e = altintas(2.0, b, fz, kt, kr, st, ex);
        // Boundary read to ~0.15 c in radius: Δφ ≈ 0.15c(R − a_e)/(R² sin φ);
        // and the force jumps by J = b f_z sin φ_b (K_T, K_R) where the chip is
        // thickest (exit of up, entry of down milling): sampled δ = T/200
        // apart, the trapezoid's share of it is off by at most J/(2·200).
        let dphi = 0.15 * 5e-5 * (r - a_e) / (r * r * ang.sin());
        let jump = b * fz * ang.sin() * (kt + kr);
        let tol = 2.0 * b * fz * (kt + kr) * dphi / (2.0 * PI)
            + jump / 400.0
            + 1e-3 * e[0].abs().max(e[1].abs());
        assert!(
            (m[0] - e[0]).abs() < tol,
            "φ {st:.3}..{ex:.3}: Fx {} vs {}",
            m[0],
            e[0]
        );
        assert!(
            (m[1] - e[1]).abs() < tol,
            "φ {st:.3}..{ex:.3}: Fy {} vs {}",
            m[1],
            e[1]
        );
    }
}

/// The job's cutting process and the lobe solver ([`crate::chatter`]) on the
/// same tool mode (the Insperger–Stépán benchmark on X only, the 1-DOF
/// model's feed direction), material, immersion and speed: a straight cut
/// along +X at 0.8× the semi-discretization's critical depth shows no
/// chatter, at 1.25× it does, at the lobe's chatter frequency (Hopf: the
/// crossing frequency; flip: f_tp/2 + m f_tp), and the chattering tool stays
/// bounded (multiple regeneration: teeth that leave the cut remove nothing).
/// Hopf and flip lobes, up and down milling, a slot and low immersions.
#[test]
fn job_cutting_chatter_agrees_with_the_lobes() {
    use crate::chatter::{Milling, ModalParams};
    // The Insperger–Stépán benchmark mode (922 Hz) with its cutting coefficients.
    let cases = [
        (1.0, Milling::Down, 10_000.0, "hopf"),
        (0.25, Milling::Up, 16_000.0, "hopf"),
        (0.1, Milling::Down, 22_000.0, "hopf"),
        (0.1, Milling::Down, 10_000.0, "flip"),
        (0.1, Milling::Up, 19_000.0, "flip"),
    ];
    lobes_agreement(
        &ModalParams::benchmark(),
        [true, false],
        6e8,
        2e8,
        &cases,
        0.0,
    );
}

/// The default machine's tool mode: a Ø6 mm carbide end mill 20 mm out of the
/// collet, k = 3EI/L³ = 5.86 N/µm, tip mass (33/140)ρAL = 1.24 g (10.96 kHz),
/// ζ = 0.02 (python/minimill/config.py), in Al7075 (K_T 767, K_R 168.8 N/mm²):
/// the same agreement, with the job's cutting sub-stepped at 12 steps per mode
/// period and the monitor at 4 samples per period (`substeps`).
#[test]
fn job_cutting_chatter_agrees_with_the_lobes_on_the_default_tool() {
    let modal = default_tool_mode();
    lobes_agreement(
        &modal,
        [true, false],
        767e6,
        168.8e6,
        &DEFAULT_TOOL_CASES,
        0.0,
    );
}

/// The default tool's mode (k = 5.863 N/µm, m = 1.237 g, ζ = 0.02; config.py `_TOOL_*`).
fn default_tool_mode() -> crate::chatter::ModalParams {
    let (k, m, zeta) = (5.863e6, 1.237e-3, 0.02);
    crate::chatter::ModalParams {
        mass_kg: m,
        natural_freq_hz: (k / m).sqrt() / (2.0 * PI),
        damping_ratio: zeta,
    }
}

/// Cases for the default tool (a/D, milling, rpm, crossing at the boundary):
/// its Hopf lobes in the spindle's range (lobe numbers 15–30, the tool's mode
/// 11 kHz against 700–800 Hz tooth passing); its flip lobes lie only at low
/// lobe numbers, for a 5 % cut above 110 000 rpm — two of them (down and up
/// milling) check the flip crossing of the same model there.
const DEFAULT_TOOL_CASES: [(f64, crate::chatter::Milling, f64, &str); 5] = [
    (1.0, crate::chatter::Milling::Down, 21_200.0, "hopf"),
    (0.25, crate::chatter::Milling::Up, 21_200.0, "hopf"),
    (0.1, crate::chatter::Milling::Down, 22_000.0, "hopf"),
    (0.05, crate::chatter::Milling::Down, 210_000.0, "flip"),
    (0.05, crate::chatter::Milling::Up, 230_000.0, "flip"),
];

/// The tool's mode in X and Y (the 2-DOF model, [`crate::chatter::two_dof`]): the
/// job's cutting process against the 2-DOF semi-discretization on the default tool —
/// X and Y in a 25 % up-milling pass and a slot at 21 200 rpm, Y alone up and down
/// milling (Hopf lobes: this tool has no flip lobe below 700 000 rpm in 2-DOF) — and on
/// the benchmark mode in X and Y, whose 2-DOF flip lobes lie at 19 000–23 000 rpm for
/// 5–10 % immersion.
#[test]
fn job_cutting_chatter_agrees_with_the_two_dof_lobes() {
    use crate::chatter::{Milling, ModalParams};
    let tool = default_tool_mode();
    let both = [
        (0.25, Milling::Up, 21_200.0, "hopf"),
        (1.0, Milling::Down, 21_200.0, "hopf"),
    ];
    lobes_agreement(&tool, [true, true], 767e6, 168.8e6, &both, 0.0);
    let y_alone = [
        (0.25, Milling::Up, 21_200.0, "hopf"),
        (0.25, Milling::Down, 21_200.0, "hopf"),
    ];
    lobes_agreement(&tool, [false, true], 767e6, 168.8e6, &y_alone, 0.0);
    let flip = [
        (0.05, Milling::Down, 20_000.0, "flip"),
        (0.1, Milling::Up, 19_000.0, "flip"),
    ];
    lobes_agreement(
        &ModalParams::benchmark(),
        [true, true],
        6e8,
        2e8,
        &flip,
        0.0,
    );
}

/// With process damping (`material.process_damping_n_per_m`, C = 2·10⁴ N/m): the
/// job's flank force ([`force::process_damping_force`] against the tool mode's
/// velocity) against the lobes' periodic damping `b (C/V_c) Σ g n nᵀ`, on the default
/// tool (Ø6 mm, V_c = π D n/60): in X and Y a slot at 10 000 rpm (critical depth
/// 0.43 → 1.31 mm with the damping) and a half-width down cut at 16 000 rpm
/// (0.85 → 1.29 mm); in X alone (the 1-DOF lobes) 25 % up milling at 20 000 rpm
/// (2.34 → 3.11 mm).
///
/// Deeper in the process-damped range the job's 1.25× cut settles on a small limit
/// cycle at the lobe's frequency instead (50 % down at 12 000 rpm, 2.96 mm: 6.8 µm
/// non-harmonic RMS at 11.07 kHz under 58 µm of forced vibration), which the monitor
/// does not call chatter; docs/cutting.md.
#[test]
fn job_cutting_chatter_agrees_with_the_lobes_with_process_damping() {
    use crate::chatter::Milling;
    let tool = default_tool_mode();
    let both = [
        (1.0, Milling::Down, 10_000.0, "hopf"),
        (0.5, Milling::Down, 16_000.0, "hopf"),
    ];
    lobes_agreement(&tool, [true, true], 767e6, 168.8e6, &both, 2e4);
    let x_alone = [(0.25, Milling::Up, 20_000.0, "hopf")];
    lobes_agreement(&tool, [true, false], 767e6, 168.8e6, &x_alone, 2e4);
}

/// The default material's edge force (K_TE 27.7, K_RE 26.6 N/mm; config.py) on the
/// default tool in X and Y, 0.05 mm a tooth: the job's edge force steps on and off
/// where the chip is zero, so the vibration moves how long it acts, and the lobes
/// hold that as the end-of-cut pulse of [`crate::chatter::engagement::arc_end_jumps`]
/// (up milling's critical depth 0.58–0.61× the shear-only one at these speeds, the
/// slot's 0.81×). The job below 0.8× and above 1.25× of those lobes, up milling at
/// three speeds and a slot, and two of them at 0.02 mm a tooth. Measured and not asserted (session 34, depths 0.3–2×):
/// the job's onset is 0.89–1.0×, 1.05–1.16×, 1.06–1.18× and 0.98–1.11× of these
/// lobes (of the shear-only ones 0.51–0.58×, 0.64–0.71×, 0.64–0.72×, 0.80–0.91×);
/// down milling at a/D 0.25 is quieter than either (1.3–1.9× of these); and the
/// flip lobes the pulse opens near S21400 and S22800 (0.73 and 0.77 mm) ring in the
/// job and in an independent time-domain integration at a few µm, below the
/// detector's level, up to 1.06 mm (docs/cutting.md, "The edge force in the lobes").
#[test]
fn job_cutting_chatter_agrees_with_the_lobes_with_the_edge_force() {
    use crate::chatter::Milling;
    let tool = default_tool_mode();
    let material = Material {
        edge_kte_n_per_m: 27.7e3,
        edge_kre_n_per_m: 26.6e3,
        ..shear_only(767e6, 168.8e6)
    };
    let cases = [
        (0.25, Milling::Up, 10_000.0, "hopf"),
        (0.25, Milling::Up, 20_000.0, "hopf"),
        (0.25, Milling::Up, 21_200.0, "hopf"),
        (1.0, Milling::Down, 21_200.0, "hopf"),
    ];
    lobes_agreement_of(&tool, [true, true], material, &cases, Some(5e-5));
    // A finishing feed, 0.02 mm a tooth: the pulse 2.5× stronger (as 1/f_z), the lobes
    // 0.974 mm (0.43× the shear-only 2.264 mm) and 0.219 mm (0.69× of 0.316 mm).
    let thin = [
        (0.25, Milling::Up, 10_000.0, "hopf"),
        (1.0, Milling::Down, 21_200.0, "hopf"),
    ];
    lobes_agreement_of(&tool, [true, true], material, &thin, Some(2e-5));
    let down = [
        (0.5, Milling::Down, 21_200.0, "hopf"),
        (0.75, Milling::Down, 21_200.0, "hopf"),
    ];
    lobes_agreement_of(&tool, [true, true], material, &down, Some(5e-5));
}

/// Straight cuts along +X at 0.8× and 1.25× the semi-discretization's
/// critical depth for each `(a/D, milling, rpm, crossing)`, the mode on the
/// axes `[x, y]` (X alone: the 1-DOF lobes; else the 2-DOF ones), process
/// damping `c_pd` (N/m) in both: no chatter below, chatter above at the lobe's
/// frequency (5 %), the swing bounded.
/// `modal` as an axis's `compliance.model: modal` (m, k = mω², c = 2ζmω).
fn modal_compliance(modal: &crate::chatter::ModalParams) -> ComplianceParams {
    ComplianceParams {
        model: ComplianceModel::Modal,
        stiffness_n_per_m: modal.stiffness(),
        damping_n_s_per_m: 2.0 * modal.damping_ratio * modal.omega_n() * modal.mass_kg,
        mass_kg: modal.mass_kg,
    }
}

fn lobes_agreement(
    modal: &crate::chatter::ModalParams,
    axes: [bool; 2],
    kt: f64,
    kr: f64,
    cases: &[(f64, crate::chatter::Milling, f64, &str)],
    c_pd: f64,
) {
    let material = Material {
        process_damping_n_per_m: c_pd,
        ..shear_only(kt, kr)
    };
    lobes_agreement_of(modal, axes, material, cases, None);
}

/// [`lobes_agreement`] on any `material` (its edge terms, if any, in the lobes
/// too), at the feed per tooth `feed` (None: 0.1 mm, less where the run would
/// leave the block).
fn lobes_agreement_of(
    modal: &crate::chatter::ModalParams,
    axes: [bool; 2],
    material: Material,
    cases: &[(f64, crate::chatter::Milling, f64, &str)],
    feed: Option<f64>,
) {
    use crate::chatter::{critical_depth, CutParams, Milling, SdOptions, ToolModes};
    let (kt, kr, c_pd) = (
        material.kt_n_per_m2,
        material.kr_n_per_m2,
        material.process_damping_n_per_m,
    );
    let mode = modal_compliance(modal);
    let rigid = rigid();
    let mut p = params(2, material, 40);
    p.stock.max_m[0] = 0.1;
    p.stock.min_m[2] = -0.01;
    let r = p.tool.radius();
    for &(a_d, milling, rpm, kind) in cases {
        // 0.1 mm per tooth, less where the 1.2 s run would leave the 0.1 m block
        // (the shear's linear stability does not depend on the feed; the edge
        // force's end-of-cut term does, as 1/f_z).
        let fz = feed.unwrap_or(1e-4f64.min(0.09 / (1.2 * 2.0 * rpm / 60.0)));
        let cut = CutParams::new(2, kt, kr, a_d, milling)
            .and_then(|c| c.with_process_damping(c_pd, p.tool.diameter_m))
            .and_then(|c| {
                c.with_edge_force(material.edge_kte_n_per_m, material.edge_kre_n_per_m, fz)
            })
            .unwrap();
        let crit = if axes == [true, false] {
            critical_depth(modal, &cut, rpm, &SdOptions::default()).unwrap()
        } else {
            let modes =
                ToolModes::new(axes[0].then_some(*modal), axes[1].then_some(*modal)).unwrap();
            critical_depth(&modes, &cut, rpm, &SdOptions::default()).unwrap()
        };
        assert_eq!(crit.crossing.name(), kind, "{a_d} {milling:?} {rpm}");
        let f_lobe = crit.chatter_freq_hz;
        // Tool centre: a slot on the block's centre line; M3 feeding +X is up
        // milling with the material on the +Y side of the tool, down milling
        // with it on the −Y side.
        let a_e = a_d * 2.0 * r;
        let yc = match (a_d, milling) {
            (1.0, _) => 0.0,
            (_, Milling::Up) => p.stock.min_m[1] - r + a_e,
            (_, Milling::Down) => p.stock.max_m[1] + r - a_e,
        };
        let v = fz * 2.0 * rpm / 60.0;
        let run = |b: f64| {
            let n = (1.2 * SERVO) as usize;
            let (x0, z) = (-0.004, 0.01 - b);
            let mut cp = CuttingProcess::new(
                &p,
                [
                    if axes[0] { &mode } else { &rigid },
                    if axes[1] { &mode } else { &rigid },
                    &rigid,
                ],
                SERVO,
                &vec![rpm; n],
                [x0, yc, z],
            )
            .unwrap();
            let mut q_max = 0.0f64;
            for i in 0..n {
                let t = i as f64 / SERVO;
                let x = x0 + v * t;
                let s = [x, yc, z];
                tick_on_path(&mut cp, t, 3, rpm, &s, &[v, 0.0, 0.0]);
                let q = cp.deflection();
                q_max = q_max.max(q[0].hypot(q[1]));
            }
            (cp.summary(), q_max)
        };
        let (quiet, _) = run(0.8 * crit.depth_m);
        assert!(
            !quiet.chatter.detected,
            "{axes:?} {kind} {a_d} {milling:?} {rpm} rpm at 0.8 b_crit = {:.3} mm: {:?}",
            0.8e3 * crit.depth_m,
            quiet.chatter
        );
        let (loud, q_max) = run(1.25 * crit.depth_m);
        let ch = &loud.chatter;
        assert!(
            ch.detected,
            "{axes:?} {kind} {a_d} {milling:?} {rpm} rpm at 1.25 b_crit = {:.3} mm: {ch:?}",
            1.25e3 * crit.depth_m
        );
        let f = ch.chatter_frequency_hz.unwrap();
        assert!(
            (f - f_lobe).abs() < 0.05 * f_lobe,
            "{axes:?} {kind} {a_d} {milling:?} {rpm}: chatter at {f} Hz, lobe {f_lobe} Hz"
        );
        // Bounded: the tool's swing stays of the order of the chip, far from
        // the unbounded growth of single regeneration (a few f_z at most).
        let q_static = 1.25 * crit.depth_m * kt.max(kr) * fz / modal.stiffness();
        assert!(
            q_max < 10.0 * fz + 3.0 * q_static,
            "{kind} {a_d} {milling:?} {rpm}: |q| up to {q_max} m"
        );
    }
}

/// The job's force law, linearised about a real side-milling cut, is Altintas' directional
/// matrix (Altintas & Budak 1995; Manufacturing Automation eq. 3.33): a tooth at the
/// immersion angle φ (clockwise from +Y, M3, feed +X) with the tool displaced by δ from where
/// it was one tooth period earlier feels `ΔF = b A(φ) δ`,
/// `A = [−K_T sc − K_R s², −K_T c² − K_R sc; K_T s² − K_R sc, K_T sc − K_R c²]`
/// (s = sin φ, c = cos φ). Up milling (φ in 0..60°) and down milling (120..180°) at a/D = 0.25,
/// the engagement and the chip read from the height map and the delay line after 16 mm of
/// cut: ∂F/∂δx and ∂F/∂δy of the job's teeth against A(φ) written here, so a sign or frame
/// error in X or Y shows directly.
#[test]
fn job_force_law_linearises_to_altintas_directional_matrix() {
    let (kt, kr) = (767e6, 168.8e6);
    let rigid = rigid();
    let mut p = params(2, shear_only(kt, kr), 40);
    p.stock.max_m[0] = 0.1;
    p.stock.min_m[2] = -0.01;
    let r = p.tool.radius();
    let (rpm, fz, b) = (21_200.0, 2.1e-5, 1e-3);
    let v = fz * 2.0 * rpm / 60.0;
    let a_e = 0.25 * 2.0 * r;
    let phi_ex = (1.0f64 - 2.0 * 0.25).acos();
    for (up, yc) in [
        (true, p.stock.min_m[1] - r + a_e),
        (false, p.stock.max_m[1] + r - a_e),
    ] {
        let secs = 0.02 / v;
        let n = (secs * SERVO) as usize;
        let (x0, z) = (-0.004, 0.01 - b);
        let mut c =
            CuttingProcess::new(&p, [&rigid; 3], SERVO, &vec![rpm; n], [x0, yc, z]).unwrap();
        let mut s = [x0, yc, z];
        for i in 0..n {
            let t = i as f64 / SERVO;
            s = [x0 + v * t, yc, z];
            tick_on_path(&mut c, t, 1, rpm, &s, &[v, 0.0, 0.0]);
        }
        // The tool point at the end of the last tick is the newest sample of the delay line.
        let p_now = [s[0] + v / SERVO, s[1], s[2]];
        let lag = p.tool.tooth_period(rpm) / c.delta;
        let delta = 1e-8;
        let (lo, hi) = if up { (0.0, phi_ex) } else { (PI - phi_ex, PI) };
        let mut checked = 0;
        for k in 1..12 {
            // Interior angles (the map's boundary is resolved to a cell).
            let phi = lo + (hi - lo) * k as f64 / 12.0;
            let theta = 0.5 * PI - phi;
            let f0 = c.tooth_forces(&p_now, theta, lag, -1.0).f;
            let (sn, cs) = phi.sin_cos();
            let a = [
                [-kt * sn * cs - kr * sn * sn, -kt * cs * cs - kr * sn * cs],
                [kt * sn * sn - kr * sn * cs, kt * sn * cs - kr * cs * cs],
            ];
            for j in 0..2 {
                let mut pd = p_now;
                pd[j] += delta;
                let fd = c.tooth_forces(&pd, theta, lag, -1.0).f;
                for i in 0..2 {
                    let got = (fd[i] - f0[i]) / delta;
                    let want = b * a[i][j];
                    let scale = b * (kt + kr);
                    assert!(
                        (got - want).abs() < 1e-6 * scale,
                        "{} milling φ = {phi:.3}: ∂F{}/∂δ{} = {got:.6e} vs b·A = {want:.6e}",
                        if up { "up" } else { "down" },
                        ["x", "y"][i],
                        ["x", "y"][j]
                    );
                }
            }
            checked += 1;
        }
        assert_eq!(checked, 11);
    }
}

/// Three significant digits, as the report's figures: what a micro tool survives is
/// not "0 N".
#[test]
fn figures_in_fault_messages_keep_three_significant_digits() {
    use super::sig3;
    assert_eq!(sig3(814.3), "814");
    assert_eq!(sig3(0.030_21), "0.0302");
    assert_eq!(sig3(5.863), "5.86");
    assert_eq!(sig3(279_824.0), "279824");
    assert_eq!(sig3(1701.4), "1701");
    assert_eq!(sig3(7.24e-6), "0.00000724");
    assert_eq!(sig3(99.4), "99.4");
    assert_eq!(sig3(-12.34), "-12.3");
    assert_eq!(sig3(0.0), "0");
}

/// A lateral force past what the tool survives (π(0.8D)³σ/(32 L S): 814 N
/// for the Ø6 mm tool at 20 mm stick-out, TRS 3 GPa, S = 2) is the fault
/// `tool_overload`, once per line; a normal slot raises none.
#[test]
fn force_past_the_tool_strength_is_a_tool_overload() {
    let r = rigid();
    let p = params(2, shear_only(767e6, 168.8e6), 40);
    let limit = p.strength.force_limit_n(&p.tool);
    assert!((limit - 814.3).abs() < 0.5, "{limit}");
    // 1 mm deep, f_z = 0.05 mm: |F| ≈ K_T b f_z ≈ 40 N.
    let (c, run) = slot_run(
        &p,
        [&r, &r, &r],
        10_000.0,
        0.05e-3 * 2.0 * 10_000.0 / 60.0,
        1e-3,
        0.3,
    );
    assert!(run.iter().any(|s| s.2[0] != 0.0));
    assert!(c.summary().faults.is_empty(), "{:?}", c.summary().faults);
    // 5 mm deep, f_z = 0.3 mm: |F| ≈ K_T b f_z ≈ 1.15 kN at the peak: past the
    // design limit, below the rupture load 2 × 814 N.
    let (c, _) = slot_run(
        &p,
        [&r, &r, &r],
        10_000.0,
        0.3e-3 * 2.0 * 10_000.0 / 60.0,
        5e-3,
        0.3,
    );
    let s = c.summary();
    assert_eq!(s.faults.len(), 1, "{:?}", s.faults);
    let f = &s.faults[0];
    assert_eq!((f.kind, f.line), ("tool_overload", 7));
    assert!(f.message.contains("814 N"), "{}", f.message);
    assert!(s.peak_force_n[0].hypot(s.peak_force_n[1]) > limit);
}

/// Past the rupture load π(0.8D)³σ/(32 L) = 1629 N (Ø6 mm, 20 mm, 3 GPa) the
/// tool breaks (`tool_broken`): from then on it feels no force and removes
/// nothing.
#[test]
fn force_past_the_rupture_load_breaks_the_tool() {
    let r = rigid();
    let p = params(2, shear_only(767e6, 168.8e6), 40);
    let d = 0.8 * 6e-3;
    let rupture = PI * d * d * d * 3.0e9 / (32.0 * 0.02);
    assert!((rupture - 1628.6).abs() < 0.5, "{rupture}");
    // 8 mm deep, f_z = 0.3 mm: |F| ≈ K_T b f_z ≈ 1.8 kN at the peak.
    let (c, run) = slot_run(
        &p,
        [&r, &r, &r],
        10_000.0,
        0.3e-3 * 2.0 * 10_000.0 / 60.0,
        8e-3,
        0.3,
    );
    let s = c.summary();
    let kinds: Vec<_> = s.faults.iter().map(|f| (f.kind, f.line)).collect();
    assert_eq!(
        kinds,
        [("tool_overload", 7), ("tool_broken", 7)],
        "{:?}",
        s.faults
    );
    let t_break = s.faults[1].time_s;
    assert!(
        s.faults[1].message.contains("1629 N"),
        "{}",
        s.faults[1].message
    );
    // The peak lateral force is where it broke (within one sub-step's growth).
    let peak = s.peak_force_n[0].hypot(s.peak_force_n[1]);
    assert!(peak > rupture && peak < 1.2 * rupture, "{peak}");
    // It breaks on entry (the front tooth's 0.3 mm × 8 mm chip), before the
    // removal two cells behind the tool lowers the map; from the tick after the
    // break on: no force, and nothing removed over the 27 mm it still travels
    // (8 × 6 × 27 = 1300 mm³ if it were cutting).
    let after: Vec<_> = run.iter().filter(|s| s.0 > t_break + 2e-4).collect();
    assert!(after.len() > 1000 && after.iter().all(|s| s.2 == [0.0; 3]));
    assert_eq!(c.stock().removed_volume_m3(), 0.0);
}

/// The chatter monitor's analysis on its worker thread ([`monitor_feed`]) gives
/// the summary of the inline monitor to the bit — report, per-line windows,
/// everything — on a chattering slot of the default tool (1.25× the
/// semi-discretization's critical depth, 1.2 s: ≈ 26 batches, 12 windows, chatter
/// declared), with summaries and a copy of the process taken mid-run (which
/// must not change what comes after), over lines that change every 0.1 s.
#[test]
fn monitor_on_its_worker_gives_the_inline_summary_to_the_bit() {
    use crate::chatter::{critical_depth, CutParams, Milling, SdOptions};
    let modal = default_tool_mode();
    let (kt, kr, rpm) = (767e6, 168.8e6, 21_200.0);
    let mode = modal_compliance(&modal);
    let r = rigid();
    let mut p = params(2, shear_only(kt, kr), 40);
    p.stock.max_m[0] = 0.1;
    p.stock.min_m[2] = -0.01;
    let cut = CutParams::new(2, kt, kr, 1.0, Milling::Down).unwrap();
    let b = 1.25
        * critical_depth(&modal, &cut, rpm, &SdOptions::default())
            .unwrap()
            .depth_m;
    let fz = 1e-4f64.min(0.09 / (1.2 * 2.0 * rpm / 60.0));
    let v = fz * 2.0 * rpm / 60.0;
    let n = (1.2 * SERVO) as usize;
    let run = |threaded: bool| {
        let (x0, z) = (-0.004, 0.01 - b);
        let mut cp =
            CuttingProcess::new(&p, [&mode, &r, &r], SERVO, &vec![rpm; n], [x0, 0.0, z]).unwrap();
        cp.set_monitor_thread(threaded);
        let mut mid = Vec::new();
        let mut copy = None;
        // Tick `i`, on a line that changes every 500 ticks.
        let step = |cp: &mut CuttingProcess, i: usize| {
            let t = i as f64 / SERVO;
            let (s, sv) = ([x0 + v * t, 0.0, z], [v, 0.0, 0.0]);
            tick_on_path(cp, t, 3 + (i / 500) as i32, rpm, &s, &sv);
        };
        for i in 0..n {
            step(&mut cp, i);
            if i % 1700 == 1699 {
                mid.push(format!("{:?}", cp.summary()));
            }
            if i == 3000 {
                copy = Some(cp.clone());
            }
        }
        assert_eq!(cp.monitor.get_mut().has_worker(), threaded);
        // The copy goes on from where it was taken, as the original did.
        let mut c = copy.unwrap();
        for i in 3001..n {
            step(&mut c, i);
        }
        (cp.summary(), mid, format!("{:?}", c.summary()))
    };
    let (inline, inline_mid, inline_copy) = run(false);
    let (worker, worker_mid, worker_copy) = run(true);
    assert!(
        inline.chatter.detected && inline.chatter.windows >= 10,
        "{:?}",
        inline.chatter
    );
    assert!(inline.lines.iter().filter(|l| l.chatter).count() >= 5);
    assert_eq!(format!("{inline:?}"), format!("{worker:?}"));
    assert_eq!(inline_mid, worker_mid);
    assert_eq!(inline_copy, worker_copy);
    assert_eq!(inline_copy, format!("{inline:?}"));
}

/// The removal behind the tick on a worker that falls behind (each batch of
/// removals 0.3 ms late, so many pend while the teeth probe the map) gives the
/// inline process's results to the bit: every tick's force, the summary (line
/// table with its removed volumes, faults, chatter report), the removed volume and
/// the height map, and a copy taken mid-run goes on as the original. The run: the
/// default tool's mode on X and Y with the end-cutting model, a slot, a step-over
/// into the slot's wall, side milling back, a ramp, a plunge, a tool change to a
/// Ø4 mm cutter and a slot with it, and the spindle stopped while the tool feeds
/// into the stock (the `spindle_off_in_cut` crash, whose check needs the volume at
/// once).
#[test]
fn removal_behind_the_tick_gives_the_inline_results_to_the_bit() {
    let mode = modal_compliance(&default_tool_mode());
    let r = rigid();
    let mut p = aluminium_job();
    p.stock.max_m[0] = 0.03;
    p.drilling = Some(drilling::DrillingParams {
        kc1_n_per_m2: 7e8,
        mc: 0.25,
        point_angle_deg: 180.0,
    });
    let strength = p.strength;
    let cutters = [
        Cutter {
            tool: p.tool,
            strength,
            length_m: 0.0,
        },
        Cutter {
            tool: Tool::new(4e-3, 3, 0.012).unwrap(),
            strength: crate::cutting::tool::ToolStrength {
                stick_out_m: 0.012,
                ..strength
            },
            length_m: 0.0,
        },
    ];
    let rpm = 10_000.0;
    // Segments: end point (m), feed (m/s), spindle (rpm), cutter.
    let top = 0.01;
    // The Ø4 mm cutter rises in the plunged hole before its slot: a ramp out of the
    // hole's 1.5 mm chattered violently, its peak force (300–1050 N) and whether it
    // broke the tool before the crash changing with the sub-step (chaotic).
    // The spindle stops in the cut (a crash), starts again (the queue flushed where it
    // starts) and stops in the job's last tick (the flush's volume carried past the end).
    let path: [([f64; 3], f64, f64, usize); 11] = [
        ([-0.004, 0.0, top - 5e-4], 0.0, rpm, 0),
        ([0.008, 0.0, top - 5e-4], 0.02, rpm, 0),
        ([0.008, 0.002, top - 5e-4], 0.02, rpm, 0),
        ([0.0, 0.002, top - 5e-4], 0.02, rpm, 0),
        ([0.006, -0.001, top - 1e-3], 0.01, rpm, 0),
        ([0.006, -0.001, top - 1.5e-3], 0.002, rpm, 0),
        ([0.006, -0.001, top - 3e-4], 0.01, rpm, 1),
        ([0.014, -0.001, top - 3e-4], 0.01, rpm, 1),
        ([0.016, -0.001, top - 3e-4], 0.01, 0.0, 1),
        ([0.020, -0.001, top - 3e-4], 0.01, rpm, 1),
        ([0.020 + 0.01 / SERVO, -0.001, top - 3e-4], 0.01, 0.0, 1),
    ];
    let run = |behind: bool| {
        let start = path[0].0;
        let mut c = CuttingProcess::with_cutters(
            &p,
            &cutters,
            [&mode, &mode, &r],
            SERVO,
            RpmRange::of(&[rpm, 0.0]).unwrap(),
            start,
        )
        .unwrap();
        c.set_monitor_thread(false);
        removal_behind_late(&mut c, behind);
        let (mut forces, mut copy, mut tick, mut line) = (Vec::new(), None, 0usize, 1);
        let mut pos = start;
        for &(end, feed, s, cutter) in &path[1..] {
            if cutter != c.cutters().1 {
                c.select(cutter, pos);
            }
            let d: Vec<f64> = (0..3).map(|i| end[i] - pos[i]).collect();
            let len = d.iter().map(|v| v * v).sum::<f64>().sqrt();
            let n = (len / feed * SERVO).ceil() as usize;
            let vel = [d[0] / len * feed, d[1] / len * feed, d[2] / len * feed];
            let from = pos;
            line += 1;
            for k in 0..n {
                let tau = k as f64 / SERVO;
                pos = std::array::from_fn(|i| from[i] + vel[i] * tau);
                let t = tick as f64 / SERVO;
                let l = line * 10 + (k / 700) as i32;
                forces.push(tick_on_path(&mut c, t, l, s, &pos, &vel).map(f64::to_bits));
                tick += 1;
                if tick == 4000 {
                    copy = Some((c.clone(), tick, pos));
                }
            }
            pos = end;
        }
        assert_eq!(c.stock.is_behind(), behind);
        let (copy, from_tick, _) = copy.unwrap();
        (c, copy, from_tick, forces)
    };
    let (a, a_copy, _, fa) = run(false);
    let (b, b_copy, _, fb) = run(true);
    let sa = a.summary();
    assert!(sa.removed_volume_m3 > 1e-8, "{}", sa.removed_volume_m3);
    assert!(
        sa.faults.iter().any(|f| f.kind == "spindle_off_in_cut"),
        "{:?}",
        sa.faults
    );
    assert!(
        sa.lines
            .iter()
            .filter(|l| l.removed_volume_m3 > 0.0)
            .count()
            >= 8
    );
    assert!(sa.lines.iter().any(|l| l.drilling_time_s > 0.0));
    // Every removed cell is in one line's row: the rows add up to the map's total, the
    // spindle's stops and starts (whose queued points are removed at once) included.
    for s in [&sa, &b.summary()] {
        let rows: f64 = s.lines.iter().map(|l| l.removed_volume_m3).sum();
        assert!(
            (rows - s.removed_volume_m3).abs() < 1e-9 * s.removed_volume_m3,
            "rows {rows:e} against the total {:e}",
            s.removed_volume_m3
        );
    }
    assert_eq!(fa.len(), fb.len());
    for (k, (x, y)) in fa.iter().zip(&fb).enumerate() {
        assert_eq!(x, y, "tick {k}");
    }
    assert_eq!(format!("{sa:?}"), format!("{:?}", b.summary()));
    assert_eq!(
        sa.removed_volume_m3.to_bits(),
        b.stock().removed_volume_m3().to_bits()
    );
    assert!(a
        .stock()
        .view()
        .top_m
        .iter()
        .zip(b.stock().view().top_m)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    // The copies (taken mid-slot) hold the same state.
    assert_eq!(
        format!("{:?}", a_copy.summary()),
        format!("{:?}", b_copy.summary())
    );
    assert_eq!(a_copy.stock().view().top_m, b_copy.stock().view().top_m);
}

/// Ticks whose teeth cannot reach material ([`quiet`]) and free ticks skip the teeth
/// and the hold's zero terms; the results are those of every tick evaluated in full,
/// to the bit: every tick's force, the summary (line table, chatter report, faults),
/// the removed volume and the map — with the removal inline, and behind the tick on a
/// worker that falls behind (which lowers the tiles' bounds late, so the same tick
/// may be skipped or not: the results may not depend on it). The run is the
/// six-minute benchmark's raster on the default tool's mode on X and Y, shortened: a
/// slot, then rows at 0.5 mm step-over in alternate directions with the step-overs
/// between them, the tip wandering ±1 µm about the programmed depth (the Z drive's
/// following error, so that the floor an earlier row left lies now above, now below
/// the tip), then a ramp out; and once with one tool point NaN mid-raster (found in
/// review: the full tick's probe read cell (0, 0) at a NaN radius, which no box holds;
/// a NaN point is now outside the map). The test checks that it is not vacuous (a
/// third of the ticks skipped).
#[test]
fn skipped_teeth_give_the_full_tick_results_to_the_bit() {
    let mode = modal_compliance(&default_tool_mode());
    let r = rigid();
    let p = aluminium_job();
    let rpm = 10_000.0;
    let z0 = 0.01 - 3e-4;
    // Corners (x, y) of the raster, all at depth z0.
    let mut corners = vec![[-0.004, -0.006]];
    for row in 0..5 {
        let y = -0.006 + 5e-4 * row as f64;
        let (a, b) = if row % 2 == 0 {
            (-0.004, 0.012)
        } else {
            (0.012, -0.004)
        };
        if row > 0 {
            corners.push([a, y]);
        }
        corners.push([b, y]);
    }
    let run = |skip: bool, behind: bool, nan_at: usize| {
        let start = [corners[0][0], corners[0][1], z0];
        let mut c = CuttingProcess::new(&p, [&mode, &mode, &r], SERVO, &[rpm], start).unwrap();
        c.set_monitor_thread(false);
        c.set_skip_teeth(skip);
        removal_behind_late(&mut c, behind);
        let (mut forces, mut tick) = (Vec::new(), 0usize);
        let feed = 0.01;
        let mut step = |c: &mut CuttingProcess, xy: [f64; 2], v: [f64; 2], line: i32| {
            let t = tick as f64 / SERVO;
            let w = 2.0 * PI * 7.0;
            let mut pos = [xy[0], xy[1], z0 + 1e-6 * (w * t).sin()];
            if tick == nan_at {
                // One tool point not a number (a diverging drive, which the job stops
                // at): it reaches the delay line, and a tooth period later the probe's
                // radius; a NaN point is no material, skipped or not.
                pos[0] = f64::NAN;
            }
            let vel = [v[0], v[1], 1e-6 * w * (w * t).cos()];
            forces.push(tick_on_path(c, t, line, rpm, &pos, &vel).map(f64::to_bits));
            tick += 1;
        };
        for (k, w) in corners.windows(2).enumerate() {
            let d = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
            let len = d[0].hypot(d[1]);
            let v = [d[0] / len * feed, d[1] / len * feed];
            for i in 0..(len / feed * SERVO).ceil() as usize {
                let tau = i as f64 / SERVO;
                let xy = [w[0][0] + v[0] * tau, w[0][1] + v[1] * tau];
                step(&mut c, xy, v, 10 + k as i32);
            }
        }
        // A ramp up and out of the stock.
        let last = *corners.last().unwrap();
        for i in 0..3000 {
            let tau = i as f64 / SERVO;
            step(&mut c, [last[0] - feed * tau, last[1]], [-feed, 0.0], 99);
        }
        (c, forces)
    };
    for (behind, nan_at) in [(false, usize::MAX), (true, usize::MAX), (false, 14_801)] {
        let (full, f_full) = run(false, false, nan_at);
        let s_full = full.summary();
        assert_eq!(full.skipped_ticks(), (0, 0));
        assert!(
            s_full.removed_volume_m3 > 1e-8,
            "{}",
            s_full.removed_volume_m3
        );
        let (c, f) = run(true, behind, nan_at);
        let (quiet, free) = c.skipped_ticks();
        let n = f.len() as u64;
        // Every quiet tick is free (no force in the hold), and so are the ticks away
        // from the stock.
        assert!(
            quiet > n / 3 && free >= quiet,
            "{quiet} quiet, {free} free of {n} ticks"
        );
        assert_eq!(f.len(), f_full.len());
        for (k, (x, y)) in f.iter().zip(&f_full).enumerate() {
            assert_eq!(x, y, "tick {k} (behind: {behind})");
        }
        assert_eq!(format!("{s_full:?}"), format!("{:?}", c.summary()));
        assert!(c
            .stock()
            .view()
            .top_m
            .iter()
            .zip(full.stock().view().top_m)
            .all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

/// A free damped mode never goes beyond its reach `√(q² + q̇²/ω_n²)` (the bound the
/// quiet ticks rest on, [`quiet`]): from states of every phase, over 200 periods of
/// the exact sub-step map (a tick has 2.2), for the default tool's mode and for an
/// undamped one (where the bound is reached: the amplitude of the exact free
/// vibration, and the energy is conserved to rounding).
#[test]
fn a_free_mode_stays_within_its_reach() {
    let m = default_tool_mode();
    let (k, mass) = (m.stiffness(), m.mass_kg);
    let w = (k / mass).sqrt();
    for c in [2.0 * m.damping_ratio * w * mass, 0.0] {
        let delta = 2.0 * PI / w / 8.2;
        for start in 0..16 {
            let a = start as f64 * PI / 8.0;
            let mut md = mode::ToolMode::new(mass, k, c, delta);
            md.z = nalgebra::Vector2::new(1e-5 * a.cos(), 1e-5 * w * a.sin());
            let reach = md.free_reach();
            assert!((reach - 1e-5).abs() < 1e-5 * 1e-8, "{reach}");
            let mut top: f64 = 0.0;
            for _ in 0..(200.0 * 8.2) as usize {
                md.step_free();
                top = top.max(md.deflection().abs());
                // The energy does not grow beyond rounding (undamped: conserved), far
                // inside the reach's margin of 1e-9 over 200 periods.
                let grown = md.free_reach() / reach - 1.0;
                assert!(grown < 1e-12, "the reach grew by {grown:e} (c = {c})");
            }
            assert!(top <= reach, "{top} > {reach}");
            if c == 0.0 {
                // Undamped: the samples come within (1 − cos(π/8.2)) of the amplitude.
                assert!(top > reach * (PI / 8.2).cos(), "{top} vs {reach}");
            }
        }
    }
}

/// The tool's mode rings down to exactly zero after the cut, never through the
/// subnormal numbers (where every step of it took ≈ 150 cycles more a
/// multiplication): a 0.3 mm deep slot (below the lobes' limit) into the stock's
/// edge on the default tool's mode in X and Y, then the tool lifted clear of the
/// stock for 1.5 s of free ticks. Every tick's mode state is 0 or a normal number,
/// and the mode is at rest (`z = 0`) when the closed-form free decay of its reach,
/// `R e^{−ζω_n t}` with `|q̇| ≤ ω_n R`, has taken the velocity below
/// [`mode::AT_REST`]: within 2 % of that time, and not before the deflection's bound.
#[test]
fn a_free_mode_comes_to_rest_without_subnormals() {
    let modal = default_tool_mode();
    let mode = modal_compliance(&modal);
    let p = aluminium_job();
    let (rpm, v, z) = (10_000.0, 0.01, 0.01 - 3e-4);
    let x0 = -0.004;
    let mut c =
        CuttingProcess::new(&p, [&mode, &mode, &rigid()], SERVO, &[rpm], [x0, 0.0, z]).unwrap();
    c.set_monitor_thread(false);
    let cut_ticks = (0.3 * SERVO) as usize;
    let lift = 0.02;
    let (w, sigma) = (modal.omega_n(), modal.damping_ratio * modal.omega_n());
    let state = |c: &CuttingProcess| c.modes[0].unwrap().z;
    let (mut reach, mut rest_tick) = (0.0, None);
    for k in 0..cut_ticks + (1.5 * SERVO) as usize {
        let t = k as f64 / SERVO;
        let x = x0 + v * t;
        let zk = if k < cut_ticks { z } else { lift };
        tick_on_path(&mut c, t, 7, rpm, &[x, 0.0, zk], &[v, 0.0, 0.0]);
        for m in c.modes[..2].iter().flatten() {
            for s in [m.z[0], m.z[1]] {
                assert!(
                    s == 0.0 || s.is_normal(),
                    "tick {k}: a subnormal state {s:e}"
                );
            }
        }
        if k + 1 == cut_ticks {
            reach = c.modes[0].unwrap().free_reach();
            assert!(reach > 1e-9, "the slot rang the tool: {reach:e} m");
        }
        if k >= cut_ticks && rest_tick.is_none() && state(&c) == nalgebra::Vector2::zeros() {
            rest_tick = Some(k + 1 - cut_ticks);
        }
    }
    let rest_s = rest_tick.expect("the mode came to rest") as f64 / SERVO;
    let velocity_bound_s = (w * reach / mode::AT_REST).ln() / sigma;
    let deflection_bound_s = (reach / mode::AT_REST).ln() / sigma;
    assert!(
        rest_s >= deflection_bound_s,
        "{rest_s} s < {deflection_bound_s} s"
    );
    assert!(
        (rest_s / velocity_bound_s - 1.0).abs() < 0.02,
        "{rest_s} s vs {velocity_bound_s} s"
    );
}

/// (rpm, sled position, sled velocity) of one tick.
type Step = (f64, [f64; 3], [f64; 3]);

/// Straight segments through `corners` (m) at `feed` (m/s) after `steps`, the spindle at
/// `rpm(tick)`, the tip wandering ±1 µm at 7 Hz (the Z drive's following error).
fn polyline(steps: &mut Vec<Step>, corners: &[[f64; 3]], feed: f64, rpm: &dyn Fn(usize) -> f64) {
    let w = 2.0 * PI * 7.0;
    for seg in corners.windows(2) {
        let d: [f64; 3] = std::array::from_fn(|i| seg[1][i] - seg[0][i]);
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let v = d.map(|x| x / len * feed);
        for i in 0..(len / feed * SERVO).ceil() as usize {
            let k = steps.len();
            let (t, tau) = (k as f64 / SERVO, i as f64 / SERVO);
            let p: [f64; 3] = std::array::from_fn(|a| seg[0][a] + v[a] * tau);
            let wander = [0.0, 0.0, 1e-6 * (w * t).sin()];
            let wander_v = [0.0, 0.0, 1e-6 * w * (w * t).cos()];
            steps.push((
                rpm(k),
                std::array::from_fn(|a| p[a] + wander[a]),
                std::array::from_fn(|a| v[a] + wander_v[a]),
            ));
        }
    }
}

/// `steps` run with the teeth always evaluated, skipped ([`quiet`]), and skipped with
/// the height test alone ([`NO_CHIP_BOUND`]): every tick's force, the summary and the map
/// the same to the bit. Cutter `i` is selected at the tick `k` of each `(k, i)` of
/// `select`. Returns the quiet ticks with both tests and with the height test alone.
fn skipped_and_full_agree(
    name: &str,
    p: &CuttingParams,
    cutters: &[Cutter],
    comp: [&ComplianceParams; 3],
    steps: &[Step],
    select: &[(usize, usize)],
) -> (u64, u64) {
    let rpms: Vec<f64> = steps.iter().map(|s| s.0).collect();
    let run = |skip: bool, height_only: bool| {
        NO_CHIP_BOUND.with(|c| c.set(height_only));
        let range = RpmRange::of(&rpms).unwrap();
        let mut c =
            CuttingProcess::with_cutters(p, cutters, comp, SERVO, range, steps[0].1).unwrap();
        c.set_monitor_thread(false);
        c.set_skip_teeth(skip);
        removal_behind_late(&mut c, false);
        let mut forces = Vec::with_capacity(steps.len());
        for (k, (rpm, pos, vel)) in steps.iter().enumerate() {
            if let Some(&(_, i)) = select.iter().find(|s| s.0 == k) {
                c.select(i, *pos);
            }
            let t = k as f64 / SERVO;
            forces.push(tick_on_path(&mut c, t, 3, *rpm, pos, vel).map(f64::to_bits));
        }
        NO_CHIP_BOUND.with(|c| c.set(false));
        (c, forces)
    };
    let (full, f_full) = run(false, false);
    assert_eq!(full.skipped_ticks(), (0, 0));
    let s_full = format!("{:?}", full.summary());
    assert!(full.summary().removed_volume_m3 > 1e-9, "{name}: no cut");
    let mut quiet = [0; 2];
    for (q, height_only) in quiet.iter_mut().zip([false, true]) {
        let (c, f) = run(true, height_only);
        for (k, (x, y)) in f.iter().zip(&f_full).enumerate() {
            assert_eq!(x, y, "{name}: tick {k} (height test alone: {height_only})");
        }
        assert_eq!(s_full, format!("{:?}", c.summary()), "{name}");
        let (map, full_map) = (c.stock().view().top_m, full.stock().view().top_m);
        assert!(
            map.iter()
                .zip(full_map)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "{name}: the map"
        );
        *q = c.skipped_ticks().0;
    }
    (quiet[0], quiet[1])
}

/// The chip bound of [`quiet`] (a tooth whose first-period chip stays below the minimum
/// is clear) against the full tick, to the bit, where
/// [`skipped_teeth_give_the_full_tick_results_to_the_bit`] does not go (review of
/// session 14): a slot fed back along itself (the teeth facing the feed read the
/// material they cut, their chip negative), a step-over and a dwell in the cut (the
/// chip about 0), then on; with (1) M4, four teeth, no minimum chip, a mode on Z too
/// and process damping; (2) the spindle's speed ramped and stepped mid-cut (the lag
/// changing tick to tick, then at once) and a tool change to a four-flute cutter and
/// back; (3) a 20 µm minimum chip from a start buried in the block (the first ticks
/// before the delay line reaches a tooth period); (4) four teeth and a rigid tool slowing
/// from 80 000 to 70 000 rpm (a tick turns the tool by 96–84°: the arc's box the whole
/// circle, then the chord's; the tooth period grows past the tick's 43 sub-steps, and
/// the delay line's reads over a tick reach back from inside it to just before it, the
/// chip bound usable from there on). Each case checks that the chip bound clears ticks
/// the height test alone does not (it is not vacuous): 5 % of the ticks or more (236,
/// 1024, 953 and 170 of 4426, 8351, 4350 and 1024 in review). It does not catch the
/// delay line's newest sample left uncorrected before the test (the paths' sleds move
/// as their velocities say, so the extrapolation is right to rounding).
#[test]
fn chip_cleared_ticks_give_the_full_tick_results_to_the_bit() {
    let mode = modal_compliance(&default_tool_mode());
    let r = rigid();
    let base = aluminium_job();
    let mut four = base;
    four.tool = Tool::new(6e-3, 4, 0.02).unwrap();
    let cutter = |p: &CuttingParams| Cutter {
        tool: p.tool,
        strength: p.strength,
        length_m: 0.0,
    };
    let z = 0.01 - 3e-4;
    let there_and_back = |rpm: &dyn Fn(usize) -> f64, feed: f64| {
        let mut s = Vec::new();
        let a = [
            [-0.0032, 0.0, z],
            [0.004, 0.0, z],
            [0.001, 0.0, z],
            [0.001, 5e-4, z],
        ];
        polyline(&mut s, &a, feed, rpm);
        let p = s.last().unwrap().1;
        for _ in 0..500 {
            s.push((rpm(s.len()), p, [0.0; 3]));
        }
        polyline(&mut s, &[p, [0.006, 5e-4, z]], feed, rpm);
        s
    };
    let mut cases = Vec::new();
    // (1) M4, four teeth, no minimum chip, a mode on each axis, process damping.
    let mut m4 = four;
    m4.min_chip_m = 0.0;
    m4.material.process_damping_n_per_m = 2e4;
    let steps = there_and_back(&|_| -10_000.0, 0.02);
    let q = skipped_and_full_agree("m4", &m4, &[cutter(&m4)], [&mode; 3], &steps, &[]);
    cases.push(("m4", q, steps.len()));
    // (2) The speed ramped 10 000 → 12 500 rpm and stepped to 9 000; a tool change.
    let rpm = |k: usize| match k {
        0..=1999 => 10_000.0,
        2000..=2999 => 10_000.0 + 2.5 * (k - 2000) as f64,
        3000..=4999 => 12_500.0,
        _ => 9_000.0,
    };
    let steps = there_and_back(&rpm, 0.01);
    let select = [(4000, 1), (6500, 0)];
    let cutters = [cutter(&base), cutter(&four)];
    let q = skipped_and_full_agree(
        "speeds",
        &base,
        &cutters,
        [&mode, &mode, &r],
        &steps,
        &select,
    );
    cases.push(("speeds", q, steps.len()));
    // (3) A 20 µm minimum chip, the tool starting buried in the block.
    let mut thick = base;
    thick.min_chip_m = 20e-6;
    let mut steps = Vec::new();
    let a = [
        [0.01, 0.0, z],
        [0.014, 0.0, z],
        [0.014, 7e-4, z],
        [0.01, 7e-4, z],
    ];
    polyline(&mut steps, &a, 0.01, &|_| 10_000.0);
    let q = skipped_and_full_agree(
        "buried",
        &thick,
        &[cutter(&thick)],
        [&mode, &mode, &r],
        &steps,
        &[],
    );
    cases.push(("buried", q, steps.len()));
    // (4) Four teeth slowing from 80 000 to 70 000 rpm: the tooth period grows past the
    // tick's length.
    let fast = |k: usize| 80_000.0 - 10_000.0 * k as f64 / 1024.0;
    let steps = there_and_back(&fast, 0.15);
    let q = skipped_and_full_agree("fast", &four, &[cutter(&four)], [&r; 3], &steps, &[]);
    cases.push(("fast", q, steps.len()));
    for (name, (quiet, height_only), n) in cases {
        assert!(
            quiet >= height_only + n as u64 / 20,
            "{name}: {quiet} quiet, {height_only} by the height test alone, of {n} ticks"
        );
    }
}

/// `RpmRange::check` against its rule written out sample by sample: a speed passes when it
/// is finite, `|v| ≤ 1e6`, and 0 or `|v|` in the declared `[min, max]`; a chunk passes when
/// every speed does, and a refused chunk names its first sample that is not finite or above
/// 1e6, else its first outside the range (counted from the job's first tick). Random chunks of every length up to 40 (the flags' lanes and their
/// tail), speeds drawn from the range, its edges, just outside them, 0, ±0, NaN, ±∞, 1e6
/// and above; the stopped spindle's range too.
#[test]
fn rpm_check_is_its_rule() {
    let mut rng = crate::rng::Rng::new(17);
    let ranges = [
        RpmRange {
            min_abs_nonzero: 2000.0,
            max_abs: 24000.0,
        },
        RpmRange {
            min_abs_nonzero: 10000.0,
            max_abs: 10000.0,
        },
        RpmRange::STOPPED,
    ];
    for r in ranges {
        let (lo, hi) = (r.min_abs_nonzero, r.max_abs);
        let pool = [
            0.0,
            -0.0,
            lo,
            -lo,
            hi,
            -hi,
            lo * (1.0 - 1e-16),
            hi * (1.0 + 1e-15),
            0.5 * (lo + hi),
            -0.5 * (lo + hi),
            1e6,
            1e6 * (1.0 + 1e-15),
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1.0,
        ];
        let ok = |v: f64| {
            v.is_finite() && v.abs() <= 1e6 && (v == 0.0 || (v.abs() >= lo && v.abs() <= hi))
        };
        for _ in 0..4000 {
            let n = (rng.uniform_open() * 41.0) as usize;
            // Mostly good chunks, so that the whole-chunk pass is exercised both ways.
            let rate = if rng.uniform_open() < 0.5 { 0.0 } else { 0.05 };
            let good: Vec<f64> = pool.iter().copied().filter(|&v| ok(v)).collect();
            let chunk: Vec<f64> = (0..n)
                .map(|_| {
                    if rng.uniform_open() < rate {
                        pool[(rng.uniform_open() * pool.len() as f64) as usize % pool.len()]
                    } else {
                        good[(rng.uniform_open() * good.len() as f64) as usize % good.len()]
                    }
                })
                .collect();
            let first = (rng.uniform_open() * 1000.0) as usize;
            let got = r.check(&chunk, first);
            // The first sample that is not finite or above 1e6, else the first outside the
            // declared range.
            let first_bad = chunk
                .iter()
                .position(|&v| !(v.is_finite() && v.abs() <= 1e6))
                .or_else(|| chunk.iter().position(|&v| !ok(v)));
            match first_bad {
                None => assert!(got.is_ok(), "{chunk:?} in [{lo}, {hi}]: {got:?}"),
                Some(k) => {
                    let e = got.expect_err("a bad speed passed").to_string();
                    assert!(
                        e.contains(&format!("sample {} ", first + k)),
                        "{e} for {chunk:?}"
                    );
                }
            }
        }
    }
}
