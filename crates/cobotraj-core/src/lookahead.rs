//! Stage 1: velocity look-ahead at the break points (paper §2.1, Eqs. 1-10, Fig. 2).
//!
//! ```text
//!   v_0 = v_start      v_1      v_2            v_(n-1)     v_n = v_end
//!      P0 ──l_1──► P1 ──l_2──► P2 ── ... ──► P(n-1) ──l_n──► Pn
//!                   \ K_1 = |u_2 - u_1|  (change of unit direction, Eq. 6)
//! ```
//! 1. Corner cap at every interior point (Eq. 4): `v_i^2 <= min(v_m^2, a_m * dl_i / K_i)`,
//!    `dl_i = min(l_step, l_i)`. Eq. 4 models the change of direction at the corner, so it keeps
//!    `a_m`; on a finely sampled arc of radius R it is the centripetal limit `v^2 / R <= a_m`.
//!    A straight run (`K_i = 0`) is capped by `v_m` alone.
//! 2. Neighbour constraint (Eq. 8): `|v_i^2 - v_(i-1)^2| <= 2 A_a l_i`, lowering the larger speed
//!    (Eqs. 9-10). **Correction 1**: the paper prints `a_m` here; the ACC/DEC profile of stage 2
//!    really has the average acceleration `A_a = 2/3 a_m` (Eq. 12) and peaks at `1.5 A_a`, so with
//!    `a_m` in Eq. 8 the tool would reach `1.5 a_m`. We use `A_a` in Eqs. 8-10 and in Tab. 1.
//!
//! Two implementations of rule 2, which give the same (largest feasible) speeds:
//! - [`iterative_v2`]: the paper's adjustment, sweeps over all pairs repeated until no speed
//!   changes (Fig. 2). Kept as the reference; O(n · passes).
//! - [`two_pass_v2`]: one backward pass (rule: `v_i^2 <= v_(i+1)^2 + 2 A l_(i+1)`, so the tool can
//!   always slow down in time) and one forward pass (`v_i^2 <= v_(i-1)^2 + 2 A l_i`, so it can
//!   speed up in time), as in CNC and 3D-printer planners (grbl's `planner.c`). O(n), the default.
//!
//! Both passes are [`passes_v2`], which the joint-space timing (stage 4) runs too, with its own
//! per-segment reach (an acceleration that depends on the speed) instead of `2 A l`.
//!
//! Everything runs on squared speeds (`_v2`, mm²/s²): Eq. 8 is linear in them.

use crate::checks::{check_non_negative, check_positive, check_tool_limit};
use crate::error::{PlanError, Result};
use crate::path::Polyline;
use crate::tolerances::{REL_SLACK, STRAIGHT_K};

/// Which implementation of the neighbour constraint (Eq. 8) to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Backward + forward pass (default).
    #[default]
    TwoPass,
    /// The paper's repeated adjustment (Fig. 2).
    Iterative,
}

/// The tool's Cartesian limits: speed `v_max` (mm/s) and acceleration `a_max` (mm/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianLimits {
    pub v_max: f64,
    pub a_max: f64,
}

impl CartesianLimits {
    pub fn new(v_max: f64, a_max: f64) -> Result<Self> {
        check_tool_limit("v_max", v_max, "mm/s")?;
        check_tool_limit("a_max", a_max, "mm/s²")?;
        Ok(CartesianLimits { v_max, a_max })
    }

    /// The ACC/DEC profile's average acceleration `A_a = 2/3 a_m` (Eq. 12), mm/s².
    pub fn a_avg(&self) -> f64 {
        2.0 / 3.0 * self.a_max
    }
}

/// Options of the look-ahead. Speeds in mm/s, lengths in mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    pub method: Method,
    /// Step length of the discretised path (Eq. 1); `None` = infinite, so `dl_i = l_i`.
    pub l_step: Option<f64>,
    /// Speed at the first point (the paper: 0).
    pub v_start: f64,
    /// Speed at the last point (the paper: 0).
    pub v_end: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options { method: Method::TwoPass, l_step: None, v_start: 0.0, v_end: 0.0 }
    }
}

