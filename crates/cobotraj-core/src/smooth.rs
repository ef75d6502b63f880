//! The planned polyline smoothed within a share of the path tolerance (beyond the paper): the
//! points between sharp corners move by at most `budget` mm, so that the fit no longer follows
//! every kink of a chorded curve.
//!
//! ```text
//!  planned points y ─► pieces between pinned points ─► per piece the smoothest z with ─► z
//!  (on the input     (the ends, sharp corners,         max |z_k - y_k| <= budget
//!   polyline)         points the caller pins)          (a smoothing spline, its length bisected)
//! ```
//! A glyph, a sketch or a drawn curve arrives as chords 1-3 mm long that turn by 10-40° at every
//! point. Interpolated, every turn is a kink of the path: the curvature and its change there
//! bound the speed (the tool jerk `v³ dκ/ds` above all), although the tolerance allows the tool
//! to cut each kink. Within a piece, `z` minimises
//! `Σ w_k |z_k - y_k|² + λ Σ w_k |D²z_k|²`, with `D²` the second divided difference in arc
//! length and `w_k` the mean length of the segments at point `k` (the discrete cubic smoothing
//! spline, `∫ |z''|²` as the penalty), both ends clamped to their legs; `λ = ℓ⁴`, and the
//! smoothing length `ℓ` is the largest the bisection finds that keeps every point within
//! `budget` of where it was, then longer where holding the points that would go over harder
//! makes the sharpest bend gentler. Where a point is, it stays within `budget` of the input
//! polyline too (it started on it).
//! A straight run is left as it is (its second differences are zero), and the sharp corners are
//! pinned: cut within a fraction of a millimetre, a corner of 60° or more becomes a hairpin the
//! tool must crawl through, while the timing's corner rule passes it in a short dip.

use crate::path::{distance, Point};
use crate::tolerances::{
    PARALLEL_MIN_SPANS, SMOOTH_BISECTIONS, SMOOTH_LENGTH_RATIO, SMOOTH_LONGER_FACTOR, SMOOTH_LONGER_STEPS, SMOOTH_MAX_SEGMENTS, SMOOTH_REWEIGHTS,
};
use rayon::prelude::*;

/// The points `y` (mm) smoothed (module docs): `pinned[k]` keeps point `k` where it is (the
/// first and last are always kept); every other point moves by at most `budget` mm.
pub fn smooth(y: &[Point], pinned: &[bool], budget: f64) -> Vec<Point> {
    let n = y.len();
    let mut z = y.to_vec();
    if n < 3 || budget <= 0.0 {
        return z;
    }
    // The pieces between pinned points (three points and more), each smoothed on its own: on
    // a long path, side by side.
    let mut pieces = Vec::new();
    let mut start = 0;
    for k in 1..n {
        if k == n - 1 || pinned[k] {
            if k - start >= 2 {
                pieces.push(start..k + 1);
            }
            start = k;
        }
    }
    let one = |r: &std::ops::Range<usize>| smooth_piece(&y[r.clone()], budget);
    let smoothed: Vec<Vec<Point>> = match n > PARALLEL_MIN_SPANS && pieces.len() > 1 {
        true => pieces.par_iter().map(one).collect(),
        false => pieces.iter().map(one).collect(),
    };
    for (r, piece) in pieces.into_iter().zip(smoothed) {
        z[r].copy_from_slice(&piece);
    }
    z
}

