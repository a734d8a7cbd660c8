"""armkit: velocity kinematics, statics and Euler-Lagrange dynamics of robot manipulators.

Conventions (the notes' own; every one is pinned by a test):

- SI units, radians, float64. Column vectors; ``T @ p`` maps a point from the frame on the
  right to the frame on the left.
- Standard DH (the notes, Spong) unless a model says "modified" (Craig). Standard:
  joint i moves about/along ``z_{i-1}``, ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.
  Modified: ``A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``, joint i about ``z_i``.
- Joint variables: ``theta_i = q_i + theta`` (revolute), ``d_i = q_i + d`` (prismatic); the
  table's entry is an offset.
- ``T_world_ee = base @ A_1 @ ... @ A_n @ tool``; with ``base = I`` the world is frame {0}.
- Velocity (twist) ``xi = [v; omega]``, linear first, in world axes; ``v`` is the velocity
  of the end-effector point (or of the point asked for). ``J`` is ``6 x n``, rows
  ``[J_v; J_omega]``.
- Wrench ``F = [f; n]``, force first, in world axes, about the end-effector point: what the
  robot exerts on its environment; ``tau = J^T F``.
- Gravity is a world-frame acceleration, default ``[0, 0, -9.81]``.
- Link inertia: mass ``m_i``; centre of mass in frame {i}; inertia tensor about the centre
  of mass, in the axes of frame {i}.
- Shapes: ``q`` is ``(n,)`` or ``(..., n)``; results are ``(..., 4, 4)``, ``(..., 6, n)``,
  ``(..., n, n)`` or ``(..., n)``. A batched call equals a loop of single calls.

``import armkit`` loads only NumPy; the compiled kernels (numba), SciPy and PyYAML load on
first use; matplotlib with ``armkit.plot`` (pictures) and sympy with ``armkit.symbolic``
(the formulas), each on its first use.
"""

from __future__ import annotations

from . import robots
from ._batch import settings as batch_settings
from .controllers import LQR, ResolvedAcceleration
from .derivatives import (
    bias_acceleration,
    forward_dynamics_derivatives,
    inverse_dynamics_derivatives,
    jacobian_derivative,
)
from .dynamics import (
    Payload,
    christoffel,
    coriolis_matrix,
    forward_dynamics,
    inverse_dynamics,
    kinetic_energy,
    lagrangian,
    mass_matrix,
    potential_energy,
)
from .errors import (
    ArmkitError,
    ChainError,
    FileFormatError,
    InputError,
    ModelError,
    ModelWarning,
    PhysicallyImplausibleWarning,
    RobotNotFoundError,
    SingularityError,
)
from .files import dumps, load, loads, save
from .identification import (  # issue 24
    BaseParameters,
    Excitation,
    Identification,
    Parameters,
    base_parameters,
    excitation_trajectory,
    identify,
    inertial_parameters,
    regressor,
)
from .ik import IKResult, ik, pose_error
from .kinematics import (
    analytic_jacobian,
    euler_rate_matrix,
    fk,
    fk_all,
    jacobian,
    jacobian_numeric,
    jacobian_of,
)
from .linear import LinearModel, linearize
from .model import Link, Robot
from .motion import Motion, resolved_rate
from .simulate import (
    PD,
    ComputedTorque,
    EnergyBalance,
    PDGravity,
    SimulationWarning,
    StoppedEarlyWarning,
    Trajectory,
    simulate,
)
from .singularity import (
    PathScan,
    SingularityReport,
    condition_number,
    is_singular,
    manipulability,
    nearest_singularity,
    singular_values,
    singularity,
)
from .statics import (
    Capacity,
    ForceEllipsoid,
    Wrench,
    WrenchSolution,
    force_capacity,
    force_ellipsoid,
    gravity_torques,
    joint_torques,
    payload_capacity,
    payload_torques,
    wrench_from_torques,
)
from .urdf import UrdfChain, dumps_urdf, loads_urdf, read_urdf
from .velocity import (
    VelocitySolution,
    joint_limit_gradient,
    joint_velocity,
    left_pinv,
    manipulability_gradient,
    null_space,
    null_space_projector,
    right_pinv,
    solve_velocity,
)
from .viewer import Viewer, teach, view

__version__ = "0.1.0"


def __getattr__(name: str) -> object:
    """``armkit.plot`` and ``armkit.symbolic`` are imported on first use, so that ``import
    armkit`` stays light."""
    if name in ("plot", "symbolic"):
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "LQR",
    "PD",
    "ArmkitError",
    "BaseParameters",
    "Capacity",
    "ChainError",
    "ComputedTorque",
    "EnergyBalance",
    "Excitation",
    "FileFormatError",
    "ForceEllipsoid",
    "IKResult",
    "Identification",
    "InputError",
    "LinearModel",
    "Link",
    "ModelError",
    "ModelWarning",
    "Motion",
    "PDGravity",
    "Parameters",
    "PathScan",
    "Payload",
    "PhysicallyImplausibleWarning",
    "ResolvedAcceleration",
    "Robot",
    "RobotNotFoundError",
    "SimulationWarning",
    "SingularityError",
    "SingularityReport",
    "StoppedEarlyWarning",
    "Trajectory",
    "UrdfChain",
    "VelocitySolution",
    "Viewer",
    "Wrench",
    "WrenchSolution",
    "analytic_jacobian",
    "base_parameters",
    "batch_settings",
    "bias_acceleration",
    "christoffel",
    "condition_number",
    "coriolis_matrix",
    "dumps",
    "dumps_urdf",
    "euler_rate_matrix",
    "excitation_trajectory",
    "fk",
    "fk_all",
    "force_capacity",
    "force_ellipsoid",
    "forward_dynamics",
    "forward_dynamics_derivatives",
    "gravity_torques",
    "identify",
    "ik",
    "inertial_parameters",
    "inverse_dynamics",
    "inverse_dynamics_derivatives",
    "is_singular",
    "jacobian",
    "jacobian_derivative",
    "jacobian_numeric",
    "jacobian_of",
    "joint_limit_gradient",
    "joint_torques",
    "joint_velocity",
    "kinetic_energy",
    "lagrangian",
    "left_pinv",
    "linearize",
    "load",
    "loads",
    "loads_urdf",
    "manipulability",
    "manipulability_gradient",
    "mass_matrix",
    "nearest_singularity",
    "null_space",
    "null_space_projector",
    "payload_capacity",
    "payload_torques",
    "pose_error",
    "potential_energy",
    "read_urdf",
    "regressor",
    "resolved_rate",
    "right_pinv",
    "robots",
    "save",
    "simulate",
    "singular_values",
    "singularity",
    "solve_velocity",
    "teach",
    "view",
    "wrench_from_torques",
]
