//! cobotraj-core: trajectory planning for collaborative robots after the seed paper
//! ("Trajectory Planning of High Precision Collaborative Robots"), stage by stage. Pure Rust;
//! the Python binding lives in `cobotraj-py`. Units everywhere: mm, rad, s.
//!
//! # The route `plan()` takes
//!
//! ```text
//!  points ─► validate ─► subdivide ─► smooth ─► kinematics ─► timing ─► bspline ─► certify ─┐
//!            request     planned      within    IK of every   stage 4:   stage 5:  stage 6:   │
//!            scan        polyline     half the  planned point caps, the  quintic   exact      │
//!                        (linear      tolerance (stage 3)     passes,    fit per   joints,    │
//!                        points)      (pinned                 Eq. 15     joint     sampled    │
//!                                     corners)                  ▲                  tool       │
//!                                                               └── repair: stretch time ◄────┘
//!         ─► repair: global time scale s ─► trajectory (certificate, report)
//! ```
//!
//! | step | module | what |
//! |---|---|---|
//! | request scan | [`validate`] | every problem of the request before any maths |
//! | subdivision | [`subdivide`] | the planned polyline: distinct points plus graded linear points |
//! | orientations | [`orientation`] | a pose path's quaternions or matrices checked, signs made continuous, slerped onto the planned points |
//! | smoothing | [`smooth`] | the planned points moved by at most half the path tolerance, sharp corners kept: the polyline the fit follows (the certificate's corridor stays the unsmoothed one) |
//! | stage 3 | [`kinematics`] | robot model, FK, Jacobians, IK along the path |
//! | stage 4 | [`timing`], [`jerk_filter`] | caps on v², the two passes, Tab. 2 per segment, Eq. 15 with the Cartesian time; for `jerk_limited` the moving-average filter that makes the S-curve |
//! | stage 5 | [`bspline`] | quintic B-spline through `(t_i, q_i)`, one banded solve for all joints |
//! | stage 6 | [`certify`], [`repair`] | every limit (and the path and orientation tolerances) checked per span; local refits, then one global scale |
//! | result | [`trajectory`] | the certified spline, its evaluation, the report |
//! | orchestrator | [`planner`], [`batch`] | `plan()` runs the steps above; `plan_batch` many paths on rayon |
//!
//! The paper's stand-alone Cartesian stage is [`lookahead`] (stage 1, Eqs. 1-10), [`profile`]
//! (stage 2, Eq. 11 and Tabs. 1-2) and [`cartesian`] (the two joined, the tool's motion along
//! the polyline): Python's `ct.lookahead` and `ct.cartesian_plan`. `plan()` does not run it: the
//! timing redoes the Cartesian look-ahead with the caps the fit needs, on the same passes
//! ([`lookahead::passes_v2`]) and the same Tab. 2 durations ([`profile::segment_time`]).
//!
//! # The module graph
//!
//! Acyclic: each module imports only modules of the layers below its own. From the top:
//!
//! ```text
//!  batch       ─► planner, options, trajectory, kinematics, path, error, tolerances
//!  planner     ─► validate, repair, subdivide, smooth, timing, options, trajectory, certify,
//!                 orientation, kinematics, lookahead, path, error, tolerances
//!  repair      ─► timing, certify, bspline, trajectory, kinematics, lookahead, checks, error,
//!                 tolerances
//!  validate    ─► subdivide, options, profile, orientation, kinematics, path, checks, error,
//!                 tolerances
//!  subdivide   ─► options, path, error, tolerances
//!  smooth      ─► bspline, path, error, tolerances
//!  options     ─► certify, kinematics, profile, tolerances
//!  trajectory  ─► certify, bspline, kinematics, path, checks, error
//!  timing      ─► jerk_filter, lookahead, profile, bspline, kinematics, path, error, tolerances
//!  jerk_filter ─► profile, error
//!  cartesian   ─► lookahead, profile, path, error, tolerances
//!  certify     ─► bspline, kinematics, path, checks, error, tolerances
//!  kinematics  ─► path, checks, error, tolerances
//!  lookahead   ─► path, checks, error, tolerances
//!  profile     ─► checks, error, tolerances
//!  path        ─► checks, error, tolerances
//!  orientation ─► error, tolerances
//!  bspline     ─► error
//!  checks      ─► error, tolerances
//!  error, tolerances: leaves
//! ```

pub mod batch;
pub mod bspline;
pub mod cartesian;
pub mod certify;
pub mod checks;
pub mod error;
pub mod jerk_filter;
pub mod kinematics;
pub mod lookahead;
pub mod options;
pub mod orientation;
pub mod path;
pub mod planner;
pub mod profile;
pub mod repair;
pub mod smooth;
pub mod subdivide;
pub mod timing;
pub mod tolerances;
pub mod trajectory;
pub mod validate;

pub use error::{PlanError, Result};
