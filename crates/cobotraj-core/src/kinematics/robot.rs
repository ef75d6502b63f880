//! The robot model: a serial chain of revolute joints from its D-H table (standard or modified),
//! its tool and base transforms and joint limits, each checked when the robot is built, so that
//! a [`Robot`] value is always valid; and the paper's 4-DOF arm (Tab. 3, Tab. 5) with its closed
//! form.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion};

use super::chain::{Chain, Frame, LinkConst, Links};
use super::ur::UrArm;
use super::paper_arm::{PaperArm, PAPER_A2_MM, PAPER_A3_MM, PAPER_A4_MM, PAPER_D1_MM};
use crate::checks::{check_non_negative, Found};
use crate::error::{PlanError, Result};
use crate::tolerances::{LIMIT_RANGE, MAX_ANGLE_RAD, MAX_COORD_MM, ROTATION_TOL};

/// Most joints a chain may have: the hot loops keep their Jacobians in `6 × MAX_DOF` stack
/// matrices.
pub const MAX_DOF: usize = 8;

/// Which D-H convention a table is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Convention {
    /// Standard (distal) D-H: `A_i = RotZ(theta_i) TransZ(d_i) TransX(a_i) RotX(alpha_i)`.
    #[default]
    Standard,
    /// Modified (proximal, Craig) D-H: `A_i = RotX(alpha_(i-1)) TransX(a_(i-1)) RotZ(theta_i)
    /// TransZ(d_i)`; row i holds `a_(i-1)`, `alpha_(i-1)`, `d_i` and joint i's offset.
    Modified,
}

/// One row of a D-H table (revolute joint): `theta = q + offset_rad`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhLink {
    pub d_mm: f64,
    pub a_mm: f64,
    pub alpha_rad: f64,
    pub offset_rad: f64,
}

impl DhLink {
    pub fn new(d_mm: f64, a_mm: f64, alpha_rad: f64, offset_rad: f64) -> Self {
        DhLink {
            d_mm,
            a_mm,
            alpha_rad,
            offset_rad,
        }
    }
}

/// Per-joint limits: range (rad), velocity (rad/s), acceleration (rad/s²) and optional jerk
/// (rad/s³; `None` = no jerk limit). Plain fields; [`JointLimits::validate`] checks them.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    pub range_lo: Vec<f64>,
    pub range_hi: Vec<f64>,
    pub v_max: Vec<f64>,
    pub a_max: Vec<f64>,
    pub j_max: Option<Vec<f64>>,
}

impl JointLimits {
    /// The limits of a `dof`-joint chain: one value per joint everywhere; finite ranges with
    /// `lo < hi`; velocity, acceleration and jerk limits finite and > 0. Errors name the joint.
    /// (The certification takes any such limits; a robot's must also pass
    /// [`JointLimits::check_envelope`].)
    pub fn validate(&self, dof: usize) -> Result<()> {
        let fields = self.fields();
        for (name, v, _) in &fields {
            if v.len() != dof {
                return Err(PlanError::invalid(format!("{name} has {} values, the chain has {dof} joints", v.len())));
            }
        }
        for j in 0..dof {
            let (lo, hi) = (self.range_lo[j], self.range_hi[j]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(PlanError::invalid_at(j, format!("joint {j}: the range must be finite with range_lo < range_hi, got [{lo}, {hi}] rad")));
            }
            for (name, v, unit) in &fields[2..] {
                if !(v[j].is_finite() && v[j] > 0.0) {
                    return Err(PlanError::invalid_at(j, format!("{name}[{j}] (joint {j}) must be a finite number > 0 ({unit}), got {}", v[j])));
                }
            }
        }
        Ok(())
    }

    /// A robot's joint limits (already through [`JointLimits::validate`]) against the envelope:
    /// range bounds within [`MAX_ANGLE_RAD`], velocity, acceleration and jerk limits inside
    /// [`LIMIT_RANGE`].
    pub fn check_envelope(&self) -> Result<()> {
        let fields = self.fields();
        let mut found = Found::first();
        for j in 0..self.range_lo.len() {
            let (lo, hi) = (self.range_lo[j], self.range_hi[j]);
            if lo.abs().max(hi.abs()) > MAX_ANGLE_RAD {
                return Err(PlanError::invalid_at(j, format!("joint {j}: the range [{lo}, {hi}] rad is outside the numeric envelope (|angle| <= {MAX_ANGLE_RAD:e} rad)")));
            }
            for (name, v, unit) in &fields[2..] {
                found.limit(Some(j), &format!("{name}[{j}] (joint {j})"), v[j], unit, &LIMIT_RANGE);
            }
        }
        found.into_result()
    }

