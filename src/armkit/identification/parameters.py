"""A robot's inertial parameters as one vector ``pi``: what the equations of motion are
linear in (``tau = Y(q, qd, qdd) pi``, :func:`armkit.regressor`).

Per link i, in this order (the names say link and entry):

==========  ===========================================================================
``m2``      the mass (kg)
``mc2_x``   the first moment ``m c`` (3: x, y, z; kg m), ``c`` the centre of mass in
            frame {i}
``I2_xx``   the inertia tensor **about the origin of frame {i}**, in its axes (6: xx, xy,
            xz, yy, yz, zz; kg m^2): ``I = I_c + m (|c|^2 1 - c c^T)``, the parallel-axis
            step from the tensor about the centre of mass a :class:`~armkit.Link` holds
``fv2``     with ``friction=True``: joint i's viscous (N m s/rad) and Coulomb (N m)
``fc2``     friction, ``tau_f = fv qd + fc sign(qd)``
``Ia2``     with ``armature=True``: joint i's armature (reflected rotor inertia)
==========  ===========================================================================

The first moment and the tensor about the frame's origin (not ``c`` and ``I_c``) are what
``tau`` is linear in; :meth:`Parameters.to_robot` takes them back (``c = h / m``, ``I_c = I
- m (|c|^2 1 - c c^T)``) with the robot's checks of mass and inertia.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._boundary import RG_ARMATURE, RG_FRICTION, RG_INERTIAL
from .._inputs import as_float_array, check_robot, flag, require_masses
from ..errors import InputError, ModelError, brief
from ..model import Robot, implausible_inertia

__all__ = ["Parameters", "inertial_parameters", "parameter_names"]

Array = NDArray[np.float64]
#: The ten inertial entries of a link, in the order of ``pi`` (``{i}`` the link).
INERTIAL_NAMES = ("m{i}", "mc{i}_x", "mc{i}_y", "mc{i}_z",
                  "I{i}_xx", "I{i}_xy", "I{i}_xz", "I{i}_yy", "I{i}_yz", "I{i}_zz")  # fmt: skip
#: (row, column) of the tensor entries xx, xy, xz, yy, yz, zz.
TENSOR = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def per_link(friction: bool, armature: bool) -> int:
    """The number of parameters of one link (its regressor columns)."""
    return RG_INERTIAL + RG_FRICTION * bool(friction) + RG_ARMATURE * bool(armature)


def parameter_names(n: int, friction: bool = False, armature: bool = False) -> tuple[str, ...]:
    """The names of ``pi`` for n links: ``("m1", "mc1_x", ..., "I1_zz", "fv1", "fc1",
    "Ia1", "m2", ...)``."""
    names: list[str] = []
    for i in range(1, n + 1):
        names += [k.format(i=i) for k in INERTIAL_NAMES]
        if friction:
            names += [f"fv{i}", f"fc{i}"]
        if armature:
            names.append(f"Ia{i}")
    return tuple(names)


def tensor_entries(I: Array) -> list[float]:
    """The six entries xx, xy, xz, yy, yz, zz of a symmetric 3x3 tensor."""
    return [float(I[r, c]) for r, c in TENSOR]


def tensor(entries: Sequence[float]) -> Array:
    """The symmetric 3x3 tensor of the six entries xx, xy, xz, yy, yz, zz."""
    I = np.empty((3, 3))
    for (r, c), v in zip(TENSOR, entries, strict=True):
        I[r, c] = I[c, r] = v
    return I


def spread(m: float, c: Array) -> Array:
    """``m (|c|^2 1 - c c^T)``: what the parallel-axis step adds to a tensor."""
    return m * (float(c @ c) * np.eye(3) - np.outer(c, c))


@dataclass(frozen=True, eq=False)
class Parameters:
    """The vector ``pi`` of a robot's inertial parameters (the module docstring gives its
    order).

    Attributes:
        values: ``pi``, shape ``(p,)``, ``p = n * (10 [+ 2 friction] [+ 1 armature])``.
        names: the name of each entry (``"m2"``, ``"mc2_x"``, ``"I2_xx"``, ``"fv3"`` ...).
        robot: the robot they are of (its geometry is what ``to_robot`` keeps).
        friction, armature: whether the friction and armature entries are in.
    """

    values: Array
    names: tuple[str, ...]
    robot: Robot
    friction: bool = False
    armature: bool = False

    @property
    def per_link(self) -> int:
        """Entries per link: 10, 11, 12 or 13."""
        return per_link(self.friction, self.armature)

    def __len__(self) -> int:
        return len(self.names)

    def __getitem__(self, name: str) -> float:
        """The entry named ``name`` (``params["m2"]``)."""
        try:
            return float(self.values[self.names.index(name)])
        except ValueError:
            raise KeyError(f"no parameter {name!r}; names are {brief(list(self.names))}") from None

    def as_dict(self) -> dict[str, float]:
        return {k: float(v) for k, v in zip(self.names, self.values, strict=True)}

    def to_robot(self, values: ArrayLike | None = None, *, strict: bool = False) -> Robot:
        """The robot with these parameters (or ``values``, a ``(p,)`` vector in the same
        order): per link ``c = h / m``, ``I_c = I - m (|c|^2 1 - c c^T)``; friction and
        armature replaced when they are in the vector, kept otherwise.

        Raises:
            ModelError: naming the link and entry, for a negative mass, a first moment
                without a mass, or a tensor about the centre of mass that is not positive
                semi-definite; with ``strict=True`` also one that breaks the triangle
                inequality (no real body has it; a warning otherwise).
        """
        pi = self.values if values is None else as_float_array(values, "values")
        if pi.shape != (len(self.names),):
            raise InputError(
                f"to_robot: values must have shape ({len(self.names)},), one per parameter "
                f"of robot {brief(self.robot.name, 40)}; got shape {pi.shape}"
            )
        bad = np.flatnonzero(~np.isfinite(pi))
        if bad.size:
            raise InputError(
                f"to_robot: {self.names[bad[0]]} is {pi[bad[0]]}; values must be finite"
            )
        w = self.per_link
        links = []
        for i, lk in enumerate(self.robot.links):
            block = pi[i * w : (i + 1) * w]
            links.append(lk.replace(**self._link_fields(i + 1, lk.name, block)))
        with implausible_inertia("error" if flag(strict, "strict") else "warn"):
            return self.robot.replace(links=tuple(links))

    def _link_fields(self, i: int, name: str, block: Array) -> dict[str, Any]:
        m, h, I_O = float(block[0]), block[1:4], tensor(block[4:10])
        where = f"to_robot: link {i} ({brief(name, 40)})"
        scale = max(1.0, float(np.abs(block[:10]).max()))
        if m < 0:
            raise ModelError(f"{where}: mass m{i} = {m:.6g} is negative")
        if m == 0:
            if np.abs(h).max() > 1e-12 * scale:
                raise ModelError(
                    f"{where}: mass m{i} is 0 but the first moment mc{i} = "
                    f"{brief(h.tolist())} is not: a massless link has no centre of mass"
                )
            c = np.zeros(3)
        else:
            c = h / m
        I_c = I_O - spread(m, c)
        fields: dict[str, Any] = {"mass": m, "com": c, "inertia": 0.5 * (I_c + I_c.T)}
        k = RG_INERTIAL
        if self.friction:
            fields["viscous"], fields["coulomb"] = float(block[k]), float(block[k + 1])
            k += RG_FRICTION
        if self.armature:
            fields["armature"] = float(block[k])
        return fields

    def __str__(self) -> str:
        width = max(len(k) for k in self.names)
        rows = [f"{k:<{width}}  {v: .6g}" for k, v in zip(self.names, self.values, strict=True)]
        return f"inertial parameters of {self.robot.name} ({len(self)}):\n" + "\n".join(rows)


def inertial_parameters(
    robot: Robot, *, friction: bool = False, armature: bool = False
) -> Parameters:
    """The vector ``pi`` of ``robot``'s inertial parameters, in the order
    :func:`armkit.regressor` takes them (see :mod:`armkit.identification.parameters`): per link
    m, m c (3), the inertia tensor about the link frame's origin (xx, xy, xz, yy, yz, zz),
    then with ``friction=True`` the joint's viscous and Coulomb friction, with
    ``armature=True`` its armature. ``regressor(robot, q, qd, qdd, friction=f,
    armature=a) @ pi == inverse_dynamics(robot, q, qd, qdd, friction=f, armature=a)``.
    """
    check_robot(robot)
    friction, armature = flag(friction, "friction"), flag(armature, "armature")
    require_masses(robot, "inertial_parameters")
    values: list[float] = []
    for lk in robot.links:
        m, c = float(lk.mass or 0.0), np.asarray(lk.com, dtype=float)
        values += [m, *(m * c).tolist(), *tensor_entries(lk.inertia + spread(m, c))]
        if friction:
            values += [lk.viscous, lk.coulomb]
        if armature:
            values.append(lk.armature)
    pi = np.array(values)
    pi.setflags(write=False)
    return Parameters(pi, parameter_names(robot.n, friction, armature), robot, friction, armature)
