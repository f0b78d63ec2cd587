"""What maps can show and sweep of the bending tube: :data:`OUTPUTS`, :data:`SWEEPABLE` and the caption
lines of :func:`describe` (the model contract's map surface, user units)."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from softjax.bending.model import BendingParams, Options
from softjax.core import units
from softjax.core.contract import (
    POSITIVE,
    Output,
    Sweepable,
    caption_number,
    caption_value,
    fibre_angle_access,
    fibre_caption,
    field_access,
)
from softjax.materials import LIBRARY

__all__ = ["OUTPUTS", "SWEEPABLE", "describe"]


OUTPUTS = {
    "kappa": Output(label="bend per unit length κ", unit="deg/mm", fn=lambda s: units.rad_to_deg(s.kappa)),
    "min_stretch": Output(label="smallest axial stretch λz,min", unit="", fn=lambda s: s.min_stretch),
}
"""User-unit outputs of a :class:`BendState` (contract :class:`softjax.core.contract.Output`)."""


def _set_mu(params, value_kpa):
    m = units.kpa_to_mpa(jnp.asarray(value_kpa, float))
    return params._replace(mu_limited=m, mu_extensible=m)


def _get_mu(params):
    return float(units.mpa_to_kpa(0.5 * (float(params.mu_limited) + float(params.mu_extensible))))


SWEEPABLE = {
    "alpha": Sweepable("deg", -90.0, 90.0, *fibre_angle_access(),
                       label="fibre angle α from the hoop"),
    "Ri": Sweepable("mm", POSITIVE, math.inf, *field_access("Ri"), "inner radius Ri"),
    "Ro": Sweepable("mm", POSITIVE, math.inf, *field_access("Ro"), "outer radius Ro"),
    "mu": Sweepable("kPa", POSITIVE, math.inf, _set_mu, _get_mu, "effective modulus μ̄"),
    "phi_bar": Sweepable("deg", POSITIVE, math.nextafter(90.0, 0.0),
                         *field_access("phi_bar", units.deg_to_rad, units.rad_to_deg),
                         "neutral-axis angle φ̄"),
    "E": Sweepable("MPa", POSITIVE, math.inf, *field_access("E"), "fibre modulus E"),
}
"""Parameters a sweep can vary, user units (contract :class:`softjax.core.contract.Sweepable`).

"alpha" keeps the sign pattern of the base params (a +-5 deg base gives +-alpha; ``get`` returns
|alpha| of the first family); "mu" sets both halves to mu_bar (kPa; ``get`` returns their mean);
"Ri", "Ro" in mm (a sweep must keep Ri < Ro); "phi_bar" in deg, in (0, 90); "E" in MPa.
"""


def describe(params: BendingParams, *, opts: Options | None = None, swept=()) -> list[str]:
    """Caption lines naming a bending map's fixed parameters (user units); the ``swept`` ones (axis
    names, keys of :data:`SWEEPABLE`) are named as such.

    Parameters
    ----------
    params : BendingParams
        Concrete parameters (internal units).
    opts : Options, optional
        Not used (the caption names no option); accepted as every model's ``describe``.
    swept : sequence of str
        The swept axes.

    Returns
    -------
    list of str
        Effective elastomer (mu_bar in kPa, both halves or each) and neutral axis (deg), geometry (Ri,
        Ro, wall in mm), fibres (library name, E in GPa, the angles in deg).
    """
    g = caption_number
    lim, ext = float(params.mu_limited) * 1e3, float(params.mu_extensible) * 1e3
    mub = f"μ̄ = {g(lim)} kPa" if np.isclose(lim, ext) else f"μ̄ = {g(lim)} / {g(ext)} kPa " \
        "(strain-limited / extensible)"
    return ["elastomer (effective): " + caption_value("mu", mub, swept) + "; neutral axis "
            + caption_value("phi_bar", f"φ̄ = {g(np.degrees(float(params.phi_bar)))}°", swept),
            "geometry: " + ", ".join([caption_value("Ri", f"Ri = {g(params.Ri)} mm", swept),
                                      caption_value("Ro", f"Ro = {g(params.Ro)} mm", swept),
                                      f"wall = {g(float(params.Ro) - float(params.Ri))} mm"]),
            fibre_caption(params, LIBRARY, swept)]
