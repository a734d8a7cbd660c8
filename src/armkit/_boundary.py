"""Names for what crosses between the API and the compiled kernels, besides the packed robot
(:mod:`armkit._packed`): the codes a kernel is given, and the statuses and the columns of
the results it gives back. Each is written down here once; the kernels and the API import
them (tests/test_layers.py: no other module assigns these names, and no module reads a
result's column by its number).

Statuses (every kernel returns one):

- 0 for success; ``BAD_SHAPE``: an array does not fit the robot (nothing was written);
- forward dynamics: ``SINGULAR_ROW + b``, b the first row whose mass matrix is not
  positive definite;
- velocity solving, per matrix: ``BAD_J``, ``BAD_XDOT``, ``BAD_Z`` (a NaN or an infinity
  in it: nothing written), ``OUT_OF_RANGE`` (an answer beyond float64's range); for a
  batch ``VELOCITY_ROW * b + status`` for the first matrix b refused;
- inverse kinematics, per target: ``IK_BAD_START``, ``IK_BAD_TARGET`` (not a finite rigid
  transform), ``IK_STOPPED`` (Ctrl-C); for a batch ``IK_ROW * (b + 1) + status``.
"""

from __future__ import annotations

# ------------------------------------------------------------------------- statuses
BAD_SHAPE = -1
SINGULAR_ROW = 1
BAD_J, BAD_XDOT, BAD_Z, OUT_OF_RANGE = 1, 2, 3, 4
VELOCITY_ROW = 5
IK_BAD_START, IK_BAD_TARGET, IK_STOPPED = 1, 2, 3
IK_ROW = 10

# --------------------------------------------------------------- forward dynamics' path
#: Forward dynamics takes the articulated-body algorithm (armkit._kernels.aba) from this many
#: joints on, and the mass matrix and its Cholesky factor below. Measured by
#: benchmarks/aba.py (random revolute chains, 2026-12-22, 2 shared cores, load 2.7-7.7; each
#: kernel on one thread, one configuration after another as a simulation runs it, and in
#: lanes as a batch does): from 6 to 15 joints the two are within this machine's noise of
#: each other (the articulated bodies 0.6-1.3x the other's time one at a time, 0.75-1.2x in
#: lanes, one run and the next); from 20 joints on they were faster in every run (0.6-0.9x
#: one at a time, 0.7-0.85x in lanes), at 30 0.55-0.6x and 0.4-0.65x, at 100 0.1x and 0.14x.
#: So 20, and an arm's six or seven joints keep the path and the bits they had
#: (docs/long_chains.md). The API, the single-call entries and the integrators choose by it.
ARTICULATED_FROM = 20

# ------------------------------------------------------------------------ Jacobians
#: The axes a Jacobian is expressed in (``jacobian(frame=...)``), by name.
AXES = {"world": 0, "local": 1, "ee": 2}
WORLD, LOCAL, EE = AXES["world"], AXES["local"], AXES["ee"]
#: The link number that means the end effector (frame {n} and the tool).
END_EFFECTOR = -1

# ----------------------------------------------------------------- velocity solving
#: The methods of ``solve_velocity``, a method's code its index here; AUTO lets the kernel
#: choose one.
METHOD_NAMES = ("inverse", "left_pinv", "right_pinv", "svd", "damped")
INVERSE, LEFT, RIGHT, SVD, DAMPED = range(len(METHOD_NAMES))
AUTO = -1
METHOD_CODES = {"auto": AUTO, **{name: code for code, name in enumerate(METHOD_NAMES)}}
#: The columns of a solution's ``info`` row (``VELOCITY_INFO`` numbers).
V_METHOD, V_EXACT, V_RESIDUAL, V_RANK, V_CONDITION, V_TOLERANCE, V_DAMPING = range(7)
VELOCITY_INFO = 7

# --------------------------------------------------------------- inverse kinematics
#: The columns of a solution's ``info`` row (``IK_INFO`` numbers): the weighted error, the
#: position and orientation errors, the steps taken, the attempts made, success (1.0).
IK_ERROR, IK_POSITION_ERROR, IK_ORIENTATION_ERROR, IK_ITERATIONS, IK_ATTEMPTS, IK_SUCCESS = range(6)
IK_INFO = 6

# ----------------------------------------------------------------------- regressor
#: The regressor's columns for one link (armkit._kernels.regressor): its ten inertial
#: parameters, then (when asked for) its joint's viscous and Coulomb friction, then the
#: joint's armature; a result's last axis holds ``RG_INERTIAL`` plus those asked for.
RG_INERTIAL, RG_FRICTION, RG_ARMATURE = 10, 2, 1
