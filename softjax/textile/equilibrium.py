"""The textile actuator's equilibria in internal units (docs/physics.md section 4): the volume path,
its ballooning limit and the pressure-controlled states on the loaded branch (jittable, ``opts`` static).

The model (energy, volume, the two pressures, the residuals) is in :mod:`softjax.textile.model`; this
module solves it with the shared root solve (:func:`softjax.core.solver.solve`, implicit differentiation)
and the shared continuation (:mod:`softjax.core.continuation`). Static configuration is an
:class:`Options` (pressure ``definition`` "hoop" | "energy", the volume path, solver, limit-refinement and
quadrature sizes); jitted entry points take it as a static argument (one compile per Options).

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

The width solve (the glove's design equation) is :mod:`softjax.textile.width`; the eager user-unit API
(mm, kPa, degrees) that raises is :mod:`softjax.textile.api`.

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
from typing import NamedTuple

import jax
import jax.numpy as jnp

from softjax.core import contract
from softjax.core.continuation import LimitPoint, first_maximum, path
from softjax.core.contract import jit_with_options
from softjax.core.solver import Solution, linear_solve, solve_along
from softjax.core.solver import attach as _attach
from softjax.core.solver import solve as _root
from softjax.textile.model import (
    TextileParams,
    TextileState,
    load,
    make_state,
    pressure_residual,
    unknowns,
    untwisted_layout,
    untwisted_unknowns,
    volume_ratio,
    volume_residual,
)
from softjax.textile.options import Options
from softjax.textile.options import check as check_options

__all__ = ["REFERENCE", "volume_path", "limit_pressure", "solve", "ramp", "solve_full", "v_max",
           "system_state", "as_system_unknowns", "path_slope"]

REFERENCE = (0.0, 1.0, 1.0, 1.0, 0.0, 0.0)  # (c, a, b, k, t, lam_hat)
"""The unknowns of the straight, undeformed actuator, where the volume path starts."""
_V_TOL = 1e-8  # tolerance of the volume comparisons (branch and traced range)


def _v_ratios(opts: Options):
    return jnp.linspace(*opts.v_path)


def v_max(opts: Options) -> float:
    """The largest V/(pi Ri^2 L) of the traced volume path (``opts.v_path``), with the volume tolerance."""
    return float(opts.v_path[1]) + _V_TOL


def _vres(opts: Options):
    return functools.partial(volume_residual, n_quad=opts.n_quad, twist=bool(opts.twist))


def _pres(opts: Options):
    return functools.partial(pressure_residual, definition=opts.definition, n_quad=opts.n_quad,
                             twist=bool(opts.twist))


def _system_y(y, opts: Options):
    """Unknowns in the layout of ``opts``' system: (6,) with the twist, the untwisted (5,) without."""
    return unknowns(y) if opts.twist else untwisted_unknowns(y)


def system_state(y, params, opts: Options, *args):
    """:func:`~softjax.textile.model.make_state` of a solution y of ``opts``' system (its ``y`` (6,)
    either way)."""
    return make_state(y, params, *args, n_quad=opts.n_quad, twist=bool(opts.twist))


def _public_limit(lp: LimitPoint, params, opts: Options) -> LimitPoint:
    """The limit point as returned: ``y`` (6,); for the untwisted system (``opts.twist`` False) and a
    layout that twists, ``found`` False and ``load`` NaN (that system's maximum is not the knit's)."""
    lp = lp._replace(y=unknowns(lp.y))
    if opts.twist:
        return lp
    good = untwisted_layout(params)
    return lp._replace(found=lp.found & good, load=jnp.where(good, lp.load, jnp.nan))


def _load(y, params, opts: Options):
    return load(y, params, opts.definition, opts.n_quad)


# ------------------------------------------------------------------------------------------------
# Volume path and limit point (internal units, jittable)
# ------------------------------------------------------------------------------------------------


def _path_y(params, v_ratios, opts: Options):
    ref = _system_y(jnp.array(REFERENCE), opts)
    return path(_vres(opts), ref, (params, v_ratios[0]), lambda a, v: (a[0], v), v_ratios, opts.solver)


def _predict(y1, s1, t1, y2, s2, n_ok, s):
    """The quadratic predictor of :func:`softjax.core.continuation.path` (the same expression, so
    that the samples :func:`_path_to_decrease` solves are that path's)."""
    h, d = s - s1, s2 - s1
    quad = (n_ok >= 2) & (d != 0)
    c = (y2 - y1 - t1 * d) / jnp.where(quad, d * d, 1.0)
    extrap = y1 + t1 * h + jnp.where(quad, c * h * h, 0.0)
    return jnp.where((n_ok >= 1) & jnp.all(jnp.isfinite(extrap)), extrap, y1)


