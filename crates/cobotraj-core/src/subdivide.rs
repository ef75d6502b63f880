//! The planned polyline: the input's distinct points with linear points on every segment, so
//! that the quintic fit of stage 5 meets points dense and even enough to follow the path.
//!
//! ```text
//!  input ──► merge duplicates ──► per point the piece size it wants:     ──► pieces per segment,
//!  points    (Polyline)           min(neighbouring lengths, l_step),        graded from both ends
//!                                 v_max²/(8 a_max) at the ends and at       (growth ≤ 1.5x), the
//!                                 sharp corners, 0.05 mm at reversals,      middle shared evenly
//!                                 1 mm at corners of 106° and more
//!                                 and a_max³/j_max² at the ends
//!                                 (jerk_limited), and what the path
//!                                 tolerance allows
//!  ──► graded across the input points (neighbouring pieces within 2x)
//! ```
//! On a position path, a point closer than `ABSORB_SHARE · tolerance` to the last point kept
//! is absorbed into it before the pieces are sized ([`Polyline::absorbing`]): a segment that
//! short would grade its neighbours' pieces down to its own length. The slack this leaves
//! between the polyline and the input's is taken off the tolerance here and by the smoothing,
//! and added to the certificate's deviations.
//! **The path tolerance.** The fit rounds a vertex by about `ROUNDING_PER_MM_RAD · min(turn,
//! ROUNDING_TURN_CAP_RAD) · h` for pieces of `h` mm next to it (turn in rad), whatever the
//! speed: slowing down hardly changes where an interpolating spline goes, shorter pieces do.
//! So the pieces next to every vertex are sized for the tolerance; where
//! the certificate still finds the tool outside it, the planner plans again with the pieces
//! there shortened (`tighten`, per input point).
//! A quintic through sparse or uneven points rings: four points on 50 mm with a reversal once
//! took the tool 128 mm off the path, a 60 mm segment beside 0.5 mm ones swung a joint 12 % of
//! its range past its bound. The maps between input and planned points let every error name the
//! caller's index.

use crate::error::{PlanError, Result};
use crate::options::PlanOptions;
use crate::path::{Point, Polyline};
use crate::profile::ProfileKind;
use crate::tolerances::{
    ABSORB_SHARE, CORNER_K, DUPLICATE_MM, END_PIECE_TURN_K, GRADE_BISECTIONS, GRADE_RATIO, MAX_PIECE_MM, PAIR_PIECES,
    PAIR_PIECE_SHARE, PAPER_STOP_K, PIECE_COUNT_SLACK, REVERSAL_K, REVERSAL_PIECE_MM, ROUNDING_PER_MM_RAD,
    ROUNDING_TURN_CAP_RAD, SLOW_CORNER_PIECE_MM,
};

/// The planned polyline and its maps to and from the input points.
#[derive(Debug, Clone)]
pub struct PlannedPath {
    /// The distinct input points plus the linear points.
    pub path: Polyline,
    /// For every input point, the index of its planned point.
    pub input_to_planned: Vec<usize>,
    /// For every planned point, the first input point mapped to it, or for a linear point the
    /// input point before it.
    pub planned_to_input: Vec<usize>,
    /// How far (mm) the polyline of the input points kept may be from the input polyline: the
    /// points absorbed into a neighbour ([`ABSORB_SHARE`]); 0 if none was.
    pub slack: f64,
}

impl PlannedPath {
    /// Subdivide `points` (see the module docs) for the limits, `l_step` and `tolerance` of
    /// `opts`, with the tolerance's piece size times `tighten[i]` (≤ 1) next to input point `i`;
    /// with `absorb`, the points within [`ABSORB_SHARE`] of the tolerance of the last point
    /// kept absorbed into it first ([`Polyline::absorbing`]; not for a pose path, whose points
    /// each carry an orientation).
    pub fn new(points: &[Point], opts: &PlanOptions, tighten: &[f64], absorb: bool) -> Result<PlannedPath> {
        let (path, input_to_planned, slack) = planned_path(points, opts, tighten, absorb)?;
        let mut planned_to_input = vec![0usize; path.n_points()];
        for (inp, &pl) in input_to_planned.iter().enumerate().rev() {
            planned_to_input[pl] = inp;
        }
        for i in 1..planned_to_input.len() {
            if input_to_planned[planned_to_input[i]] != i {
                planned_to_input[i] = planned_to_input[i - 1];
            }
        }
        Ok(PlannedPath { path, input_to_planned, planned_to_input, slack })
    }

    /// The planned points alone, the rest dropped.
    pub fn into_points(self) -> Vec<Point> {
        self.path.points
    }