/// One piece (its two ends pinned): the smoothest `z` within `budget` of `y`, by bisection on
/// the smoothing length `ℓ` between a hundredth of the shortest segment (hardly any smoothing)
/// and the piece's length, or [`SMOOTH_MAX_SEGMENTS`] mean segments if that is shorter.
fn smooth_piece(y: &[Point], budget: f64) -> Vec<Point> {
    let h: Vec<f64> = y.windows(2).map(|w| distance(&w[0], &w[1])).collect();
    let total: f64 = h.iter().sum();
    let shortest = h.iter().copied().fold(f64::INFINITY, f64::min);
    let moved = |z: &[Point]| y.iter().zip(z).map(|(a, b)| distance(a, b)).fold(0.0, f64::max);
    let longest = total.min(SMOOTH_MAX_SEGMENTS * total / h.len() as f64);
    let (mut lo, mut hi) = (0.01 * shortest, longest);
    let mut best: Option<Vec<Point>> = None;
    let even = vec![1.0; y.len()];
    let mut normal = Normal::new(y, &h);
    // `z`: each solve's result, in one buffer that trades places with `best`'s.
    let mut z = Vec::with_capacity(y.len());
    if normal.solve(hi, &even, &mut z) && moved(&z) <= budget {
        return z;
    }
    for _ in 0..SMOOTH_BISECTIONS {
        if hi / lo < SMOOTH_LENGTH_RATIO {
            break;
        }
        let mid = (lo * hi).sqrt();
        if normal.solve(mid, &even, &mut z) && moved(&z) <= budget {
            lo = mid;
            z = best.replace(z).unwrap_or_default();
        } else {
            hi = mid;
        }
    }
    let Some(mut best) = best else { return y.to_vec() };
    // One smoothing length for the whole piece is what its most demanding point allows. Longer
    // ones, with the points that would move too far held harder (their data weight raised by
    // the square of how far over they went, a few times), smooth the rest further.
    let mut ell = lo;
    let mut weight = even;
    'longer: for _ in 0..SMOOTH_LONGER_STEPS {
        ell *= SMOOTH_LONGER_FACTOR;
        if ell > longest {
            break;
        }
        for _ in 0..SMOOTH_REWEIGHTS {
            if !normal.solve(ell, &weight, &mut z) {
                break 'longer;
            }
            let mut over = false;
            for (k, (a, b)) in y.iter().zip(&z).enumerate() {
                let d = distance(a, b);
                if d > budget {
                    weight[k] *= 2.0 * (d / budget).powi(2);
                    over = true;
                }
            }
            if !over {
                // Kept only if its sharpest bend is gentler: holding points harder can bend
                // the curve more next to them.
                if roughness(&z, &h) < roughness(&best, &h) {
                    std::mem::swap(&mut best, &mut z);
                }
                continue 'longer;
            }
        }
        break;
    }
    best
}

/// The second divided difference at interior point `k` over the segment lengths `h`:
/// `D²z_k = d0 z_{k-1} - (d0 + d2) z_k + d2 z_{k+1}`, and `w`, the mean length at `k`.
#[inline]
fn second_difference(h: &[f64], k: usize) -> (f64, f64, f64) {
    let w = 0.5 * (h[k - 1] + h[k]);
    (w, 1.0 / (h[k - 1] * w), 1.0 / (h[k] * w))
}

/// The largest `|D²z_k|` (1/mm, the discrete curvature) of a piece over the arc lengths `h` of
/// its unsmoothed segments.
fn roughness(z: &[Point], h: &[f64]) -> f64 {
    (1..z.len() - 1)
        .map(|k| {
            let (_, d0, d2) = second_difference(h, k);
            let d: Point = std::array::from_fn(|c| d0 * z[k - 1][c] - (d0 + d2) * z[k][c] + d2 * z[k + 1][c]);
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        })
        .fold(0.0, f64::max)
}

/// The normal equations `(W Ω + λ Dᵀ W D) z = W Ω y` of one piece, over its free points `1..m`
/// (the two ends are fixed and move to the right-hand side): a symmetric positive definite
/// pentadiagonal system. The penalty `Dᵀ W D` and its right-hand side depend on the points
/// alone, so they are assembled once per piece; each solve (a few dozen per piece) scales them
/// by `λ = ℓ⁴`, adds the data weights, and factorises by `L D Lᵀ` without pivoting, one
/// factorisation for the three coordinates. O(m) each.
struct Normal<'a> {
    y: &'a [Point],
    /// `W`: the mean segment length at every free point (mm).
    w: Vec<f64>,
    /// `Dᵀ W D`: its diagonal and first and second superdiagonals, and what the fixed points
    /// (the ends and the clamps' virtual points) put on the right-hand side.
    p0: Vec<f64>,
    p1: Vec<f64>,
    p2: Vec<f64>,
    pb: Vec<Point>,
    /// Scratch of [`Normal::solve`], reused from solve to solve: the factor's `1 / d_i` and
    /// two subdiagonals per free point.
    fac: Vec<[f64; 3]>,
}

