//! Every epsilon of the planner, with its meaning and unit, in one place.
//!
//! Units: mm, rad, s. Relative tolerances are fractions of the quantity they compare.

// ── The input path ──────────────────────────────────────────────────────────────────────────

/// Two consecutive path points closer than this (mm) are one point: they are merged before
/// anything divides by a segment length. 1 nm is far below any robot's repeatability and far
/// above f64 rounding of coordinates up to 1e5 mm (about 1e-11 mm).
pub const DUPLICATE_MM: f64 = 1e-6;

/// Largest piece of the planned polyline when no `l_step` is given (mm): the spline between two
/// points is only as close to the straight segment as the points are dense, and a quintic
/// through a few far-apart points rings (4 points on 50 mm of line swung the tool 128 mm off).
pub const MAX_PIECE_MM: f64 = 2.0;

/// Piece length next to a reversal (mm): the tool stops there, and the spline passes through
/// the stop with the slope of its neighbours, so it overshoots by a fraction of the spacing.
pub const REVERSAL_PIECE_MM: f64 = 0.05;

/// `jerk_limited`: piece length (mm) at most next to a corner with `K` at least
/// [`PAPER_STOP_K`] (106° and sharper). The tool passes such a corner at a few mm/s, so a
/// 2 mm piece lasts ~0.2 s, and the fit, seeing only its ends, takes the braking into the turn
/// as one parabola of the acceleration vector: 1.10-1.17 a_m on the corpus's short strokes and
/// stars. On the corpus from 2 mm to this: first fits without a refit 22 -> 25 of 56 at 0.5 mm
/// (median duration / TOPP-RA 1.022 -> 1.023, worst 1.146 -> 1.138), 17 -> 18 at 0.1 mm
/// (1.109 -> 1.111, worst 1.397 -> 1.406). With 0.7 mm, or from `K` 1.4, the median or the
/// worst grew by 1-1.5 %; at the path's ends too (from rest), 9 of 56 first fits held.
pub const SLOW_CORNER_PIECE_MM: f64 = 1.0;

/// `jerk_limited`: the first and last pieces are `a_max³ / j_max²` mm (6x the distance of the
/// jerk ramp from rest, so they last about twice that ramp; 0.25 mm at the corpus's limits)
/// unless the end segment is shorter than two pieces and turns at its other end by `K` at least
/// this (dimensionless): the grading from the short piece would shorten the pieces at that turn,
/// and slow it. A 2 mm piece from rest lasts 3-5x its neighbour, and the fit, seeing only its
/// ends, rounds the ramp into one 3-10 % over the limit. On the corpus, first fits without a
/// refit 30 -> 34 of 56 at 0.5 mm (median duration / TOPP-RA 1.024 -> 1.019, worst 1.138 ->
/// 1.134), 21 -> 24 at 0.1 mm (1.114 -> 1.113, worst 1.410 -> 1.420); with the turn's exception
/// at `K` 0.1 or 0.25 the same, without it a 3-point stroke took 1.179x TOPP-RA's time.
pub const END_PIECE_TURN_K: f64 = 0.25;

/// Relative slack when counting the pieces of a segment (`ceil(l / h - PIECE_COUNT_SLACK)`):
/// a segment a rounding error longer than `k h` gets `k` pieces, not `k + 1` tiny-ended ones.
pub const PIECE_COUNT_SLACK: f64 = 1e-9;

/// A remainder of a segment shorter than this fraction of `l_step` is its end point, not one more
/// linear point (dimensionless).
pub const LINEAR_POINT_REMAINDER: f64 = 1e-9;

// ── Relations that hold by construction ─────────────────────────────────────────────────────

/// Relative slack when checking a kinematic relation that was constructed to hold exactly
/// (Eq. 8 between neighbour speeds, a profile's end speed against its peak): it absorbs
/// f64 rounding only, never a real violation.
pub const REL_SLACK: f64 = 1e-9;

/// Relative rounding allowance of the timing (dimensionless): a joint's time counts as longer
/// than the Cartesian one only beyond it, and a segment's acceleration is raised to what its
/// end speeds already need times `1 + ROUNDING_REL`.
pub const ROUNDING_REL: f64 = 1e-12;

