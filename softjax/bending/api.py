"""Fibre-reinforced bending tube: solves, ramps, the limit search and the eager user-unit API.

Physics in :mod:`softjax.bending.model` (docs/physics.md section 3). This module implements the model
contract of :mod:`softjax.core.contract`:

* :func:`solve`, :func:`ramp`, :func:`limit_pressure`, :func:`solve_batch` and the checked helpers
  :func:`pressure_of_curvature`, :func:`top_line_length`, :func:`bottom_line_length` work in internal
  units (mm, MPa, rad), are pure, jittable (``opts`` static), vmappable and differentiable
  (implicit differentiation in :func:`softjax.core.solver.solve`); they assume validated input and
  flag (status fields, NaN) instead of raising;
* :func:`make_params`, :func:`validate_params`, :func:`describe`, :func:`state`, :func:`curvature`,
  :func:`bend_angle_deg`, :func:`bend_segment`, :func:`pressure_for_bend_kpa` are the eager API (mm,
  kPa, degrees): they validate and raise (:func:`state` is the contract's one eager path,
  :func:`softjax.core.contract.eager_state`, with the hooks :data:`EAGER`; :func:`curvature` raises
  through the same hooks).

The static configuration, :class:`Options`, is in :mod:`softjax.bending.options` (re-exported by
:mod:`softjax.bending.model`, whose kernels take it).

Admissibility and the limit (section 3.3). No state reaches ``kappa_0`` (:func:`max_curvature`), where
the strain-limited side is compressed through zero stretch; the quadrature does not see that point, so
a root solve could "converge" beyond it. :func:`limit_pressure` samples ``P(kappa)`` on
``kappa in [0, (1 - kappa_margin) kappa_0]`` (the covered range) and refines a first maximum with
:func:`softjax.core.continuation.first_maximum`; normally there is none (``found = False``) and ``load``
is ``P`` at the end of the covered range. A state is ``admissible`` when its smallest stretch is
positive, ``kappa`` lies in the covered range and (with no maximum found) ``P <= load``; ``stable``
when ``dP/dkappa > 0``; below the limit when no maximum was found or the state is stable and before it.

Root solve. The residual is ``(P(kappa) - P) / mu_bar`` and the unknown
``u = -log(1 - kappa / kappa_0)`` (:func:`softjax.bending.model.curvature_of_unknown`), so no Newton
iterate can pass ``kappa_0``: in ``y = kappa Ri`` (the code before issue 11) a Newton step could jump
past it and "converge" on a quadrature artefact (800 kPa at the thesis geometry, or moderate
pressures at small ``phi_bar`` where ``P(kappa)`` is concave). The start is the linearised
``P / P'(0)``, clamped to the covered range. The states of the old solve are unchanged to ~1e-14.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.bending.model import (
    CAPS,
    OPTIONS,
    QUAD,
    BendingParams,
    Options,
    Quadrature,
    Section,
    admissible_curvature,
    cap_integral,
    cap_moment,
    check_options,
    fibre_fractions,
    inverse_pressure,
    kappa_of_u,
    lever_arm,
    material_moment,
    max_curvature,
    min_stretch,
    mu_bar,
    pressure_and_slope,
    quadrature_points,
    section,
    section_pressure,
    section_residual,
    sigma_zz_elastomer,
    sigma_zz_fibre_layer,
    unknown_of_curvature,
    unknown_of_section_curvature,
)
from softjax.bending.options import OPTION_RULES
from softjax.core import defaults, units
from softjax.core.continuation import LimitPoint, first_maximum
from softjax.core.contract import (
    POSITIVE,
    EagerCall,
    EagerHooks,
    Output,
    Sweepable,
    caption_number,
    caption_value,
    eager_state,
    fibre_angle_access,
    fibre_caption,
    field_access,
    jit_with_options,
    ok_flag,
    raise_not_ok,
)
from softjax.core.errors import InadmissibleError, LimitPointError
from softjax.core.solver import attach as _attach
from softjax.core.solver import solve as _root_solve
from softjax.core.validation import check_broadcast, check_fibre_angles, check_number, check_range
from softjax.materials import LIBRARY, get_material

__all__ = [
    # the model contract
    "Options", "Params", "State", "Result", "make_params", "validate_params", "solve", "ramp",
    "limit_pressure", "state", "describe", "OUTPUTS", "SWEEPABLE", "EAGER", "OPTION_RULES", "check_options",
    # types and configuration
    "BendingParams", "BendState", "BendResult", "Curvature", "BendSegment", "Quadrature", "QUAD", "CAPS",
    # batched / jittable helpers (internal units)
    "solve_batch", "max_curvature", "admissible_curvature", "min_stretch", "pressure_of_curvature",
    "top_line_length", "bottom_line_length",
    # eager user-unit helpers
    "curvature", "bend_angle_deg", "bend_segment", "pressure_for_bend_kpa",
    # physics (softjax.bending.model)
    "mu_bar", "fibre_fractions", "sigma_zz_elastomer", "sigma_zz_fibre_layer", "lever_arm",
    "quadrature_points", "material_moment", "cap_integral", "cap_moment", "inverse_pressure",
]


class BendState(NamedTuple):
    """Equilibrium of the bending tube (internal units); fields gain a leading axis when batched.

    Attributes
    ----------
    kappa : jax.Array
        Curvature, rad/mm.
    min_stretch : jax.Array
        Smallest axial stretch in the section (:func:`min_stretch`), dimensionless.
    converged, residual_norm, iterations, stable, admissible, ok : jax.Array
        The contract's status fields (:data:`softjax.core.contract.STATUS_FIELDS`); the residual is
        ``(P(kappa) - P) / mu_bar``.
    """

    kappa: jax.Array
    min_stretch: jax.Array
    converged: jax.Array
    residual_norm: jax.Array
    iterations: jax.Array
    stable: jax.Array
    admissible: jax.Array
    ok: jax.Array


class BendResult(NamedTuple):
    """Eager result of :func:`state` (Python scalars, user units).

    kappa_rad_per_mm, kappa_deg_per_mm: curvature; pressure_kpa: the pressure asked; limit_kpa: the
    limit pressure when a maximum was found, else None; max_kappa_deg_per_mm: the largest admissible
    curvature :func:`admissible_curvature`; min_stretch: smallest axial stretch; then the status fields.
    """

    kappa_rad_per_mm: float
    kappa_deg_per_mm: float
    pressure_kpa: float
    limit_kpa: float | None
    max_kappa_deg_per_mm: float
    min_stretch: float
    converged: bool
    residual_norm: float
    iterations: int
    stable: bool
    admissible: bool
    ok: bool


class Curvature(NamedTuple):
    """User-unit curvature at an array of pressures: rad/mm and deg/mm, the solves' converged flags and
    residual norms (every entry is ``ok``: :func:`curvature` raises otherwise)."""

    kappa_rad_per_mm: jax.Array
    kappa_deg_per_mm: jax.Array
    converged: jax.Array
    residual_norm: jax.Array


class BendSegment(NamedTuple):
    """A bent segment of initial length l0: bend angle (deg), top and bottom line lengths (mm)."""

    angle_deg: jax.Array
    top_mm: jax.Array
    bottom_mm: jax.Array


Params = BendingParams
State = BendState
Result = BendResult


# --------------------------------------------------------------------------------------------
# parameters
# --------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------
# limit search, flags and solves (internal units, jittable)
# --------------------------------------------------------------------------------------------


class _Bounds(NamedTuple):
    """What a state is checked against: found (a pressure maximum exists), kappa_lim (curvature at it,
    inf if none), kappa_cov (end of the covered range) and p_cov (largest pressure there when no
    maximum was found, else inf)."""

    found: jax.Array
    kappa_lim: jax.Array
    kappa_cov: jax.Array
    p_cov: jax.Array


def _bounds(sec: Section, opts: Options, limit: LimitPoint | None) -> _Bounds:
    k_cov = sec.kappa_0 * (1.0 - opts.kappa_margin)  # admissible_curvature
    if limit is None:
        return _Bounds(jnp.asarray(False), jnp.asarray(jnp.inf), k_cov, section_pressure(sec, k_cov))
    found = jnp.asarray(limit.found, bool)
    return _Bounds(found, jnp.where(found, limit.control, jnp.inf),
                   jnp.where(found, k_cov, jnp.minimum(k_cov, limit.control)),
                   jnp.where(found, jnp.inf, limit.load))


def _sample(sec: Section, opts: Options):
    """``P(kappa)`` and ``dP/dkappa`` at ``kappa_0 (1 - margin^t)``, ``t`` equally spaced in [0, 1]:
    equally spaced in ``-log(1 - kappa/kappa_0)``, dense where P rises steeply; the last sample is the
    covered end. Returns (kappas, loads, slopes), each (n_limit,); one pass of the compact
    value-and-slope kernel (:func:`softjax.bending.model.pressure_and_slope`) per sample. The sample
    curvatures do not depend on the fibre angles (nor does the elastomer part of the section), so under
    ``vmap`` over angles only the fibre terms are evaluated per angle."""
    frac = 1.0 - float(opts.kappa_margin) ** np.linspace(0.0, 1.0, int(opts.n_limit))
    kappas = sec.kappa_0 * frac
    loads, slopes = jax.vmap(lambda k: pressure_and_slope(sec, k))(kappas)
    return kappas, loads, slopes


def _no_limit() -> LimitPoint:
    nan = jnp.asarray(jnp.nan)
    return LimitPoint(jnp.asarray(False), nan, nan, jnp.full((1,), jnp.nan))


def _slope(sec: Section, kappa):
    """``dP/dkappa`` (MPa mm) at ``kappa`` (one forward-mode pass through the compact integrand)."""
    return jax.jvp(lambda k: section_pressure(sec, k), (kappa,), (jnp.ones_like(kappa),))[1]


_RTOL = 1e-9  # rounding allowance of the covered-range comparisons


def _cold_guess(pressure, slope0, kappa_cov):
    """Start of a solve without a warm start: the linearised ``P / P'(0)``, clamped to the covered range."""
    k_lin = pressure / slope0
    return jnp.where(k_lin <= kappa_cov, k_lin, kappa_cov)


