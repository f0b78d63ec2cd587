"""Textile bending actuator of two anisotropic knit layers (HGO energy), with its ballooning limit.

Implements the model contract of :mod:`softjax.core.contract` (``Options``, ``Params``, ``State``,
``Result``, ``make_params``, ``validate_params``, ``solve``, ``ramp``, ``limit_pressure``, ``state``,
``OUTPUTS``, ``SWEEPABLE``) plus :func:`volume_path`, :func:`solve_width` (the glove's design equation)
and :func:`critical_pressure_kpa`; all in :mod:`softjax.textile.api`. The physics lives in
:mod:`softjax.textile.model`, private to this package (use the names exported here); HGO fits to sheet
tests in :mod:`softjax.textile.fit`.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.textile.api import *  # noqa: F401,F403
from softjax.textile.api import __all__ as _api_all
from softjax.textile.fit import HGOFit, SheetData, fit_hgo  # noqa: F401

__all__ = [*_api_all, "HGOFit", "SheetData", "fit_hgo"]
