"""Textile bending actuator (docs/physics.md section 4): volume path, ballooning limit, pressure states.

The model (energy, volume, the two pressures, the residuals) is in :mod:`softjax.textile.model`; this
module solves it with the shared root solve (:func:`softjax.core.solver.solve`, implicit differentiation)
and the shared continuation (:mod:`softjax.core.continuation`), and implements the model contract of
:mod:`softjax.core.contract`. Static configuration is an :class:`Options` (pressure ``definition``
"hoop" | "energy", the volume path, solver, limit-refinement and quadrature sizes); jitted entry points take
it as a static argument (one compile per Options).

* :func:`volume_path`: stationary U on the family (the twisted torus segments of docs/physics.md
  section 4.7) at fixed V = v pi Ri^2 L, warm-started from the reference (0, 1, 1, 1, 0) upward
  (``lax.scan``). The unknowns are (c, a, b, k, t, lam_hat), t = tau Ri the twist, lam_hat P_s the
  Lagrange multiplier = the "energy" pressure dU/dV. The twist is free (no end torque); it is exactly 0
  when each knit's stiff direction lies on an axis (the default layout, wale along the axis) and not
  otherwise (a knit laid with its wale at an angle, ``make_params(top_wale_angle=...,
  bottom_wale_angle=...)``, or an off-axis ``top_stiff``/``bottom_stiff``). ``Options(twist=False)``
  solves the untwisted system (5 unknowns, t held at 0): the same states, faster, for a layout with
  every stiff direction and wale on the axes (:func:`softjax.textile.model.untwisted_layout`); for one
  that twists its states are flagged not admissible and the eager functions refuse it.
* :func:`limit_pressure`: the first maximum of p_hoop or p_energy along that path
  (:func:`softjax.core.continuation.first_maximum`), the ballooning pressure P_crit.
* :func:`solve` / :func:`ramp`: pressure-controlled states on the loaded branch. The path gives the
  warm start (the states bracketing P on the rising part of the path, the limit state itself near
  P_crit), then one Newton solve of the pressure equations. Above P_crit no state is returned: ``ok``
  is False and ``y`` is the limit state (never a far-branch state).
* :func:`solve_width`: the width at which the state at a given pressure bends a given amount per unit
  length (the glove's design equation), implicitly differentiable.
* :func:`state`, :func:`critical_pressure_kpa`, :func:`make_params`, :func:`validate_params`: eager
  user-unit API (mm, kPa, degrees).

Status fields (every :class:`TextileState`, see :data:`softjax.core.contract.STATUS_FIELDS`):

* ``converged``, ``residual_norm``, ``iterations``: of the Newton solve (for a state above P_crit,
  of the attempted solve; ``y`` then holds the limit state);
* ``stable``: the Hessian of U - lam V on (c, a, b, k) is positive definite, lam the state's
  work-conjugate (energy) pressure, i.e. the configuration is a minimum of U - lam V and stable
  under pressure control; on the volume path it fails exactly past the energy maximum;
* ``admissible``: :func:`softjax.textile.model.admissible` (every principal stretch of both layers
  positive at the quadrature points, a > 0, b > 0, 0 < k < 2, V/(pi Ri^2 L) inside the traced volume
  path, ``Options.v_path``) and the pressure inside the range the limit search covered (when the path
  shows no maximum, pressures above its largest one are not admissible);
* ``ok = contract.ok_flag(converged, stable, admissible, below_limit)``; ``below_limit``: the state
  lies below the first maximum of the ``definition``'s pressure on the volume path (dP/dV > 0 all the
  way from the reference; with a ``y0`` start, dP/dV > 0 at the state).

The "hoop" choice. Only the energy maximum is a true stability limit of the family (docs/physics.md
section 4); the source nevertheless calls the first maximum of the hoop pressure the ballooning
pressure and uses every hoop state below it. That is kept: for "hoop", ``below_limit`` refers to the
hoop maximum, and ``stable`` reports whether the same configuration is still stable. With the thesis
textiles the hoop maximum lies at a smaller volume than the energy maximum (V/(pi Ri^2 L) = 4.140
against 4.167, the same for every W and L by the section-4 self-similarity), so every hoop state below
P_crit is stable and ``ok`` equals the source's "converged on the loaded branch"; a textile whose hoop
maximum lay past its energy maximum would get hoop states flagged ``stable = ok = False`` in between.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.core import contract, defaults, units
from softjax.core.continuation import LimitPoint, first_maximum, path
from softjax.core.contract import (
    POSITIVE,
    EagerCall,
    EagerHooks,
    Output,
    Sweepable,
    caption_number,
    caption_value,
    eager_state,
    field_access,
    jit_with_options,
    material_name,
)
from softjax.core.errors import ConvergenceError, InadmissibleError, LimitPointError
from softjax.core.solver import attach as _attach
from softjax.core.solver import solve as _root
from softjax.core.validation import check_number, check_positive, check_range
from softjax.materials import HGO, LIBRARY, get_material
from softjax.textile.model import (
    DEFINITIONS,
    N_QUAD,
    TextileParams,
    TextileState,
    admissible,
    bend_per_length,
    energy,
    hoop_pressure,
    hoop_stress,
    load,
    make_state,
    pressure_residual,
    pressures,
    radii,
    scales,
    section_stretches,
    shear,
    stability,
    stiff_direction,
    stretches,
    unknowns,
    untwisted_layout,
    untwisted_unknowns,
    volume,
    volume_ratio,
    volume_residual,
)
from softjax.textile.options import N_BISECT, OPTION_RULES, V_PATH, Options
from softjax.textile.options import check as check_options

__all__ = [
    # the model contract
    "Options", "Params", "State", "Result", "make_params", "validate_params", "solve", "ramp",
    "limit_pressure", "state", "describe", "OUTPUTS", "SWEEPABLE", "map_options", "EAGER", "OPTION_RULES",
    "check_options",
    # textile-specific API
    "TextileParams", "TextileState", "TextileResult", "WidthState", "volume_path", "solve_width",
    "critical_pressure_kpa", "bend_per_length", "REFERENCE", "V_PATH", "N_BISECT", "N_QUAD", "DEFINITIONS",
    # the physics (internal units, jittable)
    "energy", "volume", "volume_ratio", "hoop_pressure", "hoop_stress", "pressures", "stretches",
    "section_stretches", "shear", "stiff_direction", "unknowns", "untwisted_unknowns", "untwisted_layout",
    "stability", "admissible", "make_state",
    "volume_residual", "pressure_residual", "radii", "scales",
]

REFERENCE = (0.0, 1.0, 1.0, 1.0, 0.0, 0.0)  # (c, a, b, k, t, lam_hat)
_V_TOL = 1e-8  # tolerance of the volume comparisons (branch and traced range)


Params = TextileParams
State = TextileState


_check_opts = check_options  # softjax.textile.options.check: the contract's check_options


def _v_ratios(opts: Options):
    return jnp.linspace(*opts.v_path)


def _v_max(opts: Options) -> float:
    return float(opts.v_path[1]) + _V_TOL


def _vres(opts: Options):
    return functools.partial(volume_residual, n_quad=opts.n_quad, twist=bool(opts.twist))


def _pres(opts: Options):
    return functools.partial(pressure_residual, definition=opts.definition, n_quad=opts.n_quad,
                             twist=bool(opts.twist))


def _system_y(y, opts: Options):
    """Unknowns in the layout of ``opts``' system: (6,) with the twist, the untwisted (5,) without."""
    return unknowns(y) if opts.twist else untwisted_unknowns(y)


