"""Fit the bending tube's effective modulus mu_bar (and optionally phi_bar) to measured (P, kappa) pairs.

The source fitted mu_bar = 78 kPa to one finite-element run at +-5 deg (docs/physics.md section 3). Here
the fit is gradient-based least squares (Levenberg-Marquardt, :func:`softjax.core.optim.least_squares`)
**through the forward model** kappa(P) of :func:`softjax.bending.solve`, whose derivatives w.r.t. mu_bar
and phi_bar come from implicit differentiation. Why forward rather than the explicit P(kappa): pressure
is the set (controlled) variable and kappa the measured, noisy one, so the residual belongs in kappa;
minimising pressure residuals would put the noise in the regressor and bias the fitted modulus
(errors-in-variables).

Parametrisation: mu_bar = mu0 exp(x0) (positive), phi_bar = 90 deg * sigmoid(x1) (inside (0, 90) deg).
With two elastomers both halves are scaled by the same factor (their ratio is kept); ``mu_kpa`` reports
their mean. phi_bar and mu_bar are hard to separate from a single fibre angle (both mainly set the slope);
pass data at two or more fibre angles (``alpha_deg`` per point) to fit both.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.bending.api import BendingParams, make_params, mu_bar
from softjax.bending.api import solve as bend_solve
from softjax.core import units
from softjax.core.optim import least_squares, residual_and_jacobian
from softjax.core.validation import check_range


class BendFit(NamedTuple):
    """Fit result in user units: mu_kpa (fitted mu_bar), phi_bar_deg (fitted or fixed), residuals
    (kappa_model - kappa_measured, rad/mm, (N,)), rms (rad/mm), converged (LM stationary, every
    forward solve converged), iterations, params (the fitted :class:`BendingParams`)."""

    mu_kpa: float
    phi_bar_deg: float
    residuals: np.ndarray
    rms: float
    converged: bool
    iterations: int
    params: BendingParams


def _model_params(x, base: BendingParams, fit_phi: bool):
    s = jnp.exp(x[0])
    p = base._replace(mu_limited=base.mu_limited * s, mu_extensible=base.mu_extensible * s)
    if fit_phi:
        p = p._replace(phi_bar=0.5 * jnp.pi * jax.nn.sigmoid(x[1]))
    return p


def _kappa_model(p: BendingParams, pressure, alpha):
    """kappa (N,) rad/mm at pressures (N,) MPa, symmetric angles alpha (N,) rad (or None: p.alpha)."""
    if alpha is None:
        st = jax.vmap(lambda P: bend_solve(p, P))(pressure)
    else:
        st = jax.vmap(lambda P, a: bend_solve(p._replace(alpha=jnp.stack([a, -a])), P))(pressure, alpha)
    return st.kappa, st.converged


def _residual(x, base, data, scale, fit_phi):
    pr, kk, al = data
    km, _ = _kappa_model(_model_params(x, base, fit_phi), pr, al)
    return (km - kk) / scale


# one compiled residual + Jacobian per choice of fitted parameters, reused by every fit
_JACOBIAN = {fp: residual_and_jacobian(functools.partial(_residual, fit_phi=fp)) for fp in (False, True)}


@functools.partial(jax.jit, static_argnames="fit_phi")
def _fitted(x, base, data, fit_phi):
    p_fit = _model_params(x, base, fit_phi)
    km, ok = _kappa_model(p_fit, data[0], data[2])
    return p_fit, km, ok


def fit_modulus(pressures_kpa, kappas_rad_per_mm, params: BendingParams | None = None, alpha_deg=None,
                fit_phi_bar: bool = False, mu0_kpa: float | None = None, phi_bar0_deg: float | None = None,
                maxiter: int = 100, gtol: float = 1e-9) -> BendFit:
    """Least-squares fit of mu_bar (and phi_bar if ``fit_phi_bar``) to measured curvatures.

    pressures_kpa (N,): applied pressures, kPa (>= 0); kappas_rad_per_mm (N,): measured curvatures;
    params: the tube (default :func:`make_params`), its mu / phi_bar are the starting values unless
    ``mu0_kpa`` / ``phi_bar0_deg`` are given; alpha_deg (N,) optional per-point symmetric fibre angle
    (+-alpha, deg). Residuals are scaled by the rms of the data. ``converged`` requires the
    Levenberg-Marquardt loop to have stopped by one of its convergence criteria within ``maxiter``
    iterations (gradient norm of the sum of squared scaled residuals <= ``gtol``, or a step below its
    tolerance: :func:`softjax.core.optim.least_squares`) and every forward solve at the fit to have
    converged.
    Raises ``ValueError`` for malformed data.
    """
    P = np.atleast_1d(np.asarray(pressures_kpa, dtype=float))
    K = np.atleast_1d(np.asarray(kappas_rad_per_mm, dtype=float))
    if P.ndim != 1 or K.shape != P.shape:
        raise ValueError(f"pressures_kpa and kappas_rad_per_mm must be 1-D of equal length, got shapes "
                         f"{P.shape} and {K.shape}")
    n_fit = 2 if fit_phi_bar else 1
    if P.size < n_fit + 1:
        raise ValueError(f"need at least {n_fit + 1} (P, kappa) pairs to fit {n_fit} parameter(s), "
                         f"got {P.size}")
    check_range("pressures_kpa", P, 0.0, math.inf, "kPa")
    check_range("kappas_rad_per_mm", K, -math.inf, math.inf, "rad/mm")
    alpha = None
    if alpha_deg is not None:
        A = np.atleast_1d(np.asarray(alpha_deg, dtype=float))
        if A.shape != P.shape:
            raise ValueError(f"alpha_deg must have the shape of pressures_kpa {P.shape}, got {A.shape}")
        check_range("alpha_deg", A, -90.0, 90.0, "deg")
        alpha = units.deg_to_rad(A)
    base = make_params() if params is None else params
    if mu0_kpa is not None:
        check_range("mu0_kpa", mu0_kpa, 0.0, math.inf, "kPa", lo_inclusive=False)
        s = units.kpa_to_mpa(mu0_kpa) / mu_bar(base)
        base = base._replace(mu_limited=base.mu_limited * s, mu_extensible=base.mu_extensible * s)
    if phi_bar0_deg is not None:
        check_range("phi_bar0_deg", phi_bar0_deg, 0.0, 90.0, "deg", lo_inclusive=False, hi_inclusive=False)
        base = base._replace(phi_bar=units.deg_to_rad(phi_bar0_deg))
    x0 = [0.0]
    if fit_phi_bar:
        t = float(base.phi_bar) / (0.5 * np.pi)
        x0.append(math.log(t / (1.0 - t)))
    x0 = jnp.asarray(x0)
    scale = float(np.sqrt(np.mean(K**2))) or 1.0
    data = (units.kpa_to_mpa(P), jnp.asarray(K), alpha)

    res = least_squares(None, x0[None], args=(base, data, jnp.asarray(scale)),
                        jacobian=_JACOBIAN[fit_phi_bar], max_iter=maxiter, ftol=0.0, gtol=gtol)
    p_fit, km, ok = _fitted(jnp.asarray(res.u[0]), base, data, fit_phi_bar)
    r = np.asarray(km) - K
    conv = bool(np.all(ok)) and bool(res.converged[0])
    return BendFit(float(units.mpa_to_kpa(mu_bar(p_fit))), float(units.rad_to_deg(p_fit.phi_bar)), r,
                   float(np.sqrt(np.mean(r**2))), conv, int(res.iterations), p_fit)
