"""The one equilibrium-solve module: damped Newton with implicit differentiation.

Every model writes its equilibrium as ``residual(y, args) -> r`` with ``y`` a 1-D array of
unknowns (shape ``(n,)``), ``args`` an immutable pytree (parameters, pressure, ...) and ``r`` of
shape ``(n,)``, scaled by the model to be O(1). :func:`solve` finds ``y*`` with
``residual(y*, args) = 0`` and returns a :class:`Solution` carrying the converged flag, the
residual norm and the iteration count. It works under ``jit``, ``vmap`` and ``grad``.

Implicit differentiation lives here and only here (:func:`_implicit`). At a root
``F(y*(theta), theta) = 0``, so

    J dy* = - (dF/dtheta) dtheta,   J = dF/dy at (y*, theta)             (forward, JVP)
    J^T w = v,   vjp(v) = - w^T dF/dtheta                                 (reverse, VJP: the transpose)

The JVP rule solves the first system with the Jacobian the Newton iteration already holds at the
root (:func:`linear_solve`: closed form for n <= 3, LU above; the models have 1-6 unknowns) and one
JVP of ``F`` w.r.t. ``theta``; JAX transposes it for reverse mode. ``J`` enters the rule as a value
whose own derivative is ``d(dF/dy)`` along (dy*, dtheta) (:func:`_jacobian_given`), so second and higher
derivatives are exact as well, while first derivatives evaluate no Jacobian again. The Newton
iterations themselves are never differentiated, so gradients cost one linear solve.

Optimisers (least squares, bounded minimisation) live in :mod:`softjax.core.optim`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

Residual = Callable[[jax.Array, Any], jax.Array]


class Solution(NamedTuple):
    """Result of a root solve.

    y: (n,) the last iterate (the root when ``converged``); converged: bool; residual_norm:
    ||residual(y, args)||_2 at ``y``; iterations: Newton steps taken; jacobian: (n, n) d residual / dy
    at ``y`` (from the solve's last evaluation, without derivatives: stability checks and tangent
    predictors reuse it instead of evaluating the model once more).
    """

    y: jax.Array
    converged: jax.Array
    residual_norm: jax.Array
    iterations: jax.Array
    jacobian: jax.Array


class SolverOptions(NamedTuple):
    """tol: residual 2-norm at which a state counts as converged; max_iter: Newton steps;
    max_halvings: backtracking halvings of a step before it is taken anyway; polish_above: a
    converged solve whose residual norm is still above this takes one polishing Newton step (below
    it the root is already within rounding of the polished one: the step would cost one more model
    evaluation for nothing)."""

    tol: float = 1e-10
    max_iter: int = 60
    max_halvings: int = 12
    polish_above: float = 1e-13


def linear_solve(A, b):
    """x with A x = b for a small dense (n, n) system, shape (n,) (or (n, k) for a matrix b).

    n <= 3 by Cramer's rule in closed form (under ``vmap`` one fused expression per batch instead of
    one LAPACK call per matrix, ~10x faster at the batch sizes of a map); larger n by LU
    (``jnp.linalg.solve``). A singular A gives non-finite entries, which callers check.
    """
    n = A.shape[-1]
    if n == 1:
        return b / A[0, 0]
    if n == 2:
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
        inv = jnp.array([[A[1, 1], -A[0, 1]], [-A[1, 0], A[0, 0]]]) / det
        return inv @ b
    if n == 3:
        c00 = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
        c01 = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
        c02 = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
        det = A[0, 0] * c00 + A[0, 1] * c01 + A[0, 2] * c02
        adj = jnp.array([
            [c00, A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2], A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]],
            [c01, A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0], A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]],
            [c02, A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1], A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]]])
        return (adj @ b) / det
    return jnp.linalg.solve(A, b)


def _value_and_jacobian(f, y):
    """(f(y), df/dy) from one forward-mode pass: the primal is the JVPs' shared primal."""
    def twice(x):
        r = f(x)
        return r, r

    J, r = jax.jacfwd(twice, has_aux=True)(y)
    return r, J


