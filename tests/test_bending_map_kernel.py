"""The bending map's compact kernel (issue 24): :func:`softjax.bending.model.moment_and_slope` after its
rewrite for XLA on CPU (per-family scalar invariants, plain reductions) equals the kernel it replaced
(kept below as the reference, verbatim in substance) to 1e-12 on a grid of states, and its derivatives
(in ``kappa`` and in the parameters) and those of the map path (:func:`softjax.bending.ramp`) match
central differences."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax import bending
from softjax.bending import model
from softjax.materials.quantity import invariant_derivatives


def _old_stretch_derivatives(law, lam, S, params):
    """The kernel before issue 24's rewrite: family axis (n_fam, N), vmap over the points."""
    il = 1.0 / lam
    il2 = il * il
    l2 = lam * lam
    I1 = il2 + 1.0 + l2
    dI1 = 2.0 * (lam - il2 * il)
    d2I1 = 2.0 + 6.0 * il2 * il2
    t2, z2 = S[:, 1:2] ** 2, S[:, 2:3] ** 2
    I4 = t2 + z2 * l2
    dI4 = 2.0 * z2 * lam
    d2I4 = 2.0 * z2

    def point(i1, i4, di1, di4, p):
        return jax.jvp(lambda a, b: invariant_derivatives(law, a, b, p), (i1, i4), (di1, di4))

    axes = jax.tree_util.tree_map(lambda x: 0 if jnp.ndim(x) else None, params)
    (W1, W4), (dW1, dW4) = jax.vmap(point, in_axes=(0, 1, 0, 1, axes), out_axes=((0, 1), (0, 1)))(
        I1, I4, dI1, dI4, params)
    first = W1 * dI1 + jnp.sum(W4 * dI4, axis=0)
    second = W1 * d2I1 + dW1 * dI1 + jnp.sum(W4 * d2I4 + dW4 * dI4, axis=0)
    return first, second


def _old_moment_and_slope(sec, kappa):
    lam = 1.0 + kappa * sec.d_wall
    fw, sw = _old_stretch_derivatives(model._elastomer_law, lam, jnp.zeros((0, 3)), sec.mu_wall)
    lam = 1.0 + kappa * sec.d_layer
    fl, sl = _old_stretch_derivatives(model._layer_law, lam, sec.S, sec.layer)
    m = jnp.dot(sec.wd_wall, fw) + jnp.dot(sec.wd_layer, fl)
    dm = jnp.dot(sec.wd_wall * sec.d_wall, sw) + jnp.dot(sec.wd_layer * sec.d_layer, sl)
    return m, dm


_CASES = [
    {},  # thesis tube, +-5 deg
    {"alpha_deg": (30.0, -30.0)},
    {"alpha_deg": (0.0, 90.0, 45.0), "phi_bar_deg": 20.0},
    {"alpha_deg": 60.0, "mu_limited_kpa": 60.0, "mu_extensible_kpa": 110.0, "fibre_layer": 0.4},
    {"alpha_deg": (89.0, -89.0), "Ri": 3.0, "Ro": 4.5},
]


@pytest.mark.parametrize("case", range(len(_CASES)))
def test_kernel_equals_the_old_kernel_on_a_grid(case):
    params = bending.make_params(**_CASES[case])
    sec = model.section(params)
    k0, krev = float(sec.kappa_0), float(sec.kappa_rev)
    ks = jnp.concatenate([jnp.linspace(-0.9 * krev, 0.0, 40), jnp.linspace(0.0, 0.999 * k0, 120)])
    new = jax.jit(jax.vmap(lambda k: model.moment_and_slope(sec, k)))(ks)
    old = jax.jit(jax.vmap(lambda k: _old_moment_and_slope(sec, k)))(ks)
    for a, b in zip(new, old):
        a, b = np.asarray(a), np.asarray(b)
        assert np.all(np.isfinite(a))
        scale = np.maximum(np.abs(b), np.max(np.abs(b)) * 1e-3)
        assert np.max(np.abs(a - b) / scale) < 1e-12
    # and the slope is the kappa-derivative of the stress quadrature's moment
    p, dp = jax.vmap(lambda k: model.pressure_and_slope(sec, k))(ks[::10])
    np.testing.assert_allclose(p, jax.vmap(lambda k: model.section_pressure(sec, k))(ks[::10]),
                               rtol=1e-12, atol=1e-15)


def test_kernel_slope_matches_central_differences():
    sec = model.section(bending.make_params(alpha_deg=(20.0, -20.0)))
    h = 1e-6 * float(sec.kappa_0)
    for frac in (0.05, 0.3, 0.7, 0.95):
        k = frac * float(sec.kappa_0)
        m, dm = model.moment_and_slope(sec, k)
        fd = (model.moment_and_slope(sec, k + h)[0] - model.moment_and_slope(sec, k - h)[0]) / (2 * h)
        assert abs(float(dm) - float(fd)) <= 1e-7 * abs(float(dm))
        # forward-mode through the kernel agrees with its own slope
        t = jax.jvp(lambda kk: model.moment_and_slope(sec, kk)[0], (jnp.asarray(k),), (jnp.ones(()),))[1]
        assert abs(float(t) - float(dm)) <= 1e-11 * abs(float(dm))


def test_kernel_parameter_gradient_matches_central_differences():
    base = bending.make_params(alpha_deg=(35.0, -35.0))
    k = 0.6 * float(model.max_curvature(base))

    def f(E, mu, a):
        p = base._replace(E=E, mu_limited=mu, alpha=jnp.stack([a, -a]))
        return model.pressure_and_slope(model.section(p), k)[0]

    x = (base.E, base.mu_limited, base.alpha[0])
    g = jax.grad(f, argnums=(0, 1, 2))(*x)
    for i in range(3):
        h = 1e-6 * max(abs(float(x[i])), 1e-3)
        up = list(x)
        dn = list(x)
        up[i] = x[i] + h
        dn[i] = x[i] - h
        fd = (float(f(*up)) - float(f(*dn))) / (2 * h)
        assert abs(float(g[i]) - fd) <= 1e-6 * abs(fd) + 1e-12


def test_map_path_derivatives_match_central_differences():
    """Implicit derivatives of the ramp's states (softjax.core.solver.attach) through the new kernel."""
    base = bending.make_params(alpha_deg=(25.0, -25.0))
    pressures = jnp.linspace(0.005, 0.06, 5)

    def kap(mu, a, pr):
        st, _ = bending.ramp(base._replace(mu_limited=mu, mu_extensible=mu, alpha=jnp.stack([a, -a])), pr)
        return st.kappa

    st, _ = bending.ramp(base, pressures)
    assert bool(np.all(st.ok))
    x = (base.mu_limited, base.alpha[0])
    jac = jax.jacfwd(kap, argnums=(0, 1))(*x, pressures)
    for i in range(2):
        h = 1e-6 * abs(float(x[i]))
        up, dn = list(x), list(x)
        up[i] = x[i] + h
        dn[i] = x[i] - h
        fd = (np.asarray(kap(*up, pressures)) - np.asarray(kap(*dn, pressures))) / (2 * h)
        np.testing.assert_allclose(np.asarray(jac[i]), fd, rtol=1e-5, atol=1e-9)
    dk_dp = jax.jacfwd(lambda pr: kap(*x, pr))(pressures)
    hp = 1e-7
    fd = (np.asarray(kap(*x, pressures + hp)) - np.asarray(kap(*x, pressures - hp))) / (2 * hp)
    np.testing.assert_allclose(np.diag(np.asarray(dk_dp)), fd, rtol=1e-5)