def _path_to_decrease(params, v_ratios, opts: Options):
    """:func:`_path_y` up to its first sampled decrease of the load (or first failed solve), and the
    tangents dy/dv there: ``(Solution (m,), tangents (m, n))``.

    The samples it solves are those of the scan (the same predictor and solve); the ones after the
    stop are not solved (``converged`` False, ``y`` the last state, no derivatives): nothing past the
    first decrease enters the ramp (its limit search brackets the maximum by the samples around that
    decrease, and :func:`_context` replaces the rest of the path by the limit point). The loop runs
    without derivatives; the implicit ones are attached to every sample from its own Jacobian."""
    vres = _vres(opts)
    fixed = jax.lax.stop_gradient(params)
    y0 = _system_y(jnp.array(REFERENCE), opts)
    m, n = v_ratios.shape[0], y0.shape[0]
    z = jnp.zeros((), float)

    def cond(c):
        return (c[0] < m) & ~c[1]

    def body(c):
        k, _, y1, s1, t1, y2, s2, n_ok, L1, Y, C, RN, IT, JS, TS = c
        s = v_ratios[k]
        sol, t = solve_along(vres, _predict(y1, s1, t1, y2, s2, n_ok, s), (fixed, v_ratios[0]),
                             lambda a, v: (a[0], v), s, opts.solver)
        ok = sol.converged
        ok_t = ok & jnp.all(jnp.isfinite(t))
        L = _load(sol.y, fixed, opts)
        stop = ~ok | ((k >= 1) & (L < L1))
        return (k + 1, stop, jnp.where(ok, sol.y, y1), jnp.where(ok, s, s1),
                jnp.where(ok_t, t, jnp.where(ok, 0.0, t1)), jnp.where(ok, y1, y2), jnp.where(ok, s1, s2),
                n_ok + ok.astype(jnp.int32), L, Y.at[k].set(sol.y), C.at[k].set(ok),
                RN.at[k].set(sol.residual_norm), IT.at[k].set(sol.iterations), JS.at[k].set(sol.jacobian),
                TS.at[k].set(t))

    init = (jnp.asarray(0), jnp.asarray(False), y0, v_ratios[0], jnp.zeros_like(y0), y0, v_ratios[0],
            jnp.asarray(0, jnp.int32), z, jnp.zeros((m, n)) + y0, jnp.zeros(m, bool), jnp.full(m, jnp.inf),
            jnp.zeros(m, jnp.int32), jnp.zeros((m, n, n)) + jnp.eye(n), jnp.zeros((m, n)))
    out = jax.lax.while_loop(cond, body, init)
    k_end, Y, C, RN, IT, JS, TS = out[0], *out[9:]
    done = jnp.arange(m) < k_end
    Y = jnp.where(done[:, None], Y, out[2])  # the unsolved tail: the last converged state
    TS = jnp.where(jnp.all(jnp.isfinite(TS), axis=1)[:, None], TS, 0.0)
    ys = jax.vmap(lambda y, v, J: _attach(vres, y, (params, v), J))(Y, v_ratios, JS)
    return Solution(ys, C, RN, IT, JS), TS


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
    opts = check_options(opts)
    v_ratios = _v_ratios(opts) if v_ratios is None else jnp.asarray(v_ratios, float)
    sols = _path_y(params, v_ratios, opts)
    loads = jax.vmap(lambda y: _load(y, params, opts))(sols.y)
    valid = jnp.cumprod(sols.converged.astype(jnp.int32)).astype(bool)
    rising = jnp.concatenate([jnp.array([True]), loads[1:] >= loads[:-1]])
    loaded = jnp.cumprod((valid & rising).astype(jnp.int32)).astype(bool)
    return jax.vmap(lambda y, c, rn, it, b: system_state(y, params, opts, c, rn, it, b))(
        sols.y, sols.converged, sols.residual_norm, sols.iterations, loaded)


def _path_tangent(J):
    """dy/dv (n,) at a volume-path state from its Jacobian ``J`` = dR/dy: the control v enters only
    the last (volume) equation, with coefficient -1, so J dy/dv = -dR/dv = e_last (no derivatives)."""
    J = jax.lax.stop_gradient(J)
    return linear_solve(J, jnp.zeros(J.shape[-1], J.dtype).at[-1].set(1.0))


