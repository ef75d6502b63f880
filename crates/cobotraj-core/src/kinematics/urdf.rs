//! Robots from URDF: the serial chain between two links of a URDF's tree, read by the `urdf-rs`
//! parser, as joint frames (no D-H table: a URDF's joint axes are lines in any position, and a
//! calibrated one's nearly parallel axes would put a D-H table's feet metres away).
//!
//! ```text
//!  base_link ─ fixed ─► ... ─ revolute j0 ─► ... ─ fixed ─► ... ─ continuous j1 ─► ... ─► tip_link
//!            (folded into joint 0's frame)   (folded into after[0])                  (into after[p-1])
//! ```
//! A URDF joint moves its child by `origin · Rot(axis, q)`. With `Ra` a rotation taking z to
//! the axis, `Rot(axis, q) = Ra RotZ(q) Raᵀ`, so joint i's frame is
//! `(fixed joints before it) · origin · Ra`, it turns about its own z, and `Raᵀ · (fixed joints
//! after it) · origin_(i+1) · Ra_(i+1)` leads to the next: the chain's `after[i]`.
//! Lengths are converted from the URDF's metres to mm. Revolute joints bring their range and
//! velocity limit, continuous joints no range (± [`MAX_ANGLE_RAD`]); acceleration and jerk
//! limits are not in URDF and come from the caller.

use std::collections::{HashMap, HashSet};

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use urdf_rs::JointType;

use super::{JointLimits, Robot};
use crate::error::{PlanError, Result};
use crate::tolerances::MAX_ANGLE_RAD;

/// Metres (URDF) to mm.
const MM_PER_M: f64 = 1000.0;

/// The chain between two links of a URDF, before the limits a URDF does not carry.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfChain {
    /// The `<robot name=...>`.
    pub robot_name: String,
    pub base_link: String,
    pub tip_link: String,
    /// The revolute and continuous joints from base to tip.
    pub joint_names: Vec<String>,
    /// The URDF's range per joint (rad); ± [`MAX_ANGLE_RAD`] for a continuous joint.
    pub range_lo: Vec<f64>,
    pub range_hi: Vec<f64>,
    pub continuous: Vec<bool>,
    /// The URDF's velocity limit per joint (rad/s), `None` where it gives none (> 0, finite).
    pub v_max: Vec<Option<f64>>,
    first: Isometry3<f64>,
    after: Vec<Isometry3<f64>>,
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = *p.xyz;
    let [r, pi, ya] = *p.rpy;
    // URDF's rpy: fixed axes x, y, z, i.e. Rz(yaw) Ry(pitch) Rx(roll), as nalgebra's.
    Isometry3::from_parts(Translation3::new(x * MM_PER_M, y * MM_PER_M, z * MM_PER_M), UnitQuaternion::from_euler_angles(r, pi, ya))
}

/// A rotation taking z to `axis` (unit).
fn z_to(axis: &Unit<Vector3<f64>>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), axis).unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
}

fn list(names: &[&str]) -> String {
    names.iter().map(|n| format!("'{n}'")).collect::<Vec<_>>().join(", ")
}

