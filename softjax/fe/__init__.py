"""Finite-element cross-checks of the analytical models (optional extra ``pip install -e ".[fe]"``).

* :mod:`softjax.fe.tube_fe`: the symmetric +-alpha fibre-reinforced tube with FElupe (axisymmetric,
  generalised plane strain, follower pressure, closed ends); needs FElupe, imported lazily.
* :func:`validity`: where the analytical tube agrees with that FE model (no FElupe needed).
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.fe.validity import STUDY, validity

__all__ = ["validity", "STUDY", "solve_ramp", "FEOptions", "FETubeResult", "thick_layer_params",
           "layer_weights"]


def __getattr__(name):
    if name in ("solve_ramp", "FEOptions", "FETubeResult", "thick_layer_params", "layer_weights",
                "is_symmetric"):
        from softjax.fe import tube_fe

        return getattr(tube_fe, name)
    raise AttributeError(f"module 'softjax.fe' has no attribute {name!r}")
