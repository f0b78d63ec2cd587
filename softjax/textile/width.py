"""The textile actuator's width solve (the glove's design equation, internal units, jittable): the width
W whose state at a pressure bends a given amount per unit length, :func:`solve_width`, implicitly
differentiable."""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp

from softjax.core.contract import jit_with_options
from softjax.core.solver import solve as _root
from softjax.textile.equilibrium import as_system_unknowns, path_slope, system_state, v_max
from softjax.textile.model import TextileParams, TextileState, bend_per_length, pressure_residual
from softjax.textile.options import Options
from softjax.textile.options import check as check_options

__all__ = ["WidthState", "solve_width"]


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
    opts = check_options(opts)
    guess = jnp.concatenate([jnp.atleast_1d(jax.lax.stop_gradient(jnp.asarray(params.W, float))),
                             as_system_unknowns(y0, opts)])
    res = functools.partial(_width_residual, definition=opts.definition, n_quad=opts.n_quad,
                            twist=bool(opts.twist))
    sol = _root(res, guess, (jnp.asarray(omega, float), jnp.asarray(pressure, float), params), opts.solver)
    W, y = sol.y[0], sol.y[1:]
    p = params._replace(W=W)
    slope = path_slope(y, p, opts)
    st = system_state(y, p, opts, sol.converged, sol.residual_norm, sol.iterations, slope > 0, v_max(opts),
                      True)
    return WidthState(W, st)


# jitted as a whole (``opts`` static), as the contract's functions: one compiled program per (opts,
# shapes) called eagerly, inlined inside other jitted code
solve_width = jit_with_options(solve_width, Options)