def _in_range(params, kappa, b: _Bounds):
    return jnp.isfinite(kappa) & (min_stretch(params, kappa) > 0) & (kappa <= b.kappa_cov * (1.0 + _RTOL))


def _solve_from(params: BendingParams, sec: Section, pressure, kappa_guess, opts: Options,
                b: _Bounds) -> BendState:
    """Newton from the curvature ``kappa_guess`` in ``u = -log(1 - kappa / kappa_0)``, then the status
    (``sec``: the :class:`Section` tables of ``params``)."""
    u0 = jax.lax.stop_gradient(unknown_of_curvature(params, kappa_guess))
    u0 = jnp.atleast_1d(jnp.where(jnp.isfinite(u0), u0, 0.0))  # a guess past a bound: straight start
    sol = _root_solve(section_residual, u0, (sec, pressure), opts.solver)
    kappa = kappa_of_u(sec.kappa_0, sec.kappa_rev, sol.y[0])
    stable = _slope(sec, jax.lax.stop_gradient(kappa)) > 0
    admissible = _in_range(params, kappa, b) & (pressure <= b.p_cov * (1.0 + _RTOL))
    below = ~b.found | (stable & (kappa <= b.kappa_lim))
    return BendState(kappa, min_stretch(params, kappa), sol.converged, sol.residual_norm, sol.iterations,
                     stable, admissible, ok_flag(sol.converged, stable, admissible, below))


