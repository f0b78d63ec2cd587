"""softjax: differentiable analytical models and gradient-based design of pneumatic soft actuators.

Importing softjax enables float64 in JAX (see :mod:`softjax._config`). Units at every public
boundary: mm, kPa, degrees; internally mm, MPa, radians (:mod:`softjax.units`).

Model modules (``softjax.tube``, ``softjax.bending``, ``softjax.textile``) each expose
``make_params`` (user units, validated), an eager ``state``-like function (user units, raises on
non-convergence or above a limit point) and jittable internal functions (``solve``, ``ramp``,
``limit_pressure``, ...) in internal units that return converged flags instead of raising.
"""

from . import (
    _config,  # noqa: F401  (enables float64 before anything else)
    bending,
    bending_fit,
    continuation,
    design,
    errors,
    glove,
    glove_file,
    kinematics,
    maps,
    materials,
    plots,
    quantity,
    solver,
    sweeps,
    textile,
    textile_fit,
    tube,
    units,
    validation,
)
from .bending import BendingParams, BendState
from .bending_fit import BendFit, fit_modulus
from .errors import ConvergenceError, DesignFileError, LimitPointError
from .glove import GloveDesignError, design_glove
from .glove_file import load as load_glove
from .maps import bending_map, extension_map, standard_map, sweep_map, textile_map, twist_map
from .materials import HGO, LIBRARY, LinearFibre, Material, NeoHookean, get_material, material_names
from .plots import plot_map, save_map
from .solver import Solution, SolverOptions, solve
from .sweeps import SweepResult
from .textile import TextileParams, TextileResult, TextileState
from .textile_fit import HGOFit, SheetData, fit_hgo
from .tube import TubeParams, TubeResult, TubeState

__version__ = "0.1.0"

__all__ = [
    "HGO",
    "LIBRARY",
    "BendFit",
    "BendState",
    "BendingParams",
    "ConvergenceError",
    "DesignFileError",
    "GloveDesignError",
    "HGOFit",
    "LimitPointError",
    "LinearFibre",
    "Material",
    "NeoHookean",
    "SheetData",
    "Solution",
    "SolverOptions",
    "SweepResult",
    "TextileParams",
    "TextileResult",
    "TextileState",
    "TubeParams",
    "TubeResult",
    "TubeState",
    "bending",
    "bending_fit",
    "bending_map",
    "continuation",
    "design",
    "design_glove",
    "errors",
    "extension_map",
    "fit_hgo",
    "fit_modulus",
    "get_material",
    "glove",
    "glove_file",
    "kinematics",
    "load_glove",
    "maps",
    "material_names",
    "materials",
    "plot_map",
    "plots",
    "quantity",
    "save_map",
    "solve",
    "solver",
    "standard_map",
    "sweep_map",
    "sweeps",
    "textile",
    "textile_fit",
    "textile_map",
    "tube",
    "twist_map",
    "units",
    "validation",
]
