//! The sampled tool pass of the certificate: the tool's speed, acceleration and (if limited)
//! jerk norms and (if a corridor is given) its distance from the path at dense samples of every
//! span, with the parabolic peak between samples and the safety margin (see the module docs of
//! [`super`]).

use super::{intervals, CertifyOptions, LimitKind, Limits, Peak, Tally, INV_FACT};
use crate::bspline::QuinticSpline;
use crate::error::{PlanError, Result};
use crate::kinematics::{Robot, MAX_DOF};
use crate::tolerances::JERK_FD_REL;

/// Samples per chunk of the tool pass.
const TOOL_CHUNK_SAMPLES: usize = 4096;


/// One tool sample: spline time and value (scaled units).
#[derive(Debug, Clone, Copy, Default)]
struct Sample {
    t: f64,
    f: f64,
}

/// The running maximum of one tool quantity along the stream of samples, with the parabolic
/// peak at every sample that is a local maximum of its two neighbours — also across a
/// breakpoint, where the sharp corners put the peaks (the two neighbours then lie in different
/// spans, at different spacings; the peak goes to the span its vertex lies in). A span's
/// maximum is therefore complete only one sample after its end: it waits in `pending`.
#[derive(Debug, Clone, Copy, Default)]
struct Track {
    /// The current span's maximum so far.
    current: Option<Sample>,
    /// The previous span's maximum, while the sample after its end is awaited.
    pending: Option<Sample>,
    /// The last two samples (valid once `seen >= 2`).
    prev: [Sample; 2],
    seen: usize,
    /// `prev[1]` is a span's end (and the next span's start).
    prev_is_boundary: bool,
}

impl Track {
    /// Feed the next sample; `boundary`: it ends the current span (and starts the next, unless
    /// it is the final end). Returns the previous span's maximum once it is complete.
    fn feed(&mut self, x: Sample, boundary: bool) -> Option<Sample> {
        let (a, b) = (self.prev[0], self.prev[1]);
        if self.seen >= 2 && b.f >= a.f && b.f >= x.f {
            if let Some((peak, t_vertex)) = parabola_peak(&a, &b, &x) {
                let peak = Sample { f: peak, ..b };
                if self.prev_is_boundary && t_vertex < b.t {
                    offer(&mut self.pending, peak);
                } else {
                    offer(&mut self.current, peak);
                }
            }
        }
        let done = if self.prev_is_boundary { self.pending.take() } else { None };
        offer(&mut self.current, x);
        if boundary {
            // x is also the first sample of the next span.
            self.pending = self.current.replace(x);
        }
        self.prev = [b, x];
        self.seen += 1;
        self.prev_is_boundary = boundary;
        done
    }
}

/// Keep the larger of `best` and `x` (samples are checked finite before they are fed).
fn offer(best: &mut Option<Sample>, x: Sample) {
    if best.is_none_or(|b| x.f > b.f) {
        *best = Some(x);
    }
}

/// The vertex of the parabola through three samples whose middle one is the largest: its value
/// and time, or `None` if the three are collinear (flat). Third-order accurate in the spacing,
/// no extra evaluations.
fn parabola_peak(a: &Sample, b: &Sample, c: &Sample) -> Option<(f64, f64)> {
    let (h1, h2) = (b.t - a.t, c.t - b.t);
    if h1 <= 0.0 || h2 <= 0.0 {
        // Samples of a span far shorter than an ulp of its time, merged by rounding.
        return None;
    }
    let (d1, d2) = ((b.f - a.f) / h1, (c.f - b.f) / h2);
    // f(t) = f_b + g (t - t_b) + k (t - t_b)^2, k < 0 since d1 >= 0 >= d2.
    let k = (d2 - d1) / (h1 + h2);
    if k.is_nan() || k >= 0.0 {
        return None;
    }
    let g = (d1 * h2 + d2 * h1) / (h1 + h2);
    let (peak, t_vertex) = (b.f - g * g / (4.0 * k), b.t - g / (2.0 * k));
    (peak.is_finite() && t_vertex.is_finite()).then_some((peak, t_vertex))
}