impl<'a> Normal<'a> {
    fn new(y: &'a [Point], h: &[f64]) -> Normal<'a> {
        let m = y.len() - 1;
        let f = m - 1; // free points 1..m, index i = k - 1
        let w = (1..m).map(|k| 0.5 * (h[k - 1] + h[k])).collect();
        let (mut p0, mut p1, mut p2) = (vec![0.0; f], vec![0.0; f], vec![0.0; f]);
        let mut pb = vec![[0.0f64; 3]; f];
        // w D^T D for a second difference D over the points `k - 1, k, k + 1` (`k` may be one
        // past either end for the clamps); a fixed point goes to the right-hand side.
        let mut term = |k: usize, d: [f64; 3], w: f64, fixed: &[Option<Point>; 3]| {
            for (p, (&dp, fp)) in d.iter().zip(fixed).enumerate() {
                if fp.is_some() {
                    continue;
                }
                let i = k + p - 2; // free index of point k - 1 + p
                for (q, (&dq, fq)) in d.iter().zip(fixed).enumerate() {
                    match fq {
                        Some(v) => (0..3).for_each(|c| pb[i][c] -= w * dp * dq * v[c]),
                        None if q == p => p0[i] += w * dp * dq,
                        None if q == p + 1 => p1[i] += w * dp * dq,
                        None if q == p + 2 => p2[i] += w * dp * dq,
                        None => {} // the lower triangle: symmetric
                    }
                }
            }
        };
        let fixed_at = |k: usize| if k == 0 || k == m { Some(y[k]) } else { None };
        for k in 1..m {
            let (w, d0, d2) = second_difference(h, k);
            term(k, [d0, -(d0 + d2), d2], w, &[fixed_at(k - 1), fixed_at(k), fixed_at(k + 1)]);
        }
        // Both ends clamped: a virtual fixed point continues the first and the last segment
        // beyond the piece (the reflection of the next point through the end), and the second
        // difference there is penalised too, so that the piece leaves a pinned corner along its
        // leg instead of turning at it (which left the corner a spike between moved neighbours).
        if m >= 2 {
            let d = 1.0 / (h[0] * h[0]);
            let virt: Point = std::array::from_fn(|c| 2.0 * y[0][c] - y[1][c]);
            term(0, [d, -2.0 * d, d], h[0], &[Some(virt), Some(y[0]), None]);
            let d = 1.0 / (h[m - 1] * h[m - 1]);
            let virt: Point = std::array::from_fn(|c| 2.0 * y[m][c] - y[m - 1][c]);
            term(m, [d, -2.0 * d, d], h[m - 1], &[None, Some(y[m]), Some(virt)]);
        }
        Normal { y, w, p0, p1, p2, pb, fac: vec![[0.0; 3]; f] }
    }

    /// The smoothed piece for the smoothing length `ell` (mm) and the data `weight`s (`Ω`, per
    /// point of the piece), into `z`. `false` if a pivot is not positive (rounding, at smoothing
    /// lengths many orders of magnitude above the segments' lengths); `z` is then unusable.
    fn solve(&mut self, ell: f64, weight: &[f64], z: &mut Vec<Point>) -> bool {
        let (y, f) = (self.y, self.w.len());
        let lambda = ell.powi(4);
        // L D Lᵀ: d_i, and L's two subdiagonals l1_i = L[i+1][i], l2_i = L[i+2][i]; the
        // right-hand side solved forward in the same sweep, in place in `z` (free point i is
        // z[i + 1]). The two rows before row i are carried, `(d, l1, l2, b)`, so the sweeps
        // index nothing.
        z.clear();
        z.resize(f + 2, y[0]);
        z[f + 1] = y[f + 1];
        let b = &mut z[1..=f];
        let fac = &mut self.fac;
        let rows = self.w.iter().zip(&weight[1..=f]).zip(&self.p0).zip(&self.p1).zip(&self.p2).zip(&self.pb).zip(&y[1..=f]);
        let (mut prev, mut prev2): (Option<(f64, f64, f64, Point)>, Option<(f64, f64, f64, Point)>) = (None, None);
        for (((((((&w, &wt), &p0), &p1), &p2), pb), yi), (bi, fi)) in rows.zip(b.iter_mut().zip(fac.iter_mut())) {
            let wi = w * wt;
            let mut di = wi + lambda * p0;
            let mut u: Point = std::array::from_fn(|c| wi * yi[c] + lambda * pb[c]);
            let mut a1 = lambda * p1;
            if let Some((dj, l1j, l2j, bj)) = prev {
                di -= l1j * l1j * dj;
                a1 -= l2j * l1j * dj;
                (0..3).for_each(|c| u[c] -= l1j * bj[c]);
            }
            if let Some((dj, _, l2j, bj)) = prev2 {
                di -= l2j * l2j * dj;
                (0..3).for_each(|c| u[c] -= l2j * bj[c]);
            }
            if !(di > 0.0 && di.is_finite()) {
                return false; // rounding at a length far beyond the segments': too long
            }
            let inv = 1.0 / di;
            let (l1, l2) = (a1 * inv, lambda * p2 * inv);
            *fi = [inv, l1, l2];
            *bi = u;
            prev2 = prev;
            prev = Some((di, l1, l2, u));
        }
        let (mut next, mut next2): (Option<Point>, Option<Point>) = (None, None);
        for (bi, &[inv, l1, l2]) in b.iter_mut().zip(fac.iter()).rev() {
            for c in 0..3 {
                let mut x = bi[c] * inv;
                if let Some(n1) = next {
                    x -= l1 * n1[c];
                }
                if let Some(n2) = next2 {
                    x -= l2 * n2[c];
                }
                bi[c] = x;
            }
            next2 = next;
            next = Some(*bi);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zigzag(n: usize, step: f64, amp: f64) -> Vec<Point> {
        (0..n).map(|k| [k as f64 * step, if k % 2 == 0 { 0.0 } else { amp }, 0.0]).collect()
    }

    /// Every point moves by at most the budget, the pinned ones and the ends not at all, and a
    /// zigzag within the budget comes out nearly straight.
    #[test]
    fn points_stay_within_the_budget_and_pins_hold() {
        let y = zigzag(41, 1.0, 0.3);
        let mut pinned = vec![false; y.len()];
        pinned[20] = true;
        let z = smooth(&y, &pinned, 0.25);
        let moved: Vec<f64> = y.iter().zip(&z).map(|(a, b)| distance(a, b)).collect();
        assert!(moved.iter().all(|&d| d <= 0.25 + 1e-12), "{moved:?}");
        assert_eq!(moved[0], 0.0);
        assert_eq!(moved[20], 0.0);
        assert_eq!(moved[40], 0.0);
        // Away from the pins the zigzag (each point 0.3 mm off its neighbours' middle) is
        // mostly gone.
        let zig = (25..35).map(|k| (z[k][1] - 0.5 * (z[k - 1][1] + z[k + 1][1])).abs()).fold(0.0, f64::max);
        assert!(zig < 0.03, "zigzag {zig}");
    }

    /// A straight run, evenly or unevenly spaced, does not move.
    #[test]
    fn a_straight_run_stays() {
        let y: Vec<Point> = [0.0, 0.3, 1.0, 2.5, 2.7, 4.0, 6.0].iter().map(|&s| [s, 2.0 * s, -s]).collect();
        let z = smooth(&y, &vec![false; y.len()], 0.5);
        for (a, b) in y.iter().zip(&z) {
            assert!(distance(a, b) < 1e-9, "{a:?} -> {b:?}");
        }
    }

    /// Random polylines (1-200 points, segments of 1 µm to 50 mm, any turn), random pins and
    /// budgets from 1 µm to 5 mm: no point moves by more than the budget, pinned points and
    /// the ends not at all, and every coordinate is finite.
    #[test]
    fn random_polylines_keep_the_budget_and_the_pins() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for case in 0..300 {
            let n = 1 + (uniform() * 200.0) as usize;
            let mut p = [0.0f64; 3];
            let mut heading = [1.0f64, 0.0, 0.0];
            let mut y = Vec::with_capacity(n);
            for _ in 0..n {
                y.push(p);
                let turn: Point = std::array::from_fn(|_| uniform() - 0.5);
                heading = std::array::from_fn(|c| heading[c] + 3.0 * uniform() * turn[c]);
                let len = (heading.iter().map(|x| x * x).sum::<f64>()).sqrt().max(1e-9);
                let step = 10f64.powf(-3.0 + 4.7 * uniform());
                p = std::array::from_fn(|c| p[c] + step * heading[c] / len);
            }
            let pinned: Vec<bool> = (0..n).map(|_| uniform() < 0.1).collect();
            let budget = 10f64.powf(-3.0 + 3.7 * uniform());
            let z = smooth(&y, &pinned, budget);
            assert_eq!(z.len(), n);
            for (k, (a, b)) in y.iter().zip(&z).enumerate() {
                assert!(b.iter().all(|x| x.is_finite()), "case {case} point {k}");
                let d = distance(a, b);
                assert!(d <= budget * (1.0 + 1e-12), "case {case} point {k}: moved {d} > {budget}");
                if pinned[k] || k == 0 || k + 1 == n {
                    assert_eq!(a, b, "case {case}: pinned point {k} moved");
                }
            }
        }
    }

    /// No budget: nothing moves.
    #[test]
    fn a_zero_budget_keeps_the_points() {
        let y = zigzag(9, 1.0, 0.3);
        assert_eq!(smooth(&y, &vec![false; 9], 0.0), y);
    }
}