def _state(y, params, opts: Options, *args):
    """:func:`make_state` of a solution y of ``opts``' system (its ``y`` (6,) either way)."""
    return make_state(y, params, *args, n_quad=opts.n_quad, twist=bool(opts.twist))


def _public_limit(lp: LimitPoint, params, opts: Options) -> LimitPoint:
    """The limit point as returned: ``y`` (6,); for the untwisted system (``opts.twist`` False) and a
    layout that twists, ``found`` False and ``load`` NaN (that system's maximum is not the knit's)."""
    lp = lp._replace(y=unknowns(lp.y))
    if opts.twist:
        return lp
    good = untwisted_layout(params)
    return lp._replace(found=lp.found & good, load=jnp.where(good, lp.load, jnp.nan))


def _refuse_twisting(params, opts: Options):
    """Eager: a ValueError naming ``Options.twist`` for the untwisted system on a layout that twists."""
    if opts.twist or bool(untwisted_layout(params)):
        return
    deg = lambda x: float(units.rad_to_deg(np.asarray(x, float)))  # noqa: E731
    raise ValueError(
        f"opts.twist = False solves without the twist, but this layout twists (a knit's stiff direction "
        f"is off the axes: top wale {deg(params.top_wale):g} deg, stiff {deg(params.top_alpha):g} deg; "
        f"bottom wale {deg(params.bottom_wale):g} deg, stiff {deg(params.bottom_alpha):g} deg); use "
        f"Options(twist=True)")


