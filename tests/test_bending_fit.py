"""Fit of mu_bar and phi_bar through the forward bending model: recovery from noisy synthetic data, and
malformed data."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax import bending as b
from softjax.bending.fit import fit_modulus


def test_fit_recovers_mu_and_phi_bar_from_noisy_synthetic_data():
    true = b.make_params(mu_kpa=90.0, phi_bar_deg=40.0)
    P = np.tile(np.linspace(10.0, 80.0, 8), 3)
    A = np.repeat([5.0, 30.0, 60.0], 8)
    sb = b.solve_batch(true._replace(alpha=jnp.deg2rad(jnp.stack([A, -A], axis=1))), P / 1000.0)
    assert bool(jnp.all(sb.converged))
    K = np.asarray(sb.kappa) * (1.0 + 1e-3 * np.random.default_rng(1).standard_normal(P.size))
    fit = fit_modulus(P, K, alpha_deg=A, fit_phi_bar=True, mu0_kpa=78.0, phi_bar0_deg=35.0)
    assert fit.converged
    np.testing.assert_allclose(fit.mu_kpa, 90.0, rtol=0.01)
    np.testing.assert_allclose(fit.phi_bar_deg, 40.0, atol=0.5)
    # residuals are kappa_model - kappa_measured at the fit, of the size of the noise
    assert fit.residuals.shape == P.shape
    assert 0.3e-3 < fit.rms / np.sqrt(np.mean(K**2)) < 3e-3
    km = jax.vmap(lambda p, a: b.solve(fit.params._replace(alpha=jnp.deg2rad(jnp.stack([a, -a]))), p).kappa)(
        P / 1000.0, A)
    np.testing.assert_allclose(fit.residuals, np.asarray(km) - K, rtol=1e-8, atol=1e-14)


def test_fit_of_noisy_single_angle_data_converges_at_a_stationary_point():
    """4 % noise at one fibre angle (notebook 02): the fit stops by its step criterion with a gradient of
    round-off size; that is convergence, and the derivative of the sum of squares in mu is ~0 there."""
    rng = np.random.default_rng(7)
    P = np.linspace(5.0, 60.0, 12)
    K = np.asarray(b.curvature(b.make_params(mu_kpa=66.0), P).kappa_rad_per_mm)
    K = K * (1.0 + 0.04 * rng.standard_normal(P.size))
    fit = fit_modulus(P, K, params=b.make_params(), mu0_kpa=78.0)
    assert fit.converged
    assert abs(fit.mu_kpa - 66.0) < 3.0

    def ssq(mu):
        km = np.asarray(b.curvature(b.make_params(mu_kpa=mu), P).kappa_rad_per_mm)
        return float(np.sum((km - K) ** 2))

    h = 1e-3 * fit.mu_kpa
    slope = (ssq(fit.mu_kpa + h) - ssq(fit.mu_kpa - h)) / (2 * h)
    curvature = (ssq(fit.mu_kpa + h) - 2 * ssq(fit.mu_kpa) + ssq(fit.mu_kpa - h)) / h**2
    assert abs(slope / curvature) < 1e-3 * fit.mu_kpa  # the minimum is within 0.1 % of mu


@pytest.mark.parametrize("P, K, kw, match", [
    ([10.0, 20.0, 30.0], [0.01, 0.02], {}, "equal length"),
    ([10.0, float("nan"), 30.0], [0.01, 0.02, 0.03], {}, "pressures_kpa"),
    ([10.0, 20.0, 30.0], [0.01, float("nan"), 0.03], {}, "kappas_rad_per_mm"),
    ([10.0, -20.0, 30.0], [0.01, 0.02, 0.03], {}, "pressures_kpa"),
    ([10.0], [0.01], {}, "at least"),
    ([10.0, 20.0, 30.0], [0.01, 0.02, 0.03], {"alpha_deg": [5.0, 5.0]}, "alpha_deg"),
])
def test_malformed_data_raises(P, K, kw, match):
    with pytest.raises(ValueError, match=match):
        fit_modulus(P, K, **kw)
