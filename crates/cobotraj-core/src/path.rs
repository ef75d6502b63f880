//! The input path: its checks, merging of repeated points, the turn at a break point (Eq. 6),
//! and the generated paths (the reference path, a benchmark spiral).
//!
//! A path is a polyline of points in mm. Consecutive points closer than
//! [`DUPLICATE_MM`](crate::tolerances::DUPLICATE_MM) are merged before anything divides by a
//! segment length; `input_to_merged` keeps the map back to the caller's indices so that every
//! result can be reported per input point.

use crate::checks::{Found, ProblemKind};
use crate::error::{PlanError, Result};
use crate::tolerances::{DUPLICATE_MM, MAX_COORD_MM, MAX_PLANNED_POINTS, MAX_SPIRAL_POINTS, MIN_L_STEP_MM, PARALLEL_MIN_POINTS};
use rayon::prelude::*;

pub type Point = [f64; 3];

/// A validated polyline of at least two distinct points (mm).
#[derive(Debug, Clone)]
pub struct Polyline {
    /// The distinct points, in order.
    pub points: Vec<Point>,
    /// `lengths[i]` is the length of segment `i` (points `i` → `i + 1`), mm. Always > DUPLICATE_MM.
    pub lengths: Vec<f64>,
    /// `units[i]` is the unit direction of segment `i`.
    pub units: Vec<Point>,
    /// For every input point, the index of the merged point it became.
    pub input_to_merged: Vec<usize>,
}

/// The segment from `a` to `b`: its length (mm) and unit direction (NaN if they coincide).
#[inline]
fn segment(a: &Point, b: &Point) -> (f64, Point) {
    let l = distance(a, b);
    (l, [(b[0] - a[0]) / l, (b[1] - a[1]) / l, (b[2] - a[2]) / l])
}

pub fn distance(a: &Point, b: &Point) -> f64 {
    ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt()
}

/// Distance (mm) of `p` from the segment `a`–`b`.
pub fn distance_to_segment(p: &Point, a: &Point, b: &Point) -> f64 {
    distance_to_segment_sq(p, a, b).sqrt()
}

/// Squared distance (mm²) of `p` from the segment `a`–`b`.
#[inline]
pub fn distance_to_segment_sq(p: &Point, a: &Point, b: &Point) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let ap = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
    let u = if len2 > 0.0 { ((ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2]) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (ap[0] - u * ab[0]).powi(2) + (ap[1] - u * ab[1]).powi(2) + (ap[2] - u * ab[2]).powi(2)
}

/// Distance (mm) of `x` from the segments `span - 1 ..= span + 1` of the polyline `points` (the
/// segments a spline span `span` through the points can be nearest to): an upper bound of its
/// distance from the whole polyline.
pub fn deviation_near(points: &[Point], span: usize, x: &Point) -> f64 {
    let last = points.len() - 2;
    let (lo, hi) = (span.min(last).saturating_sub(1), (span + 1).min(last));
    (lo..=hi).map(|k| distance_to_segment(x, &points[k], &points[k + 1])).fold(f64::INFINITY, f64::min)
}

/// The turn `K = |u_out - u_in|` between two unit directions (Eq. 6: the paper's differences of
/// direction cosines): 0 straight on, `sqrt(2)` at a right angle, 2 for a full reversal.
pub fn turn(u_in: &Point, u_out: &Point) -> f64 {
    distance(u_in, u_out)
}

/// The checks of a path alone (what [`Polyline::new`] needs): not empty, every coordinate
/// finite and inside [`MAX_COORD_MM`], at least two distinct points.
pub fn check_path(points: &[Point]) -> Result<()> {
    let mut found = Found::first();
    scan_points(points, &mut found);
    found.into_result()
}

/// Every coordinate of `p` finite and inside [`MAX_COORD_MM`]: [`point_error`] finds nothing.
#[inline]
pub fn in_envelope(p: &Point) -> bool {
    p.iter().all(|c| c.is_finite() && c.abs() <= MAX_COORD_MM)
}

/// Point `i` not finite or outside the envelope: its problem.
pub fn point_error(i: usize, p: &Point) -> Option<(ProblemKind, String)> {
    if in_envelope(p) {
        return None;
    }
    const AXES: [&str; 3] = ["x", "y", "z"];
    if let Some(k) = p.iter().position(|c| !c.is_finite()) {
        return Some((ProblemKind::NonFinite, format!("point {i} has a non-finite coordinate {} = {}", AXES[k], p[k])));
    }
    let k = p.iter().position(|c| c.abs() > MAX_COORD_MM)?;
    Some((
        ProblemKind::Envelope,
        format!("point {i} has {} = {:e} mm, outside the numeric envelope (|coordinate| <= {MAX_COORD_MM:e} mm)", AXES[k], p[k]),
    ))
}