def _load(y, params, opts: Options):
    return load(y, params, opts.definition, opts.n_quad)


# ------------------------------------------------------------------------------------------------
# Volume path and limit point (internal units, jittable)
# ------------------------------------------------------------------------------------------------


def _path_y(params, v_ratios, opts: Options):
    ref = _system_y(jnp.array(REFERENCE), opts)
    return path(_vres(opts), ref, (params, v_ratios[0]), lambda a, v: (a[0], v), v_ratios, opts.solver)


def volume_path(params: TextileParams, v_ratios=None, *, opts: Options = Options()) -> TextileState:
    """Volume-controlled states at V/(pi Ri^2 L) = ``v_ratios``, increasing from 1, warm-started.

    Parameters
    ----------
    params : TextileParams
        Internal units.
    v_ratios : array, shape (m,), optional
        Volume ratios V/(pi Ri^2 L), ascending from 1 (default ``linspace(*opts.v_path)``).
    opts : Options
        Static: ``definition`` decides which pressure's first maximum ends the loaded branch.

    Returns
    -------
    TextileState
        Fields with a leading (m,). Every state carries both pressures (MPa), ``constrained_min``
        (projected Hessian of U - lam V on grad V^perp positive definite) and ``stable``
        (pressure-control stability); ``ok``: converged, stable, admissible and before the first
        sampled decrease of the ``definition``'s pressure. Jittable (``opts`` static).
    """
    opts = _check_opts(opts)
    v_ratios = _v_ratios(opts) if v_ratios is None else jnp.asarray(v_ratios, float)
    sols = _path_y(params, v_ratios, opts)
    loads = jax.vmap(lambda y: _load(y, params, opts))(sols.y)
    valid = jnp.cumprod(sols.converged.astype(jnp.int32)).astype(bool)
    rising = jnp.concatenate([jnp.array([True]), loads[1:] >= loads[:-1]])
    loaded = jnp.cumprod((valid & rising).astype(jnp.int32)).astype(bool)
    return jax.vmap(lambda y, c, rn, it, b: _state(y, params, opts, c, rn, it, b))(
        sols.y, sols.converged, sols.residual_norm, sols.iterations, loaded)


def _limit(params, opts: Options, v_ratios, sols):
    loads = jax.vmap(lambda y: _load(y, params, opts))(sols.y)
    vres = _vres(opts)

    def load_of_control(s):
        guess = jax.vmap(lambda col: jnp.interp(s, v_ratios, col), in_axes=1)(sols.y)
        sol = _root(vres, jax.lax.stop_gradient(guess), (params, s), opts.solver)
        return _load(sol.y, params, opts), sol.y, sol.converged

    def attach(s, y):
        y = _attach(vres, y, (params, s))
        return _load(y, params, opts), y

    return first_maximum(load_of_control, v_ratios, loads, sols.converged, n_bisect=opts.n_bisect,
                         attach=attach, y_like=sols.y[0]), loads


class _PathContext(NamedTuple):
    v: jax.Array  # (m,) v ratios, the non-rising tail replaced by the limit point
    loads: jax.Array  # (m,)
    ys: jax.Array  # (m, 6), or (m, 5) for the untwisted system (opts.twist False)
    limit: LimitPoint