/// One span's joint polynomials in local time `tau = t - t_span`, per column: the ascending
/// coefficients of `S`, `S'` and `S''` (`c[d][r] = S^(r+d)(t_span+) / r!`, `r = 0..5-d`, unused
/// entries 0), taken from the span start's derivatives that the joint pass evaluates anyway.
pub(super) type SpanPoly = [[f64; 6]; 3];

/// The polynomials of span `k` of a chunk (`ends`: six derivative blocks of `nb x p`), column `j`.
#[inline]
pub(super) fn span_poly(ends: &[f64], nb: usize, p: usize, k: usize, j: usize) -> SpanPoly {
    let d = |r: usize| ends[(r * nb + k) * p + j];
    std::array::from_fn(|lv| std::array::from_fn(|r| if r + lv < 6 { d(r + lv) * INV_FACT[r] } else { 0.0 }))
}

/// `S`, `S'`, `S''` of one column at local time `tau` (Horner on each).
#[inline]
pub(super) fn eval_poly(c: &SpanPoly, tau: f64) -> [f64; 3] {
    [
      ((((c[0][5] * tau + c[0][4]) * tau + c[0][3]) * tau + c[0][2]) * tau + c[0][1]) * tau + c[0][0],
      (((c[1][4] * tau + c[1][3]) * tau + c[1][2]) * tau + c[1][1]) * tau + c[1][0],
      ((c[2][3] * tau + c[2][2]) * tau + c[2][1]) * tau + c[2][0],
    ]
}

/// The tool limits, sampled span by span (see the module docs), fed one chunk of spans at a
/// time by the joint pass (which has just evaluated the chunk's breakpoint derivatives). The
/// joint states at the samples come from each span's polynomials (Horner, exact to rounding:
/// the tests compare them with de Boor's evaluation), the tool's motion from one kinematic
/// pass per sample ([`Robot::tool_motion_into`]) into reused buffers.
pub(super) struct ToolPass<'a> {
    robot: &'a Robot,
    b: &'a [f64],
    p: usize,
    s: f64,
    limits: &'a Limits,
    opts: &'a CertifyOptions,
    margin: f64,
    with_jerk: bool,
    /// Which of the tracks (speed, acceleration, jerk, deviation) are certified.
    active: [bool; 4],
    tracks: [Track; 4],
    /// The span the samples fed so far belong to.
    current: usize,
    /// One past the last span sampled (the spline's, or a part's plus one).
    pub(super) end: usize,
    // The batch of samples awaiting the kinematics: spline times, spans (the final end is
    // tagged n_spans), joint states q, qd, qdd (each `m x p`), for the jerk the states at
    // `t ± step` and the steps; and the kinematics' outputs.
    times: Vec<f64>,
    tags: Vec<usize>,
    state: [Vec<f64>; 3],
    shifted: [Vec<f64>; 6],
    steps: Vec<f64>,
    pos: Vec<[f64; 3]>,
    vel: Vec<[f64; 3]>,
    acc: Vec<[f64; 3]>,
    acc_plus: Vec<[f64; 3]>,
    acc_minus: Vec<[f64; 3]>,
    scratch: Vec<[f64; 3]>,
}

