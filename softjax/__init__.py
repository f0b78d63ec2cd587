"""softjax: differentiable analytical models and gradient-based design of pneumatic soft actuators.

Importing softjax enables float64 in JAX. Units at every public boundary are mm, kPa and degrees;
inside, mm, MPa and radians (:mod:`softjax.core.units` is the one place that converts).

The package is laid out as the pipeline it runs:

* :mod:`softjax.core` -- numerics: the root solve with implicit differentiation, continuation and
  limit points, least squares, quadrature, bracketed roots, variable transforms, units, validation,
  errors and the model contract (:mod:`softjax.core.contract`);
* :mod:`softjax.materials` -- strain-energy laws, kinematics and stresses (``jax.grad`` of energies);
* :mod:`softjax.tube`, :mod:`softjax.bending`, :mod:`softjax.textile` -- the three models, each
  implementing the same contract;
* :mod:`softjax.maps` -- batched design-space sweeps;
* :mod:`softjax.actuator` -- multi-segment elastomer actuators (tolerance, layouts);
  :mod:`softjax.glove` -- the textile glove; :mod:`softjax.crawler` -- the pipe crawler;
  :mod:`softjax.motion` -- recordings to targets; :mod:`softjax.fe` -- finite-element cross-checks;
* :mod:`softjax.reports` -- the JSON documents; :mod:`softjax.plots` -- every figure;
* :mod:`softjax.io`, :mod:`softjax.cli` -- files, command line.

``softjax.design`` is the former name of :mod:`softjax.actuator`, kept for users.
"""

from softjax import (
    _config,  # noqa: F401  (enables float64 before anything else)
    actuator,
    bending,
    core,
    design,
    glove,
    maps,
    materials,
    plots,
    textile,
    tube,
)
from softjax.core import units
from softjax.core.errors import ConvergenceError, DesignFileError, LimitPointError

__version__ = "0.1.0"

__all__ = [
    "ConvergenceError",
    "DesignFileError",
    "LimitPointError",
    "actuator",
    "bending",
    "core",
    "design",
    "glove",
    "maps",
    "materials",
    "plots",
    "textile",
    "tube",
    "units",
]