def _context(params, opts: Options) -> _PathContext:
    v_ratios = _v_ratios(opts)
    sols = _path_y(params, v_ratios, opts)
    lp, loads = _limit(params, opts, v_ratios, sols)
    valid = jnp.cumprod(sols.converged.astype(jnp.int32)).astype(bool)
    last = jnp.max(jnp.where(valid, jnp.arange(v_ratios.shape[0]), 0))
    v_end = jnp.where(lp.found, lp.control, v_ratios[last])
    y_end = jnp.where(lp.found, lp.y, sols.y[last])
    rising = valid & (v_ratios < v_end)
    v = jnp.where(rising, v_ratios, v_end)
    loads = jnp.where(rising, loads, lp.load)
    ys = jnp.where(rising[:, None], sols.y, y_end)
    return _PathContext(v, loads, ys, lp._replace(control=v_end, y=y_end))


def limit_pressure(params: TextileParams, *, opts: Options = Options()) -> LimitPoint:
    """Ballooning: the first maximum of the ``opts.definition`` pressure along the volume path.

    Parameters
    ----------
    params : TextileParams
        Internal units.
    opts : Options
        Static (definition, volume path, refinement trips, solver, quadrature).

    Returns
    -------
    LimitPoint
        ``found``; ``control`` = V/(pi Ri^2 L) at the maximum; ``load`` = P_crit (MPa); ``y`` (6,) the
        limit state. ``found`` is False when the pressure rises over the whole traced path
        (``opts.v_path``): then ``load`` is the largest pressure on it, ``control`` and ``y`` those of
        its last converged state (and with ``opts.twist`` False on a layout that twists, ``load`` NaN).
        Jittable and vmappable in params; the derivative of ``load`` w.r.t. params is the envelope
        derivative dP/dparams at the limit state.
    """
    opts = _check_opts(opts)
    return _public_limit(_context(params, opts).limit, params, opts)


# ------------------------------------------------------------------------------------------------
# Pressure-controlled states (internal units, jittable)
# ------------------------------------------------------------------------------------------------


def _limit_flags(below, covered, limit, pressure, y):
    """``below`` and ``covered`` of a state (unknowns ``y``) at ``pressure`` (MPa), narrowed by the
    caller's ``limit`` by the contract's rule (:func:`softjax.core.contract.below_limit`,
    :func:`softjax.core.contract.within_search`) and, for a found maximum, V/(pi Ri^2 L) at most
    ``limit.control``; unchanged without a limit."""
    if limit is None:
        return below, covered
    before = ~jnp.asarray(limit.found, bool) | (volume_ratio(y[:4]) <= limit.control + _V_TOL)
    return (below & contract.below_limit(limit, pressure) & before,
            covered & contract.within_search(limit, pressure))


def _solve_on_branch(params, pressure, opts: Options, ctx: _PathContext, limit=None) -> TextileState:
    above = ctx.loads >= pressure
    feasible = jnp.any(above) & (pressure <= ctx.limit.load)
    j = jnp.argmax(above)
    i = jnp.maximum(j - 1, 0)
    dp = ctx.loads[j] - ctx.loads[i]
    t = jnp.where(dp > 0, (pressure - ctx.loads[i]) / jnp.where(dp > 0, dp, 1.0), 1.0)
    guess = jax.lax.stop_gradient(ctx.ys[i] + t * (ctx.ys[j] - ctx.ys[i]))
    # above the path's maximum there is no state on the loaded branch: no Newton solve is attempted
    # (one would run to its iteration limit). The solve is made at the path's first sample instead,
    # from that sample (a root with a regular Jacobian: no step, finite implicit derivatives), and the
    # state is reported not converged (residual norm inf, 0 steps); its y is the limit state's.
    guess = jnp.where(feasible, guess, jax.lax.stop_gradient(ctx.ys[0]))
    p_solve = jnp.where(feasible, pressure, jax.lax.stop_gradient(ctx.loads[0]))
    sol = _root(_pres(opts), guess, (params, p_solve), opts.solver)
    v_sol = volume_ratio(sol.y[:4])
    on_branch = feasible & (v_sol <= ctx.limit.control + _V_TOL)
    keep = sol.converged & on_branch
    y = jnp.where(keep, sol.y, ctx.limit.y)
    covered = ctx.limit.found | (pressure <= ctx.limit.load)
    converged = sol.converged & feasible
    rn = jnp.where(feasible, sol.residual_norm, jnp.inf)
    its = jnp.where(feasible, sol.iterations, 0)
    below, covered = _limit_flags(on_branch, covered, limit, pressure, y)
    return _state(y, params, opts, converged, rn, its, below, _v_max(opts), covered)


