"""Start curvatures of the bending tube's Newton solves (internal units, jittable): the linearised
start, the Hermite interpolant of the limit search's samples and the Chebyshev starts of a ramp."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from softjax.bending.model import pressure_and_slope

__all__ = ["N_CHEB", "N_POLY", "cold_guess", "guess_from_samples", "start_curvatures"]


def cold_guess(pressure, slope0, kappa_cov):
    """Start of a solve without a warm start: the linearised ``P / P'(0)``, clamped to the covered range."""
    k_lin = pressure / slope0
    return jnp.where(k_lin <= kappa_cov, k_lin, kappa_cov)


def guess_from_samples(kappas, loads, slopes, pressure, kappa_cov):
    """Curvature at ``pressure`` from the samples of ``P(kappa)`` that bracket it on their rising part
    (before the first decrease): the cubic Hermite interpolant of ``kappa(P)`` with the tangents
    ``dkappa/dP = 1 / (dP/dkappa)`` of the samples (the implicit-function tangent of the residual,
    so Newton starts within O(h^4) of the root), linear in P where a bracketing slope is not positive
    and finite; past the rising part, its last sample; clamped to the covered range."""
    rising = jnp.cumprod((jnp.isfinite(loads) & jnp.concatenate(
        [jnp.array([True]), loads[1:] >= loads[:-1]])).astype(jnp.int32)).astype(bool)
    above = rising & (loads >= pressure)
    j = jnp.argmax(above)
    i = jnp.maximum(j - 1, 0)
    dp = loads[j] - loads[i]
    t = jnp.clip(jnp.where(dp > 0, (pressure - loads[i]) / jnp.where(dp > 0, dp, 1.0), 1.0), 0.0, 1.0)
    last = jnp.max(jnp.where(rising, jnp.arange(loads.shape[0]), 0))
    k_lin = kappas[i] + t * (kappas[j] - kappas[i])
    si, sj = slopes[i], slopes[j]
    hermite = (si > 0) & (sj > 0) & jnp.isfinite(si) & jnp.isfinite(sj) & (dp > 0)
    # h01 = t^2 (3 - 2t) on the end values, h10 = t (1 - t)^2 and h11 = t^2 (t - 1) on dp * tangents
    ti = jnp.where(hermite, dp / jnp.where(hermite, si, 1.0), 0.0)
    tj = jnp.where(hermite, dp / jnp.where(hermite, sj, 1.0), 0.0)
    k_cub = (kappas[i] + t * t * (3.0 - 2.0 * t) * (kappas[j] - kappas[i])
             + t * (1.0 - t) * ((1.0 - t) * ti - t * tj))
    k_in = jnp.where(hermite & jnp.isfinite(k_cub), k_cub, k_lin)
    k = jnp.where(jnp.any(above), k_in, kappas[last])
    return jax.lax.stop_gradient(jnp.minimum(k, kappa_cov))


N_CHEB = 16
"""Degree of the Chebyshev interpolant of ``P(kappa)`` from which :func:`ramp` starts its states."""
N_POLY = 5
"""Newton steps on that interpolant per state (no model evaluation)."""

_T = -np.cos(np.pi * np.arange(N_CHEB + 1) / N_CHEB)  # Chebyshev-Lobatto nodes on [-1, 1], ascending
# values at the nodes -> Chebyshev coefficients (the discrete cosine transform of the Lobatto rule)
_CHEB = (2.0 / N_CHEB) * np.cos(np.outer(np.arange(N_CHEB + 1), np.arccos(_T)))
_CHEB[:, [0, -1]] *= 0.5
_CHEB[[0, -1], :] *= 0.5


def _cheb_value_and_slope(c, t):
    """``sum c_k T_k(t)`` and its t-derivative (``T_k' = k U_{k-1}``) by the three-term recurrences."""
    t0, t1, u0, u1 = jnp.ones_like(t), t, jnp.zeros_like(t), jnp.ones_like(t)
    p, dp = c[0] + c[1] * t, c[1] * jnp.ones_like(t)
    for k in range(2, c.shape[0]):
        t0, t1 = t1, 2.0 * t * t1 - t0
        u0, u1 = u1, 2.0 * t * u1 - u0
        p, dp = p + c[k] * t1, dp + (k * c[k]) * u1
    return p, dp


def _range_top(sec, kappas, loads, slopes, p_top, kappa_cov):
    """Curvature of the largest pressure of a ramp, from the limit search's samples and two Newton
    steps (clamped to the covered range): the end of the interval the starts are interpolated on."""
    k = guess_from_samples(kappas, loads, slopes, p_top, kappa_cov)
    for _ in range(2):
        p, dp = pressure_and_slope(sec, k)
        step = (p - p_top) / jnp.where(dp > 0, dp, jnp.inf)
        k = jnp.clip(k - step, 0.5 * k, jnp.minimum(2.0 * k, kappa_cov))
    return jax.lax.stop_gradient(k)


def start_curvatures(sec, kappas, loads, slopes, pressures, kappa_cov):
    """Start of every state of a ramp: the root of the degree-``N_CHEB`` Chebyshev interpolant of
    ``P(kappa)`` on ``[0, kappa_top]`` (``kappa_top``: the ramp's largest pressure,
    :func:`_range_top`), found by ``N_POLY`` Newton steps on the interpolant from the piecewise-linear
    inverse of its node values. ``P`` is analytic well beyond that interval (the nearest singularity is
    the zero stretch of the extensible side at ``kappa = -1 / d_max``), so the start lies within
    rounding of the root for ordinary ramps; one evaluation of the model then checks it."""
    top = _range_top(sec, kappas, loads, slopes, jnp.max(pressures), kappa_cov)
    top = jnp.where(top > 0, top, kappa_cov * 1e-3)
    nodes = 0.5 * top * (1.0 + _T)
    vals = jax.lax.stop_gradient(jax.vmap(lambda k: pressure_and_slope(sec, k)[0])(nodes))
    c = jnp.asarray(_CHEB) @ vals
    T = jnp.asarray(_T)

    def one(P):
        j = jnp.clip(jnp.sum(vals[1:-1] <= P), 0, N_CHEB - 1)  # node interval [j, j + 1] (monotone values)
        dv = vals[j + 1] - vals[j]
        t = T[j] + (T[j + 1] - T[j]) * jnp.clip((P - vals[j]) / jnp.where(dv > 0, dv, 1.0), 0.0, 1.0)
        for _ in range(N_POLY):
            p, dp = _cheb_value_and_slope(c, t)
            t = jnp.clip(t - (p - P) / jnp.where(dp > 0, dp, jnp.inf), -1.0, 1.5)
        return jnp.minimum(0.5 * top * (1.0 + t), kappa_cov)

    return jax.lax.stop_gradient(jax.vmap(one)(pressures))
