//! Contour error: the distance from the actual tool point to the programmed
//! path (a polyline), not to where the tool should be at that instant.
//!
//! The planner gives the path as vertices `P_0 … P_{m−1}` and, per tick, the
//! segment `j0 = path_index[k]` on which the setpoint `c` lies. The distance
//! to a segment `A→B` is `|p − (A + τ (B − A))|` with
//! `τ = clamp(((p − A)·(B − A)) / |B − A|², 0, 1)` (the nearest point of the
//! segment; a zero-length segment is its end point).
//!
//! Search window: any path point `q` nearer to `p` than `c` satisfies
//! `|q − c| ≤ |q − p| + |p − c| ≤ 2 |p − c|`, so only the part of the path
//! within `2 |p − c|` of the setpoint matters. The search walks the segments
//! backwards and forwards from `j0` until the arc length from `c` exceeds
//! `2 |p − c|` (arc length ≥ chord, so this covers that ball wherever the path
//! does not fold back within it), capped at [`MAX_SEGMENTS`] each way. Parts
//! of the path further along (a later pass over the same place) are not
//! candidates: the contour error is local to where the program is.
//!
//! Rapids: a G0 is a positioning move, not a contour the part keeps (LinuxCNC plans it
//! with no path tolerance at all, and the tool is above the stock on it or should be).
//! The polyline may mark its segments that are rapids ([`Polyline::set_rapids`]); a
//! tick whose setpoint lies on one is a rapid tick ([`Polyline::on_rapid`]), and the job
//! keeps its contour error apart from the feed moves' (`JobSim::max_rapid_contour_error`).

/// Most segments searched on each side of the setpoint's segment.
pub const MAX_SEGMENTS: usize = 4096;

/// The programmed polyline with its cumulative arc length.
#[derive(Debug, Clone)]
pub struct Polyline {
    pts: Vec<[f64; 3]>,
    /// `s[j]`: arc length from `P_0` to `P_j`, m.
    s: Vec<f64>,
    /// `rapid[j]`: segment `j` is (part of) a rapid move; empty where none is marked.
    rapid: Vec<bool>,
}