// ── Geometry of the path ────────────────────────────────────────────────────────────────────

/// A unit-direction change `K` (Eq. 6) below this counts as a straight run: the corner cap is
/// then `v_max`. At 1e-12 the Eq. 4 cap `sqrt(a_m dl / K)` exceeds any `v_max` in the envelope.
pub const STRAIGHT_K: f64 = 1e-12;

/// A path-spline curvature below this (1/mm, a radius of 1e12 mm) is straight: no centripetal cap.
pub const STRAIGHT_KAPPA_PER_MM: f64 = 1e-12;

/// Floor of `|dp/ds|` of the path spline in arc length (dimensionless, about 1 everywhere) when
/// dividing by it for the curvature: only a degenerate spline comes near it.
pub const ARC_SPEED_FLOOR: f64 = 1e-12;

/// Floor of a joint's `max |dq/ds|` over a segment (rad/mm) when dividing by it: a joint that
/// does not move on the segment then gets an acceleration budget far above any limit.
pub const DQ_DS_FLOOR_RAD_MM: f64 = 1e-12;

/// Smallest average acceleration of a segment (mm/s²): the budget of rule 4 can reach 0 on a
/// tight curve at full speed, and a profile needs a positive one.
pub const MIN_SEGMENT_ACCEL_MM_S2: f64 = 1e-9;

// ── Smoothing within the tolerance ──────────────────────────────────────────────────────────

/// Share of the path tolerance within which a point of a position path is absorbed into the
/// last point kept before it (dimensionless; `subdivide`, `Polyline::absorbing`). A segment of
/// 1e-4 mm (a closed contour's rounding, a CAD export's repeated point) otherwise grades the
/// pieces on both sides down to its length over some 40 pieces, and the fit through them took
/// 3 such steps on a corpus path from no refit to a global time scale of up to 10. The
/// absorbed polyline is within this share of the input, which the certificate adds to every
/// deviation it bounds, so that the tolerance still holds from the input polyline.
pub const ABSORB_SHARE: f64 = 0.02;

/// Share of the path tolerance the smoothing of the planned points may use (dimensionless): a
/// point moves by at most this times `tolerance`; the rest is the fit's, between the points.
pub const SMOOTH_SHARE: f64 = 0.5;

/// A planned point whose direction turns by at least this (`K`, Eq. 6: a turn of 60°,
/// `2 sin 30°`, dimensionless) is not smoothed: cut within the smoothing's budget such a
/// corner becomes a hairpin crawled through, slower than the timing's corner rule passes it
/// (a 160° corner of a drawing stroke cost 0.47 s smoothed, 0.03 s pinned). Measured on the
/// corpus (0.5 mm), median duration / TOPP-RA, paper / jerk_limited: pinned from 30° on
/// 1.121 / -, from 45° 1.083 / 1.044, from 60° 1.073 / 1.044, from 90° 1.073 / -; pinning
/// also the legs of each corner (at 45°), 1.078 for jerk_limited.
pub const SMOOTH_PIN_K: f64 = 1.0;

/// The bisection on the smoothing length stops when its bracket is narrower than this ratio
/// (dimensionless): the budget is then used to within about 20 %.
pub const SMOOTH_LENGTH_RATIO: f64 = 1.05;

/// Most bisection steps on the smoothing length per piece (a count): from a hundredth of the
/// shortest segment to the piece's length, 1e6 mm wide, the bracket needs 9 to reach
/// `SMOOTH_LENGTH_RATIO`.
pub const SMOOTH_BISECTIONS: usize = 16;

/// The smoothing length is at most this many mean segment lengths of its piece (a count). The
/// normal equations' condition grows as `(ℓ / h)⁴` (about 1e10 here), and beyond it rounding
/// decides the bisection: on the 10⁶-point spiral (one piece, 4-9 µm segments) two solvers equal
/// in exact arithmetic smoothed it 0.077 mm apart, and one of the fits needed a refit (65.9 s
/// instead of 64.1 s, `plan()` 3.8 s instead of 3.4 s). With this cap the corpus is the same to
/// 3 decimals (100 segments: one median 0.001 higher) and the spiral plans without a refit.
pub const SMOOTH_MAX_SEGMENTS: f64 = 300.0;

