"""The shared root solve: convergence, flags, implicit derivatives vs unrolled Newton and finite
differences, jit and vmap."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax.core.solver import SolverOptions, solve, solve_unrolled


def residual(y, args):
    # x^3 + a x - b = 0 coupled with y2 = sin(x) * c  (unique root for a > 0)
    a, b, c = args
    return jnp.array([y[0] ** 3 + a * y[0] - b, y[1] - c * jnp.sin(y[0])])


ARGS = (jnp.array(1.5), jnp.array(2.0), jnp.array(0.7))


def test_converges_to_root_with_flags():
    sol = solve(residual, jnp.zeros(2), ARGS)
    assert bool(sol.converged)
    assert float(sol.residual_norm) < 1e-12
    assert 0 < int(sol.iterations) < 20
    np.testing.assert_allclose(residual(sol.y, ARGS), 0.0, atol=1e-12)


def test_nonconvergence_is_flagged():
    # x^2 + 1 = 0 has no real root
    def r(y, args):
        return y**2 + args

    sol = solve(r, jnp.array([0.3]), jnp.array(1.0), SolverOptions(max_iter=30))
    assert not bool(sol.converged)
    assert float(sol.residual_norm) > 0.5


def test_implicit_gradient_matches_fd_and_unrolled():
    def x_of(args, which):
        f = solve if which == "implicit" else solve_unrolled
        return f(residual, jnp.array([1.0, 0.0]), args).y

    J_imp = jax.jacobian(lambda a: x_of(a, "implicit"))(ARGS)
    J_unr = jax.jacobian(lambda a: x_of(a, "unrolled"))(ARGS)
    J_fwd = jax.jacfwd(lambda a: x_of(a, "implicit"))(ARGS)
    h = 1e-6
    for k in range(3):
        up = list(ARGS)
        dn = list(ARGS)
        up[k] = up[k] + h
        dn[k] = dn[k] - h
        fd = (x_of(tuple(up), "implicit") - x_of(tuple(dn), "implicit")) / (2 * h)
        np.testing.assert_allclose(J_imp[k], fd, rtol=1e-7, atol=1e-10)
        np.testing.assert_allclose(J_unr[k], J_imp[k], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(J_fwd[k], J_imp[k], rtol=1e-10, atol=1e-12)


def test_jit_and_vmap():
    bs = jnp.linspace(0.5, 4.0, 7)

    @jax.jit
    def root(b):
        return solve(residual, jnp.zeros(2), (ARGS[0], b, ARGS[2]))

    sols = jax.vmap(root)(bs)
    assert bool(jnp.all(sols.converged))
    for b, y in zip(bs, sols.y):
        np.testing.assert_allclose(y[0] ** 3 + 1.5 * y[0], b, rtol=1e-12)
    g = jax.vmap(jax.grad(lambda b: root(b).y[0]))(bs)
    x = sols.y[:, 0]
    np.testing.assert_allclose(g, 1.0 / (3 * x**2 + 1.5), rtol=1e-10)


@pytest.mark.parametrize("start", [-5.0, 0.0, 10.0])
def test_damping_reaches_root_from_far(start):
    sol = solve(residual, jnp.array([start, 0.0]), ARGS)
    assert bool(sol.converged)


def test_least_squares_recovers_exponential_fit_from_several_starts():
    from softjax.core.optim import least_squares, residual_and_jacobian

    t = jnp.linspace(0.0, 2.0, 30)
    data = 2.5 * jnp.exp(-1.3 * t) + 0.4

    def r(x, t, d):
        return x[0] * jnp.exp(-x[1] * t) + x[2] - d

    U0 = np.array([[1.0, 0.5, 0.0], [4.0, 3.0, 1.0]])
    res = least_squares(r, U0, args=(t, data), max_iter=100)
    assert res.u.shape == (2, 3) and res.method == "lm"
    assert np.all(res.converged), res.stopped_by
    np.testing.assert_allclose(res.u, [[2.5, 1.3, 0.4]] * 2, rtol=1e-8)
    assert np.all(res.value < 1e-14) and res.stopped_by == ("f_abs", "f_abs")  # f_abs: exact fit
    # value and grad_norm are those of sum r^2 at the returned points
    jac = residual_and_jacobian(r)
    J, rr = jac(jnp.asarray(res.u), (t, data))
    np.testing.assert_allclose(res.value, np.sum(np.asarray(rr) ** 2, axis=1), rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(res.grad_norm, 2 * np.linalg.norm(np.einsum("smn,sm->sn", J, rr), axis=1),
                               rtol=1e-12, atol=1e-300)
    # the history decreases and the compiled Jacobian can be reused for new data
    f_hist = [h[1] for h in res.history]
    assert all(b <= a for a, b in zip(f_hist, f_hist[1:]))
    res2 = least_squares(None, U0[:1], args=(t, 1.5 * jnp.exp(-0.7 * t) - 0.2), jacobian=jac, f_abs=0.0)
    np.testing.assert_allclose(res2.u[0], [1.5, 0.7, -0.2], rtol=1e-8)


def test_least_squares_stops_at_max_iter_and_flags_it():
    from softjax.core.optim import least_squares

    # Rosenbrock as residuals: from (-1.2, 1) two iterations are not enough
    res = least_squares(lambda x: jnp.array([10.0 * (x[1] - x[0] ** 2), 1.0 - x[0]]), [-1.2, 1.0], max_iter=2)
    assert res.iterations == 2 and res.stopped_by == ("max_iter",) and not res.converged[0]
    full = least_squares(lambda x: jnp.array([10.0 * (x[1] - x[0] ** 2), 1.0 - x[0]]), [-1.2, 1.0])
    assert full.converged[0]
    np.testing.assert_allclose(full.u[0], [1.0, 1.0], rtol=1e-7)


def test_minimize_bounded_respects_bounds():
    from softjax.core.optim import minimize_bounded

    f = lambda x, a: jnp.sum((x - a) ** 2)
    res = minimize_bounded(f, jnp.zeros(3), (-jnp.ones(3), 0.5 * jnp.ones(3)), (jnp.array([1.0, 0.2, -3.0]),))
    np.testing.assert_allclose(res.params, [0.5, 0.2, -1.0], atol=1e-8)


def _res2(y, th):
    # a root that depends nonlinearly on both parameters
    return jnp.array([y[0] ** 3 + y[0] * th[1] - th[0], y[1] - jnp.sin(y[0] * th[0])])


def _f2(th, unrolled=False):
    from softjax.core.solver import solve_unrolled

    sol = (solve_unrolled if unrolled else solve)(_res2, jnp.array([0.5, 0.5]), th)
    return jnp.sum(sol.y ** 2) + sol.y[0] * sol.y[1]


def test_second_derivatives_through_the_solve_are_exact():
    th = jnp.array([1.3, 0.7])
    H = jax.hessian(_f2)(th)  # forward over reverse
    H_ff = jax.jacfwd(jax.jacfwd(_f2))(th)
    H_rr = jax.jacrev(jax.jacrev(_f2))(th)
    H_unrolled = jax.hessian(lambda t: _f2(t, unrolled=True))(th)  # differentiating Newton itself
    np.testing.assert_allclose(H_ff, H, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(H_rr, H, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(H, H_unrolled, rtol=1e-10, atol=1e-12)
    g, h = jax.grad(_f2), 1e-5
    H_fd = np.stack([(g(th + h * e) - g(th - h * e)) / (2 * h) for e in np.eye(2)])
    np.testing.assert_allclose(H, H_fd, rtol=1e-7)


def test_a_residual_that_captures_a_traced_array_is_refused():
    def f(th):
        return solve(lambda y, _: _res2(y, th), jnp.array([0.5, 0.5]), None).y[0]

    with pytest.raises(TypeError, match="captures a traced array"):
        jax.grad(f)(jnp.array([1.3, 0.7]))