def _hermite_basis(u):
    """The cubic Hermite basis on [0, 1] at u: (h00, h10, h01, h11)."""
    u2, u3 = u * u, u * u * u
    return 2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, 3 * u2 - 2 * u3, u3 - u2


def _hermite_y(u, h, ya, ta, yb, tb):
    """The cubic Hermite in v between path states ``ya``, ``yb`` (tangents dy/dv ``ta``, ``tb``, the
    interval's width ``h``) at the fraction ``u`` of the interval."""
    h00, h10, h01, h11 = _hermite_basis(u)
    return h00 * ya + h10 * h * ta + h01 * yb + h11 * h * tb


def _hermite_dy(u, h, ya, ta, yb, tb):
    """d/dv of :func:`_hermite_y` at the fraction ``u`` of the interval."""
    u2 = u * u
    d00, d10, d11 = 6 * u2 - 6 * u, 3 * u2 - 4 * u + 1, 3 * u2 - 2 * u
    return d00 * (ya - yb) / h + d10 * ta + d11 * tb


def _invert_hermite(p, u0, h, Pa, ga, Pb, gb, n_iter: int = 6):
    """u in [0, 1] with the cubic Hermite of the load (values ``Pa``, ``Pb``, slopes dP/dv ``ga``,
    ``gb`` on an interval of width ``h``) equal to ``p``: Newton on the cubic from ``u0`` (the linear
    estimate), kept inside [0, 1] (a start for the pressure solve; scalar work, no model evaluation)."""
    def step(_, u):
        h00, h10, h01, h11 = _hermite_basis(u)
        f = h00 * Pa + h10 * h * ga + h01 * Pb + h11 * h * gb - p
        u2 = u * u
        df = (6 * u2 - 6 * u) * (Pa - Pb) + (3 * u2 - 4 * u + 1) * h * ga + (3 * u2 - 2 * u) * h * gb
        du = jnp.where(df > 0, f / jnp.where(df > 0, df, 1.0), 0.0)
        return jnp.clip(u - du, 0.0, 1.0)

    return jax.lax.fori_loop(0, n_iter, step, u0, unroll=True)


def _slopes(params, opts: Options, ys, tangents):
    """dP/dv (m,) of the ``definition``'s load along the path (no derivatives): grad P . dy/dv."""
    return jax.vmap(lambda y, t: jax.jvp(lambda y_: _load(y_, params, opts), (y,), (t,))[1])(
        jax.lax.stop_gradient(ys), tangents)


def _limit(params, opts: Options, v_ratios, sols, tangents):
    loads = jax.vmap(lambda y: _load(y, params, opts))(sols.y)
    vres = _vres(opts)
    ys = jax.lax.stop_gradient(sols.y)
    m = v_ratios.shape[0]

    def load_of_control(s):
        # the start: the cubic Hermite of the path in v on the sample interval holding s
        s0 = jax.lax.stop_gradient(s)
        k = jnp.clip(jnp.searchsorted(v_ratios, s0) - 1, 0, m - 2)
        h = v_ratios[k + 1] - v_ratios[k]
        u = jnp.clip((s0 - v_ratios[k]) / h, 0.0, 1.0)
        guess = _hermite_y(u, h, ys[k], tangents[k], ys[k + 1], tangents[k + 1])
        lin = jax.vmap(lambda col: jnp.interp(s0, v_ratios, col), in_axes=1)(ys)
        guess = jnp.where(jnp.all(jnp.isfinite(guess)), guess, lin)
        sol = _root(vres, guess, (params, s), opts.solver)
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
    dy: jax.Array  # (m, n) dy/dv at the entries of ys (no derivatives): the Hermite starts
    slopes: jax.Array  # (m,) dP/dv there (no derivatives)