def solve(params: BendingParams, pressure, *, y0=None, limit: LimitPoint | None = None,
          opts: Options = OPTIONS) -> BendState:
    """Curvature ``kappa(P)`` at the internal pressure ``pressure`` (docs/physics.md section 3.2).

    Scalar root of ``(P(kappa) - P) / mu_bar`` in ``u = -log(1 - kappa / kappa_0)`` (every iterate
    below ``kappa_0``) through :func:`softjax.core.solver.solve`. Jittable (``opts`` static),
    vmappable; implicit derivatives of ``kappa`` w.r.t. ``params`` and ``pressure``. Assumes validated
    input (``P >= 0``).

    Parameters
    ----------
    params : BendingParams
    pressure : float
        Pressure, MPa (scalar).
    y0 : float, optional
        Starting curvature, rad/mm (a warm start); default the linearised ``P / P'(0)`` clamped to
        the covered range.
    limit : softjax.core.continuation.LimitPoint, optional
        :func:`limit_pressure` of ``params``: ``ok`` then also requires the state to lie before a found
        pressure maximum (stable and ``kappa <= limit.control``), and with none found ``P`` at most
        ``limit.load`` for ``admissible`` (the contract's rule, :mod:`softjax.core.contract`; as in
        :func:`ramp` and :func:`state`). Without it no maximum is searched (``below_limit`` is True:
        ``P(kappa)`` has none on the covered range for ordinary parameters, and the search costs
        several solves); admissibility (positive stretch, ``kappa`` and ``P`` inside the covered range)
        and stability are always checked.
    opts : Options
        Static configuration.

    Returns
    -------
    BendState
        Scalar fields; ``ok`` only for a converged, stable, admissible state (below the limit).
    """
    opts = check_options(opts)
    pressure = jnp.asarray(pressure, dtype=float)
    sec = section(params, opts=opts)
    b = _bounds(sec, opts, limit)
    if y0 is None:
        guess = _cold_guess(pressure, _slope(sec, jnp.zeros(())), b.kappa_cov)
    else:
        guess = jnp.minimum(jnp.reshape(jnp.asarray(y0, dtype=float), ()), b.kappa_cov)
    return _solve_from(params, sec, pressure, guess, opts, b)


def limit_pressure(params: BendingParams, *, opts: Options = OPTIONS) -> LimitPoint:
    """First maximum of ``P(kappa)`` on the covered range ``kappa in [0, (1 - kappa_margin) kappa_0]``.

    ``opts.n_limit`` samples (dense near ``kappa_0``), the first decrease refined as the root of
    ``dP/dkappa`` (:func:`softjax.core.continuation.first_maximum`). Jittable, vmappable.

    Parameters
    ----------
    params : BendingParams
    opts : Options

    Returns
    -------
    softjax.core.continuation.LimitPoint
        ``found``; ``control``: curvature at the maximum (rad/mm), or the end of the covered range when
        none was found; ``load``: the maximum pressure (MPa), or ``P`` at the end of the covered range
        (larger pressures give no admissible state); ``y``: ``(kappa,)`` there.
    """
    opts = check_options(opts)
    return _limit_search(section(params, opts=opts), opts)[0]


def _limit_search(sec: Section, opts: Options):
    """(LimitPoint, kappa samples, P samples, dP/dkappa samples, each (n_limit,)): :func:`limit_pressure`
    with the samples of ``P(kappa)`` it searched (which :func:`ramp` starts its states from); ``sec``
    the :class:`Section` tables of the parameters.

    Without a decrease among the samples (the ordinary case) no maximum can be found and the result
    is written down from the samples (``found = False``, ``load`` the largest sample, ``control`` the
    last one); only with a decrease :func:`softjax.core.continuation.first_maximum` refines it (in a
    gated loop that runs no trip otherwise, also under ``vmap``: its refinement loop would otherwise
    bisect a bracket that cannot contain a maximum, ~40 evaluations per angle). The refinement runs
    without derivatives; the load at the refined maximum is evaluated again outside it, so the limit's
    derivatives are those of :func:`first_maximum` with ``attach``."""
    kappas, loads, slopes = _sample(sec, opts)
    n = loads.shape[0]
    valid = jnp.cumprod(jnp.isfinite(loads).astype(jnp.int32)).astype(bool)
    has_dec = jnp.any((loads[1:] < loads[:-1]) & valid[1:])
    last = kappas[jnp.max(jnp.where(valid, jnp.arange(n), 0))]
    fixed = jax.lax.stop_gradient((sec, kappas, loads))

    def refine(c):
        # every input through the loop flag: XLA would otherwise hoist the loop-invariant refinement out
        # of the gated loop (and run it always)
        sec_, ks, ls = jax.tree_util.tree_map(lambda x: jnp.where(c[0], x, jnp.nan), fixed)

        def load_of_control(k):
            return section_pressure(sec_, k), jnp.atleast_1d(k), jnp.asarray(True)

        def attach(k, y):
            return section_pressure(sec_, k), jnp.atleast_1d(k)

        lp = first_maximum(load_of_control, ks, ls, jnp.isfinite(ls), n_bisect=int(opts.n_bisect),
                           attach=attach, y_like=jnp.zeros(1))
        return jnp.asarray(False), lp.found, lp.control

    _, found, ctl = jax.lax.while_loop(lambda c: c[0], refine,
                                       (has_dec, jnp.asarray(False), jax.lax.stop_gradient(last)))
    found = found & has_dec
    control = jnp.where(found, ctl, last)
    load = jnp.where(found, section_pressure(sec, jnp.where(found, ctl, last)),
                     jnp.max(jnp.where(valid, loads, -jnp.inf)))
    return LimitPoint(found, control, load, jnp.atleast_1d(control)), kappas, loads, slopes


