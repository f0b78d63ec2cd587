"""The width for a required bend (docs/physics.md section 4): the differentiable pieces of the glove's width
search, omega(W, P) = psi/L, P_crit(W) and W*(omega_req, P_limit), with their implicit jax derivatives.

Internal units mm, MPa, rad; the input is assumed validated (:class:`softjax.glove.designer.TextileDesigner`
checks it). Only the public :mod:`softjax.textile` contract is used.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from softjax import textile as tx

__all__ = ["bend_per_length", "width_for_bend", "width_and_gradient", "omega_and_gradient",
           "critical_and_gradient"]

bend_per_length = tx.bend_per_length
"""omega = psi/L (rad/mm) of textile unknowns y (5,) at width W (mm): softjax.textile.bend_per_length."""


def width_for_bend(omega_req, p_limit, base: tx.Params, guess,
                   opts: tx.Options = tx.Options()) -> tx.WidthState:
    """W*(omega_req, P_limit): the width (mm) whose state at pressure ``p_limit`` (MPa) bends ``omega_req``.

    Parameters
    ----------
    omega_req : float
        Required bend per unit length, rad/mm.
    p_limit : float
        Pressure, MPa.
    base : softjax.textile.Params
        The textile (its W is replaced).
    guess : array, shape (6,)
        Start (W mm, c, a, b, k, lam_hat).
    opts : softjax.textile.Options
        Static textile configuration (pressure definition).

    Returns
    -------
    softjax.textile.WidthState
        :func:`softjax.textile.solve_width`: ``W`` differentiable (implicitly) w.r.t. omega_req, p_limit
        and ``base``; ``state`` the textile state there (the caller checks ``state.ok`` and the bracket).
        Jittable.
    """
    guess = jnp.asarray(guess, float)
    return tx.solve_width(base._replace(W=guess[0]), jnp.asarray(p_limit, float),
                          jnp.asarray(omega_req, float), y0=guess[1:], opts=opts)


def _w_star(omega_req, p_limit, base, guess, opts):
    ws = width_for_bend(omega_req, p_limit, base, guess, opts)
    return ws.W, ws


def _omega_of(W, P, base, y0, opts):
    """omega (rad/mm) and the state at (W mm, P MPa) from y0: differentiable in W and P (implicit)."""
    s = tx.solve(base._replace(W=W), P, y0=y0, opts=opts)
    return bend_per_length(W, s.y), s


def _crit_of(W, base, opts):
    return tx.limit_pressure(base._replace(W=W), opts=opts).load


# module-level compiled functions (textile solves compile slowly: one compile each per process and Options)
_width_grad_jit = jax.jit(jax.value_and_grad(_w_star, argnums=(0, 1), has_aux=True), static_argnums=4)
omega_and_gradient = jax.jit(jax.value_and_grad(_omega_of, argnums=(0, 1), has_aux=True), static_argnums=4)
"""((omega rad/mm, softjax.textile.State), (d omega/dW, d omega/dP)) at (W mm, P MPa, base, y0 (5,), opts):
one solve warm-started from y0, derivatives implicit; compiled once per process and Options (static)."""
critical_and_gradient = jax.jit(jax.value_and_grad(_crit_of), static_argnums=2)
"""(P_crit MPa, dP_crit/dW MPa/mm) at (W mm, base, opts): :func:`softjax.textile.limit_pressure`'s load and
its jax derivative; compiled once per process and Options (static)."""



def width_and_gradient(omega_req, p_limit, base: tx.Params, guess, opts: tx.Options = tx.Options()):
    """:func:`width_for_bend` and its jax.grad (implicit, through :func:`softjax.core.solver.solve`).

    Parameters
    ----------
    omega_req, p_limit, base, guess, opts
        As :func:`width_for_bend` (rad/mm, MPa, params, (6,), static options).

    Returns
    -------
    ((W, WidthState), (dW_domega, dW_dplimit))
        W* (mm), the :class:`softjax.textile.WidthState`, dW*/d omega_req (mm per rad/mm) and
        dW*/dP_limit (mm/MPa); compiled once per process and Options.
    """
    return _width_grad_jit(jnp.asarray(omega_req, float), jnp.asarray(p_limit, float), base,
                           jnp.asarray(guess, float), opts)
