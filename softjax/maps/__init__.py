"""Design-space maps: batched, chunked, sharded sweeps (:mod:`.sweeps`) of any model that implements
the contract (:mod:`.standard`), with masks for states that are not ``ok``."""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.maps.standard import *  # noqa: F401,F403
from softjax.maps.standard import __all__ as _std_all
from softjax.maps.sweeps import SweepResult  # noqa: F401

__all__ = [*_std_all, "SweepResult"]
