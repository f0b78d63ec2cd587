"""The bending tube's model contract (:mod:`softjax.core.contract`) and its eager user-unit API (mm,
kPa, degrees): :func:`state`, :func:`curvature`, :func:`bend_angle_deg`, :func:`bend_segment` and
:func:`pressure_for_bend_kpa`, which validate and raise.

:func:`state` is the contract's one eager path, :func:`softjax.core.contract.eager_state`, with the
hooks :data:`EAGER`; :func:`curvature` raises through the same hooks. Every name of the contract is
importable from here; each lives in the module of its concept:

* :mod:`softjax.bending.model` -- the physics (docs/physics.md section 3);
* :mod:`softjax.bending.options` -- the static configuration, :class:`Options` (re-exported by
  :mod:`softjax.bending.model`, whose kernels take it);
* :mod:`softjax.bending.params` -- :func:`make_params`, :func:`validate_params`;
* :mod:`softjax.bending.equilibrium` -- :func:`solve`, :func:`ramp`, :func:`limit_pressure`,
  :func:`solve_batch` and :class:`BendState`, in internal units (mm, MPa, rad), pure, jittable
  (``opts`` static), vmappable and differentiable, flagging instead of raising (admissibility, the
  limit search and the root solve are described there); their Newton starts in
  :mod:`softjax.bending.starts`;
* :mod:`softjax.bending.segment` -- the checked internal-unit helpers :func:`pressure_of_curvature`,
  :func:`top_line_length`, :func:`bottom_line_length` (NaN outside the admissible range);
* :mod:`softjax.bending.sweep` -- what maps show and sweep, :data:`OUTPUTS`, :data:`SWEEPABLE`,
  :func:`describe`.

The eager functions stay here with the jitted programs they call (``_SOLVE_JIT``, ``_LIMIT_JIT``,
``_BOUNDS_JIT``, ``_p_of_k_many``, :func:`solve_batch`), looked up in this module at each call.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.bending.equilibrium import RTOL, BendState, limit_pressure, ramp, solve, solve_batch
from softjax.bending.model import (
    CAPS,
    OPTIONS,
    QUAD,
    BendingParams,
    Options,
    Quadrature,
    admissible_curvature,
    cap_integral,
    cap_moment,
    check_options,
    fibre_fractions,
    inverse_pressure,
    lever_arm,
    material_moment,
    max_curvature,
    min_stretch,
    mu_bar,
    quadrature_points,
    sigma_zz_elastomer,
    sigma_zz_fibre_layer,
)
from softjax.bending.options import OPTION_RULES
from softjax.bending.params import make_params, validate_params
from softjax.bending.segment import bottom_line_length, pressure_of_curvature, top_line_length
from softjax.bending.sweep import OUTPUTS, SWEEPABLE, describe
from softjax.core import units
from softjax.core.contract import EagerCall, EagerHooks, eager_state, raise_not_ok
from softjax.core.errors import InadmissibleError, LimitPointError
from softjax.core.validation import check_broadcast, check_range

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
# eager, validated user-unit API (kPa, degrees, mm)
# --------------------------------------------------------------------------------------------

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
    if not bool(lp.found) and call.pressure_kpa > load_kpa * (1.0 + RTOL):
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
    check_range("pressure_kpa", pressure_kpa, 0.0, math.inf, "kPa")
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
    check_range("length_mm", length_mm, 0.0, math.inf, "mm", lo_inclusive=False)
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
    check_range("angle_deg", angle_deg, 0.0, math.inf, "deg")
    check_range("length_mm", length_mm, 0.0, math.inf, "mm", lo_inclusive=False)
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
