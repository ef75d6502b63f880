//! Every epsilon of the planner, with its meaning and unit, in one place.
//!
//! Units: mm, rad, s. Relative tolerances are fractions of the quantity they compare.

/// Two consecutive path points closer than this (mm) are one point: they are merged before
/// anything divides by a segment length. 1 nm is far below any robot's repeatability and far
/// above f64 rounding of coordinates up to 1e5 mm (about 1e-11 mm).
pub const DUPLICATE_MM: f64 = 1e-6;

/// Relative slack when checking a kinematic relation that was constructed to hold exactly
/// (Eq. 8 between neighbour speeds, a profile's end speed against its peak): it absorbs
/// f64 rounding only, never a real violation.
pub const REL_SLACK: f64 = 1e-9;

/// A unit-direction change `K` (Eq. 6) below this counts as a straight run: the corner cap is
/// then `v_max`. At 1e-12 the Eq. 4 cap `sqrt(a_m dl / K)` exceeds any `v_max` in the envelope.
pub const STRAIGHT_K: f64 = 1e-12;

/// The largest global time scale (dimensionless) whose certificate is derived from the fitted
/// spline's (`Certificate::time_scaled`) instead of sampling again: the fitted spline is sampled
/// this much denser than `CertifyOptions::max_sample_dt`, 1 % more samples, so that the scaled
/// samples stay within the requested spacing. The scale is usually below 1.001.
pub const RESCALE_WITHOUT_RESAMPLING: f64 = 1.01;
