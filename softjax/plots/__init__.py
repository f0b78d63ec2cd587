"""Figures: design-space maps (:mod:`.maps`)."""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.plots.maps import *  # noqa: F401,F403
from softjax.plots.maps import __all__  # noqa: F401