/// After the bisection, the smoothing length is raised by this factor (dimensionless) at most
/// `SMOOTH_LONGER_STEPS` times, the points that would move too far held harder each time, up to
/// `SMOOTH_REWEIGHTS` times per length (counts): one length for a whole piece is what its most
/// demanding point allows, and a jagged sketch kept kinks of 5-9° elsewhere.
pub const SMOOTH_LONGER_FACTOR: f64 = 2.0;
pub const SMOOTH_LONGER_STEPS: usize = 4;
pub const SMOOTH_REWEIGHTS: usize = 4;

// ── The timing rules (stage 4) and the repair ───────────────────────────────────────────────

/// A point whose unit direction changes by more than this (`K`, Eq. 6; 90° is 1.414) is a sharp
/// corner (dimensionless): it gets the corner cap of the timing's rule 3 instead of the path
/// spline's curvature, and short pieces next to it.
pub const CORNER_K: f64 = 0.5;

/// How much stricter than Eq. 4 the timing's corner cap is (dimensionless): the quintic rounds a
/// 90° corner with a radius of only about 0.3 mm, so `a_m l_in / K` alone lets the fit overshoot.
pub const CORNER_FACTOR: f64 = 8.0;

/// A corner with `K` at least this (170° of turn: `2 sin 85°`, dimensionless) is a reversal: the
/// tool stops there, since any speed would carry it past the point.
pub const REVERSAL_K: f64 = 1.992;

/// With the paper profile the tool also stops at a corner with `K` at least this (a turn of
/// 106°: `2 sin 53.1°`, dimensionless): the cubic ramp reaches the corner still decelerating,
/// and the quintic turns that into a normal acceleration 10-30 % over the limit at any small
/// corner speed. Measured on the corpus (0.5 mm): from stops at 170° only to this, the worst
/// duration / TOPP-RA went from 1.316 to 1.248, the worst global scale from 1.127 to 1.008, the
/// paths with more than 2 refits from 13 to 6 of 56; the reference path has no such corner.
/// The jerk-limited profile, which holds the corner speed instead, stops at `REVERSAL_K` only
/// (its dwell costs `tau` per stop: median 1.184 -> 1.209 when it stopped from 120°).
pub const PAPER_STOP_K: f64 = 1.6;

/// With the paper profile, a corner with `K` at least this (a turn of 81°, up to
/// [`PAPER_STOP_K`]; dimensionless) gets this share of its corner cap on `v²` (dimensionless):
/// the same ramp still decelerating at the corner, milder, took the fit 4-19 % over the
/// acceleration limit at the corners of 90-106° of the corpus's drawings, about 5 mm/s through
/// each, and each took a refit. On the corpus, first fits without a refit 40 -> 47 of 56 at
/// 0.5 mm (median duration / TOPP-RA 1.070 -> 1.069) and 40 -> 43 at 0.1 mm (1.165 -> 1.153);
/// the reference path's two right angles cost 0.04 s (17.431 -> 17.473 s). With 0.8 or 0.5,
/// or from `K` 1.1 or 1.4, fewer first fits held or a median was worse; with `jerk_limited`,
/// whose ramps are gentler next to corners already ([`CORNER_ACCEL_SHARE`]), 0.8 and 0.65 took
/// its first fits without a refit from 45 to 44 of 56.
pub const PAPER_CORNER_K: f64 = 1.3;
pub const PAPER_CORNER_SHARE: f64 = 0.65;

/// `jerk_limited`: the unfiltered law passes a sharp corner at its cap less `A tau / 4`, what
/// the filter's average adds there, but not below this share of the cap (dimensionless); below
/// it the law holds the corner speed, as long as the average needs. Holding for `tau/2` on each
/// side at every sharp corner cost `tau` (0.11 s at `j_max = 20 a_max`) per corner: on the corpus
/// (0.5 mm) this and the corner cap without the former shrink by `2/3 a_m / A` took the median
/// duration / TOPP-RA from 1.166 to 1.133 and the worst from 1.399 to 1.340, no path slower
/// by more than 0.1 %; with the former shrink, a share of 0.3 or 0.7 instead of 0.5 moved the
/// median by at most 0.15 %.
pub const CORNER_LOW_SHARE: f64 = 0.5;

