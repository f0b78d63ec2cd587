"""Warm-started paths and first-maximum refinement on a problem with a known fold."""

import jax
import jax.numpy as jnp
import numpy as np

from softjax.core.continuation import first_maximum, march_to_maximum, path


def residual(y, s):
    # displacement-controlled: unknown load y[0] at control s; load(s) = s * exp(-s), max at s=1
    return jnp.array([y[0] - s * jnp.exp(-s)])


def test_path_and_first_maximum():
    s = jnp.linspace(0.0, 3.0, 31)
    sols = path(residual, jnp.zeros(1), jnp.array(0.0), lambda a, v: v, s)
    assert bool(jnp.all(sols.converged))
    loads = sols.y[:, 0]
    np.testing.assert_allclose(loads, s * jnp.exp(-s), atol=1e-12)

    def load_of(v):
        from softjax.core.solver import solve

        sol = solve(residual, jnp.zeros(1), v)
        return sol.y[0], sol.y, sol.converged

    lp = jax.jit(first_maximum, static_argnums=0)(load_of, s, loads, sols.converged)
    assert bool(lp.found)
    np.testing.assert_allclose(lp.control, 1.0, atol=1e-9)
    np.testing.assert_allclose(lp.load, np.exp(-1.0), rtol=1e-12)


def test_monotone_path_reports_no_maximum():
    s = jnp.linspace(0.0, 0.9, 10)
    sols = path(residual, jnp.zeros(1), jnp.array(0.0), lambda a, v: v, s)

    def load_of(v):
        return v * jnp.exp(-v), jnp.zeros(1), jnp.array(True)

    lp = first_maximum(load_of, s, sols.y[:, 0], sols.converged)
    assert not bool(lp.found)
    np.testing.assert_allclose(lp.load, 0.9 * np.exp(-0.9), rtol=1e-12)


def test_secant_predictor_tracks_a_fold_closely():
    # pressure control of load(x) = x exp(-x): the loaded branch x < 1 ends at the fold P_max = 1/e
    def res(y, p):
        return jnp.array([y[0] * jnp.exp(-y[0]) - p])

    P = jnp.linspace(0.0, 0.9999 * np.exp(-1.0), 40)
    with_pred = path(res, jnp.zeros(1), 0.0, lambda a, v: v, P)
    plain = path(res, jnp.zeros(1), 0.0, lambda a, v: v, P, predictor=False)
    assert bool(jnp.all(with_pred.converged))
    x = with_pred.y[:, 0]
    assert np.all(np.diff(np.asarray(x)) > 0) and float(x[-1]) < 1.0  # stays on the loaded branch
    np.testing.assert_allclose(x * jnp.exp(-x), P, atol=1e-12)
    assert int(jnp.sum(with_pred.iterations)) < int(jnp.sum(plain.iterations))


def _fold(y, a):
    # displacement control with a parameter: load y[0] = c s exp(-s) at control s; maximum c/e at s = 1
    c, s = a
    return jnp.array([y[0] - c * s * jnp.exp(-s)])


def _march(c, s):
    return march_to_maximum(_fold, jnp.zeros(1), (c, 0.0), lambda a, v: (a[0], v), s, lambda y, a: y[0])


def test_march_to_maximum_finds_the_fold_as_path_then_first_maximum_does():
    s = jnp.linspace(0.0, 3.0, 31)
    lp = jax.jit(_march)(2.0, s)
    assert bool(lp.found)
    np.testing.assert_allclose(lp.control, 1.0, atol=1e-9)
    np.testing.assert_allclose(lp.load, 2.0 * np.exp(-1.0), rtol=1e-13)
    # the same answer as the two-stage path + first_maximum
    sols = path(_fold, jnp.zeros(1), (2.0, 0.0), lambda a, v: (a[0], v), s)

    def load_of(v):
        from softjax.core.solver import solve

        sol = solve(_fold, jnp.zeros(1), (2.0, v))
        return sol.y[0], sol.y, sol.converged

    ref = jax.jit(first_maximum, static_argnums=0)(load_of, s, sols.y[:, 0], sols.converged)
    np.testing.assert_allclose(lp.load, ref.load, rtol=1e-13)
    np.testing.assert_allclose(lp.control, ref.control, atol=1e-9)


def test_march_to_maximum_on_a_rising_path_reports_the_largest_sampled_load():
    s = jnp.linspace(0.0, 0.9, 10)
    lp = jax.jit(_march)(1.0, s)
    assert not bool(lp.found)
    np.testing.assert_allclose(lp.load, 0.9 * np.exp(-0.9), rtol=1e-12)
    np.testing.assert_allclose(lp.control, 0.9, rtol=1e-14)


def test_march_to_maximum_derivative_is_the_implicit_one_and_matches_central_differences():
    s = jnp.linspace(0.0, 3.0, 31)
    load = jax.jit(lambda c: _march(c, s).load)
    g = jax.grad(lambda c: _march(c, s).load)(1.5)
    np.testing.assert_allclose(g, np.exp(-1.0), rtol=1e-10)  # d(c/e)/dc
    h = 1e-5
    np.testing.assert_allclose(g, (load(1.5 + h) - load(1.5 - h)) / (2 * h), rtol=1e-8)
