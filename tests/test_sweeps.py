"""Sweep engine on a toy model with a known fold: P = a u exp(-u), limit P* = a/e at u = 1."""

import json
import os
import subprocess
import sys
import textwrap
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax.core.continuation import path
from softjax.core.solver import solve
from softjax.maps import sweeps


def residual(u, args):
    a, p = args
    return jnp.array([(a * u[0] * jnp.exp(-u[0]) - p) / a])


@jax.jit
def single(a, p):
    return solve(residual, jnp.zeros(1), (a, p))


def point(a, p, shared):
    sol = solve(residual, jnp.zeros(1), (a, p))
    return {"u": sol.y[0], "converged": sol.converged}


def ramp(a, ps, shared):
    sols = path(residual, jnp.zeros(1), (a, ps[0]), lambda args, s: (args[0], s), ps)
    return {"u": sols.y[:, 0], "converged": sols.converged}


def limit(a, shared):
    return {"found": jnp.array(True), "load": a / jnp.e}


A = np.linspace(0.5, 2.0, 7)
P = np.linspace(0.0, 0.7, 11)


def toy_map(chunk_size=sweeps.DEFAULT_CHUNK, mesh=None, warm=True):
    raw = (sweeps.ramp_sweep if warm else sweeps.grid_sweep)(ramp if warm else point, A, P,
                                                             chunk_size=chunk_size, mesh=mesh)
    lim = sweeps.line_sweep(limit, A, mesh=mesh)
    lc = np.where(lim["found"], lim["load"], np.nan)
    return sweeps.finalize("a", "P", A, P, {"u": raw["u"]}, raw["converged"], limit_curve=lc)


class PointOut(NamedTuple):
    u: jax.Array
    converged: jax.Array


def point_typed(a, p, shared):
    sol = solve(residual, jnp.zeros(1), (a, p))
    return PointOut(sol.y[0], sol.converged)


def ramp_typed(a, ps, shared):
    sols = path(residual, jnp.zeros(1), (a, ps[0]), lambda args, s: (args[0], s), ps)
    return PointOut(sols.y[:, 0], sols.converged)


@pytest.mark.parametrize("warm", [False, True])
def test_a_sweep_returns_the_point_functions_own_structure(warm):
    """grid_sweep / ramp_sweep hand back the pytree the function returns (a NamedTuple here), each leaf
    (nx, ny), cell for cell the dict version's numbers."""
    sweep = sweeps.ramp_sweep if warm else sweeps.grid_sweep
    typed = sweep(ramp_typed if warm else point_typed, A, P, chunk_size=16)
    plain = sweep(ramp if warm else point, A, P, chunk_size=16)
    assert isinstance(typed, PointOut) and typed.u.shape == typed.converged.shape == (A.size, P.size)
    np.testing.assert_array_equal(typed.u, plain["u"])
    np.testing.assert_array_equal(typed.converged, plain["converged"])


def test_every_cell_equals_single_state_solve():
    res = toy_map()
    assert res.outputs["u"].shape == (A.size, P.size)
    for i in range(A.size):
        for j in range(P.size):
            sol = single(A[i], P[j])
            if res.mask[i, j]:
                assert np.isnan(res.outputs["u"][i, j])
            else:
                assert bool(sol.converged)
                np.testing.assert_allclose(res.outputs["u"][i, j], sol.y[0], rtol=1e-12, atol=1e-14)
                # the state is on the loaded branch and solves the equation
                u = res.outputs["u"][i, j]
                assert u <= 1.0 + 1e-12
                np.testing.assert_allclose(A[i] * u * np.exp(-u), P[j], atol=1e-12)


def test_masked_cells_are_exactly_those_without_a_state():
    res = toy_map()
    expected_beyond = P[None, :] > (A / np.e)[:, None]
    np.testing.assert_array_equal(res.beyond_limit, expected_beyond)
    assert not res.not_converged.any()
    np.testing.assert_allclose(res.limit_curve, A / np.e, rtol=1e-15)
    # no equilibrium exists in any beyond cell: a cold solve fails there
    for i, j in zip(*np.nonzero(res.beyond_limit)):
        assert not bool(single(A[i], P[j]).converged)
    assert np.all(np.isnan(res.outputs["u"][res.beyond_limit]))
    assert np.all(np.isfinite(res.outputs["u"][~res.mask]))