/// The point checks into `found`; `None` if the path cannot be measured (empty or too few valid
/// distinct points), else the lengths of the segments between consecutive distinct valid points.
pub fn scan_points(points: &[Point], found: &mut Found) -> Option<Vec<f64>> {
    if points.is_empty() {
        found.invalid(ProblemKind::TooFewPoints, None, "the path is empty: give at least two distinct points".into());
        return None;
    }
    let mut lengths = Vec::new();
    let mut last: Option<Point> = None;
    let mut all_valid = true;
    for (i, p) in points.iter().enumerate() {
        if let Some((kind, message)) = point_error(i, p) {
            all_valid = false;
            found.invalid(kind, Some(i), message);
            if found.done() {
                return None;
            }
            continue;
        }
        match last {
            None => last = Some(*p),
            Some(q) => {
                let l = distance(&q, p);
                if l > DUPLICATE_MM {
                    lengths.push(l);
                    last = Some(*p);
                }
            }
        }
    }
    if lengths.is_empty() {
        let which = if all_valid { "" } else { " valid" };
        let message = match points.len() {
            1 => "the path has 1 point: give at least two distinct points (fewer than two distinct ones)".to_string(),
            n => format!("the path has {n} points but fewer than two distinct{which} ones (points closer than {DUPLICATE_MM} mm are one point)"),
        };
        found.invalid(ProblemKind::TooFewPoints, None, message);
        return None;
    }
    Some(lengths)
}

/// `l_step` (mm): finite, at least [`MIN_L_STEP_MM`]; and the points it makes on segments of
/// `lengths` (one per `l_step` and the ends) at most [`MAX_PLANNED_POINTS`]. The look-ahead's
/// linear points run it too.
pub fn check_l_step(l_step: f64, lengths: &[f64]) -> Result<()> {
    let mut found = Found::first();
    found.limit(None, "l_step", l_step, "mm", &(MIN_L_STEP_MM..=f64::MAX));
    if found.problems.is_empty() {
        count_planned_points(&mut found, lengths, l_step, 0.0);
    }
    found.into_result()
}

/// The points a path of segments `lengths` is cut into with pieces of at most `hmax` mm (the
/// distinct points plus the linear ones), plus `extra` more (the path tolerance's shorter pieces
/// and the grading's), against [`MAX_PLANNED_POINTS`].
pub fn count_planned_points(found: &mut Found, lengths: &[f64], hmax: f64, extra: f64) {
    let planned = 1.0 + lengths.iter().map(|l| (l / hmax).ceil()).sum::<f64>() + extra;
    if planned > MAX_PLANNED_POINTS {
        let total: f64 = lengths.iter().sum();
        found.invalid(
            ProblemKind::Envelope,
            None,
            format!(
                "the path ({total:.6e} mm, pieces of at most {hmax} mm) would be planned through about {planned:.3e} points, more than the numeric envelope's {MAX_PLANNED_POINTS:e}; give a larger l_step or tolerance"
            ),
        );
    }
}

impl Polyline {
    /// Validate `points` ([`check_path`]) and merge consecutive duplicates.
    ///
    /// Errors: a non-finite coordinate or one outside the envelope (names the point index and
    /// axis), fewer than two distinct points.
    pub fn new(points: &[Point]) -> Result<Self> {
        // One pass merges and checks every point; only a path that fails is scanned again, by
        // `check_path`, for its error (the same checks, so it finds one).
        let failed = || match check_path(points) {
            Err(e) => e,
            Ok(()) => PlanError::internal("a path that failed its point checks passed check_path"),
        };
        if points.first().is_none_or(|p| !in_envelope(p)) {
            return Err(failed());
        }
        if points.len() >= PARALLEL_MIN_POINTS {
            if let Some(poly) = Self::distinct(points) {
                return Ok(poly);
            }
        }
        let mut merged: Vec<Point> = Vec::with_capacity(points.len());
        let mut lengths = Vec::with_capacity(points.len());
        let mut units = Vec::with_capacity(points.len());
        let mut input_to_merged = Vec::with_capacity(points.len());
        merged.push(points[0]);
        input_to_merged.push(0);
        for p in &points[1..] {
            if !in_envelope(p) {
                return Err(failed());
            }
            let last = merged[merged.len() - 1];
            let (l, unit) = segment(&last, p);
            if l > DUPLICATE_MM {
                units.push(unit);
                lengths.push(l);
                merged.push(*p);
            }
            input_to_merged.push(merged.len() - 1);
        }
        if lengths.is_empty() {
            return Err(failed());
        }
        Ok(Polyline { points: merged, lengths, units, input_to_merged })
    }

