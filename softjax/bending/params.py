"""The bending tube's parameters from user units: :func:`make_params` and the check of hand-built
:class:`~softjax.bending.model.BendingParams`, :func:`validate_params` (eager, raising)."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from softjax.bending.model import BendingParams
from softjax.core import defaults, units
from softjax.core.validation import check_fibre_angles, check_number, check_range
from softjax.materials import get_material

__all__ = ["make_params", "validate_params"]


def _check(name, value, lo, hi, unit, lo_inc=True, hi_inc=True):
    check_range(name, value, lo, hi, unit, lo_inc, hi_inc)


def make_params(alpha_deg=(5.0, -5.0), Ri=defaults.RI_MM, Ro=None,
                fibre_layer=defaults.FIBRE_LAYER_MM, mu_kpa=defaults.BENDING_MU_KPA, mu_limited_kpa=None,
                mu_extensible_kpa=None, phi_bar_deg=defaults.PHI_BAR_DEG, fibre="Kevlar fibre", E_mpa=None,
                fibre_density=defaults.FIBRE_DENSITY) -> BendingParams:
    """Validated :class:`BendingParams` from user units (eager).

    Parameters
    ----------
    alpha_deg : sequence of float, shape (n_fam,)
        Fibre angles from the hoop direction, deg (|alpha| <= 90; default +-5 deg); any number of
        families n_fam >= 1 (a single number is one family).
    Ri, Ro : float
        Elastomer inner / outer radius, mm (0 < Ri < Ro <= 1000; default 6.35, and Ro = Ri + 2 mm).
    fibre_layer : float
        Effective fibre-layer thickness, mm (> 0).
    mu_kpa : float
        Effective modulus mu_bar of both halves, kPa (> 0; 78 kPa, fitted by the source).
    mu_limited_kpa, mu_extensible_kpa : float, optional
        Override ``mu_kpa`` for the strain-limited / extensible half, kPa.
    phi_bar_deg : float
        Neutral-axis angle, deg, in (0, 90).
    fibre : str
        Library name of a linear-fibre material (modulus and radius).
    E_mpa : float, optional
        Overrides the fibre modulus, MPa (> 0).
    fibre_density : float
        Fibres per family per unit sin|alpha| (>= 0).

    Returns
    -------
    BendingParams
        Internal units (mm, MPa, rad).

    Raises
    ------
    ValueError
        Naming the argument, its value and the allowed range; ``alpha_deg`` empty (no family),
        nested, or a number outside [-90, 90].
    """
    for name, val in (("Ri", Ri), ("Ro", Ro), ("fibre_layer", fibre_layer), ("mu_kpa", mu_kpa),
                      ("mu_limited_kpa", mu_limited_kpa), ("mu_extensible_kpa", mu_extensible_kpa),
                      ("phi_bar_deg", phi_bar_deg), ("E_mpa", E_mpa), ("fibre_density", fibre_density)):
        if val is not None and np.ndim(val) != 0:  # a list is not a number
            check_number(name, val)
    inf = math.inf
    _check("Ri", Ri, 0.0, defaults.MAX_LENGTH_MM, "mm", lo_inc=False)
    if Ro is None:  # the thesis wall on the given inner radius: never blame an Ro the user did not set
        Ro = float(Ri) + defaults.WALL_MM
    _check("Ro", Ro, 0.0, defaults.MAX_LENGTH_MM, "mm", lo_inc=False)
    if not float(Ro) > float(Ri):
        raise ValueError(f"Ro = {float(Ro):g} mm must be larger than Ri = {float(Ri):g} mm "
                         f"(allowed range Ro > Ri)")
    _check("fibre_layer", fibre_layer, 0.0, inf, "mm", lo_inc=False)
    _check("mu_kpa", mu_kpa, 0.0, inf, "kPa", lo_inc=False)
    mu_l = mu_kpa if mu_limited_kpa is None else mu_limited_kpa
    mu_e = mu_kpa if mu_extensible_kpa is None else mu_extensible_kpa
    _check("mu_limited_kpa", mu_l, 0.0, inf, "kPa", lo_inc=False)
    _check("mu_extensible_kpa", mu_e, 0.0, inf, "kPa", lo_inc=False)
    _check("phi_bar_deg", phi_bar_deg, 0.0, 90.0, "deg", lo_inc=False, hi_inc=False)
    check_fibre_angles("alpha_deg", alpha_deg, "deg", one_angle_is_one_family=True)
    alpha = np.atleast_1d(np.asarray(alpha_deg, dtype=float))
    mat = get_material(fibre, law="linear fibre")
    E = mat.params.E if E_mpa is None else E_mpa
    _check("E_mpa", E, 0.0, inf, "MPa", lo_inc=False)
    _check("fibre_density", fibre_density, 0.0, inf, "fibres")
    f = lambda v: jnp.asarray(v, dtype=float)  # noqa: E731
    return BendingParams(f(Ri), f(Ro), f(fibre_layer), units.deg_to_rad(phi_bar_deg), units.kpa_to_mpa(mu_l),
                         units.kpa_to_mpa(mu_e), f(E), f(mat.params.radius), f(fibre_density),
                         units.deg_to_rad(alpha))


def validate_params(params: BendingParams) -> BendingParams:
    """Check a (possibly hand-built) :class:`BendingParams` (eager; skipped for traced leaves).

    Parameters
    ----------
    params : BendingParams
        Internal units (mm, MPa, rad); ``alpha`` shape (n_fam,), n_fam >= 1.

    Returns
    -------
    BendingParams
        ``params`` unchanged.

    Raises
    ------
    TypeError
        ``params`` is not a :class:`BendingParams`.
    ValueError
        Naming ``params.<field>``, its value and the allowed range.
    """
    if not isinstance(params, BendingParams):
        raise TypeError(f"params must be a softjax.bending.BendingParams, got {type(params).__name__}")
    inf = math.inf
    for name in ("Ri", "Ro", "fibre_layer", "r_f"):
        _check(f"params.{name}", getattr(params, name), 0.0, inf, "mm", lo_inc=False)
    for name in ("mu_limited", "mu_extensible", "E"):
        _check(f"params.{name}", getattr(params, name), 0.0, inf, "MPa", lo_inc=False)
    _check("params.phi_bar", params.phi_bar, 0.0, 0.5 * math.pi, "rad", lo_inc=False, hi_inc=False)
    _check("params.density", params.density, 0.0, inf, "fibres")
    check_fibre_angles("params.alpha", params.alpha, "rad")  # shape (n_fam,), n_fam >= 1
    try:
        ri, ro = float(params.Ri), float(params.Ro)
    except (TypeError, jax.errors.ConcretizationTypeError):
        return params
    if not ro > ri:
        raise ValueError(f"params.Ro = {ro:g} mm must be larger than params.Ri = {ri:g} mm "
                         f"(allowed range Ro > Ri)")
    return params