#[inline]
fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Polyline {
    /// Polyline through `pts` (at least one point).
    pub fn new(pts: Vec<[f64; 3]>) -> Self {
        let mut s = Vec::with_capacity(pts.len());
        let mut acc = 0.0;
        for (j, p) in pts.iter().enumerate() {
            if j > 0 {
                let d = sub(p, &pts[j - 1]);
                acc += dot(&d, &d).sqrt();
            }
            s.push(acc);
        }
        Polyline {
            pts,
            s,
            rapid: Vec::new(),
        }
    }

    /// Mark the path's rapid segments: `rapid[j]` for segment `j`, one flag per
    /// segment (`Err((given, segments))` otherwise, the path unchanged).
    pub fn set_rapids(&mut self, rapid: Vec<bool>) -> Result<(), (usize, usize)> {
        if rapid.len() != self.segments() {
            return Err((rapid.len(), self.segments()));
        }
        self.rapid = rapid;
        Ok(())
    }

    /// Whether the setpoint `at` lies on a rapid segment.
    #[inline]
    pub fn on_rapid(&self, at: &Setpoint) -> bool {
        self.rapid.get(at.j0).copied().unwrap_or(false)
    }

    /// Number of segments (0 for a single point).
    pub fn segments(&self) -> usize {
        self.pts.len().saturating_sub(1)
    }

    /// Distance from `p` to segment `j` and the nearest point's parameter `τ`.
    #[inline]
    fn segment_distance(&self, j: usize, p: &[f64; 3]) -> (f64, f64) {
        let a = &self.pts[j];
        let b = &self.pts[(j + 1).min(self.pts.len() - 1)];
        let ab = sub(b, a);
        let ap = sub(p, a);
        let len2 = dot(&ab, &ab);
        let tau = if len2 > 0.0 {
            (dot(&ap, &ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d = [
            ap[0] - tau * ab[0],
            ap[1] - tau * ab[1],
            ap[2] - tau * ab[2],
        ];
        (dot(&d, &d).sqrt(), tau)
    }

    /// Distance from the tool point `p` to the path near the setpoint `c`,
    /// which lies on segment `j0` (see the module doc for the window).
    #[inline(always)]
    pub fn distance(&self, p: &[f64; 3], c: &[f64; 3], j0: usize) -> f64 {
        self.distance_from(&self.setpoint(c, j0), p)
    }

    /// The setpoint `c` on segment `j0`, located once for the distances of several
    /// points from the path near it ([`Polyline::distance_from`]).
    #[inline(always)]
    pub fn setpoint(&self, c: &[f64; 3], j0: usize) -> Setpoint {
        let nseg = self.segments();
        if nseg == 0 {
            return Setpoint {
                c: *c,
                j0: 0,
                s_c: 0.0,
                off: 0.0,
            };
        }
        let j0 = j0.min(nseg - 1);
        let (off, tau_c) = self.segment_distance(j0, c);
        let s_c = self.s[j0] + tau_c * (self.s[j0 + 1] - self.s[j0]);
        Setpoint {
            c: *c,
            j0,
            s_c,
            off,
        }
    }

    /// [`Polyline::distance`] of `p` from the path near the setpoint `at`.
    #[inline(always)]
    pub fn distance_from(&self, at: &Setpoint, p: &[f64; 3]) -> f64 {
        let nseg = self.segments();
        if nseg == 0 {
            let d = sub(p, &self.pts[0]);
            return dot(&d, &d).sqrt();
        }
        let pc = sub(p, &at.c);
        self.search(at, p, 2.0 * dot(&pc, &pc).sqrt())
    }

    /// [`Polyline::distance_from`] where it may exceed `floor`, `None` where it cannot.
    ///
    /// The setpoint's segment is among those searched, and its distance from `p` is at
    /// most `|p − c| + d(c, segment)` (the triangle inequality through `c`). Each of the
    /// three is computed to within a few ulps of the coordinates (≈ 1e-16 m on a machine's
    /// travel) and a relative 1e-15, so with a margin of 1e-9 relative and 1e-12 m that
    /// bound at or below `floor` means the computed distance is too: then a maximum that
    /// only takes a distance above it is the same without computing it.
    #[inline(always)]
    pub fn distance_above(&self, at: &Setpoint, p: &[f64; 3], floor: f64) -> Option<f64> {
        if self.segments() == 0 {
            return Some(self.distance_from(at, p));
        }
        let pc = sub(p, &at.c);
        let norm = dot(&pc, &pc).sqrt();
        if (norm + at.off) * (1.0 + 1e-9) + 1e-12 <= floor {
            return None;
        }
        Some(self.search(at, p, 2.0 * norm))
    }

    /// The nearest of the segments around the setpoint's within the arc `radius` of it.
    #[inline(always)]
    fn search(&self, at: &Setpoint, p: &[f64; 3], radius: f64) -> f64 {
        let (j0, s_c, nseg) = (at.j0, at.s_c, self.segments());
        let mut best = self.segment_distance(j0, p).0;
        // Backwards: segment j spans arc [s[j], s[j+1]]; stop once it lies wholly beyond the radius.
        let mut j = j0;
        while j > 0 && j0 - j < MAX_SEGMENTS && s_c - self.s[j] <= radius {
            j -= 1;
            best = best.min(self.segment_distance(j, p).0);
        }
        let mut j = j0;
        while j + 1 < nseg && j - j0 < MAX_SEGMENTS && self.s[j + 1] - s_c <= radius {
            j += 1;
            best = best.min(self.segment_distance(j, p).0);
        }
        best
    }
}

/// A setpoint located on the path ([`Polyline::setpoint`]): the point, its segment, its
/// arc length from the path's start and its distance from that segment (0 on a line's
/// segment, the chord's sag at most where an arc's polyline has it between vertices).
#[derive(Debug, Clone, Copy)]
pub struct Setpoint {
    c: [f64; 3],
    j0: usize,
    s_c: f64,
    off: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square path; points offset perpendicular to an edge by δ are δ away,
    /// near a corner the nearest edge wins, and beyond an end the end point.
    #[test]
    fn distances_to_a_square() {
        let sq = Polyline::new(vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ]);
        let d = sq.distance(&[0.5, 0.01, 0.0], &[0.5, 0.0, 0.0], 0);
        assert!((d - 0.01).abs() < 1e-15);
        // Setpoint already on the second edge, tool lagging on the first.
        let d = sq.distance(&[0.97, -0.002, 0.0], &[1.0, 0.05, 0.0], 1);
        assert!((d - 0.002).abs() < 1e-15, "{d}");
        // Inside the corner: 0.01 from both edges.
        let d = sq.distance(&[0.99, 0.01, 0.0], &[1.0, 0.0, 0.0], 0);
        assert!((d - 0.01).abs() < 1e-15);
        // Past the last point.
        let d = sq.distance(&[-0.03, 1.04, 0.0], &[0.0, 1.0, 0.0], 2);
        assert!((d - 0.05).abs() < 1e-15);
    }

    /// A circle densified into 2000 chords: a point at radius R + δ is δ
    /// (minus the chord sag, below 1e-6 R here) from the polyline.
    #[test]
    fn offset_circle() {
        let n = 2000;
        let r = 0.01;
        let pts: Vec<[f64; 3]> = (0..=n)
            .map(|k| {
                let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                [r * a.cos(), r * a.sin(), 0.0]
            })
            .collect();
        let sag = r * (1.0 - (std::f64::consts::PI / n as f64).cos());
        let path = Polyline::new(pts.clone());
        for k in (0..n).step_by(37) {
            let a = 2.0 * std::f64::consts::PI * (k as f64 + 0.5) / n as f64;
            let p = [(r + 20e-6) * a.cos(), (r + 20e-6) * a.sin(), 0.0];
            let d = path.distance(&p, &pts[k], k);
            assert!(d >= 20e-6 - 1e-15 && d <= 20e-6 + sag + 1e-15, "{d}");
        }
    }

    /// `distance_above` against the full distance on a zig-zag of short and long
    /// segments and a densified arc (setpoints off their chords), points from on the path
    /// to a few mm off, floors on both sides of each distance, down to a few ulps of it:
    /// `None` only where the distance is at or below the floor, else the same bits.
    #[test]
    fn distance_above_is_the_distance_wherever_it_exceeds_the_floor() {
        let mut rng = crate::rng::Rng::new(7);
        let mut pts = vec![[0.1, 0.2, -0.01]];
        for k in 0..200 {
            let step = if k % 3 == 0 { 2e-3 } else { 1e-5 };
            let last = pts[pts.len() - 1];
            let a = rng.uniform_open() * std::f64::consts::TAU;
            pts.push([last[0] + step * a.cos(), last[1] + step * a.sin(), last[2]]);
        }
        for k in 1..=100 {
            let a = k as f64 * 0.01;
            pts.push([0.05 + 0.02 * a.cos(), 0.05 + 0.02 * a.sin(), -0.02]);
        }
        let path = Polyline::new(pts.clone());
        let (mut skipped, mut kept) = (0, 0);
        for i in 0..20_000 {
            let j = i % path.segments();
            let (a, b) = (pts[j], pts[j + 1]);
            let tau = rng.uniform_open();
            let mut c: [f64; 3] = std::array::from_fn(|q| a[q] + tau * (b[q] - a[q]));
            if j >= 201 {
                // On the arc itself, not its chord.
                let ang = (j as f64 - 200.0 + tau) * 0.01;
                c = [0.05 + 0.02 * ang.cos(), 0.05 + 0.02 * ang.sin(), -0.02];
            }
            let off = 10f64.powf(-9.0 + 6.0 * rng.uniform_open());
            let p = [
                c[0] + off * rng.normal(),
                c[1] + off * rng.normal(),
                c[2] + off * rng.normal(),
            ];
            let at = path.setpoint(&c, j);
            let d = path.distance_from(&at, &p);
            assert_eq!(d.to_bits(), path.distance(&p, &c, j).to_bits());
            let scale = [
                0.5,
                0.999_999,
                1.0 - 1e-15,
                1.0,
                1.0 + 1e-15,
                1.000_001,
                2.0,
            ][i % 7];
            let floor = d * scale;
            match path.distance_above(&at, &p, floor) {
                None => {
                    assert!(d <= floor, "{d:e} skipped above the floor {floor:e}");
                    skipped += 1;
                }
                Some(e) => {
                    assert_eq!(e.to_bits(), d.to_bits());
                    kept += 1;
                }
            }
        }
        // Floors well above the distance skip it (those of 2d, where d is the setpoint's
        // own distance to within its sag); the others are computed.
        assert!(
            skipped > 2000 && kept > 12_000,
            "{skipped} skipped, {kept} kept"
        );
    }
}
