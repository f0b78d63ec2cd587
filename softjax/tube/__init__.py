"""Fibre-reinforced elastomer tube that extends, expands and twists (any number of fibre families).

Physics in :mod:`softjax.tube.model` (internal to this package); the static configuration in
:mod:`softjax.tube.options`; solves, ramps, limit points, the touch state and the eager API in
:mod:`softjax.tube.api`. The package implements the model contract of :mod:`softjax.core.contract`.

``__all__`` holds the contract's names (:data:`softjax.core.contract.CONTRACT_NAMES`) and these extras:

* :func:`touch_state`, :class:`TouchState` -- the free tube at a prescribed outer radius (the pipe
  crawler's anchors pressing on the pipe wall);
* :func:`reference_radii` -- the undeformed radii (Ri, Rm, Ro) of a Params, mm;
* :data:`MODES` -- the values of ``Options.mode``;
* :data:`MAP_CHUNK_STATES` -- the contract's optional map hook (states per chunk of a map).

The model-named aliases (``TubeParams``, ``TubeState``, ``TubeResult``) and ``QUAD`` stay importable
from here but are not part of ``__all__``.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.tube.api import (
    MAP_CHUNK_STATES,
    MODES,
    OUTPUTS,
    QUAD,  # noqa: F401  (importable, not in __all__)
    SWEEPABLE,
    Options,
    Params,
    Result,
    State,
    TouchState,
    TubeParams,  # noqa: F401  (importable, not in __all__)
    TubeResult,  # noqa: F401  (importable, not in __all__)
    TubeState,  # noqa: F401  (importable, not in __all__)
    describe,
    limit_pressure,
    make_params,
    ramp,
    reference_radii,
    solve,
    state,
    touch_state,
    validate_params,
)

__all__ = [
    # the model contract (softjax.core.contract.CONTRACT_NAMES)
    "Options", "Params", "State", "Result", "make_params", "validate_params", "solve", "ramp",
    "limit_pressure", "state", "describe", "OUTPUTS", "SWEEPABLE",
    # extras (see the docstring)
    "touch_state", "TouchState", "reference_radii", "MODES", "MAP_CHUNK_STATES",
]
