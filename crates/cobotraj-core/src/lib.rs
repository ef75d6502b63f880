//! cobotraj-core: trajectory planning for collaborative robots after the seed paper
//! ("Trajectory Planning of High Precision Collaborative Robots"), stage by stage.
//!
//! ```text
//! path ─► lookahead ─► profile ─► kinematics ─► timing ─► bspline ─► certify ─► trajectory
//! ```
//! Units everywhere: mm, rad, s. Pure Rust; the Python binding lives in `cobotraj-py`.

pub mod batch;
pub mod bspline;
pub mod cartesian;
pub mod certify;
pub mod error;
pub mod kinematics;
pub mod lookahead;
pub mod path;
pub mod planner;
pub mod profile;
pub mod timing;
pub mod tolerances;
pub mod trajectory;
pub mod validate;

pub use error::{PlanError, Result};
