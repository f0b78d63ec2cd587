"""The textile actuator's parameters from user units: :func:`make_params` (library textiles or custom HGO
laws, the knits' stiff directions and wale angles) and the check of hand-built
:class:`~softjax.textile.model.TextileParams`, :func:`validate_params` (eager, raising)."""

from __future__ import annotations

import math

import jax.numpy as jnp

from softjax.core import defaults, units
from softjax.core.validation import check_number, check_positive, check_range
from softjax.materials import HGO, get_material
from softjax.textile.model import TextileParams

__all__ = ["make_params", "validate_params"]


_STIFF = {"course": 0.0, "circumferential": 0.0, "hoop": 0.0, "wale": 90.0, "axial": 90.0}


def _stiff_angle(name, stiff, material):
    if stiff is None:
        stiff = material.stiff
    if isinstance(stiff, str):
        key = stiff.strip().lower()
        if key not in _STIFF:
            raise ValueError(f"{name} = {stiff!r} must be 'course', 'wale' or an angle from the hoop "
                             f"direction in [0, 90] deg")
        return units.deg_to_rad(_STIFF[key])
    check_range(name, stiff, 0.0, 90.0, "deg")
    check_number(name, stiff, "deg")  # one stiff direction per layer: not a list, not empty
    return units.deg_to_rad(stiff)


def _wale_angle(name, angle):
    check_range(name, angle, -90.0, 90.0, "deg")
    check_number(name, angle, "deg")  # one wale direction per layer: not a list, not empty
    return units.deg_to_rad(angle)


def _textile(name, value):
    if isinstance(value, HGO):
        for field, unit in zip(HGO._fields, ("MPa", "MPa", "")):
            check_positive(f"{name}.{field}", getattr(value, field), unit)
            check_number(f"{name}.{field}", getattr(value, field), unit)
        return HGO(*(jnp.asarray(v, float) for v in value)), None
    try:
        mat = get_material(value, law="hgo")
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None
    return HGO(*(jnp.asarray(v, float) for v in mat.params)), mat


def make_params(width=20.0, length=110.0, thickness=defaults.TEXTILE_THICKNESS_MM, top="top", bottom="bottom",
                top_stiff=None, bottom_stiff=None, top_wale_angle=0.0,
                bottom_wale_angle=0.0) -> TextileParams:
    """Validated :class:`TextileParams` from user units (eager).

    Parameters
    ----------
    width : float
        Flat chamber width W, mm (Ri = W/pi).
    length : float
        Length L, mm.
    thickness : float
        Composite thickness T, mm (default ``softjax.core.defaults.TEXTILE_THICKNESS_MM``).
    top, bottom : str or HGO
        Library textile name (HGO law; "top"/"bottom" aliases) or an :class:`softjax.materials.HGO`
        (C, k1 MPa; k2).
    top_stiff, bottom_stiff : str or float, optional
        "course" (circumferential), "wale" (axial) or one angle in degrees from the hoop direction, in
        [0, 90] (a single number: each layer has one stiff direction); None takes the library's (top:
        course, bottom: wale; a custom HGO needs one). This is the stiff direction with the knit's wale
        along the actuator axis; an angle off the axes couples stretch and shear, so the actuator twists.
    top_wale_angle, bottom_wale_angle : float
        Angle of each knit's wale direction from the actuator axis, degrees in [-90, 90], positive
        towards the hoop direction (default 0: wale along the axis, as the source's actuators). The
        knit turns rigidly: its stiff direction lies at ``stiff - wale_angle`` from the hoop direction
        (a bottom knit stiff along its wale at 10 deg: 80 deg from the hoop direction; a top knit stiff
        along its course: -10 deg). Any nonzero angle makes the actuator twist as it bends
        (docs/physics.md section 4.7); mirroring both angles mirrors the twist.

    Returns
    -------
    TextileParams
        Internal units (mm, MPa, rad).

    Raises
    ------
    ValueError
        Naming the argument, its value and the allowed range (a list or an empty sequence where one
        number is expected included).
    """
    check_range("width", width, 0.0, defaults.MAX_LENGTH_MM, "mm", lo_inclusive=False)
    check_range("length", length, 0.0, defaults.MAX_LENGTH_MM, "mm", lo_inclusive=False)
    check_range("thickness", thickness, 0.0, defaults.MAX_LENGTH_MM, "mm", lo_inclusive=False)
    for name, val in (("width", width), ("length", length), ("thickness", thickness)):
        check_number(name, val, "mm")  # one number each, not a list
    p_top, m_top = _textile("top", top)
    p_bot, m_bot = _textile("bottom", bottom)
    if m_top is None and top_stiff is None:
        raise ValueError("top_stiff must be given ('course', 'wale' or degrees) for a custom top HGO")
    if m_bot is None and bottom_stiff is None:
        raise ValueError("bottom_stiff must be given ('course', 'wale' or degrees) for a custom bottom HGO")
    return TextileParams(jnp.asarray(width, float), jnp.asarray(length, float), jnp.asarray(thickness, float),
                         p_top, p_bot, _stiff_angle("top_stiff", top_stiff, m_top),
                         _stiff_angle("bottom_stiff", bottom_stiff, m_bot),
                         _wale_angle("top_wale_angle", top_wale_angle),
                         _wale_angle("bottom_wale_angle", bottom_wale_angle))


def validate_params(params: TextileParams) -> TextileParams:
    """Check a (possibly hand-built) :class:`TextileParams` (eager).

    Parameters
    ----------
    params : TextileParams
        Internal units.

    Returns
    -------
    TextileParams
        ``params`` unchanged.

    Raises
    ------
    ValueError
        Naming ``params.<field>``, the value and the allowed range (W, L, T > 0 mm; C, k1 > 0 MPa,
        k2 > 0; alphas one number each, in [0, pi/2] rad; wale angles one number each, in
        [-pi/2, pi/2] rad).
    """
    if not isinstance(params, TextileParams):
        raise ValueError(f"params must be a softjax.textile.Params (TextileParams, see make_params), got "
                         f"{type(params).__name__}")
    for field, unit in (("W", "mm"), ("L", "mm"), ("T", "mm")):
        check_positive(f"params.{field}", getattr(params, field), unit)
    for layer in ("top", "bottom"):
        for field, unit in zip(HGO._fields, ("MPa", "MPa", "")):
            check_positive(f"params.{layer}.{field}", getattr(getattr(params, layer), field), unit)
        alpha = getattr(params, f"{layer}_alpha")
        check_range(f"params.{layer}_alpha", alpha, 0.0, math.pi / 2 + 1e-12, "rad")
        check_number(f"params.{layer}_alpha", alpha, "rad")  # one stiff direction per layer
        wale = getattr(params, f"{layer}_wale")
        check_range(f"params.{layer}_wale", wale, -math.pi / 2 - 1e-12, math.pi / 2 + 1e-12, "rad")
        check_number(f"params.{layer}_wale", wale, "rad")  # one wale direction per layer
    return params