def _along(residual: Residual, args_of):
    """``f(x) = residual(x[:n], args_of(x[n]))`` of the augmented unknowns ``x = (y, s)``: its
    forward-mode Jacobian (n, n + 1) is ``[dR/dy, dR/ds]`` from one pass (one more tangent
    direction instead of a second JVP of the model for the tangent)."""
    def f(x):
        return residual(x[:-1], args_of(x[-1]))

    return f


def _norm(r):
    return jnp.sqrt(jnp.sum(r * r))


class _Newton(NamedTuple):
    y: jax.Array       # the accepted iterate
    r: jax.Array       # residual there
    J: jax.Array       # Jacobian there
    rn: jax.Array      # its 2-norm (inf before the first evaluation)
    dy: jax.Array      # Newton direction from y (zero where not finite)
    t: jax.Array       # step length being tried
    k: jax.Array       # halvings of the current step so far
    it: jax.Array      # Newton steps accepted
    phase: jax.Array   # 0: start, 1: Newton, 2: polishing step pending, 3: done


def _newton(f, y0, opts: SolverOptions, control=None):
    """Damped Newton with one evaluation of (residual, Jacobian) per loop trip.

    Every trip evaluates ``r, J`` at the trial point ``y + t dy`` (one forward-mode pass, so the
    residual is traced once per solve). A trial is accepted when ``||r||`` decreases enough
    (Armijo, 1e-4) or the step has been halved ``max_halvings`` times; otherwise ``t`` halves. After
    convergence (``||r|| <= tol``, and still above ``polish_above``) one polishing Newton step is
    tried and kept only if it lowers the residual (it brings the residual close to machine
    precision); it is skipped when no Newton step was taken. The Jacobian of the accepted iterate is
    kept (``Solution.jacobian``).

    ``control`` (scalar, optional): ``f`` is then ``f(x)`` of the augmented ``x = (y, s)``
    (:func:`_along`) and the kept Jacobian is (n, n + 1), its last column dR/ds at the accepted
    iterate (the Newton steps use the first n columns).
    """
    n = y0.shape[0]
    k = 0 if control is None else 1
    z = jnp.zeros((), y0.dtype)
    s0 = _Newton(y0, jnp.zeros(n, y0.dtype), jnp.zeros((n, n + k), y0.dtype), z + jnp.inf,
                 jnp.zeros_like(y0), z + 1.0, jnp.zeros((), jnp.int32), jnp.zeros((), jnp.int32),
                 jnp.zeros((), jnp.int32))
    ev = (lambda y_: _value_and_jacobian(f, y_)) if control is None else (
        lambda y_: _value_and_jacobian(f, jnp.concatenate([y_, jnp.reshape(control, (1,))])))

    def body(s):
        y_try = s.y + s.t * s.dy
        r_try, J = ev(y_try)
        rn_try = _norm(r_try)
        fin = jnp.isfinite(rn_try)
        start, polish = s.phase == 0, s.phase == 2
        armijo = fin & (rn_try <= (1.0 - 1e-4 * s.t) * s.rn)
        accept = jnp.where(start, True, jnp.where(polish, fin & (rn_try < s.rn),
                                                 armijo | (s.k >= opts.max_halvings)))
        dy = -linear_solve(J if k == 0 else J[:, :n], r_try)
        dy = jnp.where(jnp.all(jnp.isfinite(dy)), dy, jnp.zeros_like(dy))
        it = jnp.where(accept & (s.phase == 1), s.it + 1, s.it)
        rn = jnp.where(accept, rn_try, s.rn)
        more = (rn > opts.tol) & (it < opts.max_iter) & jnp.isfinite(rn)
        # after an accepted trial: keep iterating, or polish once (if a step was taken), or stop
        after = jnp.where(more, 1, jnp.where((it > 0) & jnp.isfinite(rn) & (rn > opts.polish_above), 2, 3))
        phase = jnp.where(polish, 3, jnp.where(accept, after, s.phase))
        return _Newton(jnp.where(accept, y_try, s.y), jnp.where(accept, r_try, s.r),
                       jnp.where(accept, J, s.J), rn,
                       jnp.where(accept, dy, s.dy), jnp.where(accept, 1.0, 0.5 * s.t),
                       jnp.where(accept, 0, s.k + 1), it, phase.astype(jnp.int32))

    s = jax.lax.while_loop(lambda s: s.phase < 3, body, s0)
    return s.y, (s.rn <= opts.tol) & jnp.isfinite(s.rn) & jnp.all(jnp.isfinite(s.y)), s.rn, s.it, s.J


