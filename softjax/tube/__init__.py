"""Fibre-reinforced elastomer tube that extends, expands and twists (any number of fibre families).

Physics in :mod:`softjax.tube.model` (internal to this package); solves, ramps, limit points, the
touch state and the eager API in :mod:`softjax.tube.api`. The package implements the model contract
of :mod:`softjax.core.contract`: use only the names in ``__all__``.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.tube.api import (
    MAP_CHUNK_STATES,
    MODES,
    OUTPUTS,
    QUAD,
    SWEEPABLE,
    Options,
    Params,
    Result,
    State,
    TouchState,
    TubeParams,
    TubeResult,
    TubeState,
    limit_pressure,
    make_params,
    ramp,
    reference_radii,
    solve,
    state,
    touch_state,
    validate_params,
)

__all__ = ["Options", "Params", "State", "Result", "TubeParams", "TubeState", "TubeResult", "TouchState",
           "make_params", "validate_params", "solve", "ramp", "limit_pressure", "touch_state", "state",
           "reference_radii", "OUTPUTS", "SWEEPABLE", "MODES", "QUAD", "MAP_CHUNK_STATES"]