def _guess_from_samples(kappas, loads, slopes, pressure, kappa_cov):
    """Curvature at ``pressure`` from the samples of ``P(kappa)`` that bracket it on their rising part
    (before the first decrease): the cubic Hermite interpolant of ``kappa(P)`` with the tangents
    ``dkappa/dP = 1 / (dP/dkappa)`` of the samples (the implicit-function tangent of the residual,
    so Newton starts within O(h^4) of the root), linear in P where a bracketing slope is not positive
    and finite; past the rising part, its last sample; clamped to the covered range."""
    rising = jnp.cumprod((jnp.isfinite(loads) & jnp.concatenate(
        [jnp.array([True]), loads[1:] >= loads[:-1]])).astype(jnp.int32)).astype(bool)
    above = rising & (loads >= pressure)
    j = jnp.argmax(above)
    i = jnp.maximum(j - 1, 0)
    dp = loads[j] - loads[i]
    t = jnp.clip(jnp.where(dp > 0, (pressure - loads[i]) / jnp.where(dp > 0, dp, 1.0), 1.0), 0.0, 1.0)
    last = jnp.max(jnp.where(rising, jnp.arange(loads.shape[0]), 0))
    k_lin = kappas[i] + t * (kappas[j] - kappas[i])
    si, sj = slopes[i], slopes[j]
    hermite = (si > 0) & (sj > 0) & jnp.isfinite(si) & jnp.isfinite(sj) & (dp > 0)
    # h01 = t^2 (3 - 2t) on the end values, h10 = t (1 - t)^2 and h11 = t^2 (t - 1) on dp * tangents
    ti = jnp.where(hermite, dp / jnp.where(hermite, si, 1.0), 0.0)
    tj = jnp.where(hermite, dp / jnp.where(hermite, sj, 1.0), 0.0)
    k_cub = (kappas[i] + t * t * (3.0 - 2.0 * t) * (kappas[j] - kappas[i])
             + t * (1.0 - t) * ((1.0 - t) * ti - t * tj))
    k_in = jnp.where(hermite & jnp.isfinite(k_cub), k_cub, k_lin)
    k = jnp.where(jnp.any(above), k_in, kappas[last])
    return jax.lax.stop_gradient(jnp.minimum(k, kappa_cov))


N_CHEB = 16
"""Degree of the Chebyshev interpolant of ``P(kappa)`` from which :func:`ramp` starts its states."""
N_POLY = 5
"""Newton steps on that interpolant per state (no model evaluation)."""

_T = -np.cos(np.pi * np.arange(N_CHEB + 1) / N_CHEB)  # Chebyshev-Lobatto nodes on [-1, 1], ascending
# values at the nodes -> Chebyshev coefficients (the discrete cosine transform of the Lobatto rule)
_CHEB = (2.0 / N_CHEB) * np.cos(np.outer(np.arange(N_CHEB + 1), np.arccos(_T)))
_CHEB[:, [0, -1]] *= 0.5
_CHEB[[0, -1], :] *= 0.5


def _cheb_value_and_slope(c, t):
    """``sum c_k T_k(t)`` and its t-derivative (``T_k' = k U_{k-1}``) by the three-term recurrences."""
    t0, t1, u0, u1 = jnp.ones_like(t), t, jnp.zeros_like(t), jnp.ones_like(t)
    p, dp = c[0] + c[1] * t, c[1] * jnp.ones_like(t)
    for k in range(2, c.shape[0]):
        t0, t1 = t1, 2.0 * t * t1 - t0
        u0, u1 = u1, 2.0 * t * u1 - u0
        p, dp = p + c[k] * t1, dp + (k * c[k]) * u1
    return p, dp


def _range_top(sec, kappas, loads, slopes, p_top, kappa_cov):
    """Curvature of the largest pressure of a ramp, from the limit search's samples and two Newton
    steps (clamped to the covered range): the end of the interval the starts are interpolated on."""
    k = _guess_from_samples(kappas, loads, slopes, p_top, kappa_cov)
    for _ in range(2):
        p, dp = pressure_and_slope(sec, k)
        step = (p - p_top) / jnp.where(dp > 0, dp, jnp.inf)
        k = jnp.clip(k - step, 0.5 * k, jnp.minimum(2.0 * k, kappa_cov))
    return jax.lax.stop_gradient(k)


def _start_curvatures(sec, kappas, loads, slopes, pressures, kappa_cov):
    """Start of every state of a ramp: the root of the degree-``N_CHEB`` Chebyshev interpolant of
    ``P(kappa)`` on ``[0, kappa_top]`` (``kappa_top``: the ramp's largest pressure,
    :func:`_range_top`), found by ``N_POLY`` Newton steps on the interpolant from the piecewise-linear
    inverse of its node values. ``P`` is analytic well beyond that interval (the nearest singularity is
    the zero stretch of the extensible side at ``kappa = -1 / d_max``), so the start lies within
    rounding of the root for ordinary ramps; one evaluation of the model then checks it."""
    top = _range_top(sec, kappas, loads, slopes, jnp.max(pressures), kappa_cov)
    top = jnp.where(top > 0, top, kappa_cov * 1e-3)
    nodes = 0.5 * top * (1.0 + _T)
    vals = jax.lax.stop_gradient(jax.vmap(lambda k: pressure_and_slope(sec, k)[0])(nodes))
    c = jnp.asarray(_CHEB) @ vals
    T = jnp.asarray(_T)

    def one(P):
        j = jnp.clip(jnp.sum(vals[1:-1] <= P), 0, N_CHEB - 1)  # node interval [j, j + 1] (monotone values)
        dv = vals[j + 1] - vals[j]
        t = T[j] + (T[j + 1] - T[j]) * jnp.clip((P - vals[j]) / jnp.where(dv > 0, dv, 1.0), 0.0, 1.0)
        for _ in range(N_POLY):
            p, dp = _cheb_value_and_slope(c, t)
            t = jnp.clip(t - (p - P) / jnp.where(dp > 0, dp, jnp.inf), -1.0, 1.5)
        return jnp.minimum(0.5 * top * (1.0 + t), kappa_cov)

    return jax.lax.stop_gradient(jax.vmap(one)(pressures))


