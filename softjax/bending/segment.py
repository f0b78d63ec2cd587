"""The checked internal-unit helpers of a bent segment (jittable): the explicit inverse model
:func:`pressure_of_curvature` and the top / bottom line lengths, NaN outside the admissible range."""

from __future__ import annotations

import jax.numpy as jnp

from softjax.bending.model import (
    OPTIONS,
    BendingParams,
    Options,
    admissible_curvature,
    inverse_pressure,
    min_stretch,
)

__all__ = ["pressure_of_curvature", "top_line_length", "bottom_line_length"]


def _kappa_admissible(params, kappa, opts):
    return (min_stretch(params, kappa) > 0) & (kappa <= admissible_curvature(params, opts=opts))


def pressure_of_curvature(params: BendingParams, kappa, *, opts: Options = OPTIONS):
    """Explicit inverse model ``P(kappa)`` (MPa), NaN where ``kappa`` is not admissible.

    Parameters
    ----------
    params : BendingParams
    kappa : float
        Curvature, rad/mm (scalar; vmap for arrays).
    opts : Options

    Returns
    -------
    jax.Array
        Pressure, MPa; NaN when the smallest stretch is not positive or ``kappa`` exceeds
        :func:`admissible_curvature`. No check against a pressure maximum (:func:`limit_pressure`).
    """
    kappa = jnp.asarray(kappa, dtype=float)
    return jnp.where(_kappa_admissible(params, kappa, opts), inverse_pressure(params, kappa, opts=opts),
                     jnp.nan)


def top_line_length(params: BendingParams, kappa, l0, *, opts: Options = OPTIONS):
    """Top line (``phi = pi``, ``rho = Ri``) of a segment of initial length ``l0``:
    ``l0 + Ri psi (cos phi_bar + 1)``, ``psi = kappa l0`` (A.5.2, docs/physics.md section 3.4).

    Parameters
    ----------
    params : BendingParams
    kappa : array_like
        Curvature, rad/mm.
    l0 : array_like
        Initial length, mm.
    opts : Options
        Its ``kappa_margin`` sets the admissible range.

    Returns
    -------
    jax.Array
        Length, mm; NaN where ``kappa`` is not admissible.
    """
    kappa = jnp.asarray(kappa, dtype=float)
    top = l0 + params.Ri * kappa * l0 * (jnp.cos(params.phi_bar) + 1.0)
    return jnp.where(_kappa_admissible(params, kappa, opts), top, jnp.nan)


def bottom_line_length(params: BendingParams, kappa, l0, *, opts: Options = OPTIONS):
    """Bottom line (``phi = 0``, ``rho = Ri``): ``l0 - Ri psi (1 - cos phi_bar)``, ``psi = kappa l0`` (mm).

    Parameters and NaN rule as :func:`top_line_length`.
    """
    kappa = jnp.asarray(kappa, dtype=float)
    bottom = l0 - params.Ri * kappa * l0 * (1.0 - jnp.cos(params.phi_bar))
    return jnp.where(_kappa_admissible(params, kappa, opts), bottom, jnp.nan)