/// Share of `a_m` the centripetal cap of the timing's rule 2 allows (dimensionless).
pub const CURVATURE_SHARE: f64 = 0.999;

/// Share of `a_m` the tangential + normal budget of the timing's rule 4 allows (dimensionless).
pub const ACCEL_SHARE: f64 = 0.995;

/// `jerk_limited`: how many times the timing may halve its ramp acceleration (a count; 1/16 of
/// `JERK_ACCEL_SHARE a_max` at most) while the filtered law's duration falls
/// (`Geometry::timing`).
pub const RAMP_HALVINGS: usize = 4;

/// `jerk_limited`: the share of the tool's and the joints' acceleration limits the
/// trapezoidal ramps run at (their peak, which is also their average), and that tangential and
/// normal parts split. The quintic through the filtered law overshoots it by up to ~2 % where
/// the acceleration has kinks.
pub const JERK_ACCEL_SHARE: f64 = 0.97;

/// `jerk_limited`: the share of the ramp acceleration `A` on the segments next to a sharp corner
/// (`K >= CORNER_K`; dimensionless). The corner's speed cap goes with its pieces' length, so
/// they last 2-4x the pieces before them, and the fit, seeing only their ends, rounds the braking
/// into the turn and the speed-up out of it into 2-14 % over the limit, 1 mm from the corner. On
/// the corpus, first fits without a refit 34 -> 45 of 56 at 0.5 mm (median duration / TOPP-RA
/// 1.019 -> 1.019, worst 1.134 -> 1.134), 24 -> 37 at 0.1 mm (1.113 -> 1.120, worst 1.420 ->
/// 1.427); 0.95 left a global scale of 1.0102, 0.9 took the medians to 1.020 and 1.125.
/// The paper profile's pieces each ramp from rest; there 0.93 slowed the reference path by 0.25 %.
pub const CORNER_ACCEL_SHARE: f64 = 0.93;

/// `jerk_limited`: the share of the tool jerk limit the filtered law keeps, tangentially (the
/// filter's width) and normally (`v³ dκ/ds`). The quintic through the filtered law overshoots
/// its jerk by ~11 % on a straight line; a wider filter costs only its width per stop.
pub const JERK_SHARE: f64 = 0.85;

/// `jerk_limited`: the cap `v³ |S'''| <= JERK_SHARE j_max` (S the path spline in arc length)
/// leaves out the segments within this many of a sharp corner (a count): the path spline rings
/// there for several segments, which the fit in time, slowed down at the corner, does not. On
/// the corpus (0.5 mm, smoothed points) with 1 segment the worst duration / TOPP-RA was 1.49
/// (stars and strokes slowed next to their corners), with 3 1.31, with 6 1.22, with 8 1.17,
/// and without the cap 4 jagged sketches needed 3-4 refits and one a global scale of 1.35.
pub const JERK_CORNER_SPANS: usize = 8;

/// The timing's rule 1 leaves out the path spline's curvature within `RINGING_SPANS` segments
/// (a count) of a corner with `K` at least `RINGING_K` (a turn of 89°: `2 sin 44.4°`, so right
/// angles count; dimensionless), besides the segments next to every sharp corner: the path
/// spline rings there, and its curvature capped the speed on the straight segments between two
/// such corners, which the fit in time, slowed to the corner cap, does not follow. On the
/// corpus, from the next segments only to these: the worst duration / TOPP-RA with
/// `jerk_limited` at 0.5 mm from 1.195 to 1.138, its median from 1.043 to 1.022, at 0.1 mm
/// from 1.128 to 1.109; paper at 0.5 mm 1.072 -> 1.068 (worst 1.246 -> 1.241); no path over 2
/// refits. With 4 segments, or from `K` 1.0, some paths needed 3 refits; from `K` 1.5 up the
/// `jerk_limited` medians stayed at 1.041 / 1.126.
pub const RINGING_K: f64 = 1.4;
pub const RINGING_SPANS: usize = 2;