class _Cell(NamedTuple):
    """What the map solve of one state carries (no derivatives): the unknown ``u`` and the status."""

    u: jax.Array
    converged: jax.Array
    residual_norm: jax.Array
    iterations: jax.Array
    stable: jax.Array


def _check_start(sec: Section, pressure, kappa, opts: Options) -> _Cell:
    """One evaluation of the model at the start ``kappa``: ``converged`` is the solver's test
    (``|(P(kappa) - P) / mu_bar| <= tol``, finite), ``stable`` the sign of ``dP/dkappa`` there, and the
    state is the start plus one Newton step in ``u`` (the polishing step of
    :func:`softjax.core.solver.solve`: a converged start is within ``tol`` of the root, the step
    brings it to rounding)."""
    p, dp = pressure_and_slope(sec, kappa)
    r = (p - pressure) / sec.mu_bar
    u = unknown_of_section_curvature(sec, kappa)
    dk_du = jnp.where(kappa >= 0, sec.kappa_0 - kappa, kappa + sec.kappa_rev)
    du = r * sec.mu_bar / (dp * dk_du)
    rn = jnp.abs(r)
    conv = (rn <= opts.solver.tol) & jnp.isfinite(rn) & jnp.isfinite(du)
    return _Cell(jnp.where(conv, u - du, u), conv, rn, jnp.ones((), jnp.int32), dp > 0)


def _ramp_states(params: BendingParams, sec: Section, pressures, opts: Options, b: _Bounds,
                 samples) -> BendState:
    """States of :func:`ramp` (with the limit search's ``samples``): every start from
    :func:`_start_curvatures`, checked by one model evaluation (:func:`_check_start`); a state whose
    start does not pass the solver's test is solved by :func:`softjax.core.solver.solve` from the
    Hermite start of the samples (:func:`_guess_from_samples`), exactly as before, in a loop gated on
    such a state (no trip, also under ``vmap``, when every start passes). Derivatives: the implicit ones
    of :func:`softjax.core.solver.solve` (:func:`softjax.core.solver.attach` at the found root)."""
    kappas, loads, slopes = samples
    sec0 = jax.lax.stop_gradient(sec)
    P0 = jax.lax.stop_gradient(pressures)
    starts = _start_curvatures(sec0, *jax.lax.stop_gradient((kappas, loads, slopes)), P0,
                               jax.lax.stop_gradient(b.kappa_cov))
    cells = jax.vmap(lambda P, k: _check_start(sec0, P, k, opts))(P0, starts)

    def fallback(c):
        todo, cur = c
        # every input through the loop flag: XLA would otherwise hoist the loop-invariant solves out of
        # the gated loop (and run them always)
        ks, ls, ss, k_cov, sec_, ps = jax.tree_util.tree_map(
            lambda x: jnp.where(todo, x, jnp.nan),
            jax.lax.stop_gradient((kappas, loads, slopes, b.kappa_cov, sec0, P0)))

        def one(P):
            g = _guess_from_samples(ks, ls, ss, P, k_cov)
            u0 = unknown_of_section_curvature(sec_, g)
            u0 = jnp.atleast_1d(jnp.where(jnp.isfinite(u0), u0, 0.0))
            sol = _root_solve(section_residual, u0, (sec_, P), opts.solver)
            kappa = kappa_of_u(sec_.kappa_0, sec_.kappa_rev, sol.y[0])
            return _Cell(sol.y[0], sol.converged, sol.residual_norm, sol.iterations, _slope(sec_, kappa) > 0)

        old = jax.vmap(one)(ps)
        keep = cur.converged
        return jnp.asarray(False), jax.tree_util.tree_map(lambda a, o: jnp.where(keep, a, o), cur, old)

    _, cells = jax.lax.while_loop(lambda c: c[0], fallback, (~jnp.all(cells.converged), cells))

    def finish(P, cell):
        u = _attach(section_residual, jnp.atleast_1d(cell.u), (sec, P))
        kappa = kappa_of_u(sec.kappa_0, sec.kappa_rev, u[0])
        admissible = _in_range(params, kappa, b) & (P <= b.p_cov * (1.0 + _RTOL))
        below = ~b.found | (cell.stable & (kappa <= b.kappa_lim))
        return BendState(kappa, min_stretch(params, kappa), cell.converged, cell.residual_norm,
                         cell.iterations, cell.stable, admissible,
                         ok_flag(cell.converged, cell.stable, admissible, below))

    return jax.vmap(finish)(pressures, cells)


