"""The import path of the actuator design before the package was split by concern, kept for users.

Everything here is :mod:`softjax.actuator` (segments, chain, problem, design file, targets, run,
fabrication, tolerance, layout); recipe.json and the other documents are :mod:`softjax.reports`, the
figures :mod:`softjax.plots`. ``softjax.design.design_file``, ``softjax.design.Problem`` and the other
names of ``softjax.actuator.__all__`` and ``softjax.design.tolerance`` keep working; new code imports
from :mod:`softjax.actuator`.
"""

from softjax.actuator import *  # noqa: F401,F403
from softjax.actuator import __all__, tolerance  # noqa: F401