/// Largest ratio of two neighbouring planned pieces anywhere on the path (dimensionless): within
/// a segment the pieces grow by at most 1.5x, and across an input point a segment's last piece
/// and the next one's first are split until they are within this. Without it a hand sketch had
/// 0.24 mm pieces next to a 1.32 mm segment, the time fit rang there to 1.16 a_m, and the local
/// repair could not remove it (global scale 1.077). On the corpus (paper, 0.5 mm) the worst
/// global scale went from 1.077 to 1.003 with 2, 1.003 with 1.5 (1.5 added 70 % more points to
/// that sketch, and another sketch then needed a scale of 1.036), 1.003 with 3 (but two paths
/// took 3-4 refits).
pub const GRADE_RATIO: f64 = 2.0;

/// Bisection steps for the ratio of the grading's split pieces (a count): 2⁻⁶⁰ of its bracket.
pub const GRADE_BISECTIONS: usize = 60;

/// Samples per segment (plus one) of the path spline's curvature (the timing's rule 1).
pub const CURVATURE_SAMPLES: usize = 8;

/// Share of a limit a repaired span is brought to (`mu`, dimensionless): a little below 1, so
/// that the refit does not land a hair above the limit again.
pub const REPAIR_SHARE: f64 = 0.995;

/// Violations that a global time scale of at most this (dimensionless; `ratio^(1/order)`: an
/// acceleration 1.6 % over, a jerk 2.4 %) would remove are left to it: a refit costs a whole
/// fit and certification, this scale 0.8 % of the duration at most (with [`SCALE_HEADROOM`],
/// under the 1 % a demanding user accepts). Measured on the corpus (0.5 mm): from a ratio
/// threshold of 1.002 to 1.003, paths without a refit went from 8 to 17 of 56 (jerk_limited);
/// from 1.003 to this, from 25 to 30 (jerk_limited) and 38 to 40 (paper), the medians of
/// duration / TOPP-RA 1.023 -> 1.024 and 1.070 -> 1.070, the worst global scale 1.0059 -> 1.0088.
pub const REPAIR_THRESHOLD: f64 = 1.008;

/// Segments on each side of a violating span over which the repair's local time stretch falls
/// back to 1 (a raised cosine; a count). Measured on the corpus (0.5 mm): with 4, no path
/// needed more than 2 refits with the paper profile (with the former rule, lowering the caps
/// and accelerations of the span, 13 of 56 did), median duration / TOPP-RA 1.177 -> 1.175 and
/// jerk_limited 1.184 -> 1.168; 2, 3, 6 and 8 segments, or a plateau of 1-4 segments at the
/// full factor, were as good or worse on one profile or the other. With the points smoothed
/// within the tolerance, 6 instead of 4 left the medians as they were (0.5 and 0.1 mm, both
/// profiles) and took the one path needing more than 2 refits with the paper profile (a sketch
/// walk, 4) to 2; with 10 one path still needed more than 2.
pub const STRETCH_SPANS: usize = 6;

/// Refits of the local repair before the global time scale when the caller does not say
/// (`PlanOptions::max_repair_rounds`, Python's `max_repair_rounds`). On the corpus (both
/// profiles, 0.5 and 0.1 mm, pieces graded by `GRADE_RATIO`) one path of 56 took more than 2
/// refits with 4 allowed: a sketch whose third refit took its global scale from 1.0053 to
/// 1.0015, for two more fits and certifications; with 2 no scale is above 1.0053.
pub const MAX_REPAIR_ROUNDS: usize = 2;

// ── Kinematics ──────────────────────────────────────────────────────────────────────────────

/// Default IK convergence tolerance on the tool position (mm).
pub const IK_TOL_MM: f64 = 1e-9;

/// Default IK convergence tolerance on the tool orientation (rad), full-pose tasks only.
pub const IK_TOL_RAD: f64 = 1e-9;