impl<'a> ToolPass<'a> {
    /// The pass over spans `start..end`.
    pub(super) fn new(
        spline: &'a QuinticSpline,
        s: f64,
        robot: &'a Robot,
        limits: &'a Limits,
        opts: &'a CertifyOptions,
        start: usize,
        end: usize,
    ) -> Self {
        let b = spline.breakpoints();
        let mut pass = ToolPass {
            robot,
            b,
            p: spline.columns(),
            s,
            limits,
            opts,
            margin: 1.0 + opts.tool_margin,
            with_jerk: limits.tool_j_max.is_some(),
            active: [true, true, limits.tool_j_max.is_some(), limits.corridor.is_some()],
            tracks: [Track::default(); 4],
            current: start,
            end,
            times: Vec::new(),
            tags: Vec::new(),
            state: Default::default(),
            shifted: Default::default(),
            steps: Vec::new(),
            pos: Vec::new(),
            vel: Vec::new(),
            acc: Vec::new(),
            acc_plus: Vec::new(),
            acc_minus: Vec::new(),
            scratch: Vec::new(),
        };
        let total: f64 = (start..end).map(|k| intervals(b, s, opts, k)).sum::<f64>() + 1.0;
        let cap = (total as usize).min(TOOL_CHUNK_SAMPLES);
        let p = pass.p;
        pass.times.reserve(cap);
        pass.tags.reserve(cap);
        for v in &mut pass.state {
            v.reserve(cap * p);
        }
        if pass.with_jerk {
            for v in &mut pass.shifted {
                v.reserve(cap * p);
            }
            pass.steps.reserve(cap);
        }
        pass
    }


    /// Sample spans `s0..s1`, whose start derivatives 0..5 are rows `0..s1-s0` of `ends` (six
    /// blocks of `nb x p`).
    pub(super) fn spans(&mut self, s0: usize, s1: usize, ends: &[f64], nb: usize, tally: &mut Tally) -> Result<()> {
        let p = self.p;
        let mut polys = [[[0.0; 6]; 3]; MAX_DOF];
        for (k, span) in (s0..s1).enumerate() {
            for (j, poly) in polys.iter_mut().enumerate().take(p) {
                *poly = span_poly(ends, nb, p, k, j);
            }
            let (t0, h) = (self.b[span], self.b[span + 1] - self.b[span]);
            let n = intervals(self.b, self.s, self.opts, span) as usize;
            let step = JERK_FD_REL * h;
            for i in 0..n {
                let tau = h * (i as f64 / n as f64);
                self.push(t0 + tau, span, tau, step, &polys[..p], tally)?;
            }
            if span == self.end - 1 {
                self.push(self.b[self.end], self.end, h, step, &polys[..p], tally)?;
            }
        }
        Ok(())
    }

    /// Queue one sample (spline time `t`, span tag, local time `tau` on `polys`' span).
    #[inline]
    fn push(&mut self, t: f64, tag: usize, tau: f64, step: f64, polys: &[SpanPoly], tally: &mut Tally) -> Result<()> {
        self.times.push(t);
        self.tags.push(tag);
        for c in polys {
            let [q, qd, qdd] = eval_poly(c, tau);
            self.state[0].push(q);
            self.state[1].push(qd);
            self.state[2].push(qdd);
        }
        if self.with_jerk {
            // The span's own quintic at t ± step (also past its ends), as the Taylor expansion.
            self.steps.push(step);
            for (half, d) in [(0, step), (3, -step)] {
                for c in polys {
                    let x = eval_poly(c, tau + d);
                    for l in 0..3 {
                        self.shifted[half + l].push(x[l]);
                    }
                }
            }
        }
        if self.times.len() >= TOOL_CHUNK_SAMPLES {
            self.flush(tally)?;
        }
        Ok(())
    }