def _path_slope(y, params, opts: Options):
    """d(load)/dv along the volume path at the state y (6,): J dy/dv = -dr/dv (the local branch test)."""
    J = jax.jacfwd(_vres(opts))(y, (params, volume_ratio(y[:4])))
    dy = jnp.linalg.solve(jax.lax.stop_gradient(J), jnp.zeros(y.shape[-1]).at[-1].set(1.0))
    return jax.jvp(lambda y_: _load(y_, params, opts), (jax.lax.stop_gradient(y),), (dy,))[1]


def _solve_local(params, pressure, y0, opts: Options, limit=None) -> TextileState:
    sol = _root(_pres(opts), y0, (params, pressure), opts.solver)
    slope = _path_slope(sol.y, params, opts)
    below, covered = _limit_flags(slope > 0, True, limit, pressure, sol.y)
    return _state(sol.y, params, opts, sol.converged, sol.residual_norm, sol.iterations, below,
                  _v_max(opts), covered)


def _as_y(y0, opts: Options):
    """The unknowns of a warm start in ``opts``' layout (:func:`_system_y`): a state's ``y``, a (6,)
    array, or an untwisted (5,) one."""
    return _system_y(y0.y if isinstance(y0, TextileState) else jnp.asarray(y0, float), opts)


def solve(params: TextileParams, pressure, *, y0=None, limit: LimitPoint | None = None,
          opts: Options = Options()) -> TextileState:
    """Pressure-controlled state at ``pressure`` on the loaded branch (internal units, jittable).

    "hoop": P_hoop(q) = P with the volume free; "energy": grad(U - P V) = 0 (``opts.definition``).

    Parameters
    ----------
    params : TextileParams
        Internal units (from :func:`make_params`); not validated here.
    pressure : float or array, scalar
        Inner pressure, MPa.
    y0 : array (6,), untwisted (5,) or TextileState, optional
        Without it the volume path and P_crit are computed and the state is flagged above P_crit
        (``ok`` False, ``y`` = the limit state). With it (e.g. a neighbouring state) only one Newton
        solve is done from there and the caller vouches for the branch: ``below_limit`` then only
        checks dP/dV > 0 at the state.
    limit : softjax.core.continuation.LimitPoint, optional
        :func:`limit_pressure` of ``params`` (same ``opts``): ``ok`` then also requires ``pressure <=
        limit.load`` and V/(pi Ri^2 L) at most ``limit.control`` when ``limit.found``, and with no
        maximum found a pressure above ``limit.load`` is not admissible (the contract's rule,
        :mod:`softjax.core.contract`). Without ``y0`` the solve traces the volume path anyway and
        uses its own limit (passing ``limit_pressure(params, opts=opts)`` changes nothing).
    opts : Options
        Static configuration.

    Returns
    -------
    TextileState
        With the status fields (see the module docstring). Differentiable (implicitly, through
        :func:`softjax.core.solver.solve`) w.r.t. every leaf of ``params`` and ``pressure``; vmappable.
    """
    opts = _check_opts(opts)
    pressure = jnp.asarray(pressure, float)
    if y0 is None:
        return _solve_on_branch(params, pressure, opts, _context(params, opts), limit)
    return _solve_local(params, pressure, _as_y(y0, opts), opts, limit)


