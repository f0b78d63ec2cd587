"""The compiled limit search holds one copy of the model's JVP (issue 24: compile-bound programs).

:func:`softjax.core.continuation.march_to_maximum` runs the march and the refinement in one loop with
one Newton solve per trip, and the tangent of every state comes from that solve's own forward-mode
pass (:func:`softjax.core.solver.solve_along`: the Jacobian of the augmented unknowns (y, s)), not
from a second JVP of the model. The program of :func:`softjax.tube.limit_pressure` therefore holds
exactly two while loops (the search and its Newton solve) and one call of the (batched) JVP of the
tube's equations; a regression that adds a solve or a tangent JVP shows here. The values are those of
the separate computation (:func:`softjax.core.solver.solve` then :func:`softjax.core.solver.tangent`).
"""

import jax
import jax.numpy as jnp
import numpy as np

from softjax import tube
from softjax.core.continuation import march_to_maximum
from softjax.core.solver import solve, solve_along, tangent
from softjax.tube import model


def _walk(jaxpr):
    """Every equation of ``jaxpr`` and of its nested jaxprs."""
    for e in jaxpr.eqns:
        yield e
        for p in e.params.values():
            for sub in p if isinstance(p, (list, tuple)) else (p,):
                inner = getattr(sub, "jaxpr", sub)
                if hasattr(inner, "eqns"):
                    yield from _walk(inner)


def _size(jaxpr) -> int:
    return sum(1 for _ in _walk(jaxpr))


def _kernel_calls(jaxpr, kernel_eqns: int):
    """Nested jit calls at least as large as the tube's equations (the model and its JVPs)."""
    return [e for e in _walk(jaxpr) if e.primitive.name in ("jit", "pjit")
            and _size(e.params["jaxpr"].jaxpr) >= kernel_eqns]


def test_limit_search_holds_one_solve_and_one_model_jvp():
    p = tube.make_params((40.0, -40.0), elastomer="Smooth-Sil 950")
    kernel = _size(jax.make_jaxpr(lambda v: model.equations(v, p))(jnp.array([1.0, 1.1, 0.0, 0.5])).jaxpr)
    jx = jax.make_jaxpr(lambda q: tube.limit_pressure(q))(p).jaxpr
    loops = [e for e in _walk(jx) if e.primitive.name == "while"]
    assert len(loops) == 2  # the march/refine loop and the one Newton solve inside it
    calls = _kernel_calls(jx, kernel)
    assert len(calls) == 1, [_size(e.params["jaxpr"].jaxpr) for e in calls]
    # the one call is the Jacobian pass of the augmented unknowns: 3 equations x (3 unknowns + the
    # control) tangent directions
    shapes = [v.aval.shape for v in calls[0].params["jaxpr"].jaxpr.outvars]
    assert any(sorted(sh) == [3, 4] for sh in shapes), shapes
    # the same under vmap (the map's use)
    jv = jax.make_jaxpr(jax.vmap(lambda a: tube.limit_pressure(p._replace(alpha=jnp.stack([a, -a])))))(
        jnp.deg2rad(jnp.array([10.0, 40.0, 70.0]))).jaxpr
    assert sum(e.primitive.name == "while" for e in _walk(jv)) == 2
    assert len(_kernel_calls(jv, kernel)) == 1


def test_solve_along_equals_solve_then_tangent():
    res = model.residual_function("free", "radius")
    set_ri = lambda a, s: (a[0], a[1].at[1].set(s / a[0].Ri))  # noqa: E731 (as tube.limit_pressure)
    unk = np.array(model.unknowns("free", "radius"))

    @jax.jit
    def both(a, s):
        p = tube.make_params((40.0,), elastomer="Dragon Skin 10")._replace(alpha=jnp.stack([a]))
        base = model.scaled(1.0, p.Ri, 0.0, 0.0, p)
        args = (p, base)
        y0 = base[unk]
        sol, t = solve_along(res, y0, args, set_ri, s)
        ref = solve(res, y0, set_ri(args, s))
        t_ref = tangent(res, ref, lambda s_: set_ri(args, s_), s)
        return sol, t, ref, t_ref

    for a, ratio in ((0.3, 1.05), (0.7, 1.2), (1.2, 1.1)):
        p = tube.make_params((40.0,), elastomer="Dragon Skin 10")
        sol, t, ref, t_ref = both(jnp.asarray(a), jnp.asarray(ratio * p.Ri))
        assert bool(sol.converged) and bool(ref.converged)
        assert int(sol.iterations) == int(ref.iterations)
        np.testing.assert_allclose(sol.y, ref.y, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(sol.jacobian, ref.jacobian, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(t, t_ref, rtol=1e-11, atol=1e-14)


def test_march_to_maximum_on_a_known_fold():
    # load(s) = s exp(-s) along y = (load,), maximum exp(-1) at s = 1; dP_max/dk = exp(-1) for
    # load = k s exp(-s) (implicit derivatives attached at s*)
    def residual(y, args):
        k, s = args
        return jnp.array([y[0] - k * s * jnp.exp(-s)])

    def lim(k):
        return march_to_maximum(residual, jnp.zeros(1), (k, jnp.asarray(0.0)), lambda a, s: (a[0], s),
                                jnp.linspace(0.0, 3.0, 31), lambda y, a: y[0])

    lp = jax.jit(lim)(1.0)
    assert bool(lp.found)
    np.testing.assert_allclose(lp.control, 1.0, atol=1e-9)
    np.testing.assert_allclose(lp.load, np.exp(-1.0), rtol=1e-14)
    np.testing.assert_allclose(jax.jit(jax.grad(lambda k: lim(k).load))(1.0), np.exp(-1.0), rtol=1e-12)