    /// Run the kinematics on the queued samples and feed them to the tracks.
    fn flush(&mut self, tally: &mut Tally) -> Result<()> {
        let m = self.times.len();
        if m == 0 {
            return Ok(());
        }
        let (s, s2, s3) = (self.s, self.s * self.s, self.s * self.s * self.s);
        self.pos.resize(m, [0.0; 3]);
        self.vel.resize(m, [0.0; 3]);
        self.acc.resize(m, [0.0; 3]);
        let [q, qd, qdd] = &self.state;
        self.robot.tool_motion_into(q, qd, qdd, &mut self.pos, &mut self.vel, &mut self.acc);
        if self.with_jerk {
            self.acc_plus.resize(m, [0.0; 3]);
            self.acc_minus.resize(m, [0.0; 3]);
            self.scratch.resize(2 * m, [0.0; 3]);
            let [qp, qdp, qddp, qm, qdm, qddm] = &self.shifted;
            let (sp, sv) = self.scratch.split_at_mut(m);
            self.robot.tool_motion_into(qp, qdp, qddp, sp, sv, &mut self.acc_plus);
            self.robot.tool_motion_into(qm, qdm, qddm, sp, sv, &mut self.acc_minus);
        }
        for i in 0..m {
            let (vel, acc) = (self.vel[i], self.acc[i]);
            let v = [vel[0] / s, vel[1] / s, vel[2] / s];
            let a = [acc[0] / s2, acc[1] / s2, acc[2] / s2];
            let t = self.times[i];
            let mut samples = [
                Sample { t, f: norm(&v) },
                Sample { t, f: norm(&a) },
                Sample::default(),
                Sample::default(),
            ];
            if let Some(c) = &self.limits.corridor {
                samples[3] = Sample { t, f: c.deviation(self.tags[i], &self.pos[i]) };
            }
            if self.with_jerk {
                let (plus, minus) = (self.acc_plus[i], self.acc_minus[i]);
                let inv = 1.0 / (2.0 * self.steps[i] * s3);
                let jv = [(plus[0] - minus[0]) * inv, (plus[1] - minus[1]) * inv, (plus[2] - minus[2]) * inv];
                samples[2] = Sample { t, f: norm(&jv), ..Sample::default() };
            }
            if samples.iter().any(|x| !x.f.is_finite()) {
                return Err(PlanError::internal(format!(
                    "certify: a tool quantity at t = {} s is not finite",
                    s * t
                )));
            }
            // The first sample of a new span (or the final end) also ends the current one.
            let boundary = self.tags[i] != self.current;
            let mut done = [None; 4];
            for (((tr, &x), d), _) in self.tracks.iter_mut().zip(&samples).zip(&mut done).zip(self.active).filter(|t| t.1) {
                *d = tr.feed(x, boundary);
            }
            if done[0].is_some() {
                finish_tool_span(self.current - 1, &done, s, self.limits, self.margin, tally);
            }
            if boundary {
                self.current = self.tags[i];
            }
        }
        self.times.clear();
        self.tags.clear();
        self.steps.clear();
        for v in self.state.iter_mut().chain(self.shifted.iter_mut()) {
            v.clear();
        }
        Ok(())
    }

    /// After the last span: the last batch, and the last span's maximum, which waits for a
    /// sample after the final end that never comes.
    pub(super) fn finish(mut self, tally: &mut Tally) -> Result<()> {
        self.flush(tally)?;
        let last: [Option<Sample>; 4] = std::array::from_fn(|k| self.tracks[k].pending.take());
        finish_tool_span(self.end - 1, &last, self.s, self.limits, self.margin, tally);
        Ok(())
    }
}

/// Hand one span's tool maxima (`None` for a limit not certified) to the tally.
fn finish_tool_span(
    span: usize,
    maxima: &[Option<Sample>; 4],
    s: f64,
    limits: &Limits,
    margin: f64,
    tally: &mut Tally,
) {
    let kinds = [
        (LimitKind::ToolSpeed, limits.tool_v_max),
        (LimitKind::ToolAcceleration, limits.tool_a_max),
        (LimitKind::ToolJerk, limits.tool_j_max.unwrap_or(f64::INFINITY)),
        (LimitKind::PathDeviation, limits.corridor.as_ref().map_or(f64::INFINITY, |c| c.tolerance)),
    ];
    for (best, (kind, limit)) in maxima.iter().zip(kinds) {
        if let Some(best) = best {
            tally.offer(Peak {
                kind,
                joint: None,
                span,
                time: s * best.t,
                ratio: best.f / limit * margin,
            });
        }
    }
}

#[inline]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn norm(a: &[f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
