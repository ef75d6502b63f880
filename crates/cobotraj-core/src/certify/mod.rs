//! Stage 6: certification (DESIGN §6, beyond the paper; STYLE 8 "construct, then verify").
//!
//! Interpolating splines overshoot between their data points, so nothing the fit produced is
//! trusted: [`certify`] checks the time-scaled trajectory `q(t) = S(t / s)` against every limit
//! and says, per polynomial span, which limit it breaks and by how much, so that the repair can
//! slow down only where it must.
//!
//! ```text
//!  span [t_i, t_(i+1)] of S ──► joint limits: EXACT extrema          ──► Peak per (span, kind, joint)
//!                          │     roots of S', S'', S''' (, S'''')        ratio = |value| / limit
//!                          │     + span ends, values by B-spline eval
//!                          └──► tool limits: dense samples (ends incl.)
//!                                |J qd|, |J qdd + Jdot qd| (, jerk)
//!                                × (1 + tool_margin)
//! ```
//!
//! * **Time scale.** `s >= 1` stretches time: `qd = S'/s`, `qdd = S''/s^2`, `qddd = S'''/s^3`
//!   (DESIGN §6, the global scale of the repair). Every time in a [`Peak`] is scaled time `s t`
//!   for the spline's time `t`.
//! * **Joint range, velocity, acceleration, jerk: exact.** On each span `S` is a quintic; the
//!   extremum of `|S^(r)|` is at a span end or at a sign change of `S^(r+1)`. The roots of the
//!   chain `S'''' → S''' → S'' → S'` are isolated level by level ([`roots`]), in the span's
//!   monomial form, and the values at those candidate times are then taken from the B-spline
//!   evaluation (the monomial form can cancel badly on ringing spans; the B-spline form does
//!   not). All derivatives are evaluated at the union of every column's candidates: a superset of
//!   the span's points that contains every extremum, so the maximum over it is still exact.
//! * **Tool speed, acceleration, jerk: sampled.** Per span at least `min_samples_per_span`
//!   uniform samples, both ends included, no more than `max_sample_dt` (scaled time) apart. At a
//!   sample that is a local maximum the parabola through it and its two neighbours gives the
//!   peak between them (third-order accurate, no extra evaluations; also across a breakpoint,
//!   where the sharp corners put their peaks), and the reported
//!   ratio is that maximum over the limit times `1 + tool_margin`: with the margin, an
//!   independent 10 kHz check finds nothing above a certified 1 (the tests check it).
//! * **Tool jerk** is the central difference of the exact tool acceleration `J qdd + Jdot qd`
//!   with the step [`JERK_FD_REL`] times the span's length; the shifted joint states are the
//!   span's own quintic, Taylor-expanded exactly from its derivatives 0..5.
//!
//! Cost `O(spans + samples)`: spans are processed in chunks whose buffers are reused, and the
//! kinematics run on whole chunks of samples.

mod roots;
#[cfg(test)]
mod tests;

use crate::bspline::QuinticSpline;
use crate::error::{check_non_negative, PlanError, Result};
use crate::kinematics::{JointLimits, Robot, MAX_DOF};

/// Central-difference step of the tool jerk, relative to the span's length. The truncation
/// error is about `(step / h)^2` times the jerk's variation over the span (1e-10), the rounding
/// error about `eps h / step` (1e-11), both far below any margin.
pub const JERK_FD_REL: f64 = 1e-5;

/// Below this tool speed (mm/s, scaled time) the direction of motion is undefined: the
/// tangential part of the acceleration is reported as 0 and the normal part as all of it.
pub const STOPPED_MM_S: f64 = 1e-9;

/// Most tool samples one call will take (about 100 s of kinematics); more means a
/// `max_sample_dt` far too small for the duration (or an absurd time scale), reported as
/// [`PlanError::InvalidInput`] rather than run.
pub const MAX_TOOL_SAMPLES: f64 = 1e9;

/// `1 / r!`, `r = 0..5`: Taylor and monomial coefficients from derivatives.
const INV_FACT: [f64; 6] = [1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0];

/// Spans per chunk of the exact joint pass (the candidate buffer holds at most
/// `10 p JOINT_CHUNK_SPANS` interior times).
const JOINT_CHUNK_SPANS: usize = 256;

