"""What maps can show and sweep of the textile actuator: :data:`OUTPUTS`, :data:`SWEEPABLE`, the map
hook :func:`map_options` and the caption lines of :func:`describe` (the model contract's map surface,
user units)."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from softjax.core import units
from softjax.core.contract import (
    POSITIVE,
    Output,
    Sweepable,
    caption_number,
    caption_value,
    field_access,
    material_name,
)
from softjax.materials import LIBRARY
from softjax.textile.model import TextileParams, untwisted_layout
from softjax.textile.options import Options

__all__ = ["OUTPUTS", "SWEEPABLE", "map_options", "describe"]


OUTPUTS = {
    "psi_per_L": Output("bend per unit length ψ/L", "deg/mm", lambda s: units.rad_to_deg(s.psi_per_L)),
    "ri_over_Ri": Output("radial expansion ri/Ri", "", lambda s: s.ri_over_Ri),
    "psi": Output("bend angle ψ", "deg", lambda s: units.rad_to_deg(s.psi)),
    "ri": Output("inner radius ri", "mm", lambda s: s.ri),
    "l_t": Output("outer line length l_t", "mm", lambda s: s.l_t),
    "k": Output("bottom share of the circumference k", "", lambda s: s.k),
    "volume": Output("enclosed volume V", "mm^3", lambda s: s.volume),
    "p_hoop": Output("hoop pressure", "kPa", lambda s: units.mpa_to_kpa(s.p_hoop)),
    "p_energy": Output("energy pressure dU/dV", "kPa", lambda s: units.mpa_to_kpa(s.p_energy)),
    "stable": Output("stable under pressure control (1 = yes)", "", lambda s: jnp.asarray(s.stable, float)),
    "twist_per_L": Output("twist per reference length twist/L", "deg/mm",
                          lambda s: units.rad_to_deg(s.twist_per_L)),
    "tau": Output("twist per unit centre-line length τ", "deg/mm", lambda s: units.rad_to_deg(s.tau)),
    "twist": Output("twist of the end section", "deg", lambda s: units.rad_to_deg(s.twist)),
}
"""User-unit outputs of a :class:`TextileState` (contract :class:`softjax.core.contract.Output`).

``psi_per_L`` and ``twist_per_L`` are both per mm of REFERENCE length L (psi/L, twist/L: a segment of
reference length l bends by psi_per_L l and turns by twist_per_L l); ``tau`` is the twist per mm of
deformed centre line (the torsion, as the tube's tau); ``twist`` the turn of the far end section."""


def _set_wale(p, v):
    """Both knits turned together: each knit's wale at ``v`` deg from the axis."""
    w = units.deg_to_rad(jnp.asarray(v, float))
    return p._replace(top_wale=w, bottom_wale=w)


def _get_wale(p):
    """The common wale angle, deg (the mean of the two knits' when they differ)."""
    both = np.asarray(p.top_wale, float) + np.asarray(p.bottom_wale, float)
    return float(units.rad_to_deg(0.5 * both))


def map_options(params: TextileParams, opts: Options, swept=()) -> Options:
    """The options a map of ``params`` solves with (:func:`softjax.maps.sweep_map` calls it): the
    untwisted system (``opts._replace(twist=False)``, the same states, about a third less work) when
    no wale angle is swept (``swept``: the axis names) and both knits lie on the axes in ``params``
    (:func:`untwisted_layout`, evaluated on the concrete parameters); else ``opts`` as given."""
    if not opts.twist or any(a in ("wale", "top_wale", "bottom_wale") for a in swept):
        return opts
    return opts._replace(twist=False) if bool(untwisted_layout(params)) else opts


_DEG, _TO_DEG = units.deg_to_rad, units.rad_to_deg  # a knit's wale angle: rad inside, deg at the boundary
SWEEPABLE = {
    "width": Sweepable("mm", POSITIVE, math.inf, *field_access("W"), "width W"),
    "length": Sweepable("mm", POSITIVE, math.inf, *field_access("L"), "length L"),
    "thickness": Sweepable("mm", POSITIVE, math.inf, *field_access("T"), "thickness T"),
    "wale": Sweepable("deg", -90.0, 90.0, _set_wale, _get_wale, "wale angle θ of both knits from the axis"),
    "top_wale": Sweepable("deg", -90.0, 90.0, *field_access("top_wale", _DEG, _TO_DEG),
                          "top knit's wale angle from the axis"),
    "bottom_wale": Sweepable("deg", -90.0, 90.0, *field_access("bottom_wale", _DEG, _TO_DEG),
                             "bottom knit's wale angle from the axis"),
}
"""Parameters a sweep can vary, user units (contract :class:`softjax.core.contract.Sweepable`):
the flat width W, the length L and the composite thickness T, all in mm; the wale angles, degrees
from the actuator axis in [-90, 90] (``make_params(top_wale_angle=..., bottom_wale_angle=...)``):
``wale`` turns both knits together (each knit's wale at the value: the knit cut at an angle),
``top_wale`` / ``bottom_wale`` one knit each."""


def describe(params: TextileParams, *, opts: Options | None = None, swept=()) -> list[str]:
    """Caption lines naming a textile map's fixed parameters (user units); the ``swept`` ones (axis
    names, keys of :data:`SWEEPABLE`) are named as such.

    Parameters
    ----------
    params : TextileParams
        Concrete parameters (internal units).
    opts : Options, optional
        Its pressure definition adds a line.
    swept : sequence of str
        The swept axes.

    Returns
    -------
    list of str
        Textiles (library names), geometry (W, L, T in mm), the knits' wale angles (deg, when not 0 or
        swept) and the pressure definition.
    """
    g, sw = caption_number, set(swept)
    top = material_name(LIBRARY, "hgo", params.top) or "custom HGO"
    bot = material_name(LIBRARY, "hgo", params.bottom) or "custom HGO"
    lines = [f"textiles: top {top}, bottom {bot}",
             "geometry: " + ", ".join([caption_value("width", f"W = {g(params.W)} mm", sw),
                                       caption_value("length", f"L = {g(params.L)} mm", sw),
                                       caption_value("thickness", f"T = {g(params.T)} mm", sw)])]
    top_w, bot_w = (float(np.degrees(float(v))) for v in (params.top_wale, params.bottom_wale))
    if "wale" in sw:
        lines.append("knits: both wale angles θ swept together (θ from the axis)")
    elif top_w or bot_w or sw & {"top_wale", "bottom_wale"}:
        lines.append("knits' wale from the axis: " + ", ".join([
            caption_value("top_wale", f"top = {g(top_w)}°", sw),
            caption_value("bottom_wale", f"bottom = {g(bot_w)}°", sw)]))
    if opts is not None:
        d = getattr(opts, "definition", "hoop")
        lines.append("pressure definition: " + ("hoop (as the source)" if d == "hoop"
                                                else "energy, P = dU/dV"))
    return lines