impl Options {
    pub fn validate(&self, limits: &CartesianLimits) -> Result<()> {
        if let Some(l) = self.l_step {
            check_positive("l_step", l)?;
        }
        for (name, v) in [("v_start", self.v_start), ("v_end", self.v_end)] {
            check_non_negative(name, v)?;
            if v > limits.v_max {
                return Err(PlanError::invalid(format!(
                    "{name} = {v} mm/s is above v_max = {} mm/s",
                    limits.v_max
                )));
            }
        }
        Ok(())
    }
}

/// Corner caps of Eq. 4 as squared speeds, one per point of `path`; the ends get the
/// requested end speeds.
pub fn corner_caps_v2(path: &Polyline, limits: &CartesianLimits, opts: &Options) -> Vec<f64> {
    let n = path.n_points();
    let vm2 = limits.v_max * limits.v_max;
    let mut caps = vec![vm2; n];
    for i in 1..n - 1 {
        let k = path.turn_at(i); // Eq. 6
        if k > STRAIGHT_K {
            let dl = opts.l_step.map_or(path.lengths[i - 1], |s| s.min(path.lengths[i - 1]));
            caps[i] = vm2.min(limits.a_max * dl / k); // Eq. 4, squared
        }
    }
    caps[0] = opts.v_start * opts.v_start;
    caps[n - 1] = opts.v_end * opts.v_end;
    caps
}

/// The backward and the forward pass over the squared speeds `v2` (one per point, the caps on
/// entry), in place: `reach(y, i)` is the largest v² at one end of segment `i` from which the
/// tool can still change to v² = `y` at its other end (speeding up and slowing down alike).
/// Only lowers speeds.
pub fn passes_v2(v2: &mut [f64], reach: impl Fn(f64, usize) -> f64) {
    let segments = v2.len() - 1;
    // Backward: from point i the tool must be able to slow down to v_(i+1) within segment i.
    for i in (0..segments).rev() {
        let reachable = reach(v2[i + 1], i);
        if reachable < v2[i] {
            v2[i] = reachable;
        }
    }
    // Forward: the tool must be able to speed up from v_i to v_(i+1) within segment i.
    for i in 0..segments {
        let reachable = reach(v2[i], i);
        if reachable < v2[i + 1] {
            v2[i + 1] = reachable;
        }
    }
}

/// Enforce Eq. 8 (`|v_i^2 - v_(i-1)^2| <= 2 a l_i`) on squared speeds in place, by a backward
/// and a forward pass ([`passes_v2`]). `lengths[i]` is the distance between points `i` and
/// `i + 1`; `a` is the average acceleration of the profile (`A_a`). Only lowers speeds; the
/// result is the largest vector below the caps that satisfies Eq. 8.
pub fn two_pass_v2(v2: &mut [f64], lengths: &[f64], a: f64) {
    debug_assert_eq!(v2.len(), lengths.len() + 1);
    passes_v2(v2, |y, i| y + 2.0 * a * lengths[i]);
}

/// The paper's adjustment of Fig. 2 on squared speeds: sweep over every neighbour pair, lower
/// the larger speed of a pair that violates Eq. 8 (Eq. 9 if the later one is larger, Eq. 10
/// otherwise), and repeat until a sweep changes nothing. Returns the number of sweeps.
pub fn iterative_v2(v2: &mut [f64], lengths: &[f64], a: f64) -> usize {
    debug_assert_eq!(v2.len(), lengths.len() + 1);
    let mut sweeps = 0;
    loop {
        sweeps += 1;
        let mut changed = false;
        for i in 0..lengths.len() {
            let reach = 2.0 * a * lengths[i];
            if v2[i + 1] >= v2[i] {
                if v2[i] + reach < v2[i + 1] {
                    v2[i + 1] = v2[i] + reach; // Eq. 9
                    changed = true;
                }
            } else if v2[i + 1] + reach < v2[i] {
                v2[i] = v2[i + 1] + reach; // Eq. 10
                changed = true;
            }
        }
        if !changed {
            return sweeps;
        }
    }
}

