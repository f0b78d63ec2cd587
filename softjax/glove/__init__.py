"""Textile glove: one articulated textile actuator per finger (widths, layout, file, figures).

:mod:`.designer` finds the narrowest width and the operating point; :mod:`.layout` the segment
lengths; :mod:`.file` reads glove files; :mod:`.thumb` is the twisting thumb. glove.json is built by
:mod:`softjax.reports.glove`, the figures are :mod:`softjax.plots.glove`.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.glove.designer import *  # noqa: F401,F403
from softjax.glove.file import load as load_glove  # noqa: F401
