"""Continuation along a parameter with warm starts, and first-maximum (limit point) location.

A *path* solves ``residual(y, set_param(args, s)) = 0`` for a sequence of values ``s`` with a
``lax.scan``, each solve started from the previous converged state. Two uses:

* a **load ramp** (``s`` = pressure): states on the loaded branch, warm-started;
* a **displacement-like path** (``s`` = a kinematic quantity such as the inner radius or the
  volume, the load being one of the unknowns): it passes through the pressure maximum where
  pressure control would jump branches. :func:`first_maximum` locates that maximum on the path and
  refines it as the root of d(load)/ds (regula falsi, Illinois), computed by implicit differentiation through
  :func:`softjax.core.solver.solve`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from softjax.core.solver import Residual, Solution, SolverOptions, attach, solve, solve_along


def _predict(y1, s1, t1, y2, s2, n_ok, s):
    """The quadratic predictor of :func:`path` at ``s`` from the last converged state ``y1`` (control
    ``s1``, tangent ``t1``) and the one before (``y2``, ``s2``), after ``n_ok`` converged states:
    ``y1 + t1 h + c h^2`` (linear after one state, ``y1`` before any or when not finite)."""
    h, d = s - s1, s2 - s1
    quad = (n_ok >= 2) & (d != 0)
    c = (y2 - y1 - t1 * d) / jnp.where(quad, d * d, 1.0)
    extrap = y1 + t1 * h + jnp.where(quad, c * h * h, 0.0)
    return jnp.where((n_ok >= 1) & jnp.all(jnp.isfinite(extrap)), extrap, y1)


def path(
    residual: Residual,
    y0,
    args,
    set_param: Callable[[Any, jax.Array], Any],
    values,
    opts: SolverOptions = SolverOptions(),
    predictor: bool = True,
) -> Solution:
    """Solutions along ``values`` (m,), warm-started; fields of the result have a leading (m,).

    Each solve starts from a quadratic predictor (``predictor``, static; else from the last converged
    state ``y1``): the tangent ``t1 = dy/ds`` at the last converged state (the implicit function
    theorem with the solve's own Jacobian and dR/ds from the same forward-mode pass,
    :func:`softjax.core.solver.solve_along`: no further evaluation of the model) and the curvature
    that makes the parabola pass through the state before it,

        y(s) = y1 + t1 h + c h^2,   h = s - s1,   c = (y2 - y1 - t1 (s2 - s1)) / (s2 - s1)^2,

    (error O(h^3), one Newton step fewer than a secant on curved paths; a linear Taylor step after
    the first converged state). A step that fails to converge does not poison the rest: the next one
    restarts from the last converged state(s). Each entry keeps its own ``converged`` flag.
    """
    values = jnp.asarray(values, dtype=float)
    y0 = jnp.asarray(y0, dtype=float)

    def step(carry, s):
        y1, s1, t1, y2, s2, n_ok = carry
        guess = _predict(y1, s1, t1, y2, s2, n_ok, s) if predictor else y1
        if predictor:  # the state and its tangent from one Newton iteration (dR/ds with the Jacobian)
            sol, t = solve_along(residual, guess, args, set_param, s, opts)
        else:
            sol, t = solve(residual, guess, set_param(args, s), opts), t1
        ok = sol.converged
        ok_t = ok & jnp.all(jnp.isfinite(t))
        new = (jnp.where(ok, sol.y, y1), jnp.where(ok, s, s1), jnp.where(ok_t, t, jnp.where(ok, 0.0, t1)),
               jnp.where(ok, y1, y2), jnp.where(ok, s1, s2), n_ok + ok.astype(jnp.int32))
        return new, sol

    init = (y0, values[0], jnp.zeros_like(y0), y0, values[0], jnp.asarray(0, jnp.int32))
    _, sols = jax.lax.scan(step, init, values)
    return sols


XTOL = 1e-12  # the refined maximum is located to this fraction of its initial bracket


class LimitPoint(NamedTuple):
    """First maximum of a load along a path.

    found: a maximum lies inside the sampled range (else ``load`` is the largest sampled load
    and the loaded branch continues past the range); control: value of the path parameter at the
    maximum; load: the maximum load (internal units); y: state there.
    """

    found: jax.Array
    control: jax.Array
    load: jax.Array
    y: jax.Array


def first_maximum(
    load_of_control: Callable[[jax.Array], tuple[jax.Array, jax.Array, jax.Array]],
    controls,
    loads,
    ok,
    n_bisect: int = 40,
    attach: Callable[[jax.Array, jax.Array], tuple[jax.Array, jax.Array]] | None = None,
    y_like=None,
    slope_of_control: Callable[[jax.Array], tuple] | None = None,
) -> LimitPoint:
    """Refine the first local maximum of ``loads`` (m,) sampled at ``controls`` (m,).

    ``load_of_control(s) -> (load, y, converged)`` evaluates one state on the path and must be
    differentiable in ``s`` (it is: it goes through :func:`solve`). ``ok`` (m,) marks converged
    samples; the path is considered only up to the first unconverged one. The maximum is bracketed
    by the samples around the first decrease and refined as the root of g = d(load)/ds (forward
    mode through the solve): both bracket ends, then regula falsi with the Illinois modification
    (superlinear), falling back to the midpoint whenever the end slopes do not bracket a maximum,
    until the bracket is ``XTOL`` of its initial width (at most ``n_bisect + 2`` trips; ~6-10
    in practice against 40 for bisection). The loop runs without derivatives; the returned state is
    the evaluated one with the smallest |g|, and its derivatives come from ``attach(s, y) -> (load,
    y)`` (the state ``y`` at ``s`` with implicit derivatives attached, e.g. via
    :func:`softjax.core.solver.attach`), or, without ``attach``, from one more
    ``load_of_control(s*)``: dP_max/dtheta = dP/dtheta at fixed s* (g = 0 there). ``y_like``: an
    array shaped like the state ``y`` (else found by tracing ``load_of_control``).
    ``slope_of_control(s) -> (load, g, y, converged)``, if given, evaluates a state and its slope
    in one go (e.g. g from the solve's own Jacobian, :func:`softjax.core.solver.tangent`) instead of
    the JVP through the solve. Jittable and vmappable.
    """
    controls = jnp.asarray(controls, float)
    loads = jnp.asarray(loads, float)
    m = loads.shape[0]
    idx = jnp.arange(m)
    valid = jnp.cumprod(ok.astype(jnp.int32)).astype(bool)
    dec = (loads[1:] < loads[:-1]) & valid[1:]
    has_dec = jnp.any(dec)
    i_dec = jnp.argmax(dec)  # first i with load[i+1] < load[i]
    lo = controls[jnp.maximum(i_dec - 1, 0)]
    hi = controls[jnp.minimum(i_dec + 1, m - 1)]

    if attach is None:
        def attach(s, y):
            load, y, _ = load_of_control(s)
            return load, y
    # the loop carries no derivatives (a while_loop): they are attached at the end
    lo, hi = jax.lax.stop_gradient(lo), jax.lax.stop_gradient(hi)
    xtol = XTOL * (hi - lo)

    def at(c):
        # the state at c and g = d(load)/ds there: from slope_of_control, or one forward-mode pass
        # (a JVP through the implicit solve: its primal is the state, so every trip solves once)
        if slope_of_control is not None:
            load, g, y, conv = slope_of_control(c)
        else:
            (load, y, conv), (g, _, _) = jax.jvp(load_of_control, (c,), (jnp.ones_like(c),))
        return jax.lax.stop_gradient(load), jax.lax.stop_gradient(y), conv, jax.lax.stop_gradient(g)

    # the state's shape: from y_like when given (tracing load_of_control once more only to learn
    # it costs as much as tracing the solve)
    y_like = jax.eval_shape(load_of_control, lo)[1] if y_like is None else jnp.asarray(y_like)
    z = jnp.zeros((), float)

    def cond(c):
        return (c[-2] < n_bisect + 2) & ~c[-1]

    def body(c):
        a, ga, b, gb, side, s_best, g_best, load_b, y_b, conv_b, i, _ = c
        # trips 0 and 1 evaluate the bracket ends; then regula falsi (Illinois), or the midpoint
        # when the end slopes do not bracket a maximum or the secant point falls outside
        rf = (a * gb - b * ga) / jnp.where(gb != ga, gb - ga, 1.0)
        use_rf = (ga > 0) & (gb < 0) & (rf > a) & (rf < b)
        s = jnp.where(i == 0, a, jnp.where(i == 1, b, jnp.where(use_rf, rf, 0.5 * (a + b))))
        load, y, conv, g = at(s)
        g = jnp.where(jnp.isfinite(g), g, 0.0)
        ends = i < 2
        rising = g > 0
        a_n = jnp.where(ends | ~rising, a, s)
        b_n = jnp.where(ends | rising, b, s)
        # Illinois: an end kept twice in a row has its slope halved
        ga_new = jnp.where(rising, g, jnp.where(side < 0, 0.5 * ga, ga))
        gb_new = jnp.where(rising, jnp.where(side > 0, 0.5 * gb, gb), g)
        ga_n = jnp.where(i == 0, g, jnp.where(ends, ga, ga_new))
        gb_n = jnp.where(i == 1, g, jnp.where(ends, gb, gb_new))
        side_n = jnp.where(ends, 0, jnp.where(rising, 1, -1))
        better = jnp.abs(g) < g_best
        done = (i >= 1) & ((b_n - a_n <= xtol) | (g == 0.0))
        keep = lambda new, old: jnp.where(better, new, old)  # noqa: E731
        return (a_n, ga_n, b_n, gb_n, side_n, keep(s, s_best), jnp.minimum(jnp.abs(g), g_best),
                keep(load, load_b), keep(y, y_b), keep(conv, conv_b), i + 1, done)

    init = (lo, z, hi, z, jnp.asarray(0), lo, z + jnp.inf, z, jnp.zeros(y_like.shape, y_like.dtype),
            jnp.asarray(False), jnp.asarray(0), jnp.asarray(False))
    out = jax.lax.while_loop(cond, body, init)
    s_star, load_star, y_star, conv = out[5], out[7], out[8], out[9]
    load_star, y_star = attach(s_star, y_star)
    last_valid = jnp.max(jnp.where(valid, idx, 0))
    found = has_dec & conv
    load_out = jnp.where(found, load_star, jnp.max(jnp.where(valid, loads, -jnp.inf)))
    s_out = jnp.where(found, s_star, controls[last_valid])
    return LimitPoint(found, s_out, load_out, y_star)


class _Search(NamedTuple):
    """Carry of :func:`march_to_maximum` (one while-loop, one solve per trip)."""

    phase: jax.Array  # 0: march, 1: refine, 2: done
    k: jax.Array  # next control index of the march
    y1: jax.Array  # last converged march state, its control, tangent, load and slope
    s1: jax.Array
    t1: jax.Array
    L1: jax.Array
    g1: jax.Array
    y2: jax.Array  # the march state before it
    s2: jax.Array
    g2: jax.Array
    L_max: jax.Array  # largest load of the converged march states
    ya: jax.Array  # the three march samples around the first decrease (interpolation anchors)
    sa: jax.Array
    ym: jax.Array
    sm: jax.Array
    yb: jax.Array
    sb: jax.Array
    a: jax.Array  # the bracket of the maximum, its end slopes and the Illinois side
    ga: jax.Array
    b: jax.Array
    gb: jax.Array
    side: jax.Array
    xtol: jax.Array
    s_best: jax.Array  # the refined state with the smallest |slope|
    g_best: jax.Array
    y_best: jax.Array
    conv_best: jax.Array
    i: jax.Array  # refinement trips
    has_dec: jax.Array


def march_to_maximum(
    residual: Residual,
    y0,
    args,
    set_param: Callable[[Any, jax.Array], Any],
    controls,
    load_of: Callable[[jax.Array, Any], jax.Array],
    opts: SolverOptions = SolverOptions(),
    n_refine: int = 40,
) -> LimitPoint:
    """First maximum of ``load_of(y, args)`` along the path ``residual(y, set_param(args, s)) = 0``:
    the work of :func:`path` followed by :func:`first_maximum`, in one loop with one solve per trip.

    **March**: the controls ``controls`` (m,), rising, one after the other from ``y0``, each solve
    started from the quadratic predictor of :func:`path` (the tangent from the solve's own Jacobian
    pass, :func:`softjax.core.solver.solve_along`, and the curvature through the state before), until
    the load first decreases, a solve fails (the path ends there) or the controls run out. The slope
    ``g = d load/ds`` of every march state comes from the same tangent (no further solve).

    **Refine**: a decrease between samples ``k-1`` and ``k`` brackets the maximum by
    ``[s_{k-2}, s_k]`` (the samples around the peak sample, as :func:`first_maximum`), whose end slopes
    are known from the march; it is refined as the root of g by regula falsi with the Illinois
    modification (the midpoint whenever the end slopes do not bracket a maximum), each solve started
    from the piecewise-linear interpolation of the three march samples, until the bracket is
    ``XTOL`` of its initial width, g = 0, or ``n_refine`` trips.

    The loop carries no derivatives (``args`` enter it through ``stop_gradient``); the returned state
    is the refined one with the smallest |g|, with the implicit derivatives of the solve attached at
    its control (:func:`softjax.core.solver.attach`): dP_max/dtheta = dP/dtheta at fixed s* (g = 0
    there). The loop stops past the maximum instead of marching the whole range, so a trip count of
    about (samples up to the maximum) + 6-10 replaces m + 8-12 solves, and the program holds one
    Newton solve whose Jacobian pass (of the augmented unknowns (y, s)) also gives the tangent: one
    copy of the model's JVP (a separate tangent JVP was a second one, ~1/3 of the program).

    Parameters
    ----------
    residual : Residual
        ``residual(y, args) -> r`` (n,), the displacement-controlled equations (the load is an unknown
        or a function of the unknowns).
    y0 : array (n,)
        The state at ``controls[0]``.
    args : pytree
        The residual's arguments; ``set_param(args, s)`` sets the control ``s``.
    controls : array (m,)
        The path's samples (rising).
    load_of : callable
        ``load_of(y, args) -> ()`` the load of a state (linear or not: its slope is a JVP along the
        tangent).
    opts : SolverOptions
        Newton options of every solve.
    n_refine : int
        Most refinement trips (static).

    Returns
    -------
    LimitPoint
        found: a maximum inside the sampled range with a converged refined state; control: s* (else
        the last converged sample's control); load: the maximum (else the largest converged sampled
        load); y: the state there in the solver's unknowns (else the last converged sample's).
        Jittable and vmappable.
    """
    controls = jax.lax.stop_gradient(jnp.asarray(controls, float))
    y0 = jax.lax.stop_gradient(jnp.asarray(y0, float))
    args_ng = jax.lax.stop_gradient(args)
    m = controls.shape[0]
    z = jnp.zeros((), float)
    zy = jnp.zeros_like(y0)
    i0 = jnp.asarray(0, jnp.int32)

    def body(c: _Search) -> _Search:
        march = c.phase == 0
        # the march's control and quadratic predictor (as path)
        s_m = controls[jnp.minimum(c.k, m - 1)]
        guess_m = _predict(c.y1, c.s1, c.t1, c.y2, c.s2, c.k, s_m)  # as path (k converged samples)
        # the refinement's control: regula falsi (Illinois) or the midpoint, and its interpolated guess
        rf = (c.a * c.gb - c.b * c.ga) / jnp.where(c.gb != c.ga, c.gb - c.ga, 1.0)
        use_rf = (c.ga > 0) & (c.gb < 0) & (rf > c.a) & (rf < c.b)
        s_r = jnp.where(use_rf, rf, 0.5 * (c.a + c.b))
        lin = lambda s, sl, yl, sh, yh: yl + (yh - yl) * ((s - sl) / jnp.where(sh > sl, sh - sl, 1.0))  # noqa: E731
        guess_r = jnp.where(s_r <= c.sm, lin(s_r, c.sa, c.ya, c.sm, c.ym), lin(s_r, c.sm, c.ym, c.sb, c.yb))
        s = jnp.where(march, s_m, s_r)
        # one Newton iteration gives the state and its tangent (dR/ds from the same Jacobian pass)
        sol, t = solve_along(residual, jnp.where(march, guess_m, guess_r), args_ng, set_param, s, opts)
        load, g = jax.jvp(lambda y: load_of(y, args_ng), (sol.y,), (t,))
        g = jnp.where(jnp.isfinite(g), g, 0.0)
        ok = sol.converged & jnp.all(jnp.isfinite(t))

        # ---- march: shift the samples, or open the bracket at the first decrease, or stop
        dec = ok & (c.k >= 1) & (load < c.L1)
        first = c.k < 2  # the decrease follows the first sample: the bracket starts there
        a0, ga0, ya0 = (jnp.where(first, c.s1, c.s2), jnp.where(first, c.g1, c.g2),
                        jnp.where(first, c.y1, c.y2))
        end_a = jnp.abs(ga0) <= jnp.abs(g)
        step = ok & ~dec
        ph_m = jnp.where(dec, jnp.where(g == 0.0, 2, 1), jnp.where(step & (c.k + 1 < m), 0, 2))
        ph_m = ph_m.astype(jnp.int32)
        mc = _Search(
            ph_m, c.k + 1,
            jnp.where(step, sol.y, c.y1), jnp.where(step, s, c.s1), jnp.where(step, t, c.t1),
            jnp.where(step, load, c.L1), jnp.where(step, g, c.g1),
            jnp.where(step, c.y1, c.y2), jnp.where(step, c.s1, c.s2), jnp.where(step, c.g1, c.g2),
            jnp.where(ok, jnp.maximum(c.L_max, load), c.L_max),
            ya0, a0, c.y1, c.s1, sol.y, s,
            a0, ga0, s, g, i0, XTOL * (s - a0),
            jnp.where(end_a, a0, s), jnp.minimum(jnp.abs(ga0), jnp.abs(g)), jnp.where(end_a, ya0, sol.y),
            dec, i0, dec)

        # ---- refine: shrink the bracket (Illinois: an end kept twice in a row has its slope halved)
        rising = g > 0
        a_n, b_n = jnp.where(rising, s, c.a), jnp.where(rising, c.b, s)
        ga_n = jnp.where(rising, g, jnp.where(c.side < 0, 0.5 * c.ga, c.ga))
        gb_n = jnp.where(rising, jnp.where(c.side > 0, 0.5 * c.gb, c.gb), g)
        better = jnp.abs(g) < c.g_best
        done = (b_n - a_n <= c.xtol) | (g == 0.0) | (c.i + 1 >= n_refine)
        rc = c._replace(
            phase=jnp.where(done, 2, 1).astype(jnp.int32), a=a_n, ga=ga_n, b=b_n, gb=gb_n,
            side=jnp.where(rising, 1, -1).astype(jnp.int32),
            s_best=jnp.where(better, s, c.s_best), g_best=jnp.minimum(jnp.abs(g), c.g_best),
            y_best=jnp.where(better, sol.y, c.y_best),
            conv_best=jnp.where(better, sol.converged, c.conv_best),
            i=c.i + 1)
        return jax.tree_util.tree_map(lambda u, v: jnp.where(march, u, v), mc, rc)

    init = _Search(i0, i0, y0, controls[0], zy, z - jnp.inf, z, y0, controls[0], z, z - jnp.inf,
                   y0, controls[0], y0, controls[0], y0, controls[0], controls[0], z, controls[0], z, i0, z,
                   controls[0], z + jnp.inf, y0, jnp.asarray(False), i0, jnp.asarray(False))
    c = jax.lax.while_loop(lambda c: c.phase < 2, body, init)
    found = c.has_dec & c.conv_best
    y_star = attach(residual, c.y_best, set_param(args, c.s_best))
    return LimitPoint(found, jnp.where(found, c.s_best, c.s1),
                      jnp.where(found, load_of(y_star, args), c.L_max), jnp.where(found, y_star, c.y1))
