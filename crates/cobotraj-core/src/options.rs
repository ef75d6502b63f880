//! What `plan` takes besides the points and the robot: the tool's limits, the joints' jerk
//! limits, the subdivision step, the path tolerance, the profile, the IK's options and the repair's budget. Plain fields
//! (`Option` where absent); [`crate::validate`] checks them before any maths.

use crate::certify::Limits;
use crate::kinematics::{IkOptions, Robot};
use crate::profile::ProfileKind;
use crate::tolerances::{DEFAULT_ORIENTATION_TOLERANCE_RAD, DEFAULT_TOLERANCE_MM, MAX_REPAIR_ROUNDS};

/// Everything `plan` takes besides the points and the robot. Units mm, rad, s.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOptions {
    /// Tool speed limit, mm/s.
    pub v_max: f64,
    /// Tool acceleration (norm) limit, mm/s².
    pub a_max: f64,
    /// Tool jerk (norm) limit, mm/s³ (certified; met by the repair and the global scale).
    pub j_max: Option<f64>,
    /// Joint jerk limits, rad/s³; `None` = the robot's own (if any).
    pub joint_j_max: Option<Vec<f64>>,
    /// Subdivide segments longer than this (mm) into linear points before planning.
    pub l_step: Option<f64>,
    /// Path tolerance (mm): the certified largest distance of the tool from the polyline.
    pub tolerance: f64,
    /// The shape of the speed changes (`JerkLimited` needs `j_max`).
    pub profile: ProfileKind,
    pub ik: IkOptions,
    /// Refits of the local repair before the global time scale.
    pub max_repair_rounds: usize,
    /// The robot's joints at the start (rad; `None`: zeros clamped into the ranges). Point 0's
    /// IK starts from them, so the plan keeps their branch, and starts at them when they put
    /// the tool on point 0; point 0 farther than `tolerance` from where they put it is refused.
    pub q_start: Option<Vec<f64>>,
    /// Tool angular speed limit (norm), rad/s; `None`: not limited.
    pub w_max: Option<f64>,
    /// Tool angular acceleration limit (norm), rad/s²; `None`: not limited.
    pub alpha_max: Option<f64>,
    /// Orientation tolerance (rad): the certified largest angle between the tool's orientation
    /// and the path's (a pose path's, or the one held on a 6- or 7-joint arm).
    pub orientation_tolerance: f64,
}

impl PlanOptions {
    /// The tool's speed (mm/s) and acceleration (mm/s²) limits, everything else by default.
    pub fn new(v_max: f64, a_max: f64) -> Self {
        PlanOptions {
            v_max,
            a_max,
            j_max: None,
            joint_j_max: None,
            l_step: None,
            tolerance: DEFAULT_TOLERANCE_MM,
            profile: ProfileKind::Paper,
            ik: IkOptions::default(),
            max_repair_rounds: MAX_REPAIR_ROUNDS,
            q_start: None,
            w_max: None,
            alpha_max: None,
            orientation_tolerance: DEFAULT_ORIENTATION_TOLERANCE_RAD,
        }
    }

    /// The limits a plan on `robot` is certified against: the robot's joint limits (with
    /// `joint_j_max` as their jerk limits, if given) and these tool limits.
    pub fn limits(&self, robot: &Robot) -> Limits {
        Limits::new(robot, self.joint_j_max.as_deref(), self.v_max, self.a_max, self.j_max).with_angular(self.w_max, self.alpha_max)
    }
}