def ramp(params: BendingParams, pressures, *, opts: Options = OPTIONS):
    """States along ascending pressures on the loaded branch, with the limit point.

    With ``opts.check_limit`` (default) every state starts from the limit search's samples of
    ``P(kappa)`` interpolated at its pressure, all pressures at once. Without it, a warm-started
    ``lax.scan``: the first state starts as :func:`solve` does, later ones from the secant through
    the last two good (converged, admissible) states (after one good state: the larger of its
    curvature and the linearised start). Starts are clamped to the covered range. Jittable,
    vmappable; each state equals :func:`solve` with ``limit=`` the returned limit point, to the
    solver tolerance.

    Parameters
    ----------
    params : BendingParams
    pressures : array_like, shape (m,)
        Ascending pressures, MPa.
    opts : Options
        With ``opts.check_limit = False`` no maximum is searched and the returned LimitPoint is
        ``(False, nan, nan, nan)``.

    Returns
    -------
    states : BendState
        Fields of shape (m,); states past the limit or outside the covered range are flagged.
    limit : softjax.core.continuation.LimitPoint
        As :func:`limit_pressure`.
    """
    opts = check_options(opts)
    pressures = jnp.asarray(pressures, dtype=float)
    sec = section(params, opts=opts)
    if opts.check_limit:
        # the limit search samples P(kappa) along the branch: every state starts from those samples
        # interpolated at its pressure, all pressures at once
        lp, kappas, loads, slopes = _limit_search(sec, opts)
        b = _bounds(sec, opts, lp)
        return _ramp_states(params, sec, pressures, opts, b, (kappas, loads, slopes)), lp
    lp = _no_limit()
    b = _bounds(sec, opts, None)
    slope0 = _slope(sec, jnp.zeros(()))

    def step(carry, P):
        k1, p1, k2, p2, n_ok = carry
        cold = _cold_guess(P, slope0, b.kappa_cov)
        dp = p1 - p2
        use = (n_ok >= 2) & (dp != 0)
        secant = k1 + (k1 - k2) * ((P - p1) / jnp.where(use, dp, 1.0))
        guess = jnp.where(use & jnp.isfinite(secant), secant, jnp.maximum(k1, cold))
        guess = jnp.minimum(jnp.where(n_ok == 0, cold, guess), b.kappa_cov)
        st = _solve_from(params, sec, P, guess, opts, b)
        good = st.converged & st.admissible
        new = (jnp.where(good, st.kappa, k1), jnp.where(good, P, p1), jnp.where(good, k1, k2),
               jnp.where(good, p1, p2), n_ok + good.astype(jnp.int32))
        return new, st

    zero = jnp.zeros(())
    _, states = jax.lax.scan(step, (zero, zero, zero, zero, jnp.asarray(0, jnp.int32)), pressures)
    return states, lp


def _batch_leaf(x, base_ndim, n):
    x = jnp.asarray(x, dtype=float)
    return x if x.ndim > base_ndim else jnp.broadcast_to(x, (n,) + x.shape)


@functools.partial(jax.jit, static_argnames=("batch_size", "opts"))
def solve_batch(params: BendingParams, pressure, *, batch_size: int = 16, opts: Options = OPTIONS,
                limit: LimitPoint | None = None) -> BendState:
    """Many independent :func:`solve` calls (jitted).

    Parameters
    ----------
    params : BendingParams
        A leaf is per state if it has a leading (N,) axis (``alpha`` (N, n_fam)), else shared.
    pressure : array_like, shape (N,)
        Pressures, MPa.
    batch_size : int
        ``lax.map`` over chunks of this many vmapped solves (on CPU chunks of ~16 are several times
        faster than one vmap over everything: the while loops stop per chunk).
    opts : Options
    limit : softjax.core.continuation.LimitPoint, optional
        One limit point shared by every state (as in :func:`solve`; only for shared params).

    Returns
    -------
    BendState
        Fields of shape (N,).
    """
    pressure = jnp.asarray(pressure, dtype=float)
    n = pressure.shape[0]
    pb = BendingParams(*(_batch_leaf(x, 1 if name == "alpha" else 0, n)
                         for name, x in zip(BendingParams._fields, params)))
    return jax.lax.map(lambda a: solve(a[0], a[1], opts=opts, limit=limit), (pb, pressure),
                       batch_size=batch_size)


def _kappa_admissible(params, kappa, opts):
    return (min_stretch(params, kappa) > 0) & (kappa <= admissible_curvature(params, opts=opts))


def pressure_of_curvature(params: BendingParams, kappa, *, opts: Options = OPTIONS):
    """Explicit inverse model ``P(kappa)`` (MPa), NaN where ``kappa`` is not admissible.

    Parameters
    ----------
    params : BendingParams
    kappa : float
        Curvature, rad/mm (scalar; vmap for arrays).
    opts : Options

    Returns
    -------
    jax.Array
        Pressure, MPa; NaN when the smallest stretch is not positive or ``kappa`` exceeds
        :func:`admissible_curvature`. No check against a pressure maximum (:func:`limit_pressure`).
    """
    kappa = jnp.asarray(kappa, dtype=float)
    return jnp.where(_kappa_admissible(params, kappa, opts), inverse_pressure(params, kappa, opts=opts),
                     jnp.nan)


def top_line_length(params: BendingParams, kappa, l0, *, opts: Options = OPTIONS):
    """Top line (``phi = pi``, ``rho = Ri``) of a segment of initial length ``l0``:
    ``l0 + Ri psi (cos phi_bar + 1)``, ``psi = kappa l0`` (A.5.2, docs/physics.md section 3.4).

    Parameters
    ----------
    params : BendingParams
    kappa : array_like
        Curvature, rad/mm.
    l0 : array_like
        Initial length, mm.
    opts : Options
        Its ``kappa_margin`` sets the admissible range.

    Returns
    -------
    jax.Array
        Length, mm; NaN where ``kappa`` is not admissible.
    """
    kappa = jnp.asarray(kappa, dtype=float)
    top = l0 + params.Ri * kappa * l0 * (jnp.cos(params.phi_bar) + 1.0)
    return jnp.where(_kappa_admissible(params, kappa, opts), top, jnp.nan)


def bottom_line_length(params: BendingParams, kappa, l0, *, opts: Options = OPTIONS):
    """Bottom line (``phi = 0``, ``rho = Ri``): ``l0 - Ri psi (1 - cos phi_bar)``, ``psi = kappa l0`` (mm).

    Parameters and NaN rule as :func:`top_line_length`.
    """
    kappa = jnp.asarray(kappa, dtype=float)
    bottom = l0 - params.Ri * kappa * l0 * (1.0 - jnp.cos(params.phi_bar))
    return jnp.where(_kappa_admissible(params, kappa, opts), bottom, jnp.nan)


# --------------------------------------------------------------------------------------------
# eager, validated user-unit API (kPa, degrees, mm)
# --------------------------------------------------------------------------------------------

