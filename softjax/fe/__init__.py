"""Finite-element cross-checks of the analytical models (optional extra ``pip install -e ".[fe]"``).

* :mod:`softjax.fe.tube_fe`: the symmetric +-alpha fibre-reinforced tube with FElupe (axisymmetric,
  generalised plane strain, follower pressure, closed ends); needs FElupe, imported lazily.
* :mod:`softjax.fe.textile_fe`: the textile bending actuator that bends and twists with FElupe (a 3-D
  closed cylinder of the two HGO knits, each with its wale at an angle to the axis, follower pressure,
  one end clamped, the bend and twist per length read in the middle); needs FElupe, imported lazily.
* :mod:`softjax.fe.backend`: the one place FElupe is imported (on first use).
* :func:`validity`: where the analytical tube agrees with that FE model (no FElupe needed).
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.fe.validity import STUDY, validity

_TUBE = ("solve_ramp", "FEOptions", "FETubeResult", "thick_layer_params", "layer_weights", "is_symmetric")
_TEXTILE = ("solve_textile_ramp", "TextileFEOptions", "TextileFEResult", "TextileFEMesh", "build_mesh",
            "stiff_angles")

__all__ = ["validity", "STUDY", "solve_ramp", "FEOptions", "FETubeResult", "thick_layer_params",
           "layer_weights", "solve_textile_ramp", "TextileFEOptions", "TextileFEResult"]


def __getattr__(name):
    if name in _TUBE:
        from softjax.fe import tube_fe  # on use: the FE modules need the optional `fe` extra (FElupe)

        return getattr(tube_fe, name)
    if name in _TEXTILE:
        from softjax.fe import textile_fe  # on use: the FE modules need the optional `fe` extra (FElupe)

        return getattr(textile_fe, name)
    raise AttributeError(f"module 'softjax.fe' has no attribute {name!r}")