    /// These limits with the jerk limits `j_max` instead of their own, if given (rad/s³).
    pub fn with_jerk(&self, j_max: Option<&[f64]>) -> JointLimits {
        let mut out = self.clone();
        if let Some(j) = j_max {
            out.j_max = Some(j.to_vec());
        }
        out
    }

    /// The per-joint vectors with their names and units (ranges first).
    fn fields(&self) -> Vec<(&'static str, &Vec<f64>, &'static str)> {
        let mut fields = vec![("range_lo", &self.range_lo, "rad"), ("range_hi", &self.range_hi, "rad"), ("v_max", &self.v_max, "rad/s"), ("a_max", &self.a_max, "rad/s²")];
        if let Some(j) = &self.j_max {
            fields.push(("j_max", j, "rad/s³"));
        }
        fields
    }
}

/// A serial chain of revolute joints with its limits; the paper's arm also carries its closed
/// form. Build with [`Robot::from_dh`], [`Robot::paper_arm`] or [`UrdfChain::robot`](super::UrdfChain::robot);
/// immutable afterwards.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// The D-H table, `None` for a robot from a URDF.
    links: Option<Vec<DhLink>>,
    base: Isometry3<f64>,
    tool: Isometry3<f64>,
    pub(super) limits: JointLimits,
    pub(super) closed_form: Option<PaperArm>,
    /// The UR family's closed form, for a chain built like a UR ([`UrArm::detect`]).
    pub(super) ur: Option<UrArm>,
    pub(super) chain: Chain,
    l_char: f64,
    joint_names: Vec<String>,
}

impl Robot {
    /// A chain from its D-H table (one [`DhLink`] per joint, 1 to [`MAX_DOF`] joints), the pose
    /// of its base in the world and of its tool in the last link's frame, and its joint limits.
    pub fn from_dh(
        links: &[DhLink],
        convention: Convention,
        limits: JointLimits,
        base: Isometry3<f64>,
        tool: Isometry3<f64>,
    ) -> Result<Robot> {
        check_dh_table(links, MAX_DOF)?;
        check_transform("base", &base)?;
        check_transform("tool", &tool)?;
        limits.validate(links.len())?;
        limits.check_envelope()?;
        let l_char = links
            .iter()
            .map(|l| l.a_mm.abs() + l.d_mm.abs())
            .sum::<f64>()
            + tool.translation.vector.norm();
        let chain = Chain {
            links: Links::Dh(convention, links.iter().map(LinkConst::new).collect()),
            base: Frame::from_isometry(&base),
            tool: Frame::from_isometry(&tool),
        };
        Ok(Robot {
            links: Some(links.to_vec()),
            base,
            tool,
            limits,
            closed_form: None,
            ur: UrArm::detect(&chain),
            chain,
            l_char: l_char.max(1.0),
            joint_names: (0..links.len()).map(|j| format!("joint_{j}")).collect(),
        })
    }

    /// A chain given by its joint frames (a URDF's, through [`super::UrdfChain`]): joint i
    /// turns about the z axis of its frame, `after[i]` leads from it, turned, to the next
    /// joint's frame; `first` is joint 0's frame in the world, `tool` the tool's pose in the
    /// last frame `after` leads to. Checked like [`Robot::from_dh`].
    pub(super) fn from_axes(first: Isometry3<f64>, after: &[Isometry3<f64>], limits: JointLimits, tool: Isometry3<f64>, names: Vec<String>) -> Result<Robot> {
        if after.is_empty() || after.len() > MAX_DOF {
            return Err(PlanError::invalid(format!("a chain has 1 to {MAX_DOF} revolute joints, this one has {}", after.len())));
        }
        check_transform("base", &first)?;
        check_transform("tool", &tool)?;
        for (i, f) in after.iter().enumerate() {
            check_transform(&format!("joint {i}'s link"), f)?;
        }
        limits.validate(after.len())?;
        limits.check_envelope()?;
        let l_char = after.iter().map(|f| f.translation.vector.norm()).sum::<f64>() + tool.translation.vector.norm();
        let chain = Chain {
            links: Links::Axes(after.iter().map(Frame::from_isometry).collect()),
            base: Frame::from_isometry(&first),
            tool: Frame::from_isometry(&tool),
        };
        Robot {
            links: None,
            base: Isometry3::identity(),
            tool,
            limits,
            closed_form: None,
            ur: UrArm::detect(&chain),
            chain,
            l_char: l_char.max(1.0),
            joint_names: Vec::new(),
        }
        .with_joint_names(names)
    }

