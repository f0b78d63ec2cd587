"""The textile ramp's cheaper starts (issue 24): the volume path stopped at its first decrease, the
path tangents dy/dv and the cubic Hermite starts of the pressure states and the limit refinement."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax import textile as tx
from softjax.textile import equilibrium as eq

OPTS = tx.Options(definition="hoop", twist=False)


@pytest.fixture(scope="module")
def paths():
    params = tx.make_params(width=18.0)
    v = eq._v_ratios(OPTS)
    full = jax.jit(lambda p: eq._path_y(p, v, OPTS))(params)
    short, tangents = jax.jit(lambda p: eq._path_to_decrease(p, v, OPTS))(params)
    return params, v, full, short, tangents


def test_stopped_path_is_the_scan_up_to_its_first_decrease(paths):
    params, v, full, short, _ = paths
    loads = np.asarray(jax.vmap(lambda y: eq._load(y, params, OPTS))(full.y))
    k = int(np.argmax(loads[1:] < loads[:-1])) + 1  # the first sample below its predecessor
    assert 2 <= k < v.shape[0] - 1
    np.testing.assert_array_equal(np.asarray(short.converged), np.arange(v.shape[0]) <= k)
    np.testing.assert_allclose(np.asarray(short.y[:k + 1]), np.asarray(full.y[:k + 1]), rtol=0, atol=1e-14)
    np.testing.assert_array_equal(np.asarray(short.iterations[:k + 1]), np.asarray(full.iterations[:k + 1]))


def test_path_tangents_are_dy_dv(paths):
    params, v, full, short, tangents = paths
    from_jacobian = jax.vmap(eq._path_tangent)(full.jacobian[:5])
    np.testing.assert_allclose(np.asarray(tangents[:5]), np.asarray(from_jacobian), rtol=1e-10, atol=1e-12)
    # against a central difference of the path itself at v = 2
    vres = eq._vres(OPTS)
    i = int(np.argmin(np.abs(np.asarray(v) - 2.0)))
    h = 1e-5
    ys = [eq._root(vres, full.y[i], (params, v[i] + d), OPTS.solver).y for d in (-h, h)]
    np.testing.assert_allclose(np.asarray(tangents[i]), np.asarray((ys[1] - ys[0]) / (2 * h)), rtol=1e-6,
                               atol=1e-8)


def test_invert_hermite_inverts_the_cubic():
    Pa, ga, Pb, gb, h = 0.02, 0.05, 0.03, 0.0, 0.3  # a bracket ending at a maximum (slope 0)
    for p in (0.02, 0.021, 0.025, 0.0299, 0.03):
        t = (p - Pa) / (Pb - Pa)
        u = eq._invert_hermite(p, t, h, Pa, ga, Pb, gb, n_iter=30)
        h00, h10, h01, h11 = eq._hermite_basis(u)
        assert abs(float(h00 * Pa + h10 * h * ga + h01 * Pb + h11 * h * gb) - p) < 1e-12


def test_ramp_states_from_the_hermite_starts():
    params = tx.make_params(width=18.0)
    pressures = jnp.linspace(0.002, 0.3, 25)
    states, lp = jax.jit(lambda p, P: eq.ramp(p, P, opts=OPTS))(params, pressures)
    lim = eq.limit_pressure(params, opts=OPTS)
    assert bool(lp.found)
    np.testing.assert_allclose(float(lp.load), float(lim.load), rtol=1e-12)
    ok = np.asarray(states.ok)
    assert ok.any() and not ok.all()
    np.testing.assert_array_equal(ok, np.asarray(pressures) <= float(lp.load))
    # the starts lie within rounding of a Newton step or two of the state
    assert int(np.max(np.asarray(states.iterations)[ok])) <= 2
    assert float(np.max(np.asarray(states.residual_norm)[ok])) <= OPTS.solver.tol
    # each state is the solve from the path's start (solve, without y0)
    for i in (0, int(ok.sum()) - 1):
        one = eq.solve(params, pressures[i], opts=OPTS)
        np.testing.assert_allclose(np.asarray(one.y), np.asarray(states.y[i]), rtol=0, atol=1e-12)