def ramp(params: TextileParams, pressures, *, opts: Options = Options()):
    """States at ascending ``pressures`` and the limit point, for one actuator (jittable).

    One volume path and limit point, then a vmapped Newton solve per pressure, each warm-started from
    the path state bracketing it (the limit state itself near P_crit).

    Parameters
    ----------
    params : TextileParams
        Internal units.
    pressures : array, shape (m,)
        Ascending pressures, MPa.
    opts : Options
        Static configuration.

    Returns
    -------
    states : TextileState
        Fields with a leading (m,); ``ok`` is False above P_crit (there ``y`` is the limit state).
        Equal to :func:`solve` (without ``y0``) at each pressure.
    limit : LimitPoint
        As :func:`limit_pressure`.
    """
    opts = _check_opts(opts)
    ctx = _context(params, opts)
    states = jax.vmap(lambda P: _solve_on_branch(params, P, opts, ctx))(jnp.asarray(pressures, float))
    return states, _public_limit(ctx.limit, params, opts)


class WidthState(NamedTuple):
    """Result of :func:`solve_width`: W (mm), the width found; state: the :class:`TextileState` at
    width W and the given pressure (status fields of the augmented solve; ``ok`` as for a ``y0`` solve)."""

    W: jax.Array
    state: TextileState


def _width_residual(x, args, definition, n_quad, twist):
    omega, P, base = args
    r = pressure_residual(x[1:], (base._replace(W=x[0]), P), definition, n_quad, twist)
    return jnp.concatenate([r, ((bend_per_length(x[0], x[1:]) - omega) / omega)[None]])


def solve_width(params: TextileParams, pressure, omega, *, y0, opts: Options = Options()) -> WidthState:
    """The width W (mm) whose state at ``pressure`` bends ``omega`` per unit length (jittable).

    One :func:`softjax.core.solver.solve` of the pressure equations (6) and
    (omega(W, y) - omega)/omega = 0 in x = (W, c, a, b, k, t, lam_hat), omega(W, y) =
    :func:`bend_per_length` (it does not depend on L). It DEFINES W*(omega, P): derivatives are
    implicit, dW*/d omega = 1/(d omega/dW), dW*/dP = -(d omega/dP)/(d omega/dW).

    Parameters
    ----------
    params : TextileParams
        Internal units; ``params.W`` is the starting width (mm), the other leaves are fixed.
    pressure : float or array, scalar
        Inner pressure, MPa.
    omega : float or array, scalar
        Required bend per unit length psi/L, rad/mm (> 0).
    y0 : array (6,), untwisted (5,) or TextileState
        Starting state (c, a, b, k, t, lam_hat), e.g. the state at ``params.W`` and ``pressure``. A start
        whose residual is already below ``opts.solver.tol`` takes no Newton step, so W is then only as
        accurate as that tolerance: to get W to round-off, start a little off the root.
    opts : Options
        Static configuration.

    Returns
    -------
    WidthState
        ``W`` differentiable (implicitly) w.r.t. ``pressure``, ``omega`` and every leaf of ``params``
        but W; ``state`` with the status fields (``below_limit``: dP/dV > 0 at the state; the caller
        vouches for the branch as with a ``y0`` in :func:`solve`).
    """
    opts = _check_opts(opts)
    guess = jnp.concatenate([jnp.atleast_1d(jax.lax.stop_gradient(jnp.asarray(params.W, float))),
                             _as_y(y0, opts)])
    res = functools.partial(_width_residual, definition=opts.definition, n_quad=opts.n_quad,
                            twist=bool(opts.twist))
    sol = _root(res, guess, (jnp.asarray(omega, float), jnp.asarray(pressure, float), params), opts.solver)
    W, y = sol.y[0], sol.y[1:]
    p = params._replace(W=W)
    slope = _path_slope(y, p, opts)
    st = _state(y, p, opts, sol.converged, sol.residual_norm, sol.iterations, slope > 0, _v_max(opts), True)
    return WidthState(W, st)


# ------------------------------------------------------------------------------------------------
# Eager user-unit API
# ------------------------------------------------------------------------------------------------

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


