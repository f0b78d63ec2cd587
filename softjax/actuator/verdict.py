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

from collections.abc import Mapping
from typing import NamedTuple

__all__ = ["MaxErrors", "Verdict", "verdict", "design_verdict", "result_line"]


class MaxErrors(NamedTuple):
    """A design's largest absolute errors from its targets over a set of configurations (mm, deg).

    Attributes
    ----------
    link_mm : float or None
        Largest link-length error, mm; None when no configuration was compared.
    bend_deg : float or None
        Largest bend-angle error, deg; None likewise.
    twist_deg : float or None
        Largest twist-angle error, deg; None when twists are not targets or nothing was compared.
    twists : bool
        Whether twist angles are targets (``twist_deg`` is then one of the errors, possibly None).
    """

    link_mm: float | None
    bend_deg: float | None
    twist_deg: float | None = None
    twists: bool = False

    def items(self) -> tuple:
        """``(name, value)`` of every error that is a target: ``link_mm``, ``bend_deg`` and, when
        twists are targets, ``twist_deg`` (the keys of recipe.json's ``max_abs_error``)."""
        out = (("link_mm", self.link_mm), ("bend_deg", self.bend_deg))
        return out + ((("twist_deg", self.twist_deg),) if self.twists else ())

    def as_dict(self) -> dict:
        """:meth:`items` as a dict (what recipe.json holds)."""
        return dict(self.items())

    def minus(self, other: MaxErrors) -> MaxErrors:
        """``self - other`` per error (None where either is None)."""
        d = lambda a, b: None if a is None or b is None else a - b
        return MaxErrors(d(self.link_mm, other.link_mm), d(self.bend_deg, other.bend_deg),
                         d(self.twist_deg, other.twist_deg), self.twists)

    @classmethod
    def of(cls, errors: MaxErrors | Mapping) -> MaxErrors:
        """``errors`` itself, or a mapping ``{"link_mm", "bend_deg"[, "twist_deg"]}`` (recipe.json's
        ``max_abs_error``) as :class:`MaxErrors`."""
        if isinstance(errors, cls):
            return errors
        return cls(errors.get("link_mm"), errors.get("bend_deg"), errors.get("twist_deg"),
                   "twist_deg" in errors)


class Verdict(NamedTuple):
    """The design's answer to its targets (user units).

    Attributes
    ----------
    targets_met : bool
        Every error of the exact design within its precision (link mm; bend and twist deg).
    tolerance_link_mm, tolerance_angle_deg : float
        The precision that matters: a link within ``tolerance_link_mm`` of its target is met, a bend or
        twist within ``tolerance_angle_deg`` (mm, deg).
    max_abs_error : MaxErrors
        Largest errors of the exact design (mm, deg); a value None (no such target) is met.
    rounded_max_abs_error : MaxErrors or None
        The same for the rounded recipe (what gets built), None when it was not evaluated.
    rounded_targets_met : bool or None
        The rounded recipe's errors within the same precision (None: not evaluated).
    failing : tuple of str
        One phrase per quantity outside its precision, e.g. ``"link 3.845 mm > 0.5 mm"``.
    """

    targets_met: bool
    tolerance_link_mm: float
    tolerance_angle_deg: float
    max_abs_error: MaxErrors
    rounded_max_abs_error: MaxErrors | None
    rounded_targets_met: bool | None
    failing: tuple


_UNIT = {"link_mm": ("link", "mm"), "bend_deg": ("bend", "deg"), "twist_deg": ("twist", "deg")}


def _outside(errors: MaxErrors, tol_link: float, tol_angle: float) -> tuple:
    out = []
    for key, value in errors.items():
        if value is None or key not in _UNIT:
            continue
        tol = tol_link if key == "link_mm" else tol_angle
        name, unit = _UNIT[key]
        if not float(value) <= tol:  # NaN is never within
            out.append(f"{name} {float(value):.3f} {unit} > {tol:g} {unit}")
    return tuple(out)


def verdict(max_abs_error: MaxErrors | Mapping, tolerance_link_mm: float, tolerance_angle_deg: float,
            rounded_max_abs_error: MaxErrors | Mapping | None = None) -> Verdict:
    """Compare a design's largest errors with the precision that matters.

    Parameters
    ----------
    max_abs_error : MaxErrors or mapping
        The exact design's largest absolute errors over all configurations, mm and deg
        (:func:`softjax.actuator.targets.max_errors`; or recipe.json's ``{"link_mm", "bend_deg"[,
        "twist_deg"]}``).
    tolerance_link_mm : float
        Precision of a link, mm (> 0).
    tolerance_angle_deg : float
        Precision of a bend or twist angle, deg (> 0).
    rounded_max_abs_error : MaxErrors or mapping, optional
        The rounded recipe's largest errors, reported beside.

    Returns
    -------
    Verdict
    """
    exact = MaxErrors.of(max_abs_error)
    rounded = None if rounded_max_abs_error is None else MaxErrors.of(rounded_max_abs_error)
    failing = _outside(exact, tolerance_link_mm, tolerance_angle_deg)
    rounded_ok = None if rounded is None else not _outside(rounded, tolerance_link_mm, tolerance_angle_deg)
    return Verdict(not failing, float(tolerance_link_mm), float(tolerance_angle_deg), exact, rounded,
                   rounded_ok, failing)


def design_verdict(design_file, max_abs_error: MaxErrors, rounded_check=None) -> Verdict:
    """The design's :class:`Verdict`: its largest errors against the design file's precision
    (``[objective] tolerance_link_mm`` / ``tolerance_bend_deg``, by default the fabrication rounding),
    with the rounded recipe's errors beside.

    Parameters
    ----------
    design_file : DesignFile
        The design file (its ``fabrication`` and precision).
    max_abs_error : MaxErrors
        :func:`softjax.actuator.targets.max_errors` of the exact design.
    rounded_check : RoundedCheck, optional
        :func:`softjax.actuator.fabrication.rounded_check` of the rounded recipe; None: not evaluated.
    """
    from softjax.actuator.fabrication import Fabrication  # on use: not loaded by `import softjax`

    fab = getattr(design_file, "fabrication", None) or Fabrication()
    tl = getattr(design_file, "tolerance_link_mm", None)
    ta = getattr(design_file, "tolerance_angle_deg", None)
    tl = fab.length_step_mm if tl is None else tl
    ta = fab.angle_step_deg if ta is None else ta
    return verdict(max_abs_error, tl, ta, None if rounded_check is None else rounded_check.rounded)


def _errors(m: MaxErrors) -> str:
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
