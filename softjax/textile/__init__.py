"""Textile bending actuator of two anisotropic knit layers (HGO energy), with its ballooning limit.

Implements the model contract of :mod:`softjax.core.contract`, one concept per module:

* :mod:`softjax.textile.model` -- the physics, private to this package (use the names exported here;
  its kernels in :mod:`softjax.textile.kernel`); :mod:`softjax.textile.options` -- the static
  configuration;
* :mod:`softjax.textile.params` -- parameters from user units (:func:`make_params`,
  :func:`validate_params`);
* :mod:`softjax.textile.equilibrium` -- the volume path, the ballooning limit and the
  pressure-controlled states in internal units (jittable);
* :mod:`softjax.textile.width` -- the width solve;
* :mod:`softjax.textile.api` -- the contract's names in one place and the eager user-unit API
  (:func:`state`, :func:`critical_pressure_kpa`);
* :mod:`softjax.textile.sweep` -- what maps show and sweep (:data:`OUTPUTS`, :data:`SWEEPABLE`,
  :func:`map_options`, :func:`describe`);
* :mod:`softjax.textile.fit` -- HGO fits to sheet tests.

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
    Params,
    Result,
    State,
    TextileResult,
    critical_pressure_kpa,
    state,
)
from softjax.textile.equilibrium import REFERENCE, limit_pressure, ramp, solve, volume_path  # noqa: F401
from softjax.textile.fit import HGOFit, SheetData, fit_hgo
from softjax.textile.model import (  # noqa: F401  (the names outside __all__ stay importable)
    DEFINITIONS,
    N_QUAD,
    TextileParams,
    TextileState,
    admissible,
    bend_per_length,
    energy,
    hoop_pressure,
    hoop_stress,
    make_state,
    pressure_residual,
    pressures,
    radii,
    scales,
    section_stretches,
    shear,
    stability,
    stiff_direction,
    stretches,
    unknowns,
    untwisted_layout,
    untwisted_unknowns,
    volume,
    volume_ratio,
    volume_residual,
)
from softjax.textile.options import N_BISECT, V_PATH, Options  # noqa: F401
from softjax.textile.params import make_params, validate_params
from softjax.textile.sweep import OUTPUTS, SWEEPABLE, describe, map_options
from softjax.textile.width import WidthState, solve_width

__all__ = [
    # the model contract (softjax.core.contract.CONTRACT_NAMES) and its optional map hook
    "Options", "Params", "State", "Result", "make_params", "validate_params", "solve", "ramp",
    "limit_pressure", "state", "describe", "OUTPUTS", "SWEEPABLE", "map_options",
    # extras (see the docstring)
    "volume_path", "solve_width", "WidthState", "critical_pressure_kpa", "fit_hgo", "HGOFit", "SheetData",
]