    /// The input point at or before planned point `k`.
    pub fn input_at(&self, k: usize) -> usize {
        self.planned_to_input[k.min(self.planned_to_input.len() - 1)]
    }

    /// Planned point `k` is an input point (not a linear point).
    pub fn is_input_point(&self, k: usize) -> bool {
        self.input_to_planned.get(self.input_at(k)) == Some(&k)
    }

    /// The first input point after span `k` of the planned path (the last input point at most).
    pub fn input_after_span(&self, k: usize) -> usize {
        self.input_to_planned.partition_point(|&pl| pl <= k).min(self.input_to_planned.len() - 1)
    }

    /// Re-point an error about planned point `i` to the first input point that became it.
    pub fn at_input(&self, e: PlanError) -> PlanError {
        let remap = |i: usize| self.planned_to_input.get(i).copied().unwrap_or(i);
        let fix = |m: String, i: usize, j: usize| m.replacen(&format!("point {i} "), &format!("point {j} "), 1);
        match e {
            PlanError::UnreachablePoint { message, index } => {
                let j = remap(index);
                PlanError::UnreachablePoint { message: fix(message, index, j), index: j }
            }
            PlanError::JointRange { message, index, joint } => {
                let j = remap(index);
                PlanError::JointRange { message: fix(message, index, j), index: j, joint }
            }
            PlanError::Singularity { message, index, condition } => {
                let j = remap(index);
                PlanError::Singularity { message: fix(message, index, j), index: j, condition }
            }
            PlanError::BranchJump { message, index, joint } => {
                let j = remap(index);
                PlanError::BranchJump { message: fix(message, index, j), index: j, joint }
            }
            other => other,
        }
    }
}

/// The longest pieces (mm) next to a vertex turning by `turn` (rad; `ROUNDING_TURN_CAP_RAD` is
/// the sharpest the model counts) that keep the fit's rounding within `tolerance` (mm).
pub fn tolerance_piece(tolerance: f64, turn: f64) -> f64 {
    tolerance / (ROUNDING_PER_MM_RAD * turn.min(ROUNDING_TURN_CAP_RAD))
}

/// `jerk_limited`: the first and last pieces' length (mm), `a_max³ / j_max²`: six times the
/// distance of the jerk ramp from rest, so the piece lasts about two ramps
/// ([`END_PIECE_TURN_K`] says where it is not used). `None` for the paper profile.
pub fn end_piece(opts: &PlanOptions) -> Option<f64> {
    match (opts.profile, opts.j_max) {
        (ProfileKind::JerkLimited, Some(j)) => Some(opts.a_max.powi(3) / (j * j)),
        _ => None,
    }
}

/// The turn (rad) at interior point `i` of `poly`, from its `K = 2 sin(turn / 2)` (Eq. 6); 0 at
/// the ends.
fn vertex_turn(poly: &Polyline, i: usize) -> f64 {
    match i > 0 && i < poly.n_segments() {
        true => 2.0 * (0.5 * poly.turn_at(i)).min(1.0).asin(),
        false => 0.0,
    }
}

/// Positions (from 0, excluding `l`) of the pieces of a segment of length `l` whose pieces start
/// at size `h0`, end at size `h1`, never exceed `hmax`, and grow by at most 1.5x from piece to
/// piece: graded from both ends towards the middle, the middle gap shared out evenly.
fn pieces(l: f64, h0: f64, h1: f64, hmax: f64, out: &mut Vec<f64>) {
    const GROWTH: f64 = 1.5;
    let (h0, h1) = (h0.min(hmax), h1.min(hmax));
    if h0 >= 0.5 * l.min(2.0 * hmax) && h1 >= 0.5 * l.min(2.0 * hmax) {
        // Neighbours at least half as long: equal pieces of at most hmax.
        let c = (l / hmax - PIECE_COUNT_SLACK).ceil().max(1.0) as usize;
        out.extend((0..c).map(|k| l * k as f64 / c as f64));
        return;
    }
    let (mut left, mut a) = (vec![0.0], h0);
    while left[left.len() - 1] + a < 0.5 * l {
        left.push(left[left.len() - 1] + a);
        a = (a * GROWTH).min(hmax);
    }
    let (mut right, mut b) = (vec![l], h1);
    while right[right.len() - 1] - b > 0.5 * l {
        right.push(right[right.len() - 1] - b);
        b = (b * GROWTH).min(hmax);
    }
    // The gap in the middle: merged into the last left piece if small, else shared out.
    let last_piece = |v: &Vec<f64>| if v.len() > 1 { (v[v.len() - 1] - v[v.len() - 2]).abs() } else { f64::INFINITY };
    let (pl, pr) = (last_piece(&left), last_piece(&right));
    let mut gap = right[right.len() - 1] - left[left.len() - 1];
    if left.len() > 1 && gap < 0.5 * pl.min(pr) {
        left.pop();
        gap = right[right.len() - 1] - left[left.len() - 1];
    }
    let c = (gap / pl.min(pr).min(hmax) - PIECE_COUNT_SLACK).ceil().max(1.0) as usize;
    let s0 = left[left.len() - 1];
    out.extend_from_slice(&left);
    out.extend((1..c).map(|k| s0 + gap * k as f64 / c as f64));
    out.extend(right[1..].iter().rev());
}

