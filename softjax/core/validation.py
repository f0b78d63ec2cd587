"""Input validation at the public API boundary.

Every check runs on *concrete* values (Python floats, NumPy or JAX arrays that are not tracers) and
raises ``ValueError`` naming the argument, the offending value and the allowed range. Under
``jit``/``vmap``/``grad`` the values are tracers and the checks are skipped: the jitted inner
functions (``*_internal``, ``residual``) assume already-validated, finite, internally-united input.
"""

from __future__ import annotations

import math

import jax
import numpy as np


def _is_tracer(value) -> bool:
    leaves = jax.tree_util.tree_leaves(value)
    return any(isinstance(leaf, jax.core.Tracer) for leaf in leaves)


def _as_array(name: str, value) -> np.ndarray | None:
    """``value`` as a float array, refusing what only looks like a number (strings, booleans)."""
    if _is_tracer(value):
        return None
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be a number, got the text {value!r}")
    raw = np.asarray(value) if not isinstance(value, (list, tuple)) else None
    if isinstance(value, (bool, np.bool_)) or (raw is not None and raw.dtype == bool):
        raise ValueError(f"{name} must be a number, got the boolean {value!r}")
    if isinstance(value, (list, tuple)):
        flat = list(_flatten(value))
        if any(isinstance(v, (bool, np.bool_)) for v in flat):
            raise ValueError(f"{name} must contain numbers, got a boolean in {value!r}")
        if any(isinstance(v, (str, bytes)) for v in flat):
            raise ValueError(f"{name} must contain numbers, got text in {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number (or array of numbers), got {value!r}") from exc
    return arr


def _flatten(v):
    if isinstance(v, (list, tuple)):
        for x in v:
            yield from _flatten(x)
    else:
        yield v


def _show(arr: np.ndarray) -> str:
    if arr.size == 1:
        return f"{float(arr.reshape(())):g}"
    return np.array2string(arr, precision=6, threshold=8)


def check_finite(name: str, value, unit: str = ""):
    """Raise ``ValueError`` if ``value`` contains NaN or +-inf. Returns ``value`` unchanged."""
    arr = _as_array(name, value)
    if arr is not None and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {_show(arr)} {unit}".rstrip())
    return value


def check_range(
    name: str,
    value,
    lo: float = -math.inf,
    hi: float = math.inf,
    unit: str = "",
    lo_inclusive: bool = True,
    hi_inclusive: bool = True,
):
    """Raise ``ValueError`` unless every entry of ``value`` is finite and lies in the interval.

    The message reads e.g. ``"Ri = -1 mm is outside the allowed range (0, inf) mm"``.
    """
    arr = _as_array(name, value)
    if arr is None:
        return value
    left = "[" if lo_inclusive and math.isfinite(lo) else "("
    right = "]" if hi_inclusive and math.isfinite(hi) else ")"
    interval = f"{left}{lo:g}, {hi:g}{right}"
    u = f" {unit}" if unit else ""
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} = {_show(arr)}{u} is not finite; allowed range {interval}{u}")
    ok_lo = arr >= lo if lo_inclusive else arr > lo
    ok_hi = arr <= hi if hi_inclusive else arr < hi
    if not np.all(ok_lo & ok_hi):
        bad = arr[~(ok_lo & ok_hi)] if arr.ndim else arr
        raise ValueError(
            f"{name} = {_show(np.asarray(bad))}{u} is outside the allowed range {interval}{u}"
        )
    return value


def check_positive(name: str, value, unit: str = ""):
    """``value`` > 0 and finite."""
    return check_range(name, value, 0.0, math.inf, unit, lo_inclusive=False)


def check_nonnegative(name: str, value, unit: str = ""):
    """``value`` >= 0 and finite."""
    return check_range(name, value, 0.0, math.inf, unit)


def check_fibre_angle(name: str, value_deg):
    """Fibre angle from the hoop direction, degrees, |alpha| <= 90."""
    return check_range(name, value_deg, -90.0, 90.0, "deg")


def check_less(name_a: str, a, name_b: str, b, unit: str = ""):
    """Require a < b (e.g. Ri < Ro)."""
    aa, bb = _as_array(name_a, a), _as_array(name_b, b)
    if aa is None or bb is None:
        return
    if not np.all(aa < bb):
        u = f" {unit}" if unit else ""
        raise ValueError(
            f"{name_a} = {_show(aa)}{u} must be smaller than {name_b} = {_show(bb)}{u}"
        )


