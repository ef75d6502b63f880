//! The exact joint pass of the certificate: range, velocity, acceleration and (if limited) jerk
//! of every joint, span by span, from the extrema of each span's quintic (the roots of the next
//! derivative, [`super::roots`]) and the span ends, the values taken by B-spline evaluation.

use super::tool::{derivative_bounds, ToolPass};
use super::{roots, LimitKind, Peak, Tally, INV_FACT};
use crate::bspline::{QuinticSpline, DEGREE};
use crate::error::{PlanError, Result};
use crate::kinematics::{JointLimits, MAX_DOF};
use crate::tolerances::RANGE_SLACK_RAD;

/// Spans per chunk of the exact joint pass (the candidate buffer holds at most
/// `10 p JOINT_CHUNK_SPANS` interior times).
const JOINT_CHUNK_SPANS: usize = 256;

/// Relative allowance for the rounding of a Bernstein bound (a few dozen flops), so that a
/// level is skipped only when its bound is below the worst by more than that.
const BOUND_ROUNDING: f64 = 1e-12;

/// Reject a non-finite value of the spline or the kinematics: an overflow somewhere, reported
/// rather than certified.
fn check_finite(what: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => {
            Err(PlanError::internal(format!("certify: {what} entry {i} is not finite ({})", values[i])))
        }
    }
}

/// Per joint, the rounding bound of each derivative order's evaluation on a span.
type Rounding = [[f64; DEGREE + 1]; MAX_DOF];

/// The unit roundoff.
const U: f64 = f64::EPSILON / 2.0;

/// How far the span's float Taylor polynomial of `S^(r)`, whose critical points are the
/// candidates, may be from the true one anywhere on a span of length `h`, per order `r` up to
/// `max_r`:
/// `E_r = sum_(i >= r) e_i h^(i-r) / (i-r)!`, with `e_i` the rounding bound `err[i]` of the
/// derivative `d_i` at the span's start plus `4u |d_i|` for the coefficient's own products.
fn taylor_rounding(err: &[f64; DEGREE + 1], d: &[f64; DEGREE + 1], h: f64, max_r: usize) -> [f64; DEGREE + 1] {
    let e: [f64; DEGREE + 1] = std::array::from_fn(|i| err[i] + 4.0 * U * d[i].abs());
    let mut out = [0.0; DEGREE + 1];
    for (r, o) in out.iter_mut().enumerate().take(max_r + 1) {
        let (mut sum, mut w) = (0.0, 1.0);
        for (k, ei) in e[r..].iter().enumerate() {
            sum += ei * w;
            w *= h / (k + 1) as f64;
        }
        *o = sum;
    }
    out
}

/// The largest ratio and where, of one (kind, joint) on the current span.
#[derive(Debug, Clone, Copy)]
struct Best {
    ratio: f64,
    t: f64,
}

impl Best {
    const NONE: Best = Best { ratio: f64::NEG_INFINITY, t: 0.0 };

    #[inline]
    fn update(&mut self, ratio: f64, t: f64) {
        // A NaN is kept, so that it reaches `Tally::offer`, which reports it.
        if ratio > self.ratio || ratio.is_nan() {
            *self = Best { ratio, t };
        }
    }
}