def _context(params, opts: Options) -> _PathContext:
    v_ratios = _v_ratios(opts)
    sols, tangents = _path_to_decrease(params, v_ratios, opts)
    lp, loads = _limit(params, opts, v_ratios, sols, tangents)
    valid = jnp.cumprod(sols.converged.astype(jnp.int32)).astype(bool)
    last = jnp.max(jnp.where(valid, jnp.arange(v_ratios.shape[0]), 0))
    v_end = jnp.where(lp.found, lp.control, v_ratios[last])
    y_end = jnp.where(lp.found, lp.y, sols.y[last])
    rising = valid & (v_ratios < v_end)
    v = jnp.where(rising, v_ratios, v_end)
    loads = jnp.where(rising, loads, lp.load)
    ys = jnp.where(rising[:, None], sols.y, y_end)
    # dy/dv and dP/dv at the end state: of the last converged sample, or at a found maximum dP/dv = 0
    # and dy/dv the derivative of the path's cubic Hermite on the sample interval holding it (no
    # model evaluation; the samples past the maximum are on the path)
    m = v_ratios.shape[0]
    v_end0 = jax.lax.stop_gradient(v_end)
    k = jnp.clip(jnp.searchsorted(v_ratios, v_end0) - 1, 0, m - 2)
    h = v_ratios[k + 1] - v_ratios[k]
    ys0 = jax.lax.stop_gradient(sols.y)
    t_lim = _hermite_dy(jnp.clip((v_end0 - v_ratios[k]) / h, 0.0, 1.0), h, ys0[k], tangents[k],
                        ys0[k + 1], tangents[k + 1])
    slopes = _slopes(params, opts, ys0, tangents)
    t_end = jnp.where(lp.found, t_lim, tangents[last])
    g_end = jnp.where(lp.found, 0.0, slopes[last])
    dy = jnp.where(rising[:, None], tangents, t_end)
    slopes = jnp.where(rising, slopes, g_end)
    return _PathContext(v, loads, ys, lp._replace(control=v_end, y=y_end), dy, slopes)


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
    opts = check_options(opts)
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
    linear = ctx.ys[i] + t * (ctx.ys[j] - ctx.ys[i])
    # the start: the cubic Hermite of the path in v at the v where the cubic Hermite of P(v) on the
    # bracket equals the pressure (values and slopes dP/dv at both ends; the linear estimate else)
    h = ctx.v[j] - ctx.v[i]
    u = _invert_hermite(pressure, t, h, ctx.loads[i], ctx.slopes[i], ctx.loads[j], ctx.slopes[j])
    cubic = _hermite_y(u, h, ctx.ys[i], ctx.dy[i], ctx.ys[j], ctx.dy[j])
    guess = jax.lax.stop_gradient(jnp.where(jnp.all(jnp.isfinite(cubic)), cubic, linear))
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
    return system_state(y, params, opts, converged, rn, its, below, v_max(opts), covered)


def path_slope(y, params, opts: Options):
    """d(load)/dv along the volume path at the state y (6,): J dy/dv = -dr/dv (the local branch test)."""
    J = jax.jacfwd(_vres(opts))(y, (params, volume_ratio(y[:4])))
    dy = jnp.linalg.solve(jax.lax.stop_gradient(J), jnp.zeros(y.shape[-1]).at[-1].set(1.0))
    return jax.jvp(lambda y_: _load(y_, params, opts), (jax.lax.stop_gradient(y),), (dy,))[1]


def _solve_local(params, pressure, y0, opts: Options, limit=None) -> TextileState:
    sol = _root(_pres(opts), y0, (params, pressure), opts.solver)
    slope = path_slope(sol.y, params, opts)
    below, covered = _limit_flags(slope > 0, True, limit, pressure, sol.y)
    return system_state(sol.y, params, opts, sol.converged, sol.residual_norm, sol.iterations, below,
                        v_max(opts), covered)


def as_system_unknowns(y0, opts: Options):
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
    opts = check_options(opts)
    pressure = jnp.asarray(pressure, float)
    if y0 is None:
        return _solve_on_branch(params, pressure, opts, _context(params, opts), limit)
    return _solve_local(params, pressure, as_system_unknowns(y0, opts), opts, limit)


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
    opts = check_options(opts)
    ctx = _context(params, opts)
    states = jax.vmap(lambda P: _solve_on_branch(params, P, opts, ctx))(jnp.asarray(pressures, float))
    return states, _public_limit(ctx.limit, params, opts)


def solve_full(params, pressure, opts: Options):
    """The state at ``pressure`` (as :func:`solve` without ``y0``) and the limit point (as
    :func:`limit_pressure`), from one traced volume path: what the eager API needs (``opts`` a checked
    :class:`Options`)."""
    ctx = _context(params, opts)
    return _solve_on_branch(params, pressure, opts, ctx), _public_limit(ctx.limit, params, opts)


# Each function of the contract is jitted as a whole (``opts`` static): called eagerly (a notebook,
# a script) it is one compiled program per (opts, shapes), reused for every new parameter value,
# never op-by-op dispatch; inside other jitted code it simply inlines.
volume_path = jit_with_options(volume_path, Options)
limit_pressure = jit_with_options(limit_pressure, Options)
solve = jit_with_options(solve, Options)
ramp = jit_with_options(ramp, Options)