/// Samples per chunk of the tool pass.
const TOOL_CHUNK_SAMPLES: usize = 4096;

/// The limits a trajectory is certified against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LimitKind {
    JointRange,
    JointVelocity,
    JointAcceleration,
    JointJerk,
    ToolSpeed,
    ToolAcceleration,
    ToolJerk,
}

/// Number of [`LimitKind`]s: the length of [`Certificate::max_ratio`] and [`Certificate::worst`].
pub const N_LIMIT_KINDS: usize = 7;

impl LimitKind {
    /// Every kind, in index order (`kind as usize`).
    pub const ALL: [LimitKind; N_LIMIT_KINDS] = [
        LimitKind::JointRange,
        LimitKind::JointVelocity,
        LimitKind::JointAcceleration,
        LimitKind::JointJerk,
        LimitKind::ToolSpeed,
        LimitKind::ToolAcceleration,
        LimitKind::ToolJerk,
    ];

    /// The snake-case name (`"joint_range"`, .. , `"tool_jerk"`), as reports and Python use it.
    pub fn name(&self) -> &'static str {
        match self {
            LimitKind::JointRange => "joint_range",
            LimitKind::JointVelocity => "joint_velocity",
            LimitKind::JointAcceleration => "joint_acceleration",
            LimitKind::JointJerk => "joint_jerk",
            LimitKind::ToolSpeed => "tool_speed",
            LimitKind::ToolAcceleration => "tool_acceleration",
            LimitKind::ToolJerk => "tool_jerk",
        }
    }
}

/// Joint limits (range rad, velocity rad/s, acceleration rad/s², optional jerk rad/s³ from
/// `joint.j_max`) and tool limits: speed mm/s, acceleration mm/s², optional jerk mm/s³. A tool
/// limit of `f64::INFINITY` means none (its ratio is then 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    pub joint: JointLimits,
    pub tool_v_max: f64,
    pub tool_a_max: f64,
    pub tool_j_max: Option<f64>,
}

/// How the tool limits are sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CertifyOptions {
    /// Relative safety margin on the sampled tool maxima (dimensionless, ≥ 0).
    pub tool_margin: f64,
    /// Largest time between tool samples inside a span (s, scaled time; `inf`: only
    /// `min_samples_per_span`).
    pub max_sample_dt: f64,
    /// Fewest tool samples per span, both ends included (≥ 2).
    pub min_samples_per_span: usize,
}

impl Default for CertifyOptions {
    /// 2 ms between samples (at least 8 per span): with the parabolic peak estimate at every local
    /// maximum the sampled peak matched a zero-margin 10 kHz check to 1e-6 even at 10 ms spacing
    /// on the reference path; the 0.1 % margin covers the rest.
    fn default() -> Self {
        CertifyOptions { tool_margin: 1e-3, max_sample_dt: 2e-3, min_samples_per_span: 8 }
    }
}

impl CertifyOptions {
    pub fn validate(&self) -> Result<()> {
        check_non_negative("tool_margin", self.tool_margin)?;
        if self.max_sample_dt.is_nan() || self.max_sample_dt <= 0.0 {
            return Err(PlanError::invalid(format!(
                "max_sample_dt must be > 0 (s; inf allowed), got {}",
                self.max_sample_dt
            )));
        }
        if self.min_samples_per_span < 2 {
            return Err(PlanError::invalid(format!(
                "min_samples_per_span must be at least 2 (both span ends), got {}",
                self.min_samples_per_span
            )));
        }
        Ok(())
    }
}

/// The worst point of one limit on one span (or overall).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    pub kind: LimitKind,
    /// The joint, for joint limits; `None` for tool limits.
    pub joint: Option<usize>,
    /// The span `[t_span, t_(span+1)]` of the spline.
    pub span: usize,
    /// Scaled time (s) of the extremum (tool limits: of the worst sample).
    pub time: f64,
    /// `|value| / limit` (joint range: `|q - mid| / half-width`; tool limits times
    /// `1 + tool_margin`); ≤ 1 is within the limit.
    pub ratio: f64,
    /// Tool acceleration only: `|a · v̂|` (mm/s²) at the worst sample; else 0.
    pub tangential: f64,
    /// Tool acceleration only: `|a - (a · v̂) v̂|` (mm/s²) at the worst sample; else 0.
    pub normal: f64,
}