/// The exact joint limits (range, velocity, acceleration, jerk) span by span, on the spans
/// `own`. Each chunk's breakpoint derivatives also go to the tool pass, which encloses the same
/// spans.
pub(super) fn joint_pass(
    spline: &QuinticSpline,
    s: f64,
    lim: &JointLimits,
    tool: &mut ToolPass,
    tally: &mut Tally,
    own: std::ops::Range<usize>,
) -> Result<()> {
    let p = spline.columns();
    let b = spline.breakpoints();
    let with_jerk = lim.j_max.is_some();
    let max_d = if with_jerk { 3 } else { 2 };
    let kinds = &LimitKind::ALL[..=max_d];
    // Per joint: the range's centre and half-width, and every limit in the spline's time
    // (the limit times s^r), so that the ratio is |S^(r)| / scaled.
    let mut mid = [0.0; MAX_DOF];
    let mut scaled = [[0.0; MAX_DOF]; 4];
    for j in 0..p {
        mid[j] = 0.5 * (lim.range_lo[j] + lim.range_hi[j]);
        // A point on the bound is fitted to within rounding of it: RANGE_SLACK_RAD, as in the IK.
        scaled[0][j] = 0.5 * (lim.range_hi[j] - lim.range_lo[j]) + RANGE_SLACK_RAD;
        scaled[1][j] = lim.v_max[j] * s;
        scaled[2][j] = lim.a_max[j] * s * s;
        scaled[3][j] = lim.j_max.as_ref().map_or(f64::INFINITY, |jm| jm[j] * s * s * s);
    }
    // Fold row `i` (time `t`) of `vals` (blocks of `m x p` per derivative) into `best`, each
    // value widened by `err[j][r]`: its rounding bound, and for the span's candidates also what
    // the rounding of the polynomial they are the critical points of can hide (below).
    let scan = |best: &mut [[Best; MAX_DOF]; 4], err: &Rounding, vals: &[f64], m: usize, i: usize, t: f64| {
        for (r, best_r) in best.iter_mut().enumerate().take(max_d + 1) {
            let row = &vals[(r * m + i) * p..(r * m + i + 1) * p];
            for (j, (&v, bj)) in row.iter().zip(best_r.iter_mut()).enumerate() {
                let centred = if r == 0 { v - mid[j] } else { v };
                bj.update((centred.abs() + err[j][r]) / scaled[r][j], t);
            }
        }
    };
    // The rounding bounds of each span's evaluation, joint by joint, of every derivative
    // (`QuinticSpline::evaluation_rounding`); a span's end values come from the evaluation of
    // the next span (right-hand derivatives), so a span takes the larger of its own and its
    // successor's. A coarse bound below 1e-9 of a limit (spline time), the tool enclosures' own
    // rounding allowance, is kept as it is; so is any coarse bound of the orders above the
    // limited ones, which reach a ratio only through `taylor_rounding`, times h^(i - r).
    let negligible: Rounding = std::array::from_fn(|j| std::array::from_fn(|r| if r <= max_d { 1e-9 * scaled[r][j] } else { f64::INFINITY }));
    let rounding = |span: usize| {
        let mut out = [[0.0; DEGREE + 1]; MAX_DOF];
        spline.evaluation_rounding(span.min(spline.n_spans() - 1), DEGREE, &negligible[..p], &mut out[..p]);
        out
    };
    let mut ends = Vec::new();
    let mut times = Vec::with_capacity(JOINT_CHUNK_SPANS * 10 * p);
    let mut starts = Vec::with_capacity(JOINT_CHUNK_SPANS + 1);
    let mut vals = Vec::new();
    let mut bounds: Vec<[f64; 6]> = Vec::with_capacity(JOINT_CHUNK_SPANS * p);
    let mut errs: Vec<Rounding> = Vec::with_capacity(JOINT_CHUNK_SPANS + 1);
    for s0 in own.clone().step_by(JOINT_CHUNK_SPANS) {
        let s1 = (s0 + JOINT_CHUNK_SPANS).min(own.end);
        // Derivatives 0..5 at the chunk's breakpoints, once: at b[span] they are the span's
        // right-hand derivatives, i.e. its monomial coefficients times r! (what
        // `span_polynomial` computes, without a second evaluation of the ends), and every
        // breakpoint is the end candidate of the spans either side.
        let nb = s1 - s0 + 1;
        ends.resize(6 * nb * p, 0.0);
        spline.eval_many_derivs(&b[s0..=s1], 5, &mut ends)?;
        check_finite("joint derivative", &ends)?;
        // Per span and joint, the Bernstein bounds of max |S^(r)|, r = 1..=5: the tool pass's
        // remainders and the levels of this pass that cannot matter (below).
        bounds.clear();
        for (k, span) in (s0..s1).enumerate() {
            let h = b[span + 1] - b[span];
            for j in 0..p {
                let c: [f64; 6] = std::array::from_fn(|r| ends[(r * nb + k) * p + j] * INV_FACT[r]);
                bounds.push(derivative_bounds(&c, h));
            }
        }
        tool.spans(s0, s1, &ends, nb, &bounds, tally)?;
        // The interior candidates of span s0 + k: times[starts[k]..starts[k + 1]].
        times.clear();
        starts.clear();
        // A level whose Bernstein bound on a span is not above the worst it will have anyway
        // (so far, or at this chunk's breakpoints, true values), nor above 1, needs no roots:
        // its extrema would change neither the worst nor the violations.
        let mut floor = [f64::INFINITY; 4];
        for (r, floor_r) in floor.iter_mut().enumerate().take(max_d + 1) {
            let mut worst = tally.worst_ratio(kinds[r]);
            for i in 0..nb {
                for j in 0..p {
                    let v = ends[(r * nb + i) * p + j];
                    worst = worst.max((if r == 0 { v - mid[j] } else { v }).abs() / scaled[r][j]);
                }
            }
            *floor_r = worst.min(1.0);
        }
        // The previous chunk's last bound (its own, not merged) is this chunk's first.
        let first = errs.last().copied().unwrap_or_else(|| rounding(s0));
        errs.clear();
        errs.push(first);
        errs.extend((s0 + 1..=s1).map(rounding));
        for k in 0..s1 - s0 {
            let next = errs[k + 1];
            for (row, next) in errs[k].iter_mut().zip(next).take(p) {
                for (e, n) in row.iter_mut().zip(next) {
                    *e = e.max(n);
                }
            }
        }
        // The candidates are the critical points of the span's float Taylor polynomial of each
        // level: its maximum there is the true maximum within `E_r` (`taylor_rounding`), and
        // its value there the true value within `E_r` again, which the evaluation reads within
        // its rounding. So every value of the span is widened by `err_r + 2 E_r`, and so is a
        // level's Bernstein bound (of the float polynomial, so within `E_r` of the true one).
        for (k, span) in (s0..s1).enumerate() {
            let h = b[span + 1] - b[span];
            for (j, e) in errs[k].iter_mut().enumerate().take(p) {
                let d: [f64; DEGREE + 1] = std::array::from_fn(|r| ends[(r * nb + k) * p + j]);
                let taylor = taylor_rounding(e, &d, h, max_d);
                for r in 0..=max_d {
                    e[r] += 2.0 * taylor[r];
                }
            }
        }
        for (k, span) in (s0..s1).enumerate() {
            starts.push(times.len());
            let (t0, h) = (b[span], b[span + 1] - b[span]);
            for j in 0..p {
                let c: [f64; 6] = std::array::from_fn(|r| ends[(r * nb + k) * p + j] * INV_FACT[r]);
                let mut bound: [f64; 4] = std::array::from_fn(|r| bounds[k * p + j][r]);
                // |S - mid| from the ends and the speed bound: the two ends' reaches meet.
                let (e0, e1) = ((ends[k * p + j] - mid[j]).abs(), (ends[(k + 1) * p + j] - mid[j]).abs());
                bound[0] = 0.5 * (e0 + e1 + h * bound[1]);
                let need: [bool; 4] = std::array::from_fn(|r| {
                    r <= max_d && (bound[r] + errs[k][j][r]) / scaled[r][j] * (1.0 + BOUND_ROUNDING) > floor[r]
                });
                roots::extremum_candidates(&c, h, need, |x| times.push(t0 + x * h));
            }
        }
        starts.push(times.len());

        let m = times.len();
        vals.resize((max_d + 1) * m * p, 0.0);
        spline.eval_many_derivs(&times, max_d, &mut vals)?;
        check_finite("joint derivative", &vals)?;
        for (k, span) in (s0..s1).enumerate() {
            let mut best = [[Best::NONE; MAX_DOF]; 4];
            // `ends` has six derivative blocks; `scan` reads the first max_d + 1 of them.
            let err = &errs[k];
            scan(&mut best, err, &ends, nb, k, b[span]);
            scan(&mut best, err, &ends, nb, k + 1, b[span + 1]);
            let own = starts[k]..starts[k + 1];
            for (i, &t) in own.clone().zip(&times[own]) {
                scan(&mut best, err, &vals, m, i, t);
            }
            for (&kind, best_r) in kinds.iter().zip(&best) {
                for (j, bj) in best_r.iter().enumerate().take(p) {
                    tally.offer(Peak {
                        kind,
                        joint: Some(j),
                        span,
                        time: s * bj.t,
                        ratio: bj.ratio,
                    });
                }
            }
        }
    }
    Ok(())
}
