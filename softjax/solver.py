"""The one equilibrium-solve module: damped Newton with implicit differentiation.

Every model writes its equilibrium as ``residual(y, args) -> r`` with ``y`` a 1-D array of
unknowns (shape ``(n,)``), ``args`` an immutable pytree (parameters, pressure, ...) and ``r`` of
shape ``(n,)``, scaled by the model to be O(1). :func:`solve` finds ``y*`` with
``residual(y*, args) = 0`` and returns a :class:`Solution` carrying the converged flag, the
residual norm and the iteration count. It works under ``jit``, ``vmap`` and ``grad``.

Implicit differentiation lives here and only here. At a root ``F(y*(theta), theta) = 0``, so

    (dF/dy) (dy*/dtheta) = - dF/dtheta                                   (forward, JVP)
    (dF/dy)^T  w        = v ,   vjp(v) = - w^T dF/dtheta                  (reverse, VJP)

``jax.lax.custom_root`` builds both from ``tangent_solve``, which solves the linear system with
the Jacobian ``J = dF/dy`` at the root (a dense ``jnp.linalg.solve``: the models have 1-6 unknowns).
The Newton iterations themselves are never differentiated, so gradients cost one linear solve.

This module is also the only place that touches :mod:`jaxopt` (unmaintained): its optimisers are
wrapped in :func:`minimize_bounded` and :func:`least_squares`, so swapping it out is a one-file
change, and its deprecation warning is silenced on import.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    warnings.simplefilter("ignore", FutureWarning)
    import jaxopt

Residual = Callable[[jax.Array, Any], jax.Array]


class Solution(NamedTuple):
    """Result of a root solve.

    y: (n,) the last iterate (the root when ``converged``); converged: bool; residual_norm:
    ||residual(y, args)||_2 at ``y``; iterations: Newton steps taken.
    """

    y: jax.Array
    converged: jax.Array
    residual_norm: jax.Array
    iterations: jax.Array


class SolverOptions(NamedTuple):
    """tol: residual 2-norm at which a state counts as converged; max_iter: Newton steps;
    max_halvings: backtracking halvings of a step before it is taken anyway."""

    tol: float = 1e-10
    max_iter: int = 60
    max_halvings: int = 12


def _jac(f, y):
    return jax.jacfwd(f)(y)


def _newton(f, y0, opts: SolverOptions):
    """Damped Newton: full step, halved until ||r|| decreases (Armijo, 1e-4), up to max_halvings."""

    def norm(r):
        return jnp.sqrt(jnp.sum(r * r))

    r0 = f(y0)
    J0 = jnp.zeros((y0.shape[0], y0.shape[0]), y0.dtype) + jnp.eye(y0.shape[0], dtype=y0.dtype)

    def cond(c):
        y, r, it, _ = c
        rn = norm(r)
        return (rn > opts.tol) & (it < opts.max_iter) & jnp.isfinite(rn)

    def body(c):
        y, r, it, _ = c
        J = _jac(f, y)
        dy = -jnp.linalg.solve(J, r)
        dy = jnp.where(jnp.all(jnp.isfinite(dy)), dy, jnp.zeros_like(dy))
        rn = norm(r)

        def ls_cond(s):
            t, r_new, k = s
            bad = ~jnp.isfinite(norm(r_new)) | (norm(r_new) > (1.0 - 1e-4 * t) * rn)
            return bad & (k < opts.max_halvings)

        def ls_body(s):
            t, _, k = s
            t = 0.5 * t
            return t, f(y + t * dy), k + 1

        t, r_new, _ = jax.lax.while_loop(ls_cond, ls_body, (1.0, f(y + dy), 0))
        return y + t * dy, r_new, it + 1, J

    y, r, it, J = jax.lax.while_loop(cond, body, (y0, r0, 0, J0))
    # one polishing (chord) step past the tolerance with the last Jacobian (no new Jacobian is
    # formed; near the root it brings the residual close to machine precision), kept only if it
    # lowers the residual
    y_p = y - jnp.linalg.solve(J, r)
    r_p = f(y_p)
    better = jnp.isfinite(norm(r_p)) & (norm(r_p) < norm(r))
    y = jnp.where(better, y_p, y)
    r = jnp.where(better, r_p, r)
    rn = norm(r)
    return y, (rn <= opts.tol) & jnp.isfinite(rn) & jnp.all(jnp.isfinite(y)), rn, it


def _tangent_solve(g, b):
    # g is the linear map v -> J v with J = dF/dy at the root; materialise J and solve J x = b.
    J = jax.jacfwd(g)(b)
    return jnp.linalg.solve(J, b)


def solve(residual: Residual, y0, args, opts: SolverOptions = SolverOptions()) -> Solution:
    """Root of ``residual(., args)`` from ``y0`` (n,), differentiable w.r.t. ``args`` implicitly.

    The returned ``y`` is differentiable (JVP and VJP) with respect to every array in ``args``
    through the implicit function theorem (see module docstring); it does not depend on ``y0``.
    ``converged`` must be checked: a non-converged ``y`` is the last iterate, not an answer.
    """
    y0 = jnp.asarray(y0, dtype=float)

    def f(y):
        return residual(y, args)

    def newton(f_, y_init):
        y, conv, rn, it = _newton(f_, jax.lax.stop_gradient(y_init), opts)
        # aux travels as floats: custom_root's JVP rule mishandles bool/int auxiliaries
        return y, jnp.stack([conv.astype(y.dtype), rn, it.astype(y.dtype)])

    y, aux = jax.lax.custom_root(f, y0, newton, _tangent_solve, has_aux=True)
    aux = jax.lax.stop_gradient(aux)
    return Solution(y, aux[0] > 0.5, aux[1], aux[2].astype(jnp.int32))


def solve_unrolled(residual: Residual, y0, args, n_iter: int = 30) -> Solution:
    """Plain Newton for a fixed ``n_iter`` steps, differentiated by unrolling (a test oracle for
    :func:`solve`'s implicit derivatives; not used by the models)."""
    y0 = jnp.asarray(y0, dtype=float)

    def f(y):
        return residual(y, args)

    def body(_, y):
        return y - jnp.linalg.solve(_jac(f, y), f(y))

    y = jax.lax.fori_loop(0, n_iter, body, y0)
    r = f(y)
    rn = jnp.sqrt(jnp.sum(r * r))
    return Solution(y, rn <= SolverOptions().tol, rn, jnp.asarray(n_iter))


# --------------------------------------------------------------------------------------------
# Optimisers (the only jaxopt entry points)
# --------------------------------------------------------------------------------------------


class OptResult(NamedTuple):
    """params: optimum (pytree); value: objective there; grad_norm; iterations; converged."""

    params: Any
    value: jax.Array
    grad_norm: jax.Array
    iterations: jax.Array
    converged: jax.Array


def minimize_bounded(fun: Callable, x0, bounds, args=(), maxiter: int = 200, tol: float = 1e-9):
    """Minimise ``fun(x, *args)`` subject to ``bounds = (lower, upper)`` with L-BFGS-B (jaxopt).

    ``fun`` must be differentiable with ``jax.grad``; returns :class:`OptResult`.
    """
    solver = jaxopt.LBFGSB(fun=fun, maxiter=maxiter, tol=tol)
    res = solver.run(x0, bounds, *args)
    g = jax.grad(fun)(res.params, *args)
    gn = jnp.sqrt(sum(jnp.sum(v * v) for v in jax.tree_util.tree_leaves(g)))
    return OptResult(res.params, res.state.value, gn, res.state.iter_num, res.state.error <= tol)


def least_squares(residual_fun: Callable, x0, args=(), maxiter: int = 100, tol: float = 1e-10):
    """Levenberg-Marquardt on ``residual_fun(x, *args) -> r`` (m,), ``x0`` (n,); minimises 0.5 ||r||^2.

    A compact dense LM (Marquardt scaling, gain-ratio damping update) in one ``lax.while_loop``: it
    compiles in a fraction of the time of jaxopt's and the models' fits have n <= 5 unknowns. Each
    step solves ``(J^T J + lam diag(J^T J)) dx = -J^T r`` with ``J = dr/dx`` (``jax.jacfwd``, so
    residuals that go through :func:`solve` are differentiated implicitly). Converged when the
    scaled gradient ``||J^T r||_inf <= tol * max(1, 0.5||r||^2)`` or the step is below
    ``tol * (1 + ||x||)`` after a successful step. ``grad_norm`` is that of the last Jacobian formed.
    """
    x0 = jnp.asarray(x0, dtype=float)
    fun = lambda x: residual_fun(x, *args)
    jac = jax.jacfwd(fun)  # traced once, at the top of the loop body (keeps compile time small)

    def cost(r):
        return 0.5 * jnp.sum(r * r)

    def cond(c):
        x, r, g, lam, it, stop = c
        return (it < maxiter) & ~stop & jnp.isfinite(cost(r))

    def body(c):
        x, r, _, lam, it, _ = c
        J = jac(x)
        g = J.T @ r
        grad_ok = jnp.max(jnp.abs(g)) <= tol * jnp.maximum(1.0, cost(r))
        A = J.T @ J
        D = jnp.maximum(jnp.diag(A), 1e-12 * jnp.max(jnp.diag(A)) + 1e-300)
        dx = -jnp.linalg.solve(A + lam * jnp.diag(D), g)
        x_new = x + dx
        r_new = fun(x_new)
        actual = cost(r) - cost(r_new)
        predicted = -(g @ dx) - 0.5 * dx @ (A @ dx)
        rho = actual / jnp.maximum(predicted, 1e-300)
        ok = jnp.isfinite(cost(r_new)) & (actual > 0) & ~grad_ok
        lam_new = jnp.where(ok, lam * jnp.maximum(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3), lam * 4.0)
        small = ok & (jnp.sqrt(jnp.sum(dx * dx)) <= tol * (1.0 + jnp.sqrt(jnp.sum(x * x))))
        x_acc = jnp.where(ok, x_new, x)
        r_acc = jnp.where(ok, r_new, r)
        return x_acc, r_acc, g, lam_new, it + 1, grad_ok | small

    r0 = fun(x0)
    init = (x0, r0, jnp.full(x0.shape, jnp.inf), jnp.asarray(1e-3, x0.dtype), 0, jnp.asarray(False))
    x, r, g, lam, it, stop = jax.lax.while_loop(cond, body, init)
    value = cost(r)
    converged = jnp.isfinite(value) & stop
    return OptResult(x, value, jnp.sqrt(jnp.sum(g * g)), it, converged)