    /// [`Polyline::new`] of a long path whose every point is in the envelope and apart from the
    /// one before it (the usual case): nothing merges, so every segment is measured on its own,
    /// side by side on rayon, with the serial pass's arithmetic (the same values). `None`
    /// otherwise: the serial pass then finds the merges or the error.
    fn distinct(points: &[Point]) -> Option<Self> {
        if !points.iter().all(in_envelope) {
            return None;
        }
        let (lengths, units): (Vec<f64>, Vec<Point>) = points
            .par_windows(2)
            .map(|w| segment(&w[0], &w[1]))
            .unzip();
        if !lengths.iter().all(|&l| l > DUPLICATE_MM) {
            return None;
        }
        Some(Polyline { points: points.to_vec(), lengths, units, input_to_merged: (0..points.len()).collect() })
    }

    /// This polyline with its short segments absorbed: every point closer than `within` (mm)
    /// to the last point kept is dropped and mapped to it, except the last point, which takes
    /// the place of a kept point closer than `within` before it (the first point always stays).
    /// Also returns the slack (mm, below `within`): no point of the new polyline is farther
    /// than that from this one. Where `U B_1 .. B_m V` became `U V` with every `B` within
    /// `within` of `U`, a point `U + t (V - U)` is `(1 - t) |U - B_m|` from `B_m + t (V - B_m)`
    /// on segment `B_m V`; where the last point `E` took the place of `K`, `K_0 + t (E - K_0)`
    /// is `t |E - K|` from `K_0 + t (K - K_0)` on segment `K_0 K`.
    pub fn absorbing(self, within: f64) -> (Polyline, f64) {
        let n = self.n_points();
        if !self.lengths.iter().any(|&l| l < within) {
            return (self, 0.0);
        }
        let mut kept: Vec<usize> = vec![0];
        // For every point, the index (into `kept`) of the point it became.
        let mut to_kept = Vec::with_capacity(n);
        to_kept.push(0usize);
        let mut slack = 0.0f64;
        for (i, p) in self.points.iter().enumerate().skip(1) {
            let d = distance(p, &self.points[kept[kept.len() - 1]]);
            if d >= within {
                kept.push(i);
            } else if i == n - 1 && kept.len() > 1 {
                // The path ends where the caller said: the last point replaces the kept one.
                let k = kept.len() - 1;
                kept[k] = i;
                slack = slack.max(d);
            } else if i < n - 1 {
                slack = slack.max(d);
            } else {
                kept.push(i); // every point within `within` of the first: the path keeps both ends
            }
            to_kept.push(kept.len() - 1);
        }
        let points: Vec<Point> = kept.iter().map(|&i| self.points[i]).collect();
        let (lengths, units): (Vec<f64>, Vec<Point>) = points.windows(2).map(|w| segment(&w[0], &w[1])).unzip();
        // The last point may have come back to within a merge distance of the kept one before
        // the one it replaced: then nothing is absorbed.
        if !lengths.iter().all(|&l| l > DUPLICATE_MM) {
            return (self, 0.0);
        }
        let input_to_merged = self.input_to_merged.iter().map(|&m| to_kept[m]).collect();
        (Polyline { points, lengths, units, input_to_merged }, slack)
    }

    pub fn n_points(&self) -> usize {
        self.points.len()
    }

    pub fn n_segments(&self) -> usize {
        self.lengths.len()
    }

    /// The turn `K` (Eq. 6) at interior point `i` (`0 < i < n_points - 1`): from segment `i - 1`
    /// into segment `i`.
    pub fn turn_at(&self, i: usize) -> f64 {
        turn(&self.units[i - 1], &self.units[i])
    }

    /// Spread a per-merged-point array back to one value per input point.
    pub fn to_input<T: Copy>(&self, merged: &[T]) -> Vec<T> {
        self.input_to_merged.iter().map(|&m| merged[m]).collect()
    }
}

enum Primitive {
    Line { from: [f64; 2], to: [f64; 2] },
    /// Anticlockwise arc: centre, radius, start and end angle in degrees.
    Arc { centre: [f64; 2], r: f64, from_deg: f64, to_deg: f64 },
}

