"""Whether a design answers the designer's question: are its targets met to the precision that matters?

The optimiser's stopping tests are about its arithmetic (a gradient, a relative change, an iteration
limit); the designer asks whether every link and angle is where it should be. A design is **done** when
every error of the exact design is within the design file's precision, ``[objective]
tolerance_link_mm`` and ``tolerance_bend_deg`` (bends and twists), which default to the fabrication
rounding of the recipe (``[fabrication] length_step_mm``, ``angle_step_deg``): a finer answer cannot be
built. ``softjax design`` then ends ``RESULT: targets met`` and exits 0 even when the optimiser stopped at
its iteration limit, and reports the optimiser's own outcome beside it (docs/physics.md section 5.3).
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["Verdict", "verdict", "result_line"]


class Verdict(NamedTuple):
    """The design's answer to its targets (user units).

    Attributes
    ----------
    targets_met : bool
        Every error of the exact design within its precision (link mm; bend and twist deg).
    tolerance_link_mm, tolerance_angle_deg : float
        The precision that matters: a link within ``tolerance_link_mm`` of its target is met, a bend or
        twist within ``tolerance_angle_deg`` (mm, deg).
    max_abs_error : dict
        Largest error of the exact design, ``{"link_mm", "bend_deg"[, "twist_deg"]}`` (mm, deg); a value
        None (no such target) is met.
    rounded_max_abs_error : dict or None
        The same for the rounded recipe (what gets built), None when it was not evaluated.
    rounded_targets_met : bool or None
        The rounded recipe's errors within the same precision (None: not evaluated).
    failing : tuple of str
        One phrase per quantity outside its precision, e.g. ``"link 3.845 mm > 0.5 mm"``.
    """

    targets_met: bool
    tolerance_link_mm: float
    tolerance_angle_deg: float
    max_abs_error: dict
    rounded_max_abs_error: dict | None
    rounded_targets_met: bool | None
    failing: tuple


_UNIT = {"link_mm": ("link", "mm"), "bend_deg": ("bend", "deg"), "twist_deg": ("twist", "deg")}


def _outside(errors: dict, tol_link: float, tol_angle: float) -> tuple:
    out = []
    for key, value in errors.items():
        if value is None or key not in _UNIT:
            continue
        tol = tol_link if key == "link_mm" else tol_angle
        name, unit = _UNIT[key]
        if not float(value) <= tol:  # NaN is never within
            out.append(f"{name} {float(value):.3f} {unit} > {tol:g} {unit}")
    return tuple(out)


def verdict(max_abs_error: dict, tolerance_link_mm: float, tolerance_angle_deg: float,
            rounded_max_abs_error: dict | None = None) -> Verdict:
    """Compare a design's largest errors with the precision that matters.

    Parameters
    ----------
    max_abs_error : dict
        ``{"link_mm": float, "bend_deg": float[, "twist_deg": float or None]}``, the exact design's
        largest absolute errors over all configurations, mm and deg.
    tolerance_link_mm : float
        Precision of a link, mm (> 0).
    tolerance_angle_deg : float
        Precision of a bend or twist angle, deg (> 0).
    rounded_max_abs_error : dict, optional
        The rounded recipe's largest errors (same keys), reported beside.

    Returns
    -------
    Verdict
    """
    failing = _outside(max_abs_error, tolerance_link_mm, tolerance_angle_deg)
    rounded_ok = None
    if rounded_max_abs_error is not None:
        rounded_ok = not _outside(rounded_max_abs_error, tolerance_link_mm, tolerance_angle_deg)
    return Verdict(not failing, float(tolerance_link_mm), float(tolerance_angle_deg), dict(max_abs_error),
                   None if rounded_max_abs_error is None else dict(rounded_max_abs_error), rounded_ok,
                   failing)


def _errors(m: dict) -> str:
    return ", ".join(f"{_UNIT[k][0]} {float(v):.3f} {_UNIT[k][1]}" for k, v in m.items()
                     if v is not None and k in _UNIT)


def result_line(v: Verdict, optimiser_message: str) -> str:
    """The ``RESULT:`` line of ``softjax design``: the verdict first, the optimiser's outcome beside it.

    Examples: ``RESULT: targets met (every error within 0.5 mm / 1 deg; largest: link 0.004 mm, bend
    0.004 deg; rounded recipe: link 0.013 mm, bend 0.053 deg); optimiser: converged (...) after 70
    iterations, objective 1.406e-04`` and ``RESULT: targets NOT met (link 3.845 mm > 0.5 mm); optimiser:
    NOT CONVERGED (iteration limit 100 reached; ...)``.
    """
    within = f"{v.tolerance_link_mm:g} mm / {v.tolerance_angle_deg:g} deg"
    rounded = ""
    if v.rounded_max_abs_error is not None:
        rounded = f"; rounded recipe: {_errors(v.rounded_max_abs_error)}" + (
            "" if v.rounded_targets_met else f", NOT within {within}")
    if v.targets_met:
        head = f"targets met (every error within {within}; largest: {_errors(v.max_abs_error)}{rounded})"
    else:
        head = f"targets NOT met ({'; '.join(v.failing)}{rounded})"
    return f"RESULT: {head}; optimiser: {optimiser_message}"
