"""softjax: differentiable analytical models and gradient-based design of pneumatic soft actuators.

Importing softjax enables float64 in JAX (see :mod:`softjax._config`). Units at every public
boundary: mm, kPa, degrees; internally mm, MPa, radians (:mod:`softjax.units`).
"""

from . import (
    _config,  # noqa: F401  (enables float64 before anything else)
    continuation,
    errors,
    kinematics,
    materials,
    quantity,
    solver,
    units,
    validation,
)
from .errors import ConvergenceError, DesignFileError, LimitPointError
from .materials import HGO, LIBRARY, LinearFibre, Material, NeoHookean, get_material, material_names
from .solver import Solution, SolverOptions, solve

__version__ = "0.1.0"

__all__ = [
    "ConvergenceError",
    "DesignFileError",
    "LimitPointError",
    "errors",
    "HGO",
    "LIBRARY",
    "LinearFibre",
    "Material",
    "NeoHookean",
    "Solution",
    "SolverOptions",
    "continuation",
    "get_material",
    "kinematics",
    "material_names",
    "materials",
    "quantity",
    "solve",
    "solver",
    "units",
    "validation",
]
