"""Fibre-reinforced bending tube (strain-limited side, neutral axis, effective modulus; docs/physics.md
section 3).

Physics in :mod:`softjax.bending.model`; the static configuration in :mod:`softjax.bending.options`;
solves, ramps, the limit search and the eager API in :mod:`softjax.bending.api`; the effective-modulus
fit in :mod:`softjax.bending.fit`. The package implements the model contract of
:mod:`softjax.core.contract`.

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
    CAPS,
    OUTPUTS,
    QUAD,
    SWEEPABLE,
    BendingParams,
    BendResult,
    BendSegment,
    BendState,
    Curvature,
    Options,
    Params,
    Quadrature,
    Result,
    State,
    admissible_curvature,
    bend_angle_deg,
    bend_segment,
    bottom_line_length,
    cap_integral,
    cap_moment,
    curvature,
    describe,
    fibre_fractions,
    inverse_pressure,
    lever_arm,
    limit_pressure,
    make_params,
    material_moment,
    max_curvature,
    min_stretch,
    mu_bar,
    pressure_for_bend_kpa,
    pressure_of_curvature,
    quadrature_points,
    ramp,
    sigma_zz_elastomer,
    sigma_zz_fibre_layer,
    solve,
    solve_batch,
    state,
    top_line_length,
    validate_params,
)
from softjax.bending.fit import BendFit, fit_modulus

__all__ = [
    # the model contract (softjax.core.contract.CONTRACT_NAMES)
    "Options", "Params", "State", "Result", "make_params", "validate_params", "solve", "ramp",
    "limit_pressure", "state", "describe", "OUTPUTS", "SWEEPABLE",
    # extras (see the docstring)
    "curvature", "bend_angle_deg", "bend_segment", "pressure_for_bend_kpa", "solve_batch", "fit_modulus",
    "BendFit",
]