/// What [`certify`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// Largest ratio of each limit (index `kind as usize`); 0 for an absent limit.
    pub max_ratio: [f64; N_LIMIT_KINDS],
    /// Where each largest ratio is; `None` for an absent limit (no jerk limit given).
    pub worst: [Option<Peak>; N_LIMIT_KINDS],
    /// One peak per (span, kind, joint) whose ratio exceeds 1, the worst of that span, sorted by
    /// span, then kind, then joint.
    pub violations: Vec<Peak>,
    /// No violation: every ratio ≤ 1.
    pub ok: bool,
}

/// Certify `q(t) = spline(t / time_scale)` on `robot` against `limits` (DESIGN §6).
///
/// Errors: [`PlanError::InvalidInput`] for a time scale that is not finite or below 1, a robot
/// whose number of joints differs from the spline's columns, invalid limits or options, or a
/// sampling that would exceed [`MAX_TOOL_SAMPLES`]; [`PlanError::Internal`] if any value turns
/// out not finite (the certificate never holds a NaN).
pub fn certify(
    spline: &QuinticSpline,
    time_scale: f64,
    robot: &Robot,
    limits: &Limits,
    opts: &CertifyOptions,
) -> Result<Certificate> {
    validate(spline, time_scale, robot, limits, opts)?;
    let mut tally = Tally::new();
    joint_pass(spline, time_scale, &limits.joint, &mut tally)?;
    tool_pass(spline, time_scale, robot, limits, opts, &mut tally)?;
    tally.finish()
}

fn validate(
    spline: &QuinticSpline,
    time_scale: f64,
    robot: &Robot,
    limits: &Limits,
    opts: &CertifyOptions,
) -> Result<()> {
    if !(time_scale.is_finite() && time_scale >= 1.0) {
        return Err(PlanError::invalid(format!("time_scale must be a finite number >= 1, got {time_scale}")));
    }
    if robot.dof() != spline.columns() {
        return Err(PlanError::invalid(format!(
            "the robot has {} joints, the spline {} columns",
            robot.dof(),
            spline.columns()
        )));
    }
    limits.joint.validate(robot.dof())?;
    let tool = [
        ("tool_v_max", Some(limits.tool_v_max)),
        ("tool_a_max", Some(limits.tool_a_max)),
        ("tool_j_max", limits.tool_j_max),
    ];
    for (name, value) in tool {
        if let Some(v) = value {
            if v.is_nan() || v <= 0.0 {
                return Err(PlanError::invalid(format!("{name} must be > 0 (inf for none), got {v}")));
            }
        }
    }
    opts.validate()
}

/// The running result: the overall worst peak of each kind and the violations.
struct Tally {
    worst: [Option<Peak>; N_LIMIT_KINDS],
    violations: Vec<Peak>,
    /// A ratio was NaN (kept to the end so that the hot loops stay branch-light).
    nan: bool,
}

impl Tally {
    /// Every present limit is offered once per span (and there is at least one span), so
    /// `worst` ends `Some` exactly for the present limits.
    fn new() -> Self {
        Tally { worst: [None; N_LIMIT_KINDS], violations: Vec::new(), nan: false }
    }

    /// The worst peak of one (span, kind, joint).
    fn offer(&mut self, peak: Peak) {
        if peak.ratio.is_nan() {
            self.nan = true;
            return;
        }
        if peak.ratio > 1.0 {
            self.violations.push(peak);
        }
        let w = &mut self.worst[peak.kind as usize];
        if w.is_none_or(|w| peak.ratio > w.ratio) {
            *w = Some(peak);
        }
    }

    fn finish(mut self) -> Result<Certificate> {
        if self.nan {
            return Err(PlanError::internal("certify: a limit ratio is NaN"));
        }
        self.violations.sort_by_key(|p| (p.span, p.kind as usize, p.joint));
        let max_ratio = std::array::from_fn(|k| self.worst[k].map_or(0.0, |p| p.ratio));
        Ok(Certificate {
            max_ratio,
            worst: self.worst,
            ok: self.violations.is_empty(),
            violations: self.violations,
        })
    }
}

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

