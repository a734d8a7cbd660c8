"""armkit.symbolic: the notes' formulas from any robot, with sympy.

``import armkit.symbolic as S`` (``import armkit`` alone does not load sympy). Every
function takes an :class:`armkit.Robot` (standard or modified DH, or a general chain, with
base, tool, prismatic joints and armature) or a :class:`SymbolicRobot`, and returns sympy
matrices in the joint symbols ``q1..qn``, ``qd1..qdn``, ``qdd1..qddn`` (real;
:func:`joint_symbols`). The conventions are armkit's and the notes':

- standard DH ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, ``theta_i = q_i + theta``
  (revolute), ``d_i = q_i + d`` (prismatic); ``T_world_ee = base A_1 ... A_n tool``;
- the Jacobian ``[J_v; J_omega]`` built column by column (§3), twists ``[v; omega]``;
- ``D = sum_i [m_i J_vci^T J_vci + J_wi^T R_i I_i R_i^T J_wi]`` (+ armature on the
  diagonal), ``K = 1/2 qd^T D qd``, ``P = -sum_i m_i g^T c_i`` with ``g = robot.gravity``;
- Christoffel symbols ``c[i, j, k] = c_ijk = 1/2 (dd_kj/dq_i + dd_ki/dq_j - dd_ij/dq_k)``
  (Spong's indices, as :func:`armkit.christoffel`), ``C_kj = sum_i c_ijk qd_i``,
  ``g_k = dP/dq_k``, ``D qdd + C qd + g = tau``.

Numbers from a robot become exact where they are simple (``pi/2``, ``0.5``, ``1/12``) and
stay floats otherwise (:func:`exact`); ``parameters="symbolic"`` names them instead
(``a1``, ``alpha1``, ``d2``, ``m1``, ``c1x``, ``I1zz``, ``g``; see
:mod:`armkit.symbolic.model`) and :func:`parameter_values` gives their numbers.

Kinematics: :func:`fk`, :func:`fk_all`, :func:`jacobian`, :func:`jacobian_of`,
:func:`jacobian_det`, :func:`where_zero`. Dynamics: :func:`mass_matrix`,
:func:`christoffel`, :func:`coriolis_matrix`, :func:`gravity_torques`,
:func:`kinetic_energy`, :func:`potential_energy`, :func:`lagrangian`,
:func:`equations_of_motion`; from any energies: :func:`euler_lagrange`. Forms:
:func:`simplify` (textbook forms, structurally first), :func:`latex`. Checking:
:func:`compare`. Numbers: :func:`lambdify` (compiled, checked against armkit's kernels).
Large results: :func:`cse` (their common subexpressions named, as ``sympy.cse`` gives them,
in one walk over their graph) and :func:`operation_count` (their size written out).

Derivations are written on a tape of small named subexpressions, so a 7-joint arm's D, C
and g take seconds; small arms are simplified by default (``simplify="auto"``), large ones
stay as derived with their repeated parts shared.
"""

from __future__ import annotations

from ._numbers import exact
from ._tape import cse, operation_count
from .check import Comparison, Difference, compare, subs
from .codegen import CompiledFunction, DynamicsFunction, LambdifyCheckError, lambdify
from .dynamics import (
    christoffel,
    coriolis_matrix,
    equations_of_motion,
    gravity_torques,
    kinetic_energy,
    lagrangian,
    mass_matrix,
    potential_energy,
)
from .energies import KineticEnergyWarning, euler_lagrange
from .eom import EquationsOfMotion
from .kinematics import (
    Determinant,
    Zeros,
    fk,
    fk_all,
    jacobian,
    jacobian_det,
    jacobian_of,
    where_zero,
)
from .linearize import linearize
from .model import (
    JointSymbols,
    SymbolicLink,
    SymbolicRobot,
    joint_symbols,
    parameter_values,
    robot_from_dh,
    symbolic_robot,
)
from .printing import latex
from .trig import simplify

__all__ = [
    "Comparison",
    "CompiledFunction",
    "Determinant",
    "Difference",
    "DynamicsFunction",
    "EquationsOfMotion",
    "JointSymbols",
    "KineticEnergyWarning",
    "LambdifyCheckError",
    "SymbolicLink",
    "SymbolicRobot",
    "Zeros",
    "christoffel",
    "compare",
    "coriolis_matrix",
    "cse",
    "equations_of_motion",
    "euler_lagrange",
    "exact",
    "fk",
    "fk_all",
    "gravity_torques",
    "jacobian",
    "jacobian_det",
    "jacobian_of",
    "joint_symbols",
    "kinetic_energy",
    "lagrangian",
    "lambdify",
    "latex",
    "linearize",
    "mass_matrix",
    "operation_count",
    "parameter_values",
    "potential_energy",
    "robot_from_dh",
    "simplify",
    "subs",
    "symbolic_robot",
    "where_zero",
]
