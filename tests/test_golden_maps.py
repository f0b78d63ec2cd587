"""The speed work of issue 13 changed no number: the standard maps and their gradients.

``tests/data/golden_maps_v1.npz`` was written by ``tests/data/make_golden_maps.py`` on the code
before that work (one damped-Newton loop with LAPACK solves, grad-based limit bisection). Here the
same maps come from the current code: every cell's mask must be identical, every ok cell's value
and every limit pressure equal to 1e-10 relative, and every gradient (of a cell's output w.r.t. the
swept parameter and the pressure, and of the limit pressure) equal to 1e-8 relative (derivatives of
converged roots: one more order of rounding).
"""

from __future__ import annotations

import functools
import pathlib
import sys

import jax
import numpy as np
import pytest

from softjax import maps

DATA = pathlib.Path(__file__).parent / "data"
sys.path.insert(0, str(DATA))
import make_golden_maps as G  # noqa: E402

GOLD = np.load(DATA / "golden_maps_v1.npz")
RTOL, ATOL = 1e-10, 1e-14


def _map(key):
    std, kw, keep = G.MAPS[key]
    kw = dict(kw)
    if key == "extension_ss950":
        kw["params"] = G.tube.make_params((40.0, -40.0), elastomer="Smooth-Sil 950")
    return maps.standard_map(std, **kw), keep


@pytest.mark.parametrize("key", list(G.MAPS))
def test_standard_map_unchanged(key):
    res, keep = _map(key)
    np.testing.assert_array_equal(res.x, GOLD[f"{key}/x"])
    np.testing.assert_array_equal(res.y, GOLD[f"{key}/y"])
    mask = GOLD[f"{key}/mask"]
    np.testing.assert_array_equal(res.mask, mask, err_msg=f"{key}: masked cells changed")
    assert (~mask).sum() > 0
    for k in keep:
        new, old = np.asarray(res.outputs[k], float), GOLD[f"{key}/{k}"]
        np.testing.assert_allclose(new[~mask], old[~mask], rtol=RTOL, atol=ATOL, err_msg=f"{key}/{k}")
        assert np.all(np.isnan(new[mask]))
    lim_new, lim_old = np.asarray(res.limit_curve, float), GOLD[f"{key}/limit"]
    np.testing.assert_array_equal(np.isnan(lim_new), np.isnan(lim_old))
    np.testing.assert_allclose(lim_new, lim_old, rtol=RTOL, equal_nan=True, err_msg=f"{key}: limit curve")


@functools.cache
def _compiled_point(model, bname, xn, out):
    """(value, d/dx, d/dP, d limit/dx) at (x, P), compiled once per (model, base, x, output): the cases of
    a group differ only in their numbers (eager grads through the ramp compiled every loop anew)."""
    prm = G.base(model, bname)

    def f(x, p):
        return G.point(model, prm, xn, x, p, out)[0]

    def lim(x):
        return G.point(model, prm, xn, x, 0.0, out)[1]

    @jax.jit
    def all_(x, p):
        val, (gx, gp) = jax.value_and_grad(f, argnums=(0, 1))(x, p)
        return val, gx, gp, jax.grad(lim)(x)

    return all_


@pytest.mark.parametrize("i", range(len(G.GRADS)),
                         ids=[f"{g[0]}-{g[2]}{g[3]:g}-P{g[4]:g}-{g[5]}" for g in G.GRADS])
def test_gradients_unchanged(i):
    model, bname, xn, xv, pk, out = G.GRADS[i]
    val, gx, gp, gl = _compiled_point(model, bname, xn, out)(float(xv), float(pk))
    old = GOLD[f"grad{i}"]
    np.testing.assert_allclose(float(val), old[0], rtol=RTOL)
    np.testing.assert_allclose([float(gx), float(gp), float(gl)], old[1:], rtol=1e-8, atol=1e-12)