@functools.partial(jax.custom_jvp, nondiff_argnums=(0,))
def _implicit(residual: Residual, y, J, args):
    """``y``, a root of ``residual(., args)`` found without derivatives, with the implicit derivatives
    attached (module docstring). ``J``: dF/dy at the root (or None: evaluated when differentiated)."""
    return y


@_implicit.defjvp
def _implicit_jvp(residual, primals, tangents):
    y, J, args = primals
    dargs = tangents[2]
    y = _implicit(residual, y, J, args)  # the root again, differentiable for higher derivatives
    J = _jacobian_at(residual, y, args) if J is None else _jacobian_given(residual, J, y, args)
    # J dy = - (dF/dtheta) dtheta
    dF = jax.jvp(lambda a: residual(y, a), (args,), (dargs,))[1]
    return y, -linear_solve(J, dF)


def _jacobian_at(residual, y, args):
    return jax.jacfwd(lambda x: residual(x, args))(y)


@functools.partial(jax.custom_jvp, nondiff_argnums=(0,))
def _jacobian_given(residual: Residual, J, y, args):
    """``J`` = dF/dy at (y, args), already evaluated; its derivative is d(dF/dy) along (dy, dargs)."""
    return J


@_jacobian_given.defjvp
def _jacobian_given_jvp(residual, primals, tangents):
    J, y, args = primals
    _, dy, dargs = tangents
    _, dJ = jax.jvp(lambda x, a: _jacobian_at(residual, x, a), (y, args), (dy, dargs))
    return J, dJ


def _refuse_traced_closure(residual):
    """The implicit derivatives are taken w.r.t. ``args`` only: a residual that captures a traced
    array (a closure or ``functools.partial`` over one) would silently lose its derivatives."""
    vals = []
    for c in getattr(residual, "__closure__", None) or ():
        try:
            vals.append(c.cell_contents)
        except ValueError:  # an empty cell
            pass
    if isinstance(residual, functools.partial):
        vals += list(residual.args) + list(residual.keywords.values())
    if any(isinstance(leaf, jax.core.Tracer) for v in vals for leaf in jax.tree_util.tree_leaves(v)):
        raise TypeError("softjax.core.solver: the residual captures a traced array; pass every "
                        "array it depends on through args (residual(y, args)) so that its implicit "
                        "derivatives are taken")


def solve(residual: Residual, y0, args, opts: SolverOptions = SolverOptions()) -> Solution:
    """Root of ``residual(., args)`` from ``y0`` (n,), differentiable w.r.t. ``args`` implicitly.

    The returned ``y`` is differentiable (JVP and VJP, any order) with respect to every array in
    ``args`` through the implicit function theorem (see module docstring); it does not depend on
    ``y0``. ``converged`` must be checked: a non-converged ``y`` is the last iterate, not an answer.
    """
    _refuse_traced_closure(residual)
    y0 = jax.lax.stop_gradient(jnp.asarray(y0, dtype=float))
    fixed = jax.lax.stop_gradient(args)
    y, conv, rn, it, J = _newton(lambda y_: residual(y_, fixed), y0, opts)
    return Solution(_implicit(residual, y, J, args), conv, rn, it, J)