# Each function of the contract is jitted as a whole (``opts`` static): called eagerly (a notebook,
# a script) it is one compiled program per (opts, shapes), reused for every new parameter value,
# never op-by-op dispatch; inside other jitted code it simply inlines.
solve = jit_with_options(solve, Options)
ramp = jit_with_options(ramp, Options)
limit_pressure = jit_with_options(limit_pressure, Options)

_SOLVE_JIT, _LIMIT_JIT = solve, limit_pressure
_BOUNDS_JIT = jax.jit(lambda p, opts: (max_curvature(p), admissible_curvature(p, opts=opts)),
                      static_argnames="opts")
_p_of_k_many = jax.jit(lambda p, k, opts: jax.vmap(lambda kk: inverse_pressure(p, kk, opts=opts))(k),
                       static_argnames="opts")

_WHAT = "bending tube"


def _deg(k_rad) -> float:
    return float(units.rad_to_deg(float(k_rad)))


def _bound_text(params, opts) -> str:
    k0, k_cov = (float(x) for x in _BOUNDS_JIT(params, opts))
    return (f"the largest admissible curvature is {_deg(k_cov):.4g} deg/mm (smallest stretch "
            f"{opts.kappa_margin:g}; zero stretch on the strain-limited side at kappa_0 = "
            f"{_deg(k0):.4g} deg/mm)")


def _eager_solve(params, P, opts, ctx):
    lp = _LIMIT_JIT(params, opts=opts)
    return _SOLVE_JIT(params, np.float64(P), opts=opts, limit=lp), lp


def _refuse_uncovered(call: EagerCall) -> None:
    """Above the covered range (no maximum found): an InadmissibleError naming the range's end."""
    lp = call.limit
    load_kpa = float(units.mpa_to_kpa(float(lp.load)))
    if not bool(lp.found) and call.pressure_kpa > load_kpa * (1.0 + _RTOL):
        raise InadmissibleError(
            f"{_WHAT}: P = {call.pressure_kpa:g} kPa is above {load_kpa:.4g} kPa, the pressure at the end "
            f"of the covered range: no admissible state ({_bound_text(call.params, call.opts)})")


def _inadmissible_reason(call: EagerCall) -> str:
    st = call.state
    return (f"kappa = {_deg(st.kappa):.4g} deg/mm, smallest stretch {float(st.min_stretch):.3g}; "
            f"{_bound_text(call.params, call.opts)}")


def _result(call: EagerCall) -> BendResult:
    st = call.state
    k_cov = float(_BOUNDS_JIT(call.params, call.opts)[1])
    return BendResult(float(st.kappa), _deg(st.kappa), call.pressure_kpa, call.limit_kpa, _deg(k_cov),
                      float(st.min_stretch), bool(st.converged), float(st.residual_norm), int(st.iterations),
                      bool(st.stable), bool(st.admissible), bool(st.ok))


EAGER = EagerHooks(check_options=check_options, validate_params=validate_params, solve=_eager_solve,
                   what=lambda call: _WHAT, result=_result, refuse=_refuse_uncovered,
                   inadmissible_reason=_inadmissible_reason)
"""The bending tube's hooks of the one eager path (:func:`softjax.core.contract.eager_state`)."""


def state(params: BendingParams, pressure_kpa, *, opts: Options = OPTIONS) -> BendResult:
    """Validated equilibrium at ``pressure_kpa`` in user units (eager).

    Parameters
    ----------
    params : BendingParams
        Checked with :func:`validate_params`.
    pressure_kpa : float
        Pressure, kPa (>= 0; one number, not a list or array: use :func:`curvature` for many).
    opts : Options

    Returns
    -------
    BendResult
        Python scalars; always ``ok``.

    Raises
    ------
    ValueError
        Bad parameters or pressure (e.g. "pressure_kpa must be a single number (kPa), not a list or
        array; got [10, 20]").
    TypeError
        ``params`` is not a :class:`BendingParams` or ``opts`` not an :class:`Options`.
    softjax.core.errors.InadmissibleError
        The pressure is above the covered range, or the state is compressed through zero stretch.
    softjax.core.errors.LimitPointError, ConvergenceError, UnstableError
        Through :func:`softjax.core.contract.raise_for`.
    """
    return eager_state(EAGER, params, pressure_kpa, opts)


def curvature(params: BendingParams, pressure_kpa, *, opts: Options = OPTIONS) -> Curvature:
    """Curvature at pressure(s) ``pressure_kpa`` (kPa, scalar or array, >= 0): rad/mm and deg/mm.

    Parameters
    ----------
    params : BendingParams
        Checked with :func:`validate_params`.
    pressure_kpa : array_like
        Pressures, kPa.
    opts : Options

    Returns
    -------
    Curvature
        Arrays of the shape of ``pressure_kpa``.

    Raises
    ------
    ValueError
        Bad parameters or a negative / NaN pressure.
    softjax.core.errors.SoftjaxError
        For the first pressure whose state is not ``ok`` (as :func:`state`).
    """
    validate_params(params)
    opts = check_options(opts)
    _check("pressure_kpa", pressure_kpa, 0.0, math.inf, "kPa")
    p_kpa = np.asarray(pressure_kpa, dtype=float)
    p = units.kpa_to_mpa(pressure_kpa)
    lp = _LIMIT_JIT(params, opts=opts)
    st = solve_batch(params, jnp.ravel(p), opts=opts, limit=lp)
    ok = np.asarray(st.ok)
    if not ok.all():
        i = int(np.argmin(ok))
        one = jax.tree_util.tree_map(lambda v: v[i], st)
        p_i = float(np.broadcast_to(p_kpa, np.shape(p)).ravel()[i])
        limit_kpa = float(units.mpa_to_kpa(float(lp.load))) if bool(lp.found) else None
        raise_not_ok(EAGER, EagerCall(params, opts, None, p_i, float(units.kpa_to_mpa(p_i)), one, lp,
                                      limit_kpa))
    k = jnp.reshape(st.kappa, jnp.shape(p))
    return Curvature(k, units.rad_to_deg(k), jnp.reshape(st.converged, jnp.shape(p)),
                     jnp.reshape(st.residual_norm, jnp.shape(p)))