def check_number(name: str, value, unit: str = ""):
    """Raise ``ValueError`` unless ``value`` is ONE finite number: not text, not a boolean, and not a
    list, tuple or array of any shape other than ``()`` (``[6.35]`` is a list, not a number).

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    value : object
        The value (a tracer is not checked).
    unit : str
        Its unit, for the message.

    Returns
    -------
    object
        ``value`` unchanged.

    Raises
    ------
    ValueError
        Naming the argument and the value.
    """
    arr = _as_array(name, value)
    if arr is None:
        return value
    if isinstance(value, (list, tuple)) or arr.ndim != 0:
        u = f" ({unit})" if unit else ""
        raise ValueError(f"{name} must be a single number{u}, not a list or array; got {value!r}")
    return check_finite(name, value, unit)


def check_fibre_angles(name: str, value, unit: str = "deg", *, one_angle_is_one_family: bool = False):
    """Raise ``ValueError`` unless ``value`` holds one fibre angle per family: a 1-D sequence of one or
    more finite angles from the hoop direction, each with ``|angle| <= 90 deg`` (``pi/2`` rad).

    Every model takes any number (>= 1) of fibre families; an empty sequence (no family) or a nested
    one is refused here, at once, rather than by a later shape error or a late ``validate_params``.

    Parameters
    ----------
    name : str
        The argument's name, for the message (``"alpha_deg"``, ``"params.alpha"``).
    value : object
        The angles (a tracer's values are not checked, its shape is).
    unit : str
        ``"deg"`` (user units, range [-90, 90]) or ``"rad"`` (internal units, [-pi/2, pi/2]).
    one_angle_is_one_family : bool
        Accept a single number as one family (``make_params(alpha_deg=30.0)``).

    Returns
    -------
    object
        ``value`` unchanged.

    Raises
    ------
    ValueError
        Naming the argument, the value (or its shape) and what is allowed.
    """
    if unit not in ("deg", "rad"):
        raise ValueError(f"unit = {unit!r} must be 'deg' or 'rad'")
    hi = 90.0 if unit == "deg" else math.pi / 2
    arr = _as_array(name, value)  # text, booleans and ragged nesting refused, naming the argument
    shape = tuple(np.shape(value)) if arr is None else arr.shape
    if one_angle_is_one_family and shape == ():
        shape = (1,)
    if len(shape) != 1 or shape[0] == 0:
        what = f"shape {shape}" + (": no fibre family" if shape == (0,) else "")
        shown = repr(value) if arr is None or arr.size <= 8 else f"an array of shape {shape}"
        raise ValueError(f"{name} must be a 1-D array (or sequence) of one or more fibre angles, one per "
                         f"family, each in [{-hi:g}, {hi:g}] {unit}; got {shown} ({what})")
    return check_fibre_angle(name, value) if unit == "deg" else check_range(name, value, -hi, hi, unit)


def check_broadcast(*named):
    """Raise ``ValueError`` unless the arrays broadcast together (NumPy rules); ``named``: pairs
    ``(name, value)``.

    Parameters
    ----------
    *named : tuple of (str, object)
        Each argument's name and value (a tracer's shape is used as is).

    Returns
    -------
    tuple of int
        The broadcast shape.

    Raises
    ------
    ValueError
        Naming every argument and its shape, e.g. ``"pressure_kpa (shape (3,)) and length_mm (shape
        (2,)) do not broadcast to one shape; they must ..."``; text, booleans or ragged lists as
        :func:`check_range`.
    """
    shapes = []
    for name, value in named:
        arr = _as_array(name, value)
        shapes.append(tuple(np.shape(value)) if arr is None else arr.shape)
    try:
        return np.broadcast_shapes(*shapes)
    except ValueError:
        listed = [f"{name} (shape {shape})" for (name, _), shape in zip(named, shapes)]
        both = " and ".join(listed) if len(listed) <= 2 else ", ".join(listed[:-1]) + " and " + listed[-1]
        raise ValueError(f"{both} do not broadcast to one shape; they must (NumPy broadcasting: along each "
                         f"trailing axis the sizes are equal or one of them is 1)") from None