/// The exact joint limits (range, velocity, acceleration, jerk) span by span.
fn joint_pass(spline: &QuinticSpline, s: f64, lim: &JointLimits, tally: &mut Tally) -> Result<()> {
    let p = spline.columns();
    let b = spline.breakpoints();
    let n_spans = spline.n_spans();
    let with_jerk = lim.j_max.is_some();
    let max_d = if with_jerk { 3 } else { 2 };
    let kinds = &LimitKind::ALL[..=max_d];
    // Per joint: the range's centre and half-width, and every limit in the spline's time
    // (the limit times s^r), so that the ratio is |S^(r)| / scaled.
    let mut mid = [0.0; MAX_DOF];
    let mut scaled = [[0.0; MAX_DOF]; 4];
    for j in 0..p {
        mid[j] = 0.5 * (lim.range_lo[j] + lim.range_hi[j]);
        scaled[0][j] = 0.5 * (lim.range_hi[j] - lim.range_lo[j]);
        scaled[1][j] = lim.v_max[j] * s;
        scaled[2][j] = lim.a_max[j] * s * s;
        scaled[3][j] = lim.j_max.as_ref().map_or(f64::INFINITY, |jm| jm[j] * s * s * s);
    }
    // Fold row `i` (time `t`) of `vals` (blocks of `m x p` per derivative) into `best`.
    let scan = |best: &mut [[Best; MAX_DOF]; 4], vals: &[f64], m: usize, i: usize, t: f64| {
        for (r, best_r) in best.iter_mut().enumerate().take(max_d + 1) {
            let row = &vals[(r * m + i) * p..(r * m + i + 1) * p];
            for (j, (&v, bj)) in row.iter().zip(best_r.iter_mut()).enumerate() {
                let centred = if r == 0 { v - mid[j] } else { v };
                bj.update(centred.abs() / scaled[r][j], t);
            }
        }
    };

    let mut ends = Vec::new();
    let mut times = Vec::with_capacity(JOINT_CHUNK_SPANS * 10 * p);
    let mut starts = Vec::with_capacity(JOINT_CHUNK_SPANS + 1);
    let mut vals = Vec::new();
    for s0 in (0..n_spans).step_by(JOINT_CHUNK_SPANS) {
        let s1 = (s0 + JOINT_CHUNK_SPANS).min(n_spans);
        // Derivatives 0..5 at the chunk's breakpoints, once: at b[span] they are the span's
        // right-hand derivatives, i.e. its monomial coefficients times r! (what
        // `span_polynomial` computes, without a second evaluation of the ends), and every
        // breakpoint is the end candidate of the spans either side.
        let nb = s1 - s0 + 1;
        ends.resize(6 * nb * p, 0.0);
        spline.eval_many_derivs(&b[s0..=s1], 5, &mut ends)?;
        check_finite("joint derivative", &ends)?;
        // The interior candidates of span s0 + k: times[starts[k]..starts[k + 1]].
        times.clear();
        starts.clear();
        for (k, span) in (s0..s1).enumerate() {
            starts.push(times.len());
            let (t0, h) = (b[span], b[span + 1] - b[span]);
            for j in 0..p {
                let c: [f64; 6] = std::array::from_fn(|r| ends[(r * nb + k) * p + j] * INV_FACT[r]);
                roots::extremum_candidates(&c, h, with_jerk, |x| times.push(t0 + x * h));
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
            scan(&mut best, &ends, nb, k, b[span]);
            scan(&mut best, &ends, nb, k + 1, b[span + 1]);
            let own = starts[k]..starts[k + 1];
            for (i, &t) in own.clone().zip(&times[own]) {
                scan(&mut best, &vals, m, i, t);
            }
            for (&kind, best_r) in kinds.iter().zip(&best) {
                for (j, bj) in best_r.iter().enumerate().take(p) {
                    tally.offer(Peak {
                        kind,
                        joint: Some(j),
                        span,
                        time: s * bj.t,
                        ratio: bj.ratio,
                        tangential: 0.0,
                        normal: 0.0,
                    });
                }
            }
        }
    }
    Ok(())
}

/// One tool sample: spline time, value (scaled units) and, for the acceleration, its
/// tangential and normal parts.
#[derive(Debug, Clone, Copy, Default)]
struct Sample {
    t: f64,
    f: f64,
    tangential: f64,
    normal: f64,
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

/// The tool limits, sampled span by span (see the module docs).
fn tool_pass(
    spline: &QuinticSpline,
    s: f64,
    robot: &Robot,
    limits: &Limits,
    opts: &CertifyOptions,
    tally: &mut Tally,
) -> Result<()> {
    let p = spline.columns();
    let b = spline.breakpoints();
    let n_spans = spline.n_spans();
    // Intervals per span: at least min_samples - 1, spacing <= max_sample_dt in scaled time.
    let intervals = |span: usize| -> f64 {
        let h = s * (b[span + 1] - b[span]);
        ((h / opts.max_sample_dt).ceil()).max((opts.min_samples_per_span - 1) as f64)
    };
    let total: f64 = (0..n_spans).map(intervals).sum::<f64>() + 1.0;
    if total > MAX_TOOL_SAMPLES {
        return Err(PlanError::invalid(format!(
            "the tool check would take {total:.3e} samples (more than {MAX_TOOL_SAMPLES:.0e}): \
             raise max_sample_dt ({} s) or lower time_scale ({s})",
            opts.max_sample_dt
        )));
    }
    let jerk_limit = limits.tool_j_max;
    let max_d = if jerk_limit.is_some() { 5 } else { 2 };
    let margin = 1.0 + opts.tool_margin;
    let (s2, s3) = (s * s, s * s * s);

    // Reused buffers: sample times (spline time), their spans (the final end is tagged
    // n_spans), the derivative blocks, and for the jerk the shifted states and steps.
    let cap = TOOL_CHUNK_SAMPLES;
    let mut times = Vec::with_capacity(cap);
    let mut tags = Vec::with_capacity(cap);
    let mut vals = Vec::with_capacity((max_d + 1) * cap * p);
    let mut steps = Vec::with_capacity(if jerk_limit.is_some() { cap } else { 0 });
    let mut shifted: [Vec<f64>; 6] = Default::default();

    let n_tracks = if jerk_limit.is_some() { 3 } else { 2 };
    let mut tracks = [Track::default(); 3];
    let mut current = 0;
    // The generator's position: span and sample index in it (in 0..intervals).
    let (mut gen_span, mut gen_k, mut gen_n) = (0, 0usize, intervals(0) as usize);
    let mut finished = false;
    while !finished {
        times.clear();
        tags.clear();
        while times.len() < cap && !finished {
            if gen_span == n_spans {
                times.push(b[n_spans]);
                tags.push(n_spans);
                finished = true;
            } else {
                let (t0, h) = (b[gen_span], b[gen_span + 1] - b[gen_span]);
                times.push(t0 + h * (gen_k as f64 / gen_n as f64));
                tags.push(gen_span);
                gen_k += 1;
                if gen_k == gen_n {
                    gen_span += 1;
                    gen_k = 0;
                    if gen_span < n_spans {
                        gen_n = intervals(gen_span) as usize;
                    }
                }
            }
        }
        let m = times.len();
        let mp = m * p;
        vals.resize((max_d + 1) * mp, 0.0);
        spline.eval_many_derivs(&times, max_d, &mut vals)?;
        check_finite("joint derivative", &vals)?;
        let (q, qd, qdd) = (&vals[..mp], &vals[mp..2 * mp], &vals[2 * mp..3 * mp]);
        let vel = robot.tool_velocities(q, qd)?;
        let acc = robot.tool_accelerations(q, qd, qdd)?;
        let jerk = match jerk_limit {
            Some(_) => {
                steps.clear();
                steps.extend(tags.iter().map(|&sp: &usize| {
                    let span = sp.min(n_spans - 1);
                    JERK_FD_REL * (b[span + 1] - b[span])
                }));
                taylor_shift(&vals, m, p, &steps, &mut shifted);
                let [qp, qdp, qddp, qm, qdm, qddm] = &shifted;
                let plus = robot.tool_accelerations(qp, qdp, qddp)?;
                let minus = robot.tool_accelerations(qm, qdm, qddm)?;
                Some((plus, minus))
            }
            None => None,
        };

        for i in 0..m {
            let v = [vel[i][0] / s, vel[i][1] / s, vel[i][2] / s];
            let a = [acc[i][0] / s2, acc[i][1] / s2, acc[i][2] / s2];
            let speed = norm(&v);
            let a_norm = norm(&a);
            let (tangential, normal) = if speed > STOPPED_MM_S {
                let along = dot(&a, &v) / speed;
                (along.abs(), (a_norm * a_norm - along * along).max(0.0).sqrt())
            } else {
                (0.0, a_norm)
            };
            let t = times[i];
            let mut samples = [
                Sample { t, f: speed, ..Sample::default() },
                Sample { t, f: a_norm, tangential, normal },
                Sample::default(),
            ];
            if let Some((plus, minus)) = &jerk {
                let inv = 1.0 / (2.0 * steps[i] * s3);
                let jv = [
                    (plus[i][0] - minus[i][0]) * inv,
                    (plus[i][1] - minus[i][1]) * inv,
                    (plus[i][2] - minus[i][2]) * inv,
                ];
                samples[2] = Sample { t, f: norm(&jv), ..Sample::default() };
            }
            if samples.iter().any(|x| !x.f.is_finite()) {
                return Err(PlanError::internal(format!(
                    "certify: a tool quantity at t = {} s is not finite",
                    s * t
                )));
            }
            // The first sample of a new span (or the final end) also ends the current one.
            let boundary = tags[i] != current;
            let mut done = [None; 3];
            for ((tr, &x), d) in tracks.iter_mut().zip(&samples).zip(&mut done).take(n_tracks) {
                *d = tr.feed(x, boundary);
            }
            if done[0].is_some() {
                finish_tool_span(current - 1, &done[..n_tracks], s, limits, margin, tally);
            }
            if boundary {
                current = tags[i];
            }
        }
    }
    // The last span waits for a sample after the final end that never comes.
    let last: [Option<Sample>; 3] = std::array::from_fn(|k| tracks[k].pending.take());
    finish_tool_span(n_spans - 1, &last[..n_tracks], s, limits, margin, tally);
    Ok(())
}

/// Hand one span's tool maxima to the tally.
fn finish_tool_span(
    span: usize,
    maxima: &[Option<Sample>],
    s: f64,
    limits: &Limits,
    margin: f64,
    tally: &mut Tally,
) {
    let kinds = [
        (LimitKind::ToolSpeed, limits.tool_v_max),
        (LimitKind::ToolAcceleration, limits.tool_a_max),
        (LimitKind::ToolJerk, limits.tool_j_max.unwrap_or(f64::INFINITY)),
    ];
    for (best, (kind, limit)) in maxima.iter().zip(kinds) {
        if let Some(best) = best {
            tally.offer(Peak {
                kind,
                joint: None,
                span,
                time: s * best.t,
                ratio: best.f / limit * margin,
                tangential: best.tangential,
                normal: best.normal,
            });
        }
    }
}

/// The joint states at `t ± step` from the derivatives 0..5 at `t` (`vals`: six blocks of
/// `m x p`): the span's quintic Taylor-expanded exactly, `S^(l)(t ± d) = sum_r S^(r)(t)
/// (±d)^(r-l) / (r-l)!`. Into `out`: q, qd, qdd at `+step`, then at `-step`, each `m x p`.
fn taylor_shift(vals: &[f64], m: usize, p: usize, steps: &[f64], out: &mut [Vec<f64>; 6]) {
    let mp = m * p;
    for (o, buf) in out.iter_mut().enumerate() {
        let (level, sign) = (o % 3, if o < 3 { 1.0 } else { -1.0 });
        buf.clear();
        buf.extend((0..mp).map(|idx| {
            let d = sign * steps[idx / p];
            // Horner in d over r = level..5.
            (level..6).rev().fold(0.0, |acc, r| acc * d + vals[r * mp + idx] * INV_FACT[r - level])
        }));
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