/// A configuration whose position Jacobian has a condition number (largest over smallest
/// singular value, dimensionless) above this is "near a singularity". At 1e3 a tool speed of
/// 200 mm/s would need joint speeds of order `200 / (sigma_max / 1e3)` ≈ 400 rad/s on a 0.5 m
/// arm: far beyond any joint limit, so the point is reported rather than planned.
pub const SINGULAR_COND: f64 = 1e3;

/// A closed-form joint angle at most this far outside its range (rad) is rounding, and is
/// clamped onto the bound.
pub const RANGE_SLACK_RAD: f64 = 1e-12;

/// The paper arm's elbow cosine `|D|` may exceed 1 by this (dimensionless) from rounding at full
/// stretch or fold; it is then clamped. 1e-12 is a wrist ~1e-10 mm beyond reach.
pub const REACH_SLACK: f64 = 1e-12;

/// A tool point closer than this to the paper arm's base axis (mm) leaves `q1` undefined: the
/// previous point's `q1` is kept instead of `atan2(0, 0)` noise.
pub const ON_AXIS_MM: f64 = 1e-9;

/// In `J^+` singular values below `PINV_RCOND * sigma_max` count as zero (they are computed from
/// `J J^T`, whose eigenvalues carry an absolute error of about 1e-16 `sigma_max^2`).
pub const PINV_RCOND: f64 = 1e-7;

/// Tolerance on `R^T R = I` (and `det R = 1`) when a 4×4 matrix is read as a rigid transform
/// (dimensionless).
pub const ROTATION_TOL: f64 = 1e-9;

// ── Certification and the global time scale ─────────────────────────────────────────────────

/// How tight the tool enclosures are made (a fraction of each limit, of the value above the
/// limit): an interval is bisected while its bound exceeds the larger of its two end values by
/// more than this. The end values
/// are true values, so a certified maximum is within this of the true one (where it matters,
/// [`ENCLOSURE_TIGHT_FROM`]); it is below the compression's headroom
/// ([`SCALE_HEADROOM`]), so that a scaled trajectory certified again stays within 1.
pub const ENCLOSURE_GAP: f64 = 2e-4;

/// Bounds from this fraction of their limit on (dimensionless) are made tight to
/// [`ENCLOSURE_GAP`] of the limit; below it to [`ENCLOSURE_REL_GAP`] of their value, or
/// [`ENCLOSURE_ABS_GAP`] of the limit if that is more. Below it nothing is decided (the repair
/// acts above 1, the compression on the binding limit, above 0.9 before it): there the
/// certificate is a close report, within 1 % of the value or of the limit, not a tight one.
/// From 0.5 and 1e-3 to these, `plan()` of a 150-point sketch took 6.0 ms instead of 7.6 ms,
/// the same trajectory to the bit.
pub const ENCLOSURE_TIGHT_FROM: f64 = 0.9;
pub const ENCLOSURE_REL_GAP: f64 = 1e-2;
pub const ENCLOSURE_ABS_GAP: f64 = 1e-2;

/// The allowance for floating-point rounding added to every tool ratio (a fraction of the
/// limit). The jets are sums of at most a few hundred products per link, each bounded by the
/// quantity's a priori bound `R B_k`, so their rounding is below 1e3 ulps of it; the span's
/// monomial coefficients come from the B-spline's derivatives at the breakpoint, whose rounding
/// is about `eps |q| / h^r` in the `r`-th derivative, below 1e-10 of the limits for spans of a
/// millisecond and longer. 1e-9 covers both with room; a finer claim would need interval
/// arithmetic throughout.
pub const ENCLOSURE_ROUNDING: f64 = 1e-9;

/// Deepest bisection of an interval, and most jets per span (counts): past either the bound is
/// kept as it is (still an upper bound, only looser), so the cost per span is bounded. 4096 jets
/// are about 1 ms.
pub const MAX_BISECTIONS: usize = 24;
pub const MAX_SPAN_JETS: usize = 4096;

