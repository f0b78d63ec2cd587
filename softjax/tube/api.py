"""Fibre-reinforced tube (docs/physics.md section 2, thesis A.4.2): solves, pressure ramps, limit points.

Physics, equations and units: :mod:`softjax.tube.model`. Three states (``Options.mode``, static):

* ``"free"``: solve R1 = R2 = R3 = 0 for (lambda_z, ri, tau);
* ``"blocked_extension"``: lambda_z = ``constraint`` (default 1), solve R1 = R3 = 0; ``force`` = R2;
* ``"blocked_twist"``: tau = ``constraint`` rad/mm (default 0), solve R1 = R2 = 0; ``torque`` = R3.

and the touch state (:func:`touch_state`): the free tube whose outer radius is prescribed, with the
pressure that brings it there as the unknown (a tube reaching a pipe wall).

The module implements the model contract of :mod:`softjax.core.contract` (``Options`` in
:mod:`softjax.tube.options`). :func:`solve`,
:func:`ramp`, :func:`limit_pressure`, :func:`touch_state` work in internal units (mm, MPa, rad),
are pure, jittable (``opts`` static), vmappable and differentiable w.r.t. params, pressure and
constraint (implicit differentiation in :func:`softjax.core.solver.solve`); they assume validated
input and return flags (the status fields of every :class:`TubeState`, ``ok`` by the contract's
rule: with ``limit`` a state above ``limit.load`` is not ok, without it no limit is checked).
:func:`make_params`, :func:`validate_params`, :func:`describe` and :func:`state` (the contract's one
eager path, :func:`softjax.core.contract.eager_state`, with the tube's hooks :data:`EAGER`) are the
eager user-unit API (mm, kPa, degrees): they validate and raise.

Limit points: soft single-family tubes reach a pressure maximum (twist, fibre unwinding,
ballooning). :func:`limit_pressure` follows a displacement-like path with ``ri`` prescribed and
unknowns (lambda_z, tau, P) (P enters R1 linearly) until P first decreases, and refines that
maximum, in one loop (:func:`softjax.core.continuation.march_to_maximum`). The path covers ``ri`` up to
``Options.ri_max_ratio * Ri``; states beyond that range are not admissible (nothing is known about
a limit point there).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.core import defaults, units
from softjax.core.continuation import LimitPoint, march_to_maximum, path
from softjax.core.contract import (
    POSITIVE,
    EagerCall,
    EagerHooks,
    Output,
    Sweepable,
    below_limit,
    caption_number,
    caption_value,
    eager_state,
    fibre_angle_access,
    fibre_caption,
    field_access,
    jit_with_options,
    material_name,
    ok_flag,
    raise_for,
    within_search,
)
from softjax.core.errors import LimitPointError
from softjax.core.solver import solve as _root
from softjax.core.validation import check_fibre_angles, check_number, check_range
from softjax.materials import NeoHookean, get_material
from softjax.materials.laws import LIBRARY
from softjax.tube.model import (
    MODES,
    QUAD,
    TubeParams,
    TubeState,
    admissible,
    current_radius,
    is_stable,
    physical,
    radii,
    residual_function,
    scaled,
    to_state,
    touch_residual,
    unknowns,
)
from softjax.tube.options import OPTION_RULES, Options
from softjax.tube.options import check as check_options

__all__ = ["Options", "Params", "State", "Result", "TubeParams", "TubeState", "TubeResult", "TouchState",
           "make_params", "validate_params", "solve", "ramp", "limit_pressure", "touch_state", "state",
           "describe", "reference_radii", "OUTPUTS", "SWEEPABLE", "MODES", "QUAD", "MAP_CHUNK_STATES",
           "OPTION_RULES", "check_options", "EAGER"]


Params = TubeParams
State = TubeState


_check_opts = check_options  # softjax.tube.options.check: the contract's check_options


# --------------------------------------------------------------------------------------------
# parameters
# --------------------------------------------------------------------------------------------


def make_params(alpha_deg=(40.0, -40.0), Ri=defaults.RI_MM, wall=defaults.WALL_MM,
                fibre_layer=defaults.FIBRE_LAYER_MM, elastomer="Dragon Skin 10", fibre="Kevlar fibre",
                mu_kpa=None, E_mpa=None, fibre_density=defaults.FIBRE_DENSITY,
                fibre_radius=None) -> TubeParams:
    """Validated :class:`TubeParams` from user units (eager).

    Parameters
    ----------
    alpha_deg : sequence of float, shape (n_fam,)
        Fibre angles from the hoop direction, deg, one per family (|alpha| <= 90); any number of
        families n_fam >= 1 (a single number is one family).
    Ri, wall, fibre_layer : float
        Inner radius, elastomer wall thickness, effective fibre-layer thickness, mm (> 0). Defaults:
        the thesis geometry (:mod:`softjax.core.defaults`).
    elastomer, fibre : str
        Material library names (neo-Hookean elastomer, linear fibre).
    mu_kpa : float, optional
        Elastomer shear modulus, kPa (> 0); overrides the library value.
    E_mpa : float, optional
        Fibre Young's modulus, MPa (> 0); overrides the library value.
    fibre_density : float
        Fibres per family per unit sin|alpha|, in [0, 1000] (:data:`softjax.core.defaults.MAX_FIBRE_DENSITY`):
        fibres per family = fibre_density sin|alpha|.
    fibre_radius : float, optional
        Fibre radius, mm (> 0); overrides the library value.

    Returns
    -------
    TubeParams
        Internal units (mm, MPa, rad).

    Raises
    ------
    ValueError
        Naming the bad argument, its value and the allowed range; ``alpha_deg`` empty (no family),
        nested, or a number outside [-90, 90].
    """
    check_fibre_angles("alpha_deg", alpha_deg, "deg", one_angle_is_one_family=True)
    alpha = np.atleast_1d(np.asarray(alpha_deg, dtype=float))
    for name, val in (("Ri", Ri), ("wall", wall), ("fibre_layer", fibre_layer)):
        check_range(name, val, 0.0, defaults.MAX_LENGTH_MM, "mm", lo_inclusive=False)
        check_number(name, val, "mm")
    check_range("fibre_density", fibre_density, 0.0, defaults.MAX_FIBRE_DENSITY)
    check_number("fibre_density", fibre_density)
    elast = get_material(elastomer, law="neo-hookean")
    fib = get_material(fibre, law="linear fibre")
    if mu_kpa is None:
        mu = float(elast.params.mu)
    else:
        check_range("mu_kpa", mu_kpa, 0.0, math.inf, "kPa", lo_inclusive=False)
        check_number("mu_kpa", mu_kpa, "kPa")
        mu = float(units.kpa_to_mpa(mu_kpa))
    if E_mpa is None:
        E = float(fib.params.E)
    else:
        check_range("E_mpa", E_mpa, 0.0, math.inf, "MPa", lo_inclusive=False)
        check_number("E_mpa", E_mpa, "MPa")
        E = float(E_mpa)
    if fibre_radius is None:
        r_f = float(fib.params.radius)
    else:
        check_range("fibre_radius", fibre_radius, 0.0, math.inf, "mm", lo_inclusive=False)
        check_number("fibre_radius", fibre_radius, "mm")
        r_f = float(fibre_radius)
    return TubeParams(float(Ri), float(wall), float(fibre_layer), mu, E, r_f, float(fibre_density),
                      jnp.asarray(units.deg_to_rad(alpha)))


def validate_params(params: TubeParams) -> TubeParams:
    """Check a (possibly hand-built) :class:`TubeParams` (eager, internal units).

    Parameters
    ----------
    params : TubeParams
        Ri, wall, fibre_layer, r_f mm (> 0); mu, E MPa (> 0); density (>= 0); alpha (n_fam,) rad,
        n_fam >= 1, |alpha| <= pi/2.

    Returns
    -------
    TubeParams
        ``params`` unchanged.

    Raises
    ------
    ValueError
        Naming ``params.<field>``, the value and the allowed range.
    """
    if not isinstance(params, TubeParams):
        raise ValueError(f"params must be a softjax.tube.Params (TubeParams), got {type(params).__name__}")
    for name in ("Ri", "wall", "fibre_layer", "mu", "E", "r_f"):
        check_range(f"params.{name}", getattr(params, name), 0.0, math.inf, lo_inclusive=False)
    check_range("params.density", params.density, 0.0, math.inf)
    check_fibre_angles("params.alpha", params.alpha, "rad")
    return params


def reference_radii(params: TubeParams):
    """Reference (undeformed) radii of the tube.

    Parameters
    ----------
    params : TubeParams

    Returns
    -------
    (Ri, Rm, Ro) : tuple of float or array
        Inner radius, elastomer/fibre-layer interface, outer radius, mm.
    """
    return radii(params)


# --------------------------------------------------------------------------------------------
# solves (internal units, jittable)
# --------------------------------------------------------------------------------------------


def _fixed(params, pressure, mode, constraint):
    """Scaled v (4,) with the prescribed entries (constraint and pressure) set."""
    if mode not in MODES:
        raise ValueError(f"mode = {mode!r} is not one of {MODES}")
    lam = constraint if (mode == "blocked_extension" and constraint is not None) else 1.0
    tau = constraint if (mode == "blocked_twist" and constraint is not None) else 0.0
    return scaled(lam, params.Ri, tau, pressure, params)


def _y0(y0, fixed, params, unk):
    if y0 is None:
        return fixed[np.array(unk)]
    if isinstance(y0, TubeState):
        v = scaled(y0.lambda_z, y0.ri, y0.tau, fixed[3] * params.mu, params)
        return v[np.array(unk)]
    return jnp.asarray(y0, float)


def _assemble(v, params, opts: Options, converged, residual_norm, iterations, below_limit, covered=True,
              jacobian=None):
    """TubeState at the full scaled v (4,) with the six status fields (``jacobian``: the solve's own,
    reused by the stability check)."""
    stable = is_stable(v, params, opts.mode, opts.quad, jacobian)
    adm = admissible(v, params, opts.quad, opts.ri_max_ratio) & covered
    ok = ok_flag(converged, stable, adm, below_limit)
    return to_state(v, params, opts.mode, converged, residual_norm, iterations, stable, adm, ok, opts.quad)


def _pressure_bound(p_limit) -> LimitPoint:
    """The LimitPoint that reads as the bare pressure bound ``p_limit`` (MPa, the deprecated keyword):
    found, load ``p_limit``, so ``below_limit = pressure <= p_limit`` and no coverage test."""
    nan = jnp.asarray(jnp.nan)
    return LimitPoint(jnp.asarray(True), nan, jnp.asarray(p_limit, float), jnp.full((4,), jnp.nan))


def _limit_flags(limit, pressure):
    """(below_limit, covered) of a state at ``pressure`` (MPa) against ``limit`` (None: no limit
    search, both True) -- the contract's rule (:func:`softjax.core.contract.below_limit`,
    :func:`softjax.core.contract.within_search`)."""
    if limit is None:
        return pressure <= jnp.inf, True
    return below_limit(limit, pressure), within_search(limit, pressure)


_P_LIMIT_ADVICE = ("pass limit=<a LimitPoint> (from limit_pressure or ramp); a bare pressure bound b "
                   "is limit=LimitPoint(True, nan, b, nan)")


def solve(params: TubeParams, pressure, *, y0=None, limit: LimitPoint | None = None,
          opts: Options = Options(), constraint=None, p_limit=None) -> TubeState:
    """Equilibrium at ``pressure`` in ``opts.mode``; internal units, no validation (jittable).

    Parameters
    ----------
    params : TubeParams
        Internal units (from :func:`make_params`).
    pressure : float or array, scalar
        Inner pressure, MPa.
    y0 : TubeState or array or None
        Start of the Newton solve: a state (its kinematics are used), an array of the mode's scaled
        unknowns, or None (the undeformed state).
    limit : softjax.core.continuation.LimitPoint, optional
        :func:`limit_pressure` of ``params`` (same ``opts`` and ``constraint``): ``ok`` then requires
        ``pressure <= limit.load`` when ``limit.found``, and with no maximum found a pressure above
        ``limit.load`` is not admissible (the contract's rule, :mod:`softjax.core.contract`; as in
        :func:`ramp` and :func:`state`). Pass it where a re-stiffened far branch could be reached.
        Without it no limit is searched: ``below_limit`` is True.
    opts : Options
        Static configuration (mode, quadrature, solver).
    constraint : float, optional
        lambda_z for ``"blocked_extension"`` (default 1.0) or tau in rad/mm for
        ``"blocked_twist"`` (default 0.0); ignored in ``"free"``.
    p_limit : float, optional
        Deprecated (a DeprecationWarning): a bare limit pressure, MPa, ``ok`` requiring ``pressure <=
        p_limit``; the same as ``limit=LimitPoint(True, nan, p_limit, nan)``.

    Returns
    -------
    TubeState
        lambda_z, ri, ro (mm), tau (rad/mm), force (N), torque (N mm) and the status fields:
        converged, residual_norm, iterations, stable (pressure control), admissible (physically
        possible, ri <= ri_max_ratio Ri, inside the searched range), ok = all of these and below the
        limit.
    """
    mode = _check_opts(opts).mode
    if p_limit is not None:
        limit = _pressure_bound(p_limit)
    fixed = _fixed(params, pressure, mode, constraint)
    unk = unknowns(mode, "pressure")
    sol = _root(residual_function(mode, "pressure", opts.quad), _y0(y0, fixed, params, unk),
                (params, fixed), opts.solver)
    v = fixed.at[np.array(unk)].set(sol.y)
    below, covered = _limit_flags(limit, pressure)
    return _assemble(v, params, opts, sol.converged, sol.residual_norm, sol.iterations, below, covered,
                     jacobian=sol.jacobian)


def _no_limit():
    nan = jnp.asarray(jnp.nan)
    return LimitPoint(jnp.asarray(False), nan, nan, jnp.full((4,), jnp.nan))


def ramp(params: TubeParams, pressures, *, opts: Options = Options(), constraint=None, y0=None):
    """States along ascending ``pressures``, warm-started, and the limit point (jittable).

    Parameters
    ----------
    params : TubeParams
    pressures : array, shape (m,)
        Ascending pressures, MPa.
    opts : Options
        Static configuration; with ``opts.check_limit`` (default) the limit point is computed by
        :func:`limit_pressure` in the same call.
    constraint : float, optional
        As in :func:`solve`.
    y0 : TubeState or array or None
        Start of the first solve (default: the undeformed state).

    Returns
    -------
    states : TubeState
        Every field with a leading (m,) (a ``lax.scan`` via :func:`softjax.core.continuation.path`).
        ``ok`` is False above the limit pressure; when no limit was found, states at pressures
        above the largest pressure the search covered are not ``admissible``.
    limit : LimitPoint
        As :func:`limit_pressure` (``(False, nan, nan, nan)`` without ``opts.check_limit``).
    """
    mode = _check_opts(opts).mode
    pressures = jnp.asarray(pressures, float)
    fixed = _fixed(params, 0.0, mode, constraint)
    unk = unknowns(mode, "pressure")
    res = residual_function(mode, "pressure", opts.quad)
    if opts.check_limit:
        lp = limit_pressure(params, opts=opts, constraint=constraint)
        below, covered = _limit_flags(lp, pressures)
    else:
        lp = _no_limit()
        below = covered = jnp.ones(pressures.shape, bool)
    sols = path(res, _y0(y0, fixed, params, unk), (params, fixed),
                lambda a, p: (a[0], a[1].at[3].set(p / a[0].mu)), pressures, opts.solver)
    v = jax.vmap(lambda y, p: fixed.at[np.array(unk)].set(y).at[3].set(p / params.mu))(sols.y, pressures)
    states = jax.vmap(lambda vv, c, rn, it, b, cov, J: _assemble(vv, params, opts, c, rn, it, b, cov, J))(
        v, sols.converged, sols.residual_norm, sols.iterations, below, covered, sols.jacobian)
    return states, lp


def limit_pressure(params: TubeParams, *, opts: Options = Options(), constraint=None) -> LimitPoint:
    """First pressure maximum on the loaded branch, internal units (jittable).

    Path: ``ri`` prescribed from its P = 0 value towards ``opts.ri_max_ratio * Ri`` in ``opts.n_steps``
    samples, unknowns = the mode's free kinematic variables with ``ri`` replaced by P, marched until P
    first decreases; that maximum is refined as the root of dP/dri (the slope from the solve's own
    Jacobian; regula falsi), all in one loop with one solve per trip
    (:func:`softjax.core.continuation.march_to_maximum`).

    Parameters
    ----------
    params : TubeParams
    opts : Options
        Static configuration (mode, ri_max_ratio, n_steps, quadrature, solver).
    constraint : float, optional
        As in :func:`solve`.

    Returns
    -------
    LimitPoint
        found; control = ri at the maximum, mm; load = P_max, MPa; y = (lambda_z, ri mm, tau
        rad/mm, P MPa) there. found = False when P rises over the whole searched range; then load
        is the largest pressure sampled.
    """
    mode = _check_opts(opts).mode
    base = _fixed(params, 0.0, mode, constraint)
    if constraint is None:
        # no constraint: P = 0 is the undeformed state exactly (stress free), ri = Ri
        ri0 = jnp.asarray(params.Ri, float)
    else:
        unk0 = np.array(unknowns(mode, "pressure"))
        s0 = _root(residual_function(mode, "pressure", opts.quad), base[unk0], (params, base), opts.solver)
        ri0 = jnp.where(s0.converged, physical(base.at[unk0].set(s0.y), params)[1], params.Ri)
    base = base.at[1].set(ri0 / params.Ri)
    unk = np.array(unknowns(mode, "radius"))
    res = residual_function(mode, "radius", opts.quad)
    controls = jnp.linspace(ri0, opts.ri_max_ratio * params.Ri, opts.n_steps)
    set_ri = lambda a, s: (a[0], a[1].at[1].set(s / a[0].Ri))  # noqa: E731
    i_load = list(unk).index(3)
    lp = march_to_maximum(res, base[unk], (params, base), set_ri, controls,
                          lambda y, a: y[i_load] * a[0].mu, opts.solver)
    v = jnp.stack(physical(base.at[1].set(lp.control / params.Ri).at[unk].set(lp.y), params))
    return LimitPoint(lp.found, lp.control, lp.load, v)


class TouchState(NamedTuple):
    """The free tube with a prescribed outer radius (internal units), from :func:`touch_state`.

    lambda_z; ri, ro mm; tau rad/mm; pressure: the inner pressure that brings the outer radius to
    ``ro``, MPa; and the status fields converged, residual_norm, iterations, stable (under pressure
    control, as :func:`solve`), admissible, ok (= all of these and below the ``limit``).
    """

    lambda_z: jax.Array
    ri: jax.Array
    ro: jax.Array
    tau: jax.Array
    pressure: jax.Array
    converged: jax.Array
    residual_norm: jax.Array
    iterations: jax.Array
    stable: jax.Array
    admissible: jax.Array
    ok: jax.Array


def touch_state(params: TubeParams, ro, *, y0=None, p0=0.0, limit: LimitPoint | None = None,
                opts: Options = Options(), p_limit=None) -> TouchState:
    """Free-tube equilibrium whose outer radius is ``ro``: the pressure is the unknown (jittable).

    Unknowns (lambda_z, ri, tau, P), equations R1 = R2 = R3 = 0 (docs/physics.md section 2) and
    ro(lambda_z, ri) = ``ro``. It is the state in which a free tube first touches a rigid wall of
    radius ``ro`` (e.g. a pipe); with the contact sticking, the deformation stays this state's at
    higher pressures and the wall carries ``P - pressure``.

    Parameters
    ----------
    params : TubeParams
    ro : float
        Prescribed outer radius, mm.
    y0 : TubeState or TouchState or array or None
        Start: a state's kinematics (with ``p0`` for a TubeState), a (4,) array of the scaled
        unknowns (lambda_z, ri/Ri, tau Ri, P/mu), or None (the undeformed state at ``p0``). A
        start near the answer matters (e.g. the free state at the operating pressure).
    p0 : float
        Starting pressure, MPa (with a TubeState or None ``y0``).
    opts : Options
        ``opts.mode`` must be ``"free"``; quadrature and solver as everywhere.
    limit : softjax.core.continuation.LimitPoint, optional
        :func:`limit_pressure` of ``params``: ``ok`` then requires the touch pressure below it, as
        :func:`solve` (the contract's rule); without it no limit is checked.
    p_limit : float, optional
        Deprecated (a DeprecationWarning), as in :func:`solve`.

    Returns
    -------
    TouchState
        Differentiable (implicitly) w.r.t. params and ``ro``.
    """
    if _check_opts(opts).mode != "free":
        raise ValueError(f"touch_state solves the free tube; opts.mode = {opts.mode!r} must be 'free'")
    if y0 is None:
        v0 = scaled(1.0, params.Ri, 0.0, p0, params)
    elif isinstance(y0, TubeState):
        v0 = scaled(y0.lambda_z, y0.ri, y0.tau, p0, params)
    elif isinstance(y0, TouchState):
        v0 = scaled(y0.lambda_z, y0.ri, y0.tau, y0.pressure, params)
    else:
        v0 = jnp.asarray(y0, float)
    sol = _root(touch_residual(opts.quad), jax.lax.stop_gradient(v0), (params, ro), opts.solver)
    v = sol.y
    lam, ri, tau, P = physical(v, params)
    ro_now = current_radius(radii(params)[2], lam, ri, params.Ri)
    stable = is_stable(v, params, "free", opts.quad)
    below, covered = _limit_flags(_pressure_bound(p_limit) if p_limit is not None else limit, P)
    adm = admissible(v, params, opts.quad, opts.ri_max_ratio) & covered
    ok = ok_flag(sol.converged, stable, adm, below)
    return TouchState(lam, ri, ro_now, tau, P, sol.converged, sol.residual_norm, sol.iterations, stable,
                      adm, ok)


# Each function of the contract is jitted as a whole (``opts`` static): called eagerly (a notebook,
# a script) it is one compiled program per (opts, shapes), reused for every new parameter value,
# never op-by-op dispatch; inside other jitted code it simply inlines.
solve = jit_with_options(solve, Options, deprecated={"p_limit": _P_LIMIT_ADVICE})
ramp = jit_with_options(ramp, Options)
limit_pressure = jit_with_options(limit_pressure, Options)
touch_state = jit_with_options(touch_state, Options, deprecated={"p_limit": _P_LIMIT_ADVICE})

# --------------------------------------------------------------------------------------------
# eager, user-unit API
# --------------------------------------------------------------------------------------------


class TubeResult(NamedTuple):
    """Eager :func:`state` result in user units (Python floats / bools).

    lambda_z: axial stretch; ri_mm, ro_mm: current radii, mm; ro_over_Ro: ro over the reference
    outer radius; tau_rad_per_mm, tau_deg_per_mm: twist per deformed length; force_n: blocked axial
    force, N; torque_n_mm: blocked torque, N mm; pressure_kpa: the pressure asked, kPa; limit_kpa:
    the limit pressure, kPa (None when none was found in the searched range); and the status fields
    (always converged, stable, admissible and ok: a state that is not ok raises).
    """

    lambda_z: float
    ri_mm: float
    ro_mm: float
    ro_over_Ro: float
    tau_rad_per_mm: float
    tau_deg_per_mm: float
    force_n: float
    torque_n_mm: float
    pressure_kpa: float
    limit_kpa: float | None
    converged: bool
    residual_norm: float
    iterations: int
    stable: bool
    admissible: bool
    ok: bool


Result = TubeResult

_RAMP_JIT = ramp  # the eager path (jitted above): one compile per (opts, n_ramp, n_fam)


def _held_ok(params: TubeParams, pressures, constraints, *, opts: Options = Options()):
    """``ok`` at the last of ``pressures`` of the held state for each of ``constraints`` (shape (n,)),
    each reached by its own warm-started :func:`ramp` (internal units; the eager API's failure path)."""
    sts, _ = jax.vmap(lambda c: ramp(params, pressures, opts=opts, constraint=c))(constraints)
    return sts.ok[:, -1]


_held_ok = jit_with_options(_held_ok, Options)
N_REACH = 33  # held states tried between the free tube's value and an unreachable constraint


def _constraint_text(mode, c) -> str:
    """The held constraint in user units, e.g. ``"twist held at 1e+06 deg/mm"``."""
    if mode == "blocked_extension":
        return f"lambda_z held at {c:.4g}"
    return f"twist held at {float(units.rad_to_deg(c)):.4g} deg/mm"


def _reach_note(params, pressures, opts, c) -> str:
    """What a failed blocked state could have held: the free tube's value at the same pressure and the
    held values that give an ``ok`` state on the way from it towards the asked ``c`` (user units).

    The constraint is moved from the free value towards ``c`` in N_REACH steps, geometrically for
    lambda_z and in asinh(tau / 0.01 rad/mm) for the twist, so that values many decades away (1e6 deg/mm,
    1e-9) are bracketed within a step of a few per cent of the reachable range.
    """
    free, _ = _RAMP_JIT(params, pressures, opts=opts._replace(mode="free"))
    t = jnp.linspace(0.0, 1.0, N_REACH)
    if opts.mode == "blocked_extension":
        f = float(free.lambda_z[-1])
        if not (f > 0 and bool(free.converged[-1])):
            return ""
        cs = jnp.exp((1 - t) * math.log(f) + t * math.log(c))
        show = lambda v: f"lambda_z {v:.4g}"
    else:
        f = float(free.tau[-1])
        if not (math.isfinite(f) and bool(free.converged[-1])):
            return ""
        s = 0.01
        cs = s * jnp.sinh((1 - t) * math.asinh(f / s) + t * math.asinh(c / s))
        show = lambda v: f"twist {float(units.rad_to_deg(v)) if abs(v) > 1e-12 else 0.0:.4g} deg/mm"
    ok = np.asarray(_held_ok(params, pressures, cs, opts=opts))
    bad = np.flatnonzero(~ok)
    last = (int(bad[0]) - 1) if bad.size else N_REACH - 1
    P = float(units.mpa_to_kpa(pressures[-1]))
    if last < 1:
        held = "no held state near it is ok either"
    else:
        held = f"held states are ok from it up to {show(float(cs[last]))} towards the value asked"
    return (f"; the free tube at {P:g} kPa has {show(f)}, and {held}: hold a value in that range, or "
            "lower the pressure")


def _eager_constraint(mode, constraint):
    if mode == "blocked_extension":
        if constraint is None:
            raise ValueError("constraint (the blocked lambda_z) is required for mode 'blocked_extension'; "
                             "allowed range [{:g}, {:g}]".format(*defaults.HELD_STRETCH_RANGE))
        check_range("constraint", constraint, *defaults.HELD_STRETCH_RANGE, "(lambda_z)")
        check_number("constraint", constraint)
        return float(constraint)
    if mode == "blocked_twist":
        if constraint is None:
            raise ValueError("constraint (the blocked twist, deg/mm) is required for mode 'blocked_twist'; "
                             "allowed range (-inf, inf) deg/mm")
        check_range("constraint", constraint, -math.inf, math.inf, "deg/mm")
        check_number("constraint", constraint, "deg/mm")
        return float(units.deg_to_rad(constraint))
    if constraint is not None:
        raise ValueError(f"constraint = {constraint!r} given for mode {mode!r}, which takes none")
    return None


def _inadmissible_reason(st, params, opts, lp, P) -> str:
    lam, ri, ro = float(st.lambda_z), float(st.ri), float(st.ro)
    ri_max = opts.ri_max_ratio * float(params.Ri)
    if not (lam > 0 and ri > 0 and ro > ri):
        return (f"lambda_z = {lam:.4g}, ri = {ri:.4g} mm, ro = {ro:.4g} mm: a stretch through zero "
                f"(needs lambda_z > 0 and 0 < ri < ro; the root found is the tube turned inside out)")
    if ri > ri_max:
        return (f"ri = {ri:.4g} mm lies beyond the range the limit search covered (ri <= "
                f"{opts.ri_max_ratio:g} Ri = {ri_max:.4g} mm); raise Options.ri_max_ratio to search further")
    if not bool(lp.found) and P > float(lp.load):
        return "no limit point was found, but the pressure exceeds " + _searched(opts, lp)
    return "a principal stretch is not positive somewhere in the wall"


def _searched(opts, lp) -> str:
    """The limit search's coverage in words (no "-inf kPa" when nothing on the path was solved)."""
    top = float(units.mpa_to_kpa(lp.load))
    if not math.isfinite(top):
        return (f"every pressure the limit search reached: no state on its path (ri up to "
                f"{opts.ri_max_ratio:g} Ri) converged")
    return f"the largest pressure on the searched path (ri up to {opts.ri_max_ratio:g} Ri, {top:.4g} kPa)"


class _Eager(NamedTuple):
    """The tube's eager context (:func:`softjax.core.contract.eager_state`'s ``ctx``): the held value
    (internal units, None in ``"free"``) and the ramp's pressures, MPa."""

    constraint: float | None
    n_ramp: int


def _prepare(params, opts, *, constraint=None, n_ramp=8) -> _Eager:
    if isinstance(n_ramp, bool) or not isinstance(n_ramp, (int, np.integer)) or n_ramp < 1:
        raise ValueError(f"n_ramp = {n_ramp!r} is outside the allowed range [1, inf) (an integer)")
    return _Eager(_eager_constraint(opts.mode, constraint), int(n_ramp))


def _pressures(P, n_ramp):
    """The eager ramp's pressures, MPa: ``n_ramp`` equal steps from 0 to ``P``."""
    return jnp.linspace(0.0, P, n_ramp + 1)[1:]


def _eager_solve(params, P, opts, ctx: _Eager):
    sts, lp = _RAMP_JIT(params, _pressures(P, ctx.n_ramp), opts=opts, constraint=ctx.constraint)
    return jax.tree_util.tree_map(lambda x: x[-1], sts), lp


def _what(call: EagerCall) -> str:
    return f"tube (mode {call.opts.mode!r})"


def _refuse_held(call: EagerCall) -> None:
    """A held state that is not ok: name the constraint and what the tube can hold at this pressure."""
    opts, c = call.opts, call.ctx.constraint
    if opts.mode == "free":
        return
    what = f"tube (mode {opts.mode!r}, {_constraint_text(opts.mode, c)})"
    reach = _reach_note(call.params, _pressures(call.pressure, call.ctx.n_ramp), opts, c)
    limit_kpa = call.limit_kpa
    if limit_kpa is not None and limit_kpa <= 1e-9 * max(1.0, call.pressure_kpa):
        raise LimitPointError(f"{what}: no loaded branch holds this constraint (the pressure maximum "
                              f"of the held path lies at 0 kPa){reach}", limit=limit_kpa)
    raise_for(call.state, what=what, pressure_kpa=call.pressure_kpa, limit_kpa=limit_kpa,
              inadmissible_reason=_inadmissible_reason(call.state, call.params, opts, call.limit,
                                                       call.pressure).rstrip(".") + reach,
              range_note=reach)


def _free_reason(call: EagerCall) -> str:
    return _inadmissible_reason(call.state, call.params, call.opts, call.limit, call.pressure)


def _free_note(call: EagerCall) -> str:
    lp = call.limit
    if call.opts.check_limit and call.limit_kpa is None and call.pressure > float(lp.load):
        return (f"; no limit point was found, but {call.pressure_kpa:g} kPa exceeds "
                + _searched(call.opts, lp))
    return ""


def _result(call: EagerCall) -> TubeResult:
    st, f = call.state, float
    Ro = radii(call.params)[2]
    return TubeResult(f(st.lambda_z), f(st.ri), f(st.ro), f(st.ro / Ro), f(st.tau),
                      f(units.rad_to_deg(st.tau)), f(st.force), f(st.torque), call.pressure_kpa,
                      call.limit_kpa, bool(st.converged), f(st.residual_norm), int(st.iterations),
                      bool(st.stable), bool(st.admissible), bool(st.ok))


EAGER = EagerHooks(check_options=check_options, validate_params=validate_params,
                   solve=_eager_solve, what=_what, result=_result, prepare=_prepare, refuse=_refuse_held,
                   inadmissible_reason=_free_reason, range_note=_free_note)
"""The tube's hooks of the one eager path (:func:`softjax.core.contract.eager_state`)."""


def state(params: TubeParams, pressure_kpa, *, opts: Options = Options(), constraint=None,
          n_ramp: int = 8) -> TubeResult:
    """Eager, validated equilibrium in user units (mm, kPa, deg); raises instead of flagging.

    The state is reached by a warm-started :func:`ramp` of ``n_ramp`` equal pressure steps from 0
    (jitted once per ``opts``, ``n_ramp`` and number of fibre families) together with the limit
    point.

    Parameters
    ----------
    params : TubeParams
        From :func:`make_params` (checked by :func:`validate_params`).
    pressure_kpa : float
        Inner pressure, kPa (>= 0); one number, not a list or array (the jittable :func:`ramp`
        takes many, in MPa).
    opts : Options
        Static configuration (mode etc.).
    constraint : float, optional
        Required for the blocked modes: lambda_z (> 0) for ``"blocked_extension"``, the twist in
        **deg/mm** for ``"blocked_twist"``; none for ``"free"``.
    n_ramp : int
        Pressure steps of the ramp (>= 1).

    Returns
    -------
    TubeResult
        User units, Python floats; ``ok`` is True.

    Raises
    ------
    LimitPointError
        Above the limit pressure ("no equilibrium above P_max = ... kPa", ``.limit`` in kPa).
    ConvergenceError
        The solve failed (with a hint when the pressure lies beyond the searched path).
    InadmissibleError
        The equilibrium is not physically possible or lies beyond the searched range.
    UnstableError
        The equilibrium is unstable under pressure control.
    ValueError
        Bad input (naming the argument, its value and the allowed range), e.g. "pressure_kpa must be a
        single number (kPa), not a list or array; got [10, 20]".
    TypeError
        ``opts`` is not an :class:`Options`.
    """
    return eager_state(EAGER, params, pressure_kpa, opts, constraint=constraint, n_ramp=n_ramp)


# --------------------------------------------------------------------------------------------
# what maps can show and sweep
# --------------------------------------------------------------------------------------------

OUTPUTS = {
    "lambda_z": Output("axial stretch λz", "", lambda s: s.lambda_z),
    "tau": Output("twist per unit length τ", "deg/mm", lambda s: units.rad_to_deg(s.tau)),
    "ri": Output("inner radius ri", "mm", lambda s: s.ri),
    "ro": Output("outer radius ro", "mm", lambda s: s.ro),
    "force": Output("blocked axial force", "N", lambda s: s.force),
    "torque": Output("blocked torque", "N mm", lambda s: s.torque),
}
"""User-unit outputs of a :class:`TubeState` (contract :class:`softjax.core.contract.Output`)."""


MAP_CHUNK_STATES = 16384
"""States per chunk of a map (:func:`softjax.maps.sweep_map`): a tube map with its limit curve solves
about 250,000 states per second on two CPU cores (4 us each), so one chunk of 16384 takes well under a
second (no progress needed) and a large chunk keeps each sequential Newton trip busy over many states."""










SWEEPABLE = {
    "alpha": Sweepable("deg", -90.0, 90.0, *fibre_angle_access(), "fibre angle α from the hoop"),
    "Ri": Sweepable("mm", POSITIVE, math.inf, *field_access("Ri"), "inner radius Ri"),
    "wall": Sweepable("mm", POSITIVE, math.inf, *field_access("wall"), "wall thickness"),
    "mu": Sweepable("kPa", POSITIVE, math.inf, *field_access("mu", units.kpa_to_mpa, units.mpa_to_kpa),
                    "elastomer shear modulus μ"),
    "E": Sweepable("MPa", POSITIVE, math.inf, *field_access("E"), "fibre modulus E"),
    "fibre_density": Sweepable("-", 0.0, defaults.MAX_FIBRE_DENSITY, *field_access("density"),
                               "fibre density"),
}
"""Parameters a sweep can vary, user units (contract :class:`softjax.core.contract.Sweepable`).

"alpha" keeps the sign pattern of the base params: a +-40 deg base gives +-alpha, a single +40 deg
family one family at +alpha (``get`` returns |alpha| of the first family). "mu" is in kPa, "E" in
MPa, "Ri" and "wall" in mm, "fibre_density" in fibres per family per unit sin|alpha|.
"""


def describe(params: TubeParams, *, opts: Options | None = None, swept=()) -> list[str]:
    """Caption lines naming a tube map's fixed parameters (user units); the ``swept`` ones (axis
    names, keys of :data:`SWEEPABLE`) are named as such.

    Parameters
    ----------
    params : TubeParams
        Concrete parameters (internal units).
    opts : Options, optional
        A mode other than ``"free"`` adds a line.
    swept : sequence of str
        The swept axes.

    Returns
    -------
    list of str
        Elastomer (library name, neo-Hookean mu in kPa), geometry (Ri, wall in mm), fibres (library
        name, E in GPa, the angles in deg) and the mode.
    """
    g = caption_number
    el = material_name(LIBRARY, "neo-hookean", NeoHookean(float(params.mu))) or "custom elastomer"
    lines = ["elastomer: " + ("μ swept" if "mu" in set(swept)
                              else f"{el}, neo-Hookean μ = {g(float(params.mu) * 1e3)} kPa"),
             "geometry: " + ", ".join([caption_value("Ri", f"Ri = {g(params.Ri)} mm", swept),
                                       caption_value("wall", f"wall = {g(params.wall)} mm", swept)]),
             fibre_caption(params, LIBRARY, swept)]
    if opts is not None and getattr(opts, "mode", "free") != "free":
        lines.append(f"mode: {opts.mode}")
    return lines
