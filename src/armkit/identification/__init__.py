"""Identification of a real arm (notes §5: the equations of motion are linear in the
inertial parameters): the regressor ``tau = Y(q, qd, qdd) pi``, the identifiable (base)
combinations of ``pi``, their estimation from measured joint data, and excitation
trajectories to measure them along. docs/identification.md says it in words.

- :func:`inertial_parameters`: a robot's ``pi`` (:class:`Parameters`), and back.
- :func:`regressor`: ``Y (..., n, p)``, a compiled Newton-Euler pass.
- :func:`base_parameters`: the identifiable combinations ``beta = B pi``.
- :func:`identify`: beta (and a physically consistent pi) from measured data.
- :func:`excitation_trajectory`: a motion that shows every base parameter.
"""

from __future__ import annotations

from .base import BaseParameters, base_parameters
from .estimate import Identification, identify
from .excitation import Excitation, excitation_trajectory
from .parameters import Parameters, inertial_parameters, parameter_names
from .regressor import regressor

__all__ = [
    "BaseParameters",
    "Excitation",
    "Identification",
    "Parameters",
    "base_parameters",
    "excitation_trajectory",
    "identify",
    "inertial_parameters",
    "parameter_names",
    "regressor",
]