/// The pieces of every segment, flat: segment `i`'s lengths (mm), in order, are
/// `lens[starts[i]..starts[i + 1]]` (one vector for the path, not one per segment).
#[derive(Debug, Clone, PartialEq)]
struct Pieces {
    lens: Vec<f64>,
    starts: Vec<usize>,
}

impl Pieces {
    /// Segment `i`'s piece lengths.
    fn segment(&self, i: usize) -> &[f64] {
        &self.lens[self.starts[i]..self.starts[i + 1]]
    }

    /// Every piece in the opposite order, segments and pieces within them.
    fn reverse(&mut self) {
        self.lens.reverse();
        let total = self.lens.len();
        self.starts = self.starts.iter().rev().map(|&s| total - s).collect();
    }
}

/// Split pieces so that no piece is more than [`GRADE_RATIO`] times either neighbour, across
/// the input points too. [`pieces`] grades a segment towards the sizes its ends want, but
/// shares its middle out at the smaller end's size, so a segment of short pieces can end next
/// to a single long one. Only splits: every piece stays as short as the tolerance asked. A
/// forward pass bounds the growth, a backward pass (the same on the pieces reversed) the
/// shrinking; the backward pass's pieces are no longer than those they split, which keeps the
/// forward pass's bound.
fn grade(p: &mut Pieces) {
    grade_forward(p);
    // The backward pass splits a piece only where it is too long for the one after it; most
    // paths have none, and then need no reversal (two copies of the pieces).
    if p.lens.windows(2).any(|w| !fits(w[0], w[1])) {
        p.reverse();
        grade_forward(p);
        p.reverse();
    }
}

/// A piece of length `l` may follow one of length `prev` without a split.
fn fits(l: f64, prev: f64) -> bool {
    l <= GRADE_RATIO * prev * (1.0 + PIECE_COUNT_SLACK)
}

