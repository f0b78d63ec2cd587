"""Shared test helpers: central differences and gradient checks (float64)."""

from __future__ import annotations

import jax
import numpy as np


def central_difference(f, x: float, h: float) -> float:
    """(f(x + h) - f(x - h)) / (2 h) of a scalar function of a scalar."""
    return (float(f(x + h)) - float(f(x - h))) / (2.0 * h)


def assert_grad_matches_fd(f, x: float, *, h: float | None = None, rtol: float = 1e-6, atol: float = 1e-12):
    """``jax.grad(f)(x)`` equals the central difference of ``f`` at ``x`` (relative step 1e-5).

    Both sides are compiled as a whole (``jax.jit``): an eager gradient through a solver loop compiles
    one program per primitive, ten times slower, and every program holds memory mappings for the rest
    of the worker's life (tests/conftest.py)."""
    x = float(x)
    h = h if h is not None else 1e-5 * max(abs(x), 1e-3)
    g = float(jax.jit(jax.grad(f))(x))
    fd = central_difference(jax.jit(f), x, h)
    np.testing.assert_allclose(g, fd, rtol=rtol, atol=atol, err_msg=f"implicit {g:.10g} vs central {fd:.10g}")
    return g