/// The reference closed path (`docs/pages/reference-path.md`): 686 points in the z = 0
/// plane (mm), anticlockwise, the last equal to the first. Primitive `k` is split into `n_k`
/// equal intervals and a point is taken at the start of each.
pub fn reference_path() -> Vec<Point> {
    use Primitive::*;
    let table: [(Primitive, usize); 13] = [
        (Line { from: [260.0, -140.0], to: [420.0, -140.0] }, 100),
        (Arc { centre: [420.0, -100.0], r: 40.0, from_deg: -90.0, to_deg: 0.0 }, 39),
        (Line { from: [460.0, -100.0], to: [460.0, 40.0] }, 87),
        (Arc { centre: [400.0, 40.0], r: 60.0, from_deg: 0.0, to_deg: 90.0 }, 59),
        (Line { from: [400.0, 100.0], to: [340.0, 100.0] }, 37),
        (Arc { centre: [340.0, 90.0], r: 10.0, from_deg: 90.0, to_deg: 180.0 }, 10),
        (Line { from: [330.0, 90.0], to: [330.0, 50.0] }, 25),
        (Line { from: [330.0, 50.0], to: [280.0, 50.0] }, 31),
        (Line { from: [280.0, 50.0], to: [280.0, 110.0] }, 37),
        (Arc { centre: [240.0, 110.0], r: 40.0, from_deg: 0.0, to_deg: 180.0 }, 78),
        (Line { from: [200.0, 110.0], to: [200.0, -100.0] }, 131),
        (Arc { centre: [240.0, -100.0], r: 40.0, from_deg: 180.0, to_deg: 270.0 }, 39),
        (Line { from: [240.0, -140.0], to: [260.0, -140.0] }, 12),
    ];
    let mut out = Vec::with_capacity(686);
    for (prim, n) in table.iter() {
        for j in 0..*n {
            let f = j as f64 / *n as f64;
            out.push(match prim {
                Line { from, to } => {
                    [from[0] + (to[0] - from[0]) * f, from[1] + (to[1] - from[1]) * f, 0.0]
                }
                Arc { centre, r, from_deg, to_deg } => {
                    let th = (from_deg + (to_deg - from_deg) * f).to_radians();
                    [centre[0] + r * th.cos(), centre[1] + r * th.sin(), 0.0]
                }
            });
        }
    }
    out.push(out[0]);
    out
}