def test_warm_and_cold_agree_and_chunking_is_invisible():
    warm, cold = toy_map(), toy_map(warm=False)
    np.testing.assert_array_equal(warm.mask, cold.mask)
    np.testing.assert_allclose(warm.outputs["u"], cold.outputs["u"], rtol=1e-11, atol=1e-13)
    f = sweeps._compiled(sweeps._GridPoint(point), sweeps.make_mesh())
    n_exe = f._cache_size()
    small = toy_map(chunk_size=5, warm=False)  # 77 states in chunks of 5: the last one padded
    small2 = toy_map(chunk_size=5, warm=False)
    assert f._cache_size() == n_exe + 1  # one executable for all 16 chunks and both calls
    np.testing.assert_array_equal(small.outputs["u"], small2.outputs["u"])
    np.testing.assert_allclose(small.outputs["u"], cold.outputs["u"], rtol=1e-13, atol=1e-15)


def test_progress_callback_and_stderr():
    calls = []
    sweeps.grid_sweep(point, A, P, chunk_size=16, progress=lambda d, t, s: calls.append((d, t)))
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    assert calls[-1] == (A.size * P.size, A.size * P.size) and len(calls) == 5

    import io

    buf = io.StringIO()
    sweeps.ramp_sweep(ramp, A, P, chunk_size=22, progress=sweeps.Progress("toy", after_s=0.0, stream=buf))
    text = buf.getvalue()
    n = A.size * P.size  # 22 states per chunk: 2 ramps of 11 pressures, 4 chunks
    assert "softjax toy: compiling the chunk function" in text or "solving chunk 1/4" in text
    assert f"solving chunk 4/4 (cells 67-{n} of {n})" in text and f"done, {n} cells" in text
    # the older call form (done, total) still prints a percentage line
    buf = io.StringIO()
    sweeps.Progress("toy", after_s=0.0, stream=buf)(n, n)
    assert "100.0 %" in buf.getvalue() and f"{n}/{n}" in buf.getvalue()


def test_bad_grid_is_rejected():
    with pytest.raises(ValueError, match="x must be finite"):
        sweeps.grid_sweep(point, [0.5, np.nan], P)
    with pytest.raises(ValueError, match="y must be a non-empty"):
        sweeps.grid_sweep(point, A, [])


SHARDED = textwrap.dedent(
    """
    import json, sys
    import jax
    import numpy as np
    sys.path.insert(0, {tests!r})
    import softjax  # noqa
    from softjax.maps import sweeps
    import test_sweeps as t
    assert len(jax.devices()) == 4, jax.devices()
    one = sweeps.make_mesh(jax.devices()[:1])
    r4, r1 = t.toy_map(chunk_size=12), t.toy_map(chunk_size=12, mesh=one)
    c4 = t.toy_map(chunk_size=12, warm=False)
    print(json.dumps({{"u4": np.nan_to_num(r4.outputs["u"], nan=-1).tolist(),
                      "u1": np.nan_to_num(r1.outputs["u"], nan=-1).tolist(),
                      "c4": np.nan_to_num(c4.outputs["u"], nan=-1).tolist(),
                      "m4": r4.mask.tolist(), "m1": r1.mask.tolist(), "n": len(jax.devices())}}))
    """
)


def test_sharded_sweep_matches_unsharded_on_4_forced_cpu_devices():
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=4", JAX_PLATFORMS="cpu")
    here = os.path.dirname(__file__)
    out = subprocess.run([sys.executable, "-c", SHARDED.format(tests=here)], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    d = json.loads(out.stdout.strip().splitlines()[-1])
    assert d["n"] == 4
    u4, u1, c4 = np.array(d["u4"]), np.array(d["u1"]), np.array(d["c4"])
    np.testing.assert_array_equal(np.array(d["m4"]), np.array(d["m1"]))
    np.testing.assert_allclose(u4, u1, rtol=0, atol=1e-12)
    here_res = toy_map()  # this process: however many devices it has, unsharded chunking
    np.testing.assert_allclose(u4, np.nan_to_num(here_res.outputs["u"], nan=-1), rtol=0, atol=1e-12)
    cold_here = np.nan_to_num(toy_map(warm=False).outputs["u"], nan=-1)
    np.testing.assert_allclose(c4, cold_here, rtol=0, atol=1e-12)