/// Stage 1 on a polyline: the speed (mm/s) at every merged point of `path`.
///
/// Errors: invalid limits or options; end speeds that cannot be kept because the path is too
/// short to slow down from `v_start` (or speed up to `v_end`) in time.
pub fn lookahead(path: &Polyline, limits: &CartesianLimits, opts: &Options) -> Result<Vec<f64>> {
    opts.validate(limits)?;
    let mut v2 = corner_caps_v2(path, limits, opts);
    let a = limits.a_avg();
    match opts.method {
        Method::TwoPass => two_pass_v2(&mut v2, &path.lengths, a),
        Method::Iterative => {
            iterative_v2(&mut v2, &path.lengths, a);
        }
    }
    let last = v2.len() - 1;
    for (name, idx, wanted) in [("v_start", 0, opts.v_start), ("v_end", last, opts.v_end)] {
        if v2[idx] < wanted * wanted * (1.0 - REL_SLACK) {
            return Err(PlanError::invalid(format!(
                "{name} = {wanted} mm/s cannot be kept: within the path's limits the tool can have at most {} mm/s there",
                v2[idx].sqrt()
            )));
        }
    }
    Ok(v2.into_iter().map(f64::sqrt).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::reference_path;

    fn square() -> Polyline {
        Polyline::new(&[[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [100.0, 100.0, 0.0], [0.0, 100.0, 0.0]])
            .unwrap()
    }

    #[test]
    fn right_angle_corner_follows_eq4() {
        let lim = CartesianLimits::new(200.0, 100.0).unwrap();
        let caps = corner_caps_v2(&square(), &lim, &Options::default());
        // K = sqrt(2) at a right angle, dl = 100 mm: v^2 = 100 * 100 / sqrt(2).
        assert!((caps[1] - 1e4 / 2f64.sqrt()).abs() < 1e-9);
        let v = lookahead(&square(), &lim, &Options::default()).unwrap();
        assert_eq!(v[0], 0.0);
        assert_eq!(v[3], 0.0);
        assert!((v[1] - caps[1].sqrt()).abs() < 1e-9);
    }

    #[test]
    fn methods_agree_on_reference_path() {
        let poly = Polyline::new(&reference_path()).unwrap();
        let lim = CartesianLimits::new(200.0, 100.0).unwrap();
        let a = lookahead(&poly, &lim, &Options::default()).unwrap();
        let opts = Options { method: Method::Iterative, ..Options::default() };
        let b = lookahead(&poly, &lim, &opts).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= 1e-9 * x.max(1.0));
        }
        // Eq. 8 with A_a holds for every pair.
        let aa = lim.a_avg();
        for i in 0..poly.n_segments() {
            assert!((a[i + 1].powi(2) - a[i].powi(2)).abs() <= 2.0 * aa * poly.lengths[i] * (1.0 + 1e-12));
        }
    }

    #[test]
    fn straight_line_reaches_v_max_only_if_long_enough() {
        let lim = CartesianLimits::new(200.0, 100.0).unwrap();
        let pts: Vec<_> = (0..=100).map(|i| [i as f64 * 10.0, 0.0, 0.0]).collect();
        let v = lookahead(&Polyline::new(&pts).unwrap(), &lim, &Options::default()).unwrap();
        assert!((v[50] - 200.0).abs() < 1e-12);
    }

    #[test]
    fn end_speed_that_cannot_be_kept_is_an_error() {
        let lim = CartesianLimits::new(200.0, 100.0).unwrap();
        let poly = Polyline::new(&[[0.0; 3], [1.0, 0.0, 0.0]]).unwrap();
        let opts = Options { v_start: 150.0, ..Options::default() };
        assert!(lookahead(&poly, &lim, &opts).is_err());
        let opts = Options { v_start: 250.0, ..Options::default() };
        assert!(lookahead(&poly, &lim, &opts).is_err());
    }
}
