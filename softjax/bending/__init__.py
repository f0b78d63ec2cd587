"""Fibre-reinforced bending tube (strain-limited side, neutral axis, effective modulus; docs/physics.md
section 3).

Physics in :mod:`softjax.bending.model`; solves, ramps, the limit search and the eager API in
:mod:`softjax.bending.api`; the effective-modulus fit in :mod:`softjax.bending.fit`. The package
implements the model contract of :mod:`softjax.core.contract`.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.bending.api import *  # noqa: F401,F403
from softjax.bending.api import __all__ as _api_all
from softjax.bending.fit import BendFit, fit_modulus  # noqa: F401

__all__ = [*_api_all, "BendFit", "fit_modulus"]
