"""The JSON documents softjax writes, built from typed results (no numerics, no figures).

:mod:`.recipe` (recipe.json of an actuator design), :mod:`.tolerance` (its ``tolerance`` and
``robust_comparison`` blocks, the tolerance report's sentences), :mod:`.layout` (layouts.json of a
layout search), :mod:`.crawler` (the pipe crawler's recipe.json and gait.json), :mod:`.glove`
(glove.json), :mod:`.targets` (targets.json of a recorded motion). Schemas: docs/schemas/. Timings
are the caller's, passed in as arguments.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