/// Bracket width (in the normalised variable `x` of `[0, 1]`) at which the root polish of the
/// exact joint extrema stops: a few ulps of 1. The value of the antiderivative at the root is
/// what matters, and it is stationary there, so the root's error enters it squared.
pub const ROOT_TOL_X: f64 = 4.0 * f64::EPSILON;

/// Relative headroom of the global time scale, compressing or stretching (dimensionless): the
/// scaled certificate is the fit's scaled, and a new certification of the scaled spline
/// (`Trajectory::verify`) bisects elsewhere, so its bounds differ by up to [`ENCLOSURE_GAP`].
/// With 1e-6, under the sampled certificate that came before the enclosures, a UR5 circle
/// compressed to a certified 0.999998 read 1.0000004 in `verify()`, and with the enclosures a
/// 4-point reversal stretched to a certified tool jerk of 0.999997 read 1.000002. At 5e-4 the
/// binding ratio lands at 0.9995 (speed) to 0.9985 (jerk).
pub const SCALE_HEADROOM: f64 = 5e-4;

// ── The numeric envelope: inputs outside it are an error, never an answer ───────────────────

/// Largest coordinate magnitude (mm) of a path point, a D-H length or a transform's
/// translation: 100 m. Coordinates up to it keep an f64 rounding of about 1e-11 mm, far below
/// [`DUPLICATE_MM`].
pub const MAX_COORD_MM: f64 = 1e5;

/// Largest magnitude of a joint-range bound or a D-H angle (rad): about 160 turns, where `sin`
/// and `cos` still carry 1e-13 rad.
pub const MAX_ANGLE_RAD: f64 = 1e3;

/// Every limit, tool and joint: speeds (mm/s, rad/s), accelerations (mm/s², rad/s²) and jerks
/// (mm/s³, rad/s³) lie in this range. Far beyond any robot at both ends, and it keeps squared
/// speeds, `a dl / K` and jerk ratios well inside f64.
pub const LIMIT_RANGE: std::ops::RangeInclusive<f64> = 1e-3..=1e6;

/// Default path tolerance (mm): the tool stays this close to the input polyline.
pub const DEFAULT_TOLERANCE_MM: f64 = 0.1;

/// The path tolerances a plan accepts (mm): below 0.1 µm the pieces next to a corner would be
/// a few merge distances long.
pub const TOLERANCE_RANGE: std::ops::RangeInclusive<f64> = 1e-4..=1e3;

/// Default orientation tolerance (rad, 0.057°): the tool's orientation stays this close to the
/// path's on a pose path, and to the held one on a position path of a 6- or 7-joint arm.
pub const DEFAULT_ORIENTATION_TOLERANCE_RAD: f64 = 1e-3;

/// The orientation tolerances a plan accepts (rad): from well below the IK's tolerance's
/// reach of the fit (1e-6) to a quarter turn.
pub const ORIENTATION_TOLERANCE_RANGE: std::ops::RangeInclusive<f64> = 1e-6..=1.6;

/// How far from 1 a quaternion's norm, and a rotation matrix from orthonormal, may be (the
/// rounding of a float32 source or a 6-digit file): within it they are normalised, beyond it
/// refused.
pub const QUAT_NORM_TOL: f64 = 1e-6;

/// How far the quintic fit rounds a vertex, per mm of the pieces next to it and per rad of
/// its turn (dimensionless): measured on Cartesian and joint fits through a single vertex,
/// 0.09 at uniform speed, and 0.22 on an arc of chords (their sagitta, 1/8, and the fit's bulge
/// beyond the circle: an arc of radius 8 mm in 1 mm chords deviates 0.0275 mm); at a sharp
/// corner, where the tool slows down, at most 0.05 per mm whatever the turn, hence the turn is
/// counted up to [`ROUNDING_TURN_CAP_RAD`]. The pieces are sized for the whole tolerance: the
/// model is an upper bound (the reference path's two right-angle corners, 2 mm pieces: 0.085 mm
/// where it says 0.1), and the certificate decides.
pub const ROUNDING_PER_MM_RAD: f64 = 0.25;
pub const ROUNDING_TURN_CAP_RAD: f64 = 0.2;