    /// This robot with its joints named `names` (one per joint, distinct, not empty): the names
    /// a controller's message carries. [`Robot::from_dh`] names them `joint_0`, `joint_1`, ...
    pub fn with_joint_names(mut self, names: Vec<String>) -> Result<Robot> {
        if names.len() != self.dof() {
            return Err(PlanError::invalid(format!("joint_names has {} names, the robot has {} joints", names.len(), self.dof())));
        }
        for (j, name) in names.iter().enumerate() {
            if name.trim().is_empty() {
                return Err(PlanError::invalid_at(j, format!("joint_names[{j}] is empty")));
            }
            if let Some(k) = names[..j].iter().position(|other| other == name) {
                return Err(PlanError::invalid_at(j, format!("joint_names[{j}] = {name:?} is also joint_names[{k}]")));
            }
        }
        self.joint_names = names;
        Ok(self)
    }

    /// The joints' names, in chain order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// The paper's arm (Tab. 3) with a pen of `tool_length_mm` along frame 4's x axis, pen
    /// straight down (`q2 + q3 + q4 = 0`), and the joint limits of Tab. 5.
    pub fn paper_arm(tool_length_mm: f64) -> Result<Robot> {
        Robot::paper_arm_with_pitch(tool_length_mm, 0.0)
    }

    /// [`Robot::paper_arm`] with the tool pitch `q2 + q3 + q4 = pitch_rad` held instead of 0.
    pub fn paper_arm_with_pitch(tool_length_mm: f64, pitch_rad: f64) -> Result<Robot> {
        check_non_negative("tool_length_mm", tool_length_mm)?;
        if !pitch_rad.is_finite() {
            return Err(PlanError::invalid(format!(
                "pitch_rad must be finite, got {pitch_rad}"
            )));
        }
        // Tab. 3 (standard D-H): the theta column's offsets are 0, +pi/2, -pi/2, -pi/2.
        let links = [
            DhLink::new(PAPER_D1_MM, 0.0, FRAC_PI_2, 0.0),
            DhLink::new(0.0, PAPER_A2_MM, 0.0, FRAC_PI_2),
            DhLink::new(0.0, PAPER_A3_MM, 0.0, -FRAC_PI_2),
            DhLink::new(0.0, PAPER_A4_MM, 0.0, -FRAC_PI_2),
        ];
        // Tab. 5.
        let limits = JointLimits {
            range_lo: vec![-0.75 * PI, -0.75 * PI, -0.25 * PI, -0.25 * PI],
            range_hi: vec![0.75 * PI, 0.75 * PI, 1.25 * PI, 1.25 * PI],
            v_max: vec![2.0, 2.5, 3.0, 3.0],
            a_max: vec![1.0, 1.2, 1.5, 1.8],
            j_max: None,
        };
        let tool = Isometry3::translation(tool_length_mm, 0.0, 0.0);
        let mut robot = Robot::from_dh(
            &links,
            Convention::Standard,
            limits,
            Isometry3::identity(),
            tool,
        )?;
        robot.closed_form = Some(PaperArm::new(tool_length_mm, pitch_rad));
        Ok(robot)
    }

    /// Number of joints `p`.
    pub fn dof(&self) -> usize {
        self.chain.len()
    }

    /// The D-H table and its convention; `None` for a robot from a URDF.
    pub fn dh(&self) -> Option<(&[DhLink], Convention)> {
        match (&self.links, &self.chain.links) {
            (Some(links), Links::Dh(convention, _)) => Some((links, *convention)),
            _ => None,
        }
    }

    /// Pose of the chain's base in the world (identity for a robot from a URDF, whose base
    /// link is the world).
    pub fn base(&self) -> &Isometry3<f64> {
        &self.base
    }

    /// Pose of the tool in the last link's frame.
    pub fn tool(&self) -> &Isometry3<f64> {
        &self.tool
    }

    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// The closed-form solver, for the paper's arm.
    pub fn closed_form(&self) -> Option<&PaperArm> {
        self.closed_form.as_ref()
    }

    /// The UR family's closed form, if this chain is built like a UR (six joints, axes 1-3
    /// parallel, the last two meeting), whatever its D-H convention or URDF.
    pub fn ur_closed_form(&self) -> Option<&UrArm> {
        self.ur.as_ref()
    }

    /// Scale of the chain (mm): the sum of its `|a|`, `|d|` and the tool offset, at least 1.
    /// Converts orientation errors to mm in full-pose IK and scales the DLS damping.
    pub fn characteristic_length_mm(&self) -> f64 {
        self.l_char
    }



    pub(super) fn check_config(&self, name: &str, q: &[f64]) -> Result<()> {
        if q.len() != self.dof() {
            return Err(PlanError::invalid(format!(
                "{name} has {} values, the robot has {} joints",
                q.len(),
                self.dof()
            )));
        }
        match q.iter().position(|v| !v.is_finite()) {
            Some(j) => Err(PlanError::invalid(format!(
                "{name}[{j}] = {} is not finite",
                q[j]
            ))),
            None => Ok(()),
        }
    }

