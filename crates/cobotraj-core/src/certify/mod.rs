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
use crate::error::{PlanError, Result};
use crate::kinematics::{JointLimits, Robot, MAX_DOF};
use crate::tolerances::{JERK_FD_REL, MAX_SAMPLE_DT_S, MAX_TOOL_SAMPLES, MIN_SAMPLES_PER_SPAN, RANGE_SLACK_RAD, STOPPED_MM_S, TOOL_MARGIN};
use crate::validate::check_non_negative;
use rayon::prelude::*;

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

    /// The power of the time scale that divides this limit's ratio when the time axis is
    /// stretched by `s` (`q(t/s)`): 0 for the range, 1 for speeds, 2 for accelerations, 3 for
    /// jerks. For the tool too: `J q̇` scales as `1/s`, `J q̈ + J̇ q̇` as `1/s²`.
    pub fn time_order(&self) -> i32 {
        match self {
            LimitKind::JointRange => 0,
            LimitKind::JointVelocity | LimitKind::ToolSpeed => 1,
            LimitKind::JointAcceleration | LimitKind::ToolAcceleration => 2,
            LimitKind::JointJerk | LimitKind::ToolJerk => 3,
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
    /// Fewest tool samples per span, both ends included (≥ 2), however short the span: the
    /// parabolic peak estimate is accurate to a fraction of the span, not of a fixed time
    /// (see [`MIN_SAMPLES_PER_SPAN`]).
    pub min_samples_per_span: usize,
}

impl Default for CertifyOptions {
    /// 1 ms between samples, at least [`MIN_SAMPLES_PER_SPAN`] (24) per span however short, with the parabolic peak estimate at every local maximum and the
    /// 0.1 % margin. Measured: on a hypothesis path (fine 0.05 mm arcs at 31 mm/s) a 5 ms-wide
    /// acceleration bump inside an 11 ms span was under-read by 0.3 % at 2 ms spacing
    /// (certified 0.9991, a 100 kHz check found 1.0011); at 1 ms and at 0.5 ms the same spline
    /// reads 1.0021 (with the margin), i.e. caught. On the reference path 2 ms matched a 10 kHz
    /// check to 2.4e-5, so 1 ms leaves room.
    fn default() -> Self {
        CertifyOptions { tool_margin: TOOL_MARGIN, max_sample_dt: MAX_SAMPLE_DT_S, min_samples_per_span: MIN_SAMPLES_PER_SPAN }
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
    /// `|value| / limit` (joint range: `|q - mid| / (half-width + RANGE_SLACK_RAD)`; tool limits times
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

impl Certificate {
    /// The certificate of the same spline with its time axis stretched by `s ≥ 1`, derived
    /// without sampling again: every ratio is divided by `s^time_order`, every time multiplied
    /// by `s`. Exact for the joint limits (certified per span); for the tool limits the samples
    /// keep their places on the curve and end `s` times further apart in time, so a certificate
    /// sampled at `max_sample_dt / s` stands for one sampled at `max_sample_dt`.
    pub fn time_scaled(&self, s: f64) -> Certificate {
        let scale = |p: &Peak| {
            let f = s.powi(p.kind.time_order());
            Peak { time: p.time * s, ratio: p.ratio / f, tangential: p.tangential / (s * s), normal: p.normal / (s * s), ..*p }
        };
        let worst = std::array::from_fn(|k| self.worst[k].as_ref().map(scale));
        let violations: Vec<Peak> = self.violations.iter().map(scale).filter(|p| p.ratio > 1.0).collect();
        Certificate {
            max_ratio: std::array::from_fn(|k| self.worst[k].as_ref().map_or(0.0, |p| scale(p).ratio)),
            worst,
            ok: violations.is_empty(),
            violations,
        }
    }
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
    check_certifiable(spline, time_scale, robot, limits, opts)?;
    let n = spline.n_spans();
    // Long splines in contiguous parts, one per thread of the current rayon pool (one thread:
    // one part, as inside a serial batch). Each part's tool pass runs one span past its end,
    // so that the peaks at the part's last breakpoint see both neighbours; that span's tool
    // maxima are offered twice and `Tally::merge` keeps the larger.
    let parts = rayon::current_num_threads().min(n / PARALLEL_MIN_SPANS).max(1);
    let cut: Vec<usize> = (0..=parts).map(|k| k * n / parts).collect();
    let tallies = (0..parts)
        .into_par_iter()
        .map(|k| {
            let mut tally = Tally::new();
            let end = (cut[k + 1] + 1).min(n);
            let mut tool = ToolPass::new(spline, time_scale, robot, limits, opts, cut[k], end);
            joint_pass(spline, time_scale, &limits.joint, &mut tool, &mut tally, cut[k]..cut[k + 1])?;
            tool.finish(&mut tally)?;
            Ok(tally)
        })
        .collect::<Result<Vec<Tally>>>()?;
    tallies.into_iter().reduce(Tally::merge).expect("at least one part").finish()
}

/// Every check [`certify`] makes before it samples: the options, the limits, the robot against
/// the spline, and the number of tool samples. A trajectory rebuilt from parts runs them at once
/// and certifies later, on first use.
pub fn check_certifiable(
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
    opts.validate()?;
    let b = spline.breakpoints();
    let total: f64 = (0..spline.n_spans()).map(|k| intervals(b, time_scale, opts, k)).sum::<f64>() + 1.0;
    if total > MAX_TOOL_SAMPLES {
        return Err(PlanError::invalid(format!(
            "the tool check would take {total:.3e} samples (more than {MAX_TOOL_SAMPLES:.0e}): \
             raise max_sample_dt ({} s) or lower time_scale ({time_scale})",
            opts.max_sample_dt
        )));
    }
    Ok(())
}

/// Splines of at least twice this many spans are certified in parallel parts (per-part work
/// of ~10 ms and more, well above the cost of a rayon task).
pub const PARALLEL_MIN_SPANS: usize = 32_768;

/// Intervals of span `k` (breakpoints `b`, time scale `s`): spacing ≤ `max_sample_dt` in scaled
/// time, and at least `min_samples_per_span - 1`.
fn intervals(b: &[f64], s: f64, opts: &CertifyOptions, k: usize) -> f64 {
    let h = s * (b[k + 1] - b[k]);
    (h / opts.max_sample_dt).ceil().max((opts.min_samples_per_span - 1) as f64)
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

    /// The tally of two parts: the larger worst peak, every violation, and of a (span, kind,
    /// joint) offered by both (the span the parts share for the tool) the larger.
    fn merge(mut self, other: Tally) -> Tally {
        self.nan |= other.nan;
        for (w, o) in self.worst.iter_mut().zip(other.worst) {
            if let Some(o) = o {
                if w.is_none_or(|w| o.ratio > w.ratio) {
                    *w = Some(o);
                }
            }
        }
        self.violations.extend(other.violations);
        self
    }

    fn finish(mut self) -> Result<Certificate> {
        if self.nan {
            return Err(PlanError::internal("certify: a limit ratio is NaN"));
        }
        self.violations.sort_by_key(|p| (p.span, p.kind as usize, p.joint));
        // Of duplicates (parts' shared spans) keep the larger: sorted by key, so adjacent.
        self.violations.dedup_by(|later, kept| {
            let same = (later.span, later.kind, later.joint) == (kept.span, kept.kind, kept.joint);
            if same && later.ratio > kept.ratio {
                *kept = *later;
            }
            same
        });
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

/// The exact joint limits (range, velocity, acceleration, jerk) span by span, on the spans
/// `own`. Each chunk's breakpoint derivatives also go to the tool pass, which samples the same
/// spans and the ones up to its own end.
fn joint_pass(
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
    for s0 in (own.start..tool.end).step_by(JOINT_CHUNK_SPANS) {
        let s1 = (s0 + JOINT_CHUNK_SPANS).min(tool.end);
        // Derivatives 0..5 at the chunk's breakpoints, once: at b[span] they are the span's
        // right-hand derivatives, i.e. its monomial coefficients times r! (what
        // `span_polynomial` computes, without a second evaluation of the ends), and every
        // breakpoint is the end candidate of the spans either side.
        let nb = s1 - s0 + 1;
        ends.resize(6 * nb * p, 0.0);
        spline.eval_many_derivs(&b[s0..=s1], 5, &mut ends)?;
        check_finite("joint derivative", &ends)?;
        tool.spans(s0, s1, &ends, nb, tally)?;
        // The tool's extra span past `own` has no joint work here.
        let s1 = s1.min(own.end);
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

/// One span's joint polynomials in local time `tau = t - t_span`, per column: the ascending
/// coefficients of `S`, `S'` and `S''` (`c[d][r] = S^(r+d)(t_span+) / r!`, `r = 0..5-d`, unused
/// entries 0), taken from the span start's derivatives that the joint pass evaluates anyway.
type SpanPoly = [[f64; 6]; 3];

/// The polynomials of span `k` of a chunk (`ends`: six derivative blocks of `nb x p`), column `j`.
#[inline]
fn span_poly(ends: &[f64], nb: usize, p: usize, k: usize, j: usize) -> SpanPoly {
    let d = |r: usize| ends[(r * nb + k) * p + j];
    std::array::from_fn(|lv| std::array::from_fn(|r| if r + lv < 6 { d(r + lv) * INV_FACT[r] } else { 0.0 }))
}

/// `S`, `S'`, `S''` of one column at local time `tau` (Horner on each).
#[inline]
fn eval_poly(c: &SpanPoly, tau: f64) -> [f64; 3] {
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
struct ToolPass<'a> {
    robot: &'a Robot,
    b: &'a [f64],
    p: usize,
    s: f64,
    limits: &'a Limits,
    opts: &'a CertifyOptions,
    margin: f64,
    with_jerk: bool,
    n_tracks: usize,
    tracks: [Track; 3],
    /// The span the samples fed so far belong to.
    current: usize,
    /// One past the last span sampled (the spline's, or a part's plus one).
    end: usize,
    // The batch of samples awaiting the kinematics: spline times, spans (the final end is
    // tagged n_spans), joint states q, qd, qdd (each `m x p`), for the jerk the states at
    // `t ± step` and the steps; and the kinematics' outputs.
    times: Vec<f64>,
    tags: Vec<usize>,
    state: [Vec<f64>; 3],
    shifted: [Vec<f64>; 6],
    steps: Vec<f64>,
    vel: Vec<[f64; 3]>,
    acc: Vec<[f64; 3]>,
    acc_plus: Vec<[f64; 3]>,
    acc_minus: Vec<[f64; 3]>,
    scratch: Vec<[f64; 3]>,
}

impl<'a> ToolPass<'a> {
    /// The pass over spans `start..end`.
    fn new(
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
            n_tracks: if limits.tool_j_max.is_some() { 3 } else { 2 },
            tracks: [Track::default(); 3],
            current: start,
            end,
            times: Vec::new(),
            tags: Vec::new(),
            state: Default::default(),
            shifted: Default::default(),
            steps: Vec::new(),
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
    fn spans(&mut self, s0: usize, s1: usize, ends: &[f64], nb: usize, tally: &mut Tally) -> Result<()> {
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
        self.vel.resize(m, [0.0; 3]);
        self.acc.resize(m, [0.0; 3]);
        let [q, qd, qdd] = &self.state;
        self.robot.tool_motion_into(q, qd, qdd, &mut self.vel, &mut self.acc);
        if self.with_jerk {
            self.acc_plus.resize(m, [0.0; 3]);
            self.acc_minus.resize(m, [0.0; 3]);
            self.scratch.resize(m, [0.0; 3]);
            let [qp, qdp, qddp, qm, qdm, qddm] = &self.shifted;
            self.robot.tool_motion_into(qp, qdp, qddp, &mut self.scratch, &mut self.acc_plus);
            self.robot.tool_motion_into(qm, qdm, qddm, &mut self.scratch, &mut self.acc_minus);
        }
        for i in 0..m {
            let (vel, acc) = (self.vel[i], self.acc[i]);
            let v = [vel[0] / s, vel[1] / s, vel[2] / s];
            let a = [acc[0] / s2, acc[1] / s2, acc[2] / s2];
            let speed = norm(&v);
            let a_norm = norm(&a);
            let (tangential, normal) = if speed > STOPPED_MM_S {
                let along = dot(&a, &v) / speed;
                (along.abs(), (a_norm * a_norm - along * along).max(0.0).sqrt())
            } else {
                (0.0, a_norm)
            };
            let t = self.times[i];
            let mut samples = [
                Sample { t, f: speed, ..Sample::default() },
                Sample { t, f: a_norm, tangential, normal },
                Sample::default(),
            ];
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
            let mut done = [None; 3];
            for ((tr, &x), d) in self.tracks.iter_mut().zip(&samples).zip(&mut done).take(self.n_tracks) {
                *d = tr.feed(x, boundary);
            }
            if done[0].is_some() {
                finish_tool_span(self.current - 1, &done[..self.n_tracks], s, self.limits, self.margin, tally);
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
    fn finish(mut self, tally: &mut Tally) -> Result<()> {
        self.flush(tally)?;
        let last: [Option<Sample>; 3] = std::array::from_fn(|k| self.tracks[k].pending.take());
        finish_tool_span(self.end - 1, &last[..self.n_tracks], self.s, self.limits, self.margin, tally);
        Ok(())
    }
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

#[inline]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn norm(a: &[f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