class TextileResult(NamedTuple):
    """One state in user units (Python floats / bools), from :func:`state`.

    rho_mm (inf when straight), ri_mm, l_t_mm (outer line), k, psi_deg (bend angle),
    psi_per_L_deg_per_mm, tau_deg_per_mm (twist per unit deformed centre-line length, right-handed
    positive, as the tube's), twist_deg (turn of the far end section about the centre line),
    twist_per_L_deg_per_mm (twist_deg per mm of reference length), ri_over_Ri, volume_mm3, p_hoop_kpa,
    p_energy_kpa (the two pressures of the state), pressure_kpa (the pressure asked), limit_kpa (P_crit
    of the definition used, kPa; None when the traced path shows no maximum) and the status fields
    (always converged, stable, admissible and ok: a state that is not ok raises).
    """

    rho_mm: float
    ri_mm: float
    l_t_mm: float
    k: float
    psi_deg: float
    psi_per_L_deg_per_mm: float
    tau_deg_per_mm: float
    twist_deg: float
    twist_per_L_deg_per_mm: float
    ri_over_Ri: float
    volume_mm3: float
    p_hoop_kpa: float
    p_energy_kpa: float
    pressure_kpa: float
    limit_kpa: float | None
    converged: bool
    residual_norm: float
    iterations: int
    stable: bool
    admissible: bool
    ok: bool


Result = TextileResult


# Each function of the contract is jitted as a whole (``opts`` static): called eagerly (a notebook,
# a script) it is one compiled program per (opts, shapes), reused for every new parameter value,
# never op-by-op dispatch; inside other jitted code it simply inlines.
volume_path = jit_with_options(volume_path, Options)
limit_pressure = jit_with_options(limit_pressure, Options)
solve = jit_with_options(solve, Options)
ramp = jit_with_options(ramp, Options)
solve_width = jit_with_options(solve_width, Options)

def _solve_full(params, pressure, opts):
    ctx = _context(params, opts)
    return _solve_on_branch(params, pressure, opts, ctx), _public_limit(ctx.limit, params, opts)


_solve_full_jit = jax.jit(_solve_full, static_argnames="opts")  # one compile per Options


def critical_pressure_kpa(params: TextileParams, definition: str | None = None, *,
                          opts: Options = Options()) -> float:
    """Ballooning pressure P_crit (kPa) of ``params`` (eager; see :func:`limit_pressure`).

    Parameters
    ----------
    params : TextileParams
        From :func:`make_params` (checked by :func:`validate_params`).
    definition : str, optional
        "hoop" or "energy"; overrides ``opts.definition``.
    opts : Options
        Static configuration.

    Returns
    -------
    float
        P_crit, kPa.

    Raises
    ------
    ConvergenceError
        The traced volume path (``opts.v_path``) shows no maximum.
    ValueError
        ``opts.twist`` is False and the layout twists (see :class:`Options`).
    """
    if definition is not None:
        opts = opts._replace(definition=definition)
    opts = _check_opts(opts)
    _refuse_twisting(validate_params(params), opts)
    _, lp = _solve_full_jit(params, jnp.asarray(0.0, dtype=float), opts=opts)
    if not bool(lp.found):
        raise ConvergenceError(f"no pressure maximum on the volume path up to V/(pi Ri^2 L) = "
                               f"{opts.v_path[1]:g} (largest pressure {float(units.mpa_to_kpa(lp.load)):.4g} "
                               f"kPa); extend Options.v_path")
    return float(units.mpa_to_kpa(lp.load))


def _eager_solve(params, P, opts, ctx):
    return _solve_full_jit(params, P, opts=opts)


def _what(call: EagerCall) -> str:
    return f"textile actuator ({call.opts.definition} pressure, W = {float(call.params.W):g} mm)"


def _refuse(call: EagerCall) -> None:
    """Above P_crit: the ballooning message; above the traced path (no maximum on it): not admissible,
    whatever the Newton solve did."""
    p_kpa, limit_kpa, lp = call.pressure_kpa, call.limit_kpa, call.limit
    if limit_kpa is not None and p_kpa > limit_kpa:
        raise LimitPointError(f"no state above P_crit = {limit_kpa:.1f} kPa ({call.opts.definition} "
                              f"pressure, W = {float(call.params.W):g} mm): the actuator balloons",
                              limit=limit_kpa)
    if limit_kpa is None and call.pressure > float(lp.load):
        raise InadmissibleError(f"{_what(call)}: the equilibrium at P = {p_kpa:g} kPa is not physically "
                                f"admissible: {_inadmissible_reason(call)}")