    /// Check a flat `N × p` array; returns `N`.
    pub(super) fn check_states(&self, name: &str, q: &[f64]) -> Result<usize> {
        let n = self.dof();
        if q.len() % n != 0 {
            return Err(PlanError::invalid(format!(
                "{name} has {} values, not a multiple of the {n} joints",
                q.len()
            )));
        }
        match q.iter().position(|v| !v.is_finite()) {
            Some(k) => Err(PlanError::invalid_at(
                k / n,
                format!("{name}[{}][{}] = {} is not finite", k / n, k % n, q[k]),
            )),
            None => Ok(q.len() / n),
        }
    }

    pub(super) fn check_same_states(&self, name: &str, x: &[f64], n_states: usize) -> Result<()> {
        if self.check_states(name, x)? != n_states {
            return Err(PlanError::invalid(format!(
                "{name} has {} rows, q has {n_states}",
                x.len() / self.dof()
            )));
        }
        Ok(())
    }
}

/// A D-H table: 1 to `max_dof` rows, every entry finite, lengths within [`MAX_COORD_MM`],
/// angles within [`MAX_ANGLE_RAD`]; errors name the row.
pub fn check_dh_table(links: &[DhLink], max_dof: usize) -> Result<()> {
    if links.is_empty() || links.len() > max_dof {
        return Err(PlanError::invalid(format!(
            "a chain has 1 to {max_dof} joints, the D-H table has {} rows",
            links.len()
        )));
    }
    for (i, l) in links.iter().enumerate() {
        let entries = [("d", l.d_mm, MAX_COORD_MM, "mm"), ("a", l.a_mm, MAX_COORD_MM, "mm"), ("alpha", l.alpha_rad, MAX_ANGLE_RAD, "rad"), ("offset", l.offset_rad, MAX_ANGLE_RAD, "rad")];
        for (name, v, max, unit) in entries {
            if !v.is_finite() {
                return Err(PlanError::invalid_at(i, format!("D-H row {i}: {name} = {v} is not finite")));
            }
            if v.abs() > max {
                return Err(PlanError::invalid_at(i, format!("D-H row {i}: |{name}| = {:e} {unit} is outside the numeric envelope (at most {max:e} {unit})", v.abs())));
            }
        }
    }
    Ok(())
}

/// A base or tool transform: finite, translation within [`MAX_COORD_MM`].
pub fn check_transform(name: &str, iso: &Isometry3<f64>) -> Result<()> {
    let t = &iso.translation.vector;
    if !t.iter().chain(iso.rotation.coords.iter()).all(|v| v.is_finite()) {
        return Err(PlanError::invalid(format!("the {name} transform has a non-finite entry")));
    }
    if t.iter().any(|v| v.abs() > MAX_COORD_MM) {
        return Err(PlanError::invalid(format!(
            "the {name} transform's translation ({}, {}, {}) mm is outside the numeric envelope (|coordinate| <= {MAX_COORD_MM:e} mm)",
            t[0], t[1], t[2]
        )));
    }
    Ok(())
}

/// The unit quaternion of a rotation matrix, in closed form (Shepperd's method). Not
/// `UnitQuaternion::from_matrix`: its iteration starts from the identity and can stop there for
/// a half turn (a symmetric matrix, such as a tool pointing straight down), up to π off.
pub fn quaternion_of(r: Matrix3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r))
}

/// Read a homogeneous 4×4 matrix as a rigid transform (for the binding's `tool=` / `base=`):
/// finite, last row `[0, 0, 0, 1]`, rotation orthonormal with determinant +1 within
/// [`ROTATION_TOL`].
pub fn isometry_from_matrix(m: &Matrix4<f64>) -> Result<Isometry3<f64>> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(PlanError::invalid("the transform has a non-finite entry"));
    }
    let last = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]];
    if last != [0.0, 0.0, 0.0, 1.0] {
        return Err(PlanError::invalid(format!(
            "the transform's last row must be [0, 0, 0, 1], got {last:?}"
        )));
    }
    let r = m.fixed_view::<3, 3>(0, 0).into_owned();
    let ortho = (r.transpose() * r - nalgebra::Matrix3::identity())
        .abs()
        .max();
    let det = r.determinant();
    if ortho > ROTATION_TOL || (det - 1.0).abs() > ROTATION_TOL {
        return Err(PlanError::invalid(format!(
            "the transform's rotation is not a rotation: |R^T R - I| = {ortho:.3e}, det R = {det}"
        )));
    }
    let rot = quaternion_of(r);
    Ok(Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        rot,
    ))
}