def solve_along(residual: Residual, y0, args, set_param, s, opts: SolverOptions = SolverOptions()):
    """:func:`solve` at ``set_param(args, s)`` and the tangent dy/ds there of the family of roots
    ``residual(y(s), set_param(args, s)) = 0``, from the same Newton iteration.

    Every Newton trip evaluates the Jacobian of the augmented unknowns ``(y, s)`` in one forward-mode
    pass (n + 1 tangent directions, :func:`_along`), so dR/ds at the root comes with dR/dy and the
    tangent solves ``J dy/ds = -dR/ds`` with no further evaluation of the model: the value of
    :func:`tangent` after :func:`solve`, from a program holding one copy of the model's JVP instead of
    two. ``s`` scalar. The returned ``y`` is differentiable w.r.t. ``args`` and ``s`` implicitly (as
    :func:`solve`); the tangent carries no derivatives.

    Parameters
    ----------
    residual : Residual
        ``residual(y, args) -> r`` (n,).
    y0 : array (n,)
        Start of the Newton iteration.
    args : pytree
        The residual's arguments before the control is set.
    set_param : callable
        ``set_param(args, s) -> args`` with the control ``s`` set.
    s : scalar
        The control.
    opts : SolverOptions
        Newton options.

    Returns
    -------
    (Solution, jax.Array)
        The solve (``jacobian`` the (n, n) dR/dy at ``y``) and the tangent (n,).
    """
    _refuse_traced_closure(residual)
    y0 = jax.lax.stop_gradient(jnp.asarray(y0, dtype=float))
    fixed = jax.lax.stop_gradient(args)
    s_fixed = jax.lax.stop_gradient(jnp.asarray(s, dtype=float))
    n = y0.shape[0]
    y, conv, rn, it, Jx = _newton(_along(residual, lambda s_: set_param(fixed, s_)), y0, opts, s_fixed)
    J, dR = Jx[:, :n], Jx[:, n]
    t = -linear_solve(J, dR)
    return Solution(_implicit(residual, y, J, set_param(args, s)), conv, rn, it, J), t


def tangent(residual: Residual, sol: Solution, args_of, s) -> jax.Array:
    """dy/ds (n,) along a family of roots ``residual(y(s), args_of(s)) = 0`` at the solved ``sol``:
    the implicit function theorem, ``J dy/ds = -dR/ds`` with the solve's own Jacobian ``J`` (no
    derivatives flow through; a predictor for the next solve of a continuation). ``s`` scalar."""
    y = jax.lax.stop_gradient(sol.y)
    dR = jax.jvp(lambda s_: residual(y, args_of(s_)), (s,), (jnp.ones_like(s),))[1]
    return -linear_solve(sol.jacobian, jax.lax.stop_gradient(dR))


def attach(residual: Residual, y, args, jacobian=None) -> jax.Array:
    """A root ``y`` (n,) of ``residual(., args)`` found elsewhere (e.g. in a loop run without
    gradients) with the implicit derivatives of :func:`solve` attached: the same linear system, no
    Newton iteration. ``y`` must be converged; its own derivatives are discarded. ``jacobian``:
    dF/dy at ``y`` if the caller has it (else evaluated, only when differentiated)."""
    y = jax.lax.stop_gradient(jnp.asarray(y, dtype=float))
    J = None if jacobian is None else jax.lax.stop_gradient(jacobian)
    return _implicit(residual, y, J, args)


def solve_unrolled(residual: Residual, y0, args, n_iter: int = 30) -> Solution:
    """Plain Newton for a fixed ``n_iter`` steps, differentiated by unrolling (a test oracle for
    :func:`solve`'s implicit derivatives; not used by the models)."""
    y0 = jnp.asarray(y0, dtype=float)

    def f(y):
        return residual(y, args)

    def body(_, y):
        r, J = _value_and_jacobian(f, y)
        return y - linear_solve(J, r)

    y = jax.lax.fori_loop(0, n_iter, body, y0)
    r, J = _value_and_jacobian(f, y)
    rn = jnp.sqrt(jnp.sum(r * r))
    return Solution(y, rn <= SolverOptions().tol, rn, jnp.asarray(n_iter), J)
