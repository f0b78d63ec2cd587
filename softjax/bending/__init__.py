"""Fibre-reinforced bending tube (strain-limited side, neutral axis, effective modulus; docs/physics.md
section 3).

The package implements the model contract of :mod:`softjax.core.contract`, one concept per module:

* :mod:`softjax.bending.model` -- the physics; :mod:`softjax.bending.options` -- the static
  configuration;
* :mod:`softjax.bending.params` -- parameters from user units (:func:`make_params`,
  :func:`validate_params`);
* :mod:`softjax.bending.equilibrium` -- solves, ramps, the limit search and batched solves in internal
  units (their Newton starts in :mod:`softjax.bending.starts`);
* :mod:`softjax.bending.segment` -- the checked internal-unit helpers of a bent segment;
* :mod:`softjax.bending.api` -- the contract's names in one place and the eager user-unit API
  (:func:`state` and the segment answers below);
* :mod:`softjax.bending.sweep` -- what maps show and sweep (:data:`OUTPUTS`, :data:`SWEEPABLE`,
  :func:`describe`);
* :mod:`softjax.bending.fit` -- the effective-modulus fit.

``__all__`` holds the contract's names (:data:`softjax.core.contract.CONTRACT_NAMES`) and these extras:

* :func:`curvature`, :func:`bend_angle_deg`, :func:`bend_segment`, :func:`pressure_for_bend_kpa` --
  the eager user-unit answers a designer asks of a bending segment (curvature, bend angle and line
  lengths at pressures, the pressure for a bend), raising as :func:`state` does;
* :func:`solve_batch` -- many independent solves in one jitted call (internal units);
* :func:`fit_modulus`, :class:`BendFit` -- the effective modulus fitted to measured bends.

The types (``BendingParams``, ``BendState``, ``BendResult``, ``Curvature``, ``BendSegment``,
``Quadrature``), the constants (``QUAD``, ``CAPS``), the checked internal-unit helpers
(``max_curvature``, ``admissible_curvature``, ``min_stretch``, ``pressure_of_curvature``,
``top_line_length``, ``bottom_line_length``) and the physics of :mod:`softjax.bending.model`
(``mu_bar``, ``fibre_fractions``, ``sigma_zz_elastomer``, ``sigma_zz_fibre_layer``, ``lever_arm``,
``quadrature_points``, ``material_moment``, ``cap_integral``, ``cap_moment``, ``inverse_pressure``) stay
importable from here but are not part of ``__all__``.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.bending.api import (  # noqa: F401  (the names outside __all__ stay importable)
    BendResult,
    BendSegment,
    Curvature,
    Params,
    Result,
    State,
    bend_angle_deg,
    bend_segment,
    curvature,
    pressure_for_bend_kpa,
    state,
)
from softjax.bending.equilibrium import BendState, limit_pressure, ramp, solve, solve_batch  # noqa: F401
from softjax.bending.fit import BendFit, fit_modulus
from softjax.bending.model import (  # noqa: F401  (the names outside __all__ stay importable)
    CAPS,
    QUAD,
    BendingParams,
    Options,
    Quadrature,
    admissible_curvature,
    cap_integral,
    cap_moment,
    fibre_fractions,
    inverse_pressure,
    lever_arm,
    material_moment,
    max_curvature,
    min_stretch,
    mu_bar,
    quadrature_points,
    sigma_zz_elastomer,
    sigma_zz_fibre_layer,
)
from softjax.bending.params import make_params, validate_params
from softjax.bending.segment import (  # noqa: F401  (the names outside __all__ stay importable)
    bottom_line_length,
    pressure_of_curvature,
    top_line_length,
)
from softjax.bending.sweep import OUTPUTS, SWEEPABLE, describe

__all__ = [
    # the model contract (softjax.core.contract.CONTRACT_NAMES)
    "Options", "Params", "State", "Result", "make_params", "validate_params", "solve", "ramp",
    "limit_pressure", "state", "describe", "OUTPUTS", "SWEEPABLE",
    # extras (see the docstring)
    "curvature", "bend_angle_deg", "bend_segment", "pressure_for_bend_kpa", "solve_batch", "fit_modulus",
    "BendFit",
]