/// A vertex turning by at least [`ROUNDING_TURN_CAP_RAD`] whose neighbouring input point also
/// does, within this many of its tolerance pieces (a count), gets pieces this share as long
/// (dimensionless): the fit rounds the two turns as one, and the cap's 0.05 per mm, measured
/// at single corners, no longer holds (turns of 41° and 25° 1.9 mm apart, 2 mm pieces: 0.22 mm
/// off at a 0.1 mm tolerance). On the corpus at 0.1 mm, paths the tolerance loop planned again
/// 7 -> 3 of 56 (paper), 6 -> 1 (jerk_limited); median duration / TOPP-RA 1.164 -> 1.165 and
/// 1.120 -> 1.123, worst 1.286 -> 1.241 and 1.427 -> 1.326. Shares of 0.4 and 0.6, or within 1.5
/// or 3 pieces, left more re-plans or a worse median; at 0.5 mm the pieces stay at `l_step`.
pub const PAIR_PIECES: f64 = 2.0;
pub const PAIR_PIECE_SHARE: f64 = 0.5;

/// Where the certified deviation exceeds the tolerance by the ratio `r`, the next plan's pieces
/// there are `TIGHTEN_SHARE / r` times as long.
pub const TIGHTEN_SHARE: f64 = 0.8;

/// Input points on each side of a span outside the tolerance whose pieces shrink with it (a
/// count). With none, a hypothesis path (an arc of radius 8 mm in 1 mm chords, 0.018 mm) moved
/// its violation two points along the arc per re-plan and failed after five; with 2 it plans.
pub const TIGHTEN_NEIGHBOURS: usize = 2;

/// Re-plans with shorter pieces where the certified deviation still exceeds the tolerance.
pub const MAX_TOLERANCE_ROUNDS: usize = 5;

/// Smallest `l_step` (mm): linear points closer than 1 µm add nothing but points.
pub const MIN_L_STEP_MM: f64 = 1e-3;

/// Longest trajectory (s): about 28 hours. A path
/// whose rest-to-rest time at `v_max` and `a_max` alone exceeds it is rejected before planning,
/// one whose joint-space timing exceeds it right after the timing.
pub const MAX_DURATION_S: f64 = 1e5;

/// Most samples one `Trajectory::report` takes (duration times rate), like Python's
/// `Trajectory.sample`: beyond it the sampled states pass 10 GB.
pub const MAX_REPORT_SAMPLES: f64 = 1e8;

/// Most points a path is planned through (the input's plus the linear points every
/// `l_step` or [`MAX_PIECE_MM`]): about 10 GB of working memory.
pub const MAX_PLANNED_POINTS: f64 = 1e7;

/// Most points of a generated benchmark path (`path::spiral`): 2.4 GB of coordinates.
pub const MAX_SPIRAL_POINTS: usize = 100_000_000;

/// Paths of at least this many segments (spline spans) run their independent parts side by
/// side on rayon: the IK beside the path spline's curvature, the smoothing's pieces, and the
/// certificate in parts of at least this many spans. A part's work is then 50 µs and more
/// (about 0.8 µs a span to certify), far above the few microseconds a rayon task costs, so that
/// a drawing's stroke of a hundred points takes both cores too. Measured on the corpus
/// (interleaved with the reference path, 2 cores): from 256 to 64, the worst planning time per
/// point against the reference's went from 7.7-9.0 to 6.8-6.9 (paper, 0.5 mm) and from
/// 11.7-12.1 to 8.5 (jerk_limited, 0.1 mm).
pub const PARALLEL_MIN_SPANS: usize = 64;

/// Polylines of at least this many points have their segments measured side by side on rayon
/// (`path::Polyline::new`, when no point merges). Each point costs a few tens of nanoseconds
/// there, so below this a rayon task's few microseconds would be a share of the work.
pub const PARALLEL_MIN_POINTS: usize = 4096;

/// Most worker threads one `plan_batch` starts. Each costs a stack and a share of the cores,
/// and planning is CPU-bound, so beyond the cores a thread only adds scheduling; a count past
/// this one is a mistake (e.g. a path count passed as the thread count), not a request.
pub const MAX_THREADS: usize = 1024;