def _inadmissible_reason(call: EagerCall) -> str:
    s, lp, P_mpa, opts = call.state, call.limit, call.pressure, call.opts
    if not bool(lp.found) and P_mpa > float(lp.load):
        p_max = float(units.mpa_to_kpa(lp.load))
        return (f"no pressure maximum was found, but the pressure exceeds the largest pressure on the traced "
                f"volume path (V/(pi Ri^2 L) up to {opts.v_path[1]:g}, {p_max:.4g} kPa); "
                f"extend Options.v_path")
    if float(s.v_ratio) > _v_max(opts):
        return (f"V/(pi Ri^2 L) = {float(s.v_ratio):.4g} lies beyond the traced volume path (up to "
                f"{opts.v_path[1]:g})")
    k = float(s.k)
    if not 0.0 < k < 2.0:
        return f"the bottom's share of the circumference k = {k:.4g} is outside (0, 2)"
    return "a principal stretch (or ri, l_t) is not positive somewhere in the section"


def _result(call: EagerCall) -> TextileResult:
    s = call.state
    deg = lambda x: float(units.rad_to_deg(x))  # noqa: E731
    return TextileResult(float(s.rho), float(s.ri), float(s.l_t), float(s.k), deg(s.psi), deg(s.psi_per_L),
                         deg(s.tau), deg(s.twist), deg(s.twist_per_L), float(s.ri_over_Ri), float(s.volume),
                         float(units.mpa_to_kpa(s.p_hoop)),
                         float(units.mpa_to_kpa(s.p_energy)), call.pressure_kpa, call.limit_kpa,
                         bool(s.converged), float(s.residual_norm), int(s.iterations), bool(s.stable),
                         bool(s.admissible), bool(s.ok))


EAGER = EagerHooks(check_options=check_options, validate_params=validate_params, solve=_eager_solve,
                   what=_what, result=_result, prepare=lambda params, opts: _refuse_twisting(params, opts),
                   refuse=_refuse, inadmissible_reason=_inadmissible_reason)
"""The textile's hooks of the one eager path (:func:`softjax.core.contract.eager_state`)."""


def state(params: TextileParams, pressure_kpa, *, opts: Options = Options()) -> TextileResult:
    """Pressure-controlled state at ``pressure_kpa`` on the loaded branch, user units (eager).

    The volume path, P_crit and the state come from one jitted call per :class:`Options`.

    Parameters
    ----------
    params : TextileParams
        From :func:`make_params` (checked by :func:`validate_params`).
    pressure_kpa : float
        Inner pressure, kPa (>= 0), in the sense of ``opts.definition``; one number, not a list or
        array (the jittable :func:`ramp` takes many, in MPa).
    opts : Options
        Static configuration (definition etc.).

    Returns
    -------
    TextileResult
        User units; ``ok`` is True.

    Raises
    ------
    LimitPointError
        Above the ballooning pressure: "no state above P_crit = ... kPa" (``.limit`` = P_crit, kPa).
    ConvergenceError
        The solve failed.
    InadmissibleError
        The state is not physically possible, lies beyond the traced volume path, or (when the path
        shows no maximum) the pressure exceeds the largest pressure on it.
    UnstableError
        The state is unstable under pressure control.
    ValueError
        Bad input (naming the argument, its value and the allowed range), e.g. "pressure_kpa must be a
        single number (kPa), not a list or array; got [10, 20]"; ``opts.twist`` False for a layout that
        twists (see :class:`Options`).
    TypeError
        ``opts`` is not an :class:`Options`.
    """
    return eager_state(EAGER, params, pressure_kpa, opts)


# ------------------------------------------------------------------------------------------------
# What maps can show and sweep
# ------------------------------------------------------------------------------------------------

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
