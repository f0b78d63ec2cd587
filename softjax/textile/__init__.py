"""Textile bending actuator of two anisotropic knit layers (HGO energy), with its ballooning limit.

Implements the model contract of :mod:`softjax.core.contract`, in :mod:`softjax.textile.api` (the static
configuration in :mod:`softjax.textile.options`). The physics lives in :mod:`softjax.textile.model`,
private to this package (use the names exported here); HGO fits to sheet tests in
:mod:`softjax.textile.fit`.

``__all__`` holds the contract's names (:data:`softjax.core.contract.CONTRACT_NAMES`), its optional map
hook :func:`map_options`, and these extras:

* :func:`volume_path` -- the volume-controlled states the limit search traces (the ballooning curve);
* :func:`solve_width`, :class:`WidthState` -- the width that bends a given amount per unit length at a
  pressure (the glove's design equation, implicitly differentiable);
* :func:`critical_pressure_kpa` -- the ballooning pressure P_crit, kPa (eager);
* :func:`fit_hgo`, :class:`HGOFit`, :class:`SheetData` -- HGO parameters fitted to sheet tests.

The model-named types (``TextileParams``, ``TextileState``, ``TextileResult``), the constants
(``REFERENCE``, ``V_PATH``, ``N_BISECT``, ``N_QUAD``, ``DEFINITIONS``) and the physics of
:mod:`softjax.textile.model` (``energy``, ``volume``, ``hoop_pressure``, ``untwisted_layout``,
``bend_per_length``, ...) stay importable from here but are not part of ``__all__``.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.textile.api import (  # noqa: F401  (the names outside __all__ stay importable)
    DEFINITIONS,
    N_BISECT,
    N_QUAD,
    OUTPUTS,
    REFERENCE,
    SWEEPABLE,
    V_PATH,
    Options,
    Params,
    Result,
    State,
    TextileParams,
    TextileResult,
    TextileState,
    WidthState,
    admissible,
    bend_per_length,
    critical_pressure_kpa,
    describe,
    energy,
    hoop_pressure,
    hoop_stress,
    limit_pressure,
    make_params,
    make_state,
    map_options,
    pressure_residual,
    pressures,
    radii,
    ramp,
    scales,
    section_stretches,
    shear,
    solve,
    solve_width,
    stability,
    state,
    stiff_direction,
    stretches,
    unknowns,
    untwisted_layout,
    untwisted_unknowns,
    validate_params,
    volume,
    volume_path,
    volume_ratio,
    volume_residual,
)
from softjax.textile.fit import HGOFit, SheetData, fit_hgo

__all__ = [
    # the model contract (softjax.core.contract.CONTRACT_NAMES) and its optional map hook
    "Options", "Params", "State", "Result", "make_params", "validate_params", "solve", "ramp",
    "limit_pressure", "state", "describe", "OUTPUTS", "SWEEPABLE", "map_options",
    # extras (see the docstring)
    "volume_path", "solve_width", "WidthState", "critical_pressure_kpa", "fit_hgo", "HGOFit", "SheetData",
]
