"""cobotraj: certified, jerk-continuous trajectories for collaborative robots.

The pipeline follows the paper "Trajectory Planning of High Precision Collaborative Robots":
velocity look-ahead at the break points, cubic ACC/DEC profiles in Cartesian space, inverse
kinematics, joint-space timing and quintic B-splines, with every limit certified.

Units everywhere: mm, rad, s. Arrays are float64; a path is (N, 3).
"""

from .cartesian import (
    CartesianPlan,
    Profile,
    cartesian_plan,
    lookahead,
    reference_path,
    spiral_path,
)
from .robot import Robot
from .spline import Spline, fit_quintic
from .trajectory import Samples, Trajectory, plan
from .batch import plan_batch
from .validate import Problem, problems, validate
from .errors import (
    BranchJumpError,
    InternalError,
    InvalidInput,
    JointRangeError,
    PlanningError,
    SingularityError,
    UnreachablePoint,
)

from ._core import ABSORB_SHARE, DEFAULT_ORIENTATION_TOLERANCE_RAD, DEFAULT_TOLERANCE_MM, SMOOTH_SHARE

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_TOLERANCE_MM",
    "DEFAULT_ORIENTATION_TOLERANCE_RAD",
    "SMOOTH_SHARE",
    "ABSORB_SHARE",
    "CartesianPlan",
    "Robot",
    "Trajectory",
    "Samples",
    "plan",
    "plan_batch",
    "validate",
    "problems",
    "Problem",
    "Spline",
    "fit_quintic",
    "Profile",
    "cartesian_plan",
    "lookahead",
    "reference_path",
    "spiral_path",
    "PlanningError",
    "InvalidInput",
    "UnreachablePoint",
    "JointRangeError",
    "SingularityError",
    "BranchJumpError",
    "InternalError",
]