impl UrdfChain {
    /// The chain from `base_link` (default: the tree's root) to `tip_link` (default: the leaf
    /// with the most revolute joints above it, if only one has that many) of the URDF `xml`.
    /// Errors ([`PlanError::InvalidInput`]) name what is wrong: malformed XML, an unknown link,
    /// a tip not below the base, a prismatic, planar, floating or spherical joint in the chain
    /// (by name), an axis that is zero or not finite, a revolute joint's empty range, no
    /// revolute joint, more than [`super::MAX_DOF`].
    pub fn parse(xml: &str, base_link: Option<&str>, tip_link: Option<&str>) -> Result<UrdfChain> {
        let urdf = urdf_rs::read_from_string(xml).map_err(|e| PlanError::invalid(format!("the URDF is malformed: {e}")))?;
        let links: Vec<&str> = urdf.links.iter().map(|l| l.name.as_str()).collect();
        let known: HashSet<&str> = links.iter().copied().collect();
        let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        for j in &urdf.joints {
            for end in [&j.parent.link, &j.child.link] {
                if !known.contains(end.as_str()) {
                    return Err(PlanError::invalid(format!("URDF joint '{}' names link '{end}', which the URDF does not have", j.name)));
                }
            }
            if let Some(other) = parent_joint.insert(j.child.link.as_str(), j) {
                return Err(PlanError::invalid(format!("URDF link '{}' is the child of two joints, '{}' and '{}'", j.child.link, other.name, j.name)));
            }
        }
        let check = |what: &str, name: &str| match known.contains(name) {
            true => Ok(()),
            false => Err(PlanError::invalid(format!("{what} '{name}' is not a link of the URDF (its links: {})", list(&links)))),
        };
        let base = match base_link {
            Some(b) => {
                check("base_link", b)?;
                b
            }
            None => {
                let roots: Vec<&str> = links.iter().copied().filter(|l| !parent_joint.contains_key(l)).collect();
                match roots[..] {
                    [r] => r,
                    _ => return Err(PlanError::invalid(format!("the URDF's links have {} roots ({}): give base_link", roots.len(), list(&roots)))),
                }
            }
        };
        // The joints from `link` up to `base` (tip first), or None if `link` is not below it.
        let path_up = |link: &str| -> Option<Vec<&urdf_rs::Joint>> {
            let (mut at, mut out) = (link, Vec::new());
            while at != base {
                let j = *parent_joint.get(at)?;
                if out.len() > urdf.joints.len() {
                    return None; // a cycle
                }
                out.push(j);
                at = j.parent.link.as_str();
            }
            Some(out)
        };
        let movable = |j: &urdf_rs::Joint| matches!(j.joint_type, JointType::Revolute | JointType::Continuous);
        let tip = match tip_link {
            Some(t) => {
                check("tip_link", t)?;
                t
            }
            None => {
                let parents: HashSet<&str> = urdf.joints.iter().map(|j| j.parent.link.as_str()).collect();
                let leaves: Vec<(&str, usize)> = links
                    .iter()
                    .copied()
                    .filter(|l| !parents.contains(l))
                    .filter_map(|l| path_up(l).map(|p| (l, p.iter().filter(|j| movable(j)).count())))
                    .collect();
                let most = leaves.iter().map(|l| l.1).max().unwrap_or(0);
                let deepest: Vec<&str> = leaves.iter().filter(|l| l.1 == most).map(|l| l.0).collect();
                match deepest[..] {
                    [t] => t,
                    _ => return Err(PlanError::invalid(format!("the URDF has {} leaves below '{base}' with {most} revolute joints above them ({}): give tip_link", deepest.len(), list(&deepest)))),
                }
            }
        };
        let mut path = path_up(tip).ok_or_else(|| PlanError::invalid(format!("tip_link '{tip}' is not below base_link '{base}' in the URDF's tree")))?;
        path.reverse();

        let mut out = UrdfChain {
            robot_name: urdf.name.clone(),
            base_link: base.to_string(),
            tip_link: tip.to_string(),
            joint_names: Vec::new(),
            range_lo: Vec::new(),
            range_hi: Vec::new(),
            continuous: Vec::new(),
            v_max: Vec::new(),
            first: Isometry3::identity(),
            after: Vec::new(),
        };
        // The fixed transform since the last revolute joint's frame (or since the base).
        let mut pending = Isometry3::identity();
        for j in path {
            let origin = pose(&j.origin);
            if !origin.translation.vector.iter().chain(origin.rotation.coords.iter()).all(|v| v.is_finite()) {
                return Err(PlanError::invalid(format!("URDF joint '{}': its origin is not finite", j.name)));
            }
            match j.joint_type {
                JointType::Fixed => pending *= origin,
                JointType::Revolute | JointType::Continuous => {
                    let axis = Vector3::from(*j.axis.xyz);
                    if !(axis.iter().all(|v| v.is_finite()) && axis.norm() > 0.0) {
                        return Err(PlanError::invalid(format!("URDF joint '{}': its axis ({}, {}, {}) is not a direction", j.name, axis.x, axis.y, axis.z)));
                    }
                    let ra = z_to(&Unit::new_normalize(axis));
                    let frame = pending * origin * ra;
                    match out.joint_names.is_empty() {
                        true => out.first = frame,
                        false => out.after.push(frame),
                    }
                    pending = Isometry3::from_parts(Translation3::identity(), ra.inverse());
                    let continuous = j.joint_type == JointType::Continuous || (j.limit.lower == f64::NEG_INFINITY && j.limit.upper == f64::INFINITY);
                    let (lo, hi) = if continuous { (-MAX_ANGLE_RAD, MAX_ANGLE_RAD) } else { (j.limit.lower, j.limit.upper) };
                    if !continuous && !(lo.is_finite() && hi.is_finite() && lo < hi) {
                        return Err(PlanError::invalid_at(out.joint_names.len(), format!("URDF joint '{}': its range [{lo}, {hi}] rad is empty or not finite (<limit lower=... upper=...>)", j.name)));
                    }
                    let v = j.limit.velocity;
                    out.joint_names.push(j.name.clone());
                    out.range_lo.push(lo);
                    out.range_hi.push(hi);
                    out.continuous.push(continuous);
                    out.v_max.push((v.is_finite() && v > 0.0).then_some(v));
                }
                ref other => {
                    let kind = format!("{other:?}").to_lowercase();
                    return Err(PlanError::invalid(format!("URDF joint '{}' between '{}' and '{}' is {kind}: cobotraj plans chains of revolute and continuous joints only", j.name, j.parent.link, j.child.link)));
                }
            }
        }
        if out.joint_names.is_empty() {
            return Err(PlanError::invalid(format!("the URDF has no revolute or continuous joint between '{base}' and '{tip}'")));
        }
        out.after.push(pending);
        Ok(out)
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// The robot: this chain with `limits` (one value per joint, in chain order) and the tool's
    /// pose `tool` in the tip link's frame (mm). Errors name the joint by its URDF name too.
    pub fn robot(&self, limits: JointLimits, tool: Isometry3<f64>) -> Result<Robot> {
        Robot::from_axes(self.first, &self.after, limits, tool, self.joint_names.clone()).map_err(|e| match e {
            PlanError::InvalidInput { message, index: Some(j) } if j < self.dof() => {
                PlanError::InvalidInput { message: format!("{message} (URDF joint '{}')", self.joint_names[j]), index: Some(j) }
            }
            other => other,
        })
    }
}
