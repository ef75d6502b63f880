//! Stage 3: kinematics (paper §4, Tab. 3). Any serial chain of revolute joints from a D-H
//! table or a URDF, and the paper's 4-DOF arm in closed form.
//!
//! ```text
//!  base ─► link 0 ─► link 1 ─► ... ─► link p-1 ─► tool        (p ≤ MAX_DOF = 8 joints)
//!          (d, a, alpha, offset) per row, standard or modified (Craig) D-H
//! ```
//! | file | what |
//! |---|---|
//! | `robot.rs` | the model: D-H rows, joint limits, tool and base, their checks; the paper arm's constructor |
//! | `urdf.rs` | a URDF's chain between two links (parsed by `urdf-rs`) as joint frames |
//! | `chain.rs` | the forward pass: link transforms (D-H, or joint frames), joint axes, Jacobian columns, `Jdot·qdot` |
//! | `forward.rs` | FK, Jacobian, tool velocities and accelerations, `J^+ v` |
//! | `jet.rs` | the tool point's exact time derivatives up to snap, and the reach bound of its partial derivatives |
//! | `inverse.rs` | IK along a path (seeded point to point), the reach test, the errors naming the index |
//! | `paper_arm.rs` | the paper arm's closed form (pen pitch held, both elbows, branch continuity) |
//! | `ur.rs` | the UR family's closed form (three parallel axes, the last two meeting: 8 solutions) |
//! | `dls.rs` | numerical IK of any chain: damped least squares with the ranges projected, null-space motion towards the seed |
//!
//! - Forward kinematics ([`Robot::fk_position`], [`Robot::fk_pose`], batched
//!   [`Robot::fk_positions`], [`Robot::fk_poses`]), the geometric Jacobian (rows: linear
//!   velocity mm/rad, then angular velocity rad/rad, both in the base's world frame) and
//!   `Jdot·qdot`, so that the tool's acceleration is `a = J qdd + Jdot qd`.
//! - Inverse kinematics of a path ([`Robot::ik_path`]): the closed form of the paper's arm
//!   ([`PaperArm`], pen pitch fixed) when the robot is that arm, else damped least squares, each
//!   point seeded with the previous point's solution so that the path stays on one branch; on
//!   a chain of 6 or more joints as a pose, with the tool's orientation at point 0 held. A
//!   point out of reach is [`PlanError::UnreachablePoint`](crate::PlanError), one reachable only
//!   outside the joint ranges `JointRange`, one near a singularity (condition number of the
//!   position Jacobian above [`SINGULAR_COND`](crate::tolerances::SINGULAR_COND))
//!   `Singularity`; all name the point's index.
//! - Joint velocities from tool velocities, `qd = J^+ v` on the position rows (for the paper
//!   arm on the pitch-constrained Jacobian, so that the pen stays down), and tool velocities and
//!   accelerations from joint states.
//!
//! Batched joint data are flat row-major slices of `N * p` values (numpy's `(N, p)` layout);
//! joints and points are numbered from 0 in every message.

mod chain;
mod dls;
mod forward;
mod inverse;
mod jet;
mod paper_arm;
mod robot;
mod ur;
mod urdf;
#[cfg(test)]
mod tests;

pub use jet::{angular_bound, angular_jet, bell, PointJet, JET_LEN};
pub use inverse::{IkMethod, IkOptions, IkSolution, IK_MAX_ITERATIONS};
pub use paper_arm::{PaperArm, PAPER_A2_MM, PAPER_A3_MM, PAPER_A4_MM, PAPER_D1_MM, PAPER_PEN_MM};
pub use ur::UrArm;
pub use urdf::UrdfChain;
pub use robot::{check_dh_table, check_transform, isometry_from_matrix, quaternion_of, Convention, DhLink, JointLimits, Robot, MAX_DOF};