def _check_length(pressure_kpa, length_mm):
    """``length_mm`` > 0 and broadcastable with ``pressure_kpa``: refused before any solve."""
    _check("length_mm", length_mm, 0.0, math.inf, "mm", lo_inc=False)
    check_broadcast(("pressure_kpa", pressure_kpa), ("length_mm", length_mm))


def bend_angle_deg(params: BendingParams, pressure_kpa, length_mm, *, opts: Options = OPTIONS):
    """Bend angle ``psi = kappa l0`` (deg) of a segment of initial length ``length_mm`` at ``pressure_kpa``.

    Parameters
    ----------
    params : BendingParams
        Checked with :func:`validate_params`.
    pressure_kpa : array_like
        Pressures, kPa (>= 0).
    length_mm : array_like
        Initial lengths, mm (> 0); must broadcast with ``pressure_kpa``.
    opts : Options

    Returns
    -------
    jax.Array
        Bend angles, deg, of the broadcast shape of ``pressure_kpa`` and ``length_mm``.

    Raises
    ------
    ValueError
        A bad length, or ``pressure_kpa`` and ``length_mm`` that do not broadcast (naming both and their
        shapes; before any solve); otherwise as :func:`curvature`.
    softjax.core.errors.SoftjaxError
        As :func:`curvature`.
    """
    _check_length(pressure_kpa, length_mm)
    return curvature(params, pressure_kpa, opts=opts).kappa_deg_per_mm * jnp.asarray(length_mm, float)


def bend_segment(params: BendingParams, pressure_kpa, length_mm, *, opts: Options = OPTIONS) -> BendSegment:
    """Bend angle (deg) and top / bottom line lengths (mm) of a segment of initial length ``length_mm``.

    Parameters
    ----------
    params : BendingParams
        Checked with :func:`validate_params`.
    pressure_kpa : array_like
        Pressures, kPa (>= 0).
    length_mm : array_like
        Initial lengths, mm (> 0); must broadcast with ``pressure_kpa``.
    opts : Options

    Returns
    -------
    BendSegment
        Arrays of the broadcast shape of ``pressure_kpa`` and ``length_mm``.

    Raises
    ------
    ValueError
        A bad length, or ``pressure_kpa`` and ``length_mm`` that do not broadcast (naming both and their
        shapes; before any solve); otherwise as :func:`curvature`.
    softjax.core.errors.SoftjaxError
        As :func:`curvature`.
    """
    _check_length(pressure_kpa, length_mm)
    k = curvature(params, pressure_kpa, opts=opts).kappa_rad_per_mm
    l0 = jnp.asarray(length_mm, float)
    return BendSegment(units.rad_to_deg(k * l0), top_line_length(params, k, l0, opts=opts),
                       bottom_line_length(params, k, l0, opts=opts))


def pressure_for_bend_kpa(params: BendingParams, angle_deg, length_mm, *, opts: Options = OPTIONS):
    """Inverse model in user units: the pressure (kPa) that bends a segment of ``length_mm`` (mm, > 0) by
    ``angle_deg`` (deg, >= 0; arrays broadcast).

    Raises
    ------
    ValueError
        Bad parameters, angle or length, or ``angle_deg`` and ``length_mm`` that do not broadcast
        (naming both and their shapes).
    softjax.core.errors.InadmissibleError
        A bend beyond the largest admissible bend ``admissible_curvature * length``.
    softjax.core.errors.LimitPointError
        A bend past a pressure maximum of ``P(kappa)`` (none for ordinary parameters).
    """
    validate_params(params)
    opts = check_options(opts)
    _check("angle_deg", angle_deg, 0.0, math.inf, "deg")
    _check("length_mm", length_mm, 0.0, math.inf, "mm", lo_inc=False)
    check_broadcast(("angle_deg", angle_deg), ("length_mm", length_mm))
    ang, length = np.broadcast_arrays(np.asarray(angle_deg, float), np.asarray(length_mm, float))
    k = units.deg_to_rad(angle_deg) / jnp.asarray(length_mm, float)
    k0, k_cov = (float(x) for x in _BOUNDS_JIT(params, opts))
    kk = np.broadcast_to(np.asarray(k), ang.shape)
    bad = kk > k_cov
    if bad.any():
        i = int(np.argmax(bad.ravel()))
        a, L = float(ang.ravel()[i]), float(length.ravel()[i])
        raise InadmissibleError(
            f"{_WHAT}: no equilibrium bends a {L:g} mm segment by {a:g} deg (kappa = "
            f"{_deg(kk.ravel()[i]):.4g} deg/mm): the largest admissible bend of that length is "
            f"{_deg(k_cov) * L:.4g} deg "
            f"(kappa <= {_deg(k_cov):.4g} deg/mm; zero stretch on the strain-limited side at kappa_0 = "
            f"{_deg(k0):.4g} deg/mm)")
    lp = _LIMIT_JIT(params, opts=opts)
    if bool(lp.found) and (kk > float(lp.control)).any():
        i = int(np.argmax((kk > float(lp.control)).ravel()))
        p_max = float(units.mpa_to_kpa(float(lp.load)))
        raise LimitPointError(
            f"{_WHAT}: a bend of {float(ang.ravel()[i]):g} deg over {float(length.ravel()[i]):g} mm lies "
            f"past the pressure maximum P_max = {p_max:.4g} kPa at kappa = {_deg(lp.control):.4g} deg/mm",
            limit=p_max)
    return units.mpa_to_kpa(jnp.reshape(_p_of_k_many(params, jnp.ravel(k), opts=opts), jnp.shape(k)))


# --------------------------------------------------------------------------------------------
# what maps can show and sweep
# --------------------------------------------------------------------------------------------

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
