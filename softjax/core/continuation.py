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

from softjax.core.solver import Residual, Solution, SolverOptions, solve, tangent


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
    theorem with the solve's own Jacobian, :func:`softjax.core.solver.tangent`: one residual JVP, no
    further Jacobian) and the curvature that makes the parabola pass through the state before it,

        y(s) = y1 + t1 h + c h^2,   h = s - s1,   c = (y2 - y1 - t1 (s2 - s1)) / (s2 - s1)^2,

    (error O(h^3), one Newton step fewer than a secant on curved paths; a linear Taylor step after
    the first converged state). A step that fails to converge does not poison the rest: the next one
    restarts from the last converged state(s). Each entry keeps its own ``converged`` flag.
    """
    values = jnp.asarray(values, dtype=float)
    y0 = jnp.asarray(y0, dtype=float)

    def step(carry, s):
        y1, s1, t1, y2, s2, n_ok = carry
        guess = y1
        if predictor:
            h, d = s - s1, s2 - s1
            quad = (n_ok >= 2) & (d != 0)
            c = (y2 - y1 - t1 * d) / jnp.where(quad, d * d, 1.0)
            extrap = y1 + t1 * h + jnp.where(quad, c * h * h, 0.0)
            guess = jnp.where((n_ok >= 1) & jnp.all(jnp.isfinite(extrap)), extrap, y1)
        a = set_param(args, s)
        sol = solve(residual, guess, a, opts)
        ok = sol.converged
        t = tangent(residual, sol, lambda s_: set_param(args, s_), s) if predictor else t1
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
