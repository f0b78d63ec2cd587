"""Where the analytical tube has been checked against finite elements (no FElupe needed).

The FElupe model of :mod:`softjax.fe.tube_fe` (axisymmetric, long closed-ended tube, follower
pressure, nearly incompressible) was compared with ``softjax.tube`` over the grid in :data:`STUDY`
(``validation/fe_tube_study.py``, docs/physics.md section 2). Inside that region and below the
tube's limit pressure the two agree to :data:`STUDY` ``["accuracy"]`` (relative difference of the
axial and radial strains). :func:`validity` says whether a design lies in it and, if not, why.
"""

from __future__ import annotations

import numpy as np

__all__ = ["STUDY", "validity"]

#: The FE-checked region and the agreement found there (validation/fe_tube_study.py).
STUDY = {
    "alpha_deg": (10.0, 80.0),  # |alpha| of a symmetric +-alpha pair, deg from the hoop direction
    "wall_over_Ri": (0.1, 1.0),  # elastomer wall thickness / inner radius
    "p_over_mu": 40.0 / 85.0,  # largest P / mu compared (40 kPa on Dragon Skin 10)
    "accuracy": 0.002,  # max(d_lambda, d_ri) found over the region (1.45e-3), rounded up
}


def _symmetric(alpha):
    a = np.sort(np.asarray(alpha, float))
    return bool(a.size == 2 and np.allclose(a, -a[::-1], atol=1e-9, rtol=0.0) and abs(a[0]) > 0)


def validity(params, pressure=None):
    """Region of a tube design relative to the FE-checked region.

    Parameters
    ----------
    params : softjax.tube.Params
        Internal units (mm, MPa, rad).
    pressure : float, optional
        Inner pressure, MPa; when given, it is compared with the largest P/mu of the study.

    Returns
    -------
    region : str
        ``"fe-verified"`` (inside the checked region: the analytical lambda_z and ri agree with FE
        to ``STUDY["accuracy"]`` where the tube state is ``ok``) or ``"unverified"``.
    warning : str or None
        None inside the region; otherwise one sentence per reason, naming the quantity, its value
        and the checked range.
    """
    reasons = []
    alpha_deg = np.degrees(np.asarray(params.alpha, float))
    if not _symmetric(params.alpha):
        reasons.append(f"fibre angles {np.round(alpha_deg, 3).tolist()} deg are not a symmetric +-alpha pair "
                       "(the FE check covers untwisted +-alpha tubes only)")
    else:
        a = float(abs(alpha_deg[0]))
        lo, hi = STUDY["alpha_deg"]
        if not lo <= a <= hi:
            reasons.append(f"|alpha| = {a:g} deg is outside the FE-checked range {lo:g}..{hi:g} deg")
    ratio = float(params.wall) / float(params.Ri)
    lo, hi = STUDY["wall_over_Ri"]
    if not lo <= ratio <= hi:
        reasons.append(f"wall/Ri = {ratio:.3g} is outside the FE-checked range {lo:g}..{hi:g}")
    if pressure is not None:
        pm = float(pressure) / float(params.mu)
        if pm > STUDY["p_over_mu"] * (1 + 1e-9):
            reasons.append(f"P/mu = {pm:.3g} is above the largest FE-checked value {STUDY['p_over_mu']:.3g}")
    if not reasons:
        return "fe-verified", None
    return "unverified", ("analytical tube outside the finite-element-checked region: " + "; ".join(reasons)
                          + f" (inside it FE and the model agree to {100 * STUDY['accuracy']:g} %)")