/// One pass of [`grade`]: every piece more than [`GRADE_RATIO`] times the one before it split
/// into a geometric run from that one.
fn grade_forward(p: &mut Pieces) {
    let mut prev = f64::INFINITY;
    // Most paths need no split: then the pieces stay as they are, without a new vector.
    if p.lens.iter().all(|&l| fits(l, std::mem::replace(&mut prev, l))) {
        return;
    }
    prev = f64::INFINITY;
    let mut lens = Vec::with_capacity(p.lens.len() + p.lens.len() / 8);
    let mut starts = Vec::with_capacity(p.starts.len());
    for w in p.starts.windows(2) {
        starts.push(lens.len());
        for &l in &p.lens[w[0]..w[1]] {
            if fits(l, prev) {
                lens.push(l);
                prev = l;
                continue;
            }
            // `prev r, prev r², ..., prev r^m`: m the fewest with r = GRADE_RATIO that reach
            // l, then r in (1/GRADE_RATIO, GRADE_RATIO] so that they sum to l.
            let x = l / prev;
            let (mut m, mut reach, mut g) = (0i32, 0.0, 1.0);
            while reach < x {
                g *= GRADE_RATIO;
                reach += g;
                m += 1;
            }
            let total = |r: f64| (1..=m).map(|k| r.powi(k)).sum::<f64>();
            let (mut lo, mut hi) = (1.0 / GRADE_RATIO, GRADE_RATIO);
            for _ in 0..GRADE_BISECTIONS {
                let mid = 0.5 * (lo + hi);
                if total(mid) < x {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let r = 0.5 * (lo + hi);
            // The bisection's last bits: the pieces still sum to l.
            let unit = l / total(r);
            lens.extend((1..=m).map(|k| unit * r.powi(k)));
            prev = unit * r.powi(m);
        }
    }
    starts.push(lens.len());
    *p = Pieces { lens, starts };
}

/// Pieces per speed-change distance `v_max² / a_max` next to a point where the speed changes
/// hard (the ends, reversals, sharp corners). With slow, brisk limits (1e-3 mm/s, 1e6 mm/s²)
/// the tool reaches full speed within nanometres, and a quintic through points millimetres
/// apart cannot follow that: from rest its peak speed is 15/8 of its mean, which the global
/// time scale then pays for (measured: 1.87x the Cartesian time on a 1 mm line).
pub const PIECES_PER_SPEED_CHANGE: f64 = 8.0;

/// The polyline to plan: the input's distinct points with linear points on the segments, so
/// that pieces are at most `l_step` (default [`MAX_PIECE_MM`]), grade smoothly between
/// neighbours, shrink to [`REVERSAL_PIECE_MM`] where the path turns back on itself and to
/// `v_max² / (PIECES_PER_SPEED_CHANGE a_max)` where the speed changes hard; and for every input
/// point the index of its planned point.
fn planned_path(points: &[Point], opts: &PlanOptions, tighten: &[f64], absorb: bool) -> Result<(Polyline, Vec<usize>, f64)> {
    let poly = Polyline::new(points)?;
    let (poly, slack) = match absorb {
        true => poly.absorbing(ABSORB_SHARE * opts.tolerance),
        false => (poly, 0.0),
    };
    // The fit's rounding gets what the absorbed points leave of the tolerance.
    let tolerance = opts.tolerance - slack;
    let (n, m) = (poly.n_points(), poly.n_segments());
    // Per merged point the smallest factor of the input points merged into it.
    let mut factor = vec![1.0f64; n];
    for (i, &k) in poly.input_to_merged.iter().enumerate() {
        factor[k] = factor[k].min(tighten.get(i).copied().unwrap_or(1.0));
    }
    let hmax = opts.l_step.unwrap_or(MAX_PIECE_MM);
    let h_speed_change = opts.v_max * opts.v_max / (PIECES_PER_SPEED_CHANGE * opts.a_max);
    // Piece size wanted at every point: its neighbouring segments' length, small at reversals.
    let mut h_point = vec![0.0; n];
    let mut h_tol = vec![f64::INFINITY; n];
    for i in 0..n {
        let l_in = if i > 0 { poly.lengths[i - 1] } else { f64::INFINITY };
        let l_out = if i < m { poly.lengths[i] } else { f64::INFINITY };
        let mut h = l_in.min(l_out).min(hmax);
        // Never below a few merge distances, so that no piece is merged away.
        let floor = (4.0 * DUPLICATE_MM).min(h);
        let k = if i > 0 && i < m {
            poly.turn_at(i) // Eq. 6
        } else {
            f64::INFINITY // the ends: at rest
        };
        if k >= CORNER_K {
            h = h.min(h_speed_change.max(floor));
        }
        if k >= PAPER_STOP_K && k.is_finite() && opts.profile == ProfileKind::JerkLimited {
            h = h.min(SLOW_CORNER_PIECE_MM).max(floor);
        }
        if k >= REVERSAL_K && k.is_finite() {
            h = h.min(REVERSAL_PIECE_MM).min(l_in.min(l_out) / 4.0).max(floor);
        }
        // The tolerance's piece size (module docs). Once the certificate asked for it, also
        // at the ends, where the tool is at rest, and wherever the position hardly turns: an
        // orientation that starts or stops turning there is rounded by the fit like a corner.
        let turn = if k.is_finite() { vertex_turn(&poly, i) } else { 0.0 };
        let turn = if factor[i] < 1.0 { turn.max(ROUNDING_TURN_CAP_RAD) } else { turn };
        if turn > 0.0 {
            h_tol[i] = tolerance_piece(factor[i] * tolerance, turn).max(floor);
            // Two turns within two pieces of each other: their roundings add up.
            let pair = |j: usize, l: f64| vertex_turn(&poly, j) >= ROUNDING_TURN_CAP_RAD && l <= PAIR_PIECES * h_tol[i];
            if turn >= ROUNDING_TURN_CAP_RAD && ((i > 0 && pair(i - 1, l_in)) || (i < m && pair(i + 1, l_out))) {
                h_tol[i] = (PAIR_PIECE_SHARE * h_tol[i]).max(floor);
            }
            h = h.min(h_tol[i]);
        }
        // jerk_limited, at the ends (at rest): the first piece lasts about two jerk ramps.
        if let (false, Some(h_end)) = (k.is_finite(), end_piece(opts)) {
            let other = if i == 0 { 1 } else { m - 1 };
            let turns = other > 0 && other < m && poly.turn_at(other) >= END_PIECE_TURN_K;
            if !turns || l_in.min(l_out) >= 2.0 * h {
                h = h.min(h_end).max(floor);
            }
        }
        h_point[i] = h;
    }
    let mut segs = Pieces { lens: Vec::with_capacity(n), starts: Vec::with_capacity(m + 1) };
    let mut at = Vec::new();
    let mut seg: Vec<f64> = Vec::new();
    for i in 0..m {
        let l = poly.lengths[i];
        at.clear();
        // Equal pieces (neighbours at least half as long) must also keep to the tolerance's size.
        let t = h_tol[i].min(h_tol[i + 1]);
        let seg_max = if t >= 0.5 * l { hmax.min(l).min(t) } else { hmax.min(l) };
        pieces(l, h_point[i], h_point[i + 1], seg_max, &mut at);
        at.push(l);
        // A piece shorter than the merge distance (rounding at a segment's end) would be merged
        // away by the polyline anyway: it joins its neighbour here, before the grading sees it.
        seg.clear();
        for w in at.windows(2) {
            match seg.last_mut() {
                Some(last) if w[1] - w[0] < DUPLICATE_MM => *last += w[1] - w[0],
                _ => seg.push(w[1] - w[0]),
            }
        }
        if seg.len() > 1 && seg[0] < DUPLICATE_MM {
            let first = seg.remove(0);
            seg[0] += first;
        }
        segs.starts.push(segs.lens.len());
        segs.lens.extend_from_slice(&seg);
    }
    segs.starts.push(segs.lens.len());
    grade(&mut segs);
    let mut pts = Vec::with_capacity(segs.lens.len() + 1);
    let mut merged_to_planned = Vec::with_capacity(n);
    for i in 0..m {
        let seg = segs.segment(i);
        merged_to_planned.push(pts.len());
        let (p0, u) = (poly.points[i], poly.units[i]);
        let mut s = 0.0;
        for h in seg {
            pts.push([p0[0] + u[0] * s, p0[1] + u[1] * s, p0[2] + u[2] * s]);
            s += h;
        }
    }
    merged_to_planned.push(pts.len());
    pts.push(poly.points[n - 1]);
    let planned = Polyline::new(&pts)?;
    // Through the planned polyline's own merge map, in case rounding merged a piece.
    let map = poly.input_to_merged.iter().map(|&m| planned.input_to_merged[merged_to_planned[m]]).collect();
    Ok((planned, map, slack))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// [`grade`] of the pieces `segs` (per segment), per segment.
    fn graded(segs: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let mut starts = vec![0];
        for s in segs {
            starts.push(starts[starts.len() - 1] + s.len());
        }
        let mut p = Pieces { lens: segs.concat(), starts };
        grade(&mut p);
        (0..segs.len()).map(|i| p.segment(i).to_vec()).collect()
    }

    proptest! {
        #[test]
        fn grading_bounds_every_neighbour_ratio_and_only_splits(
            segs in prop::collection::vec(prop::collection::vec(1e-5f64..2.0, 1..6), 1..12)
        ) {
            let graded = graded(&segs);
            let flat: Vec<f64> = graded.iter().flatten().copied().collect();
            for w in flat.windows(2) {
                let r = w[0].max(w[1]) / w[0].min(w[1]);
                prop_assert!(r <= GRADE_RATIO * (1.0 + 1e-9), "{w:?} in {graded:?}");
            }
            for (a, b) in segs.iter().zip(&graded) {
                let (sa, sb) = (a.iter().sum::<f64>(), b.iter().sum::<f64>());
                prop_assert!((sa - sb).abs() <= 1e-12 * sa, "{sa} -> {sb}");
                let longest = a.iter().copied().fold(0.0, f64::max);
                prop_assert!(b.iter().all(|&h| h <= longest * (1.0 + 1e-12)), "{a:?} -> {b:?}");
            }
        }
    }

    #[test]
    fn short_pieces_next_to_a_long_segment_are_graded_regression() {
        // A hand sketch: four 0.24 mm pieces before a vertex, then one 1.32 mm segment (the fit
        // rang there to 1.16 a_m).
        let segs = graded(&[vec![0.222, 0.333, 0.236, 0.236, 0.236], vec![1.323], vec![1.067]]);
        assert_eq!(segs[0], vec![0.222, 0.333, 0.236, 0.236, 0.236]);
        let s1 = &segs[1];
        assert!(s1.len() == 2 && s1[0] <= 2.0 * 0.236 + 1e-12 && (s1.iter().sum::<f64>() - 1.323).abs() < 1e-12, "{s1:?}");
        assert_eq!(segs[2], vec![1.067]);
    }
}