/// A reproducible benchmark path of `n` points (2 ≤ n ≤ [`MAX_SPIRAL_POINTS`]): an Archimedean
/// spiral of ten turns in the z = 0 plane, centre (330, 0) mm, radius from 60 to 140 mm (inside
/// the paper arm's reach).
pub fn spiral(n: usize) -> Result<Vec<Point>> {
    if !(2..=MAX_SPIRAL_POINTS).contains(&n) {
        return Err(crate::error::PlanError::invalid(format!(
            "a spiral has 2 to {MAX_SPIRAL_POINTS} points (at most {:.3} GB), got {n}",
            MAX_SPIRAL_POINTS as f64 * 24.0 / 1e9
        )));
    }
    Ok((0..n)
        .map(|i| {
            let f = i as f64 / (n - 1) as f64;
            let (th, r) = (f * 10.0 * std::f64::consts::TAU, 60.0 + 80.0 * f);
            [330.0 + r * th.cos(), r * th.sin(), 0.0]
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The largest distance of the points of `from` (sampled along its segments) from the
    /// polyline `to`.
    fn farthest(from: &[Point], to: &[Point]) -> f64 {
        let mut worst = 0.0f64;
        for w in from.windows(2) {
            for k in 0..=100 {
                let t = k as f64 / 100.0;
                let x = std::array::from_fn(|a| w[0][a] + t * (w[1][a] - w[0][a]));
                let d = to.windows(2).map(|s| distance_to_segment(&x, &s[0], &s[1])).fold(f64::INFINITY, f64::min);
                worst = worst.max(d);
            }
        }
        worst
    }

    #[test]
    fn short_segments_are_absorbed_within_the_slack() {
        // 1e-4 mm steps: inside, after a turn, as the last segment, and two in a row.
        let pts = [
            [0.0, 0.0, 0.0],
            [10.0, 0.0, 0.0],
            [10.0, 1e-4, 0.0],
            [10.0, 5.0, 0.0],
            [10.00007, 5.00007, 0.0],
            [10.00014, 5.0, 0.0],
            [15.0, 5.0, 0.0],
            [15.0, 5.0, 1e-4],
        ];
        let poly = Polyline::new(&pts).unwrap();
        let (abs, slack) = poly.clone().absorbing(1e-3);
        assert_eq!(abs.points, vec![pts[0], pts[1], pts[3], pts[5 + 2]]);
        assert_eq!(abs.input_to_merged, vec![0, 1, 1, 2, 2, 2, 3, 3]);
        assert!(slack > 0.0 && slack < 1e-3);
        // Every point of the absorbed polyline is within the slack of the input's.
        assert!(farthest(&abs.points, &poly.points) <= slack * (1.0 + 1e-9), "{} > {slack}", farthest(&abs.points, &poly.points));
        for (k, w) in abs.points.windows(2).enumerate() {
            assert!((abs.lengths[k] - distance(&w[0], &w[1])).abs() < 1e-12);
        }
        // Nothing shorter: the polyline as it was, bit for bit.
        let (same, none) = poly.clone().absorbing(1e-5);
        assert_eq!((same.points, same.input_to_merged, none), (poly.points.clone(), poly.input_to_merged.clone(), 0.0));
        // Two points closer than `within`: both stay.
        let (two, s2) = Polyline::new(&[pts[0], [1e-4, 0.0, 0.0]]).unwrap().absorbing(1e-3);
        assert_eq!((two.n_points(), s2), (2, 0.0));
    }

    #[test]
    fn reference_path_has_686_points_and_closes() {
        let p = reference_path();
        assert_eq!(p.len(), 686);
        assert_eq!(p[0], p[685]);
        // Consecutive primitives join: no gap larger than the longest interval (about 2.1 mm).
        let poly = Polyline::new(&p).unwrap();
        assert_eq!(poly.n_points(), 686);
        assert!(poly.lengths.iter().all(|&l| l > 0.2 && l < 2.2));
    }

    #[test]
    fn duplicates_are_merged_and_mapped() {
        let pts = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1e-9, 0.0], [2.0, 0.0, 0.0]];
        let poly = Polyline::new(&pts).unwrap();
        assert_eq!(poly.n_points(), 3);
        assert_eq!(poly.input_to_merged, vec![0, 0, 1, 1, 2]);
    }

    #[test]
    fn long_paths_are_measured_as_one_at_a_time() {
        // The side-by-side pass of a long path against the one-at-a-time pass over the same
        // points with one more at the end, which the fast pass leaves to it: a duplicate of
        // the last point (merged).
        let pts = spiral(3 * PARALLEL_MIN_POINTS).unwrap();
        let fast = Polyline::new(&pts).unwrap();
        let mut dup = pts.clone();
        dup.push(pts[pts.len() - 1]);
        let serial = Polyline::new(&dup).unwrap();
        assert_eq!(fast.points, serial.points);
        assert_eq!(fast.lengths.iter().map(|l| l.to_bits()).collect::<Vec<_>>(), serial.lengths.iter().map(|l| l.to_bits()).collect::<Vec<_>>());
        assert_eq!(fast.units, serial.units);
        assert_eq!(fast.input_to_merged[..], serial.input_to_merged[..pts.len()]);
        assert_eq!(serial.input_to_merged[pts.len()], pts.len() - 1);
        // A point outside the envelope is found and named by the serial pass.
        let mut bad = pts.clone();
        bad[PARALLEL_MIN_POINTS + 7][1] = f64::NAN;
        assert_eq!(Polyline::new(&bad).unwrap_err().index(), Some(PARALLEL_MIN_POINTS + 7));
    }

    #[test]
    fn bad_paths_are_rejected_with_index() {
        assert!(Polyline::new(&[]).is_err());
        assert!(Polyline::new(&[[1.0, 2.0, 3.0]]).is_err());
        assert!(Polyline::new(&[[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]]).is_err());
        let e = Polyline::new(&[[0.0; 3], [1.0, f64::NAN, 0.0]]).unwrap_err();
        assert_eq!(e.index(), Some(1));
        assert!(e.message().contains("y = NaN"));
        // Two points 1.5e-6 mm apart are distinct: accepted, not merged.
        assert!(check_path(&[[300.0, 0.0, 0.0], [300.0, 1.5e-6, 0.0]]).is_ok());
    }

    #[test]
    fn turn_is_eq6() {
        let poly = Polyline::new(&[[0.0; 3], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 2.0, 0.0], [1.0, 0.5, 0.0]]).unwrap();
        assert!((poly.turn_at(1) - 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(poly.turn_at(2), 0.0);
        assert_eq!(poly.turn_at(3), 2.0);
    }
}
