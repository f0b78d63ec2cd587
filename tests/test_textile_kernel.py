"""The closed-form textile kernel (softjax/textile/kernel.py) against the formulation it replaced.

The reference below is the previous formulation, kept here only as the oracle: the full (unfolded)
Gauss-Legendre rule on both halves, the per-point kinematics and HGO law of the general model with the
stationarity by ``jax.grad`` of the energy, and the hand-written untwisted gradient whose Jacobian was
``jax.jacfwd``. The kernel must give the same residuals, Jacobians, parameter derivatives (forward,
reverse, second order), hoop pressures, Hessians and stability numbers to 1e-10 relative over a grid of
states and layouts (knits on the axes and at wale angles; both pressure definitions and volume control),
its closed-form Jacobian must be the forward-mode derivative of its own plain residual, and its
derivatives must match central differences in float64.
"""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax import textile as tx
from softjax.core.quadrature import reference_rule
from softjax.materials import HGO, hgo
from softjax.textile import kernel, model

LAYOUTS = {  # knits on the axes (untwisted) and at wale angles (a shear coupling: t = 0 is not a state)
    "w9": dict(width=9.0),
    "w20": dict(width=20.0),
    "glove": dict(width=11.019, length=28.0),
    "wales at 90": dict(width=15.0, top_wale_angle=90.0, bottom_wale_angle=-90.0),
    "wales at 20/-35": dict(width=14.0, top_wale_angle=20.0, bottom_wale_angle=-35.0),
    "wale 40, T 0.3": dict(width=24.0, thickness=0.3, top_wale_angle=40.0, bottom_wale_angle=40.0),
}
KINDS = ("hoop", "energy", "volume")


def _grid(n=24, seed=7):
    """Untwisted unknowns (c, a, b, k, lam_hat) (n, 5) spanning the traced path (v up to ~8) and beyond,
    every stretch positive (a c < 1)."""
    rng = np.random.default_rng(seed)
    y = np.column_stack([rng.uniform(0.0, 0.35, n), rng.uniform(0.9, 2.4, n), rng.uniform(0.9, 1.6, n),
                         rng.uniform(0.85, 1.15, n), rng.uniform(0.0, 3.0, n)])
    y[0] = [0.0, 1.0, 1.0, 1.0, 0.0]  # the reference (straight: c = 0 is a regular point)
    return jnp.asarray(y)


# ------------------------------------------------------------------------------- the reference
def _ref_points(params, n_quad=model.N_QUAD):
    """Both halves at all n_quad points (2, n): x, w, top, sgn, law parameters, stiff direction."""
    X, WQ = reference_rule(n_quad)
    x, w = jnp.asarray(X), (jnp.pi / 2.0) * jnp.asarray(WQ)
    two = lambda b, t: jnp.stack([jnp.asarray(b, float), jnp.asarray(t, float)])  # noqa: E731
    m_theta, m_z = model.stiff_direction(two(params.bottom_alpha, params.top_alpha),
                                         two(params.bottom_wale, params.top_wale))
    mat = HGO(*(two(b, t)[:, None] for b, t in zip(params.bottom, params.top)))
    return (jnp.stack([x, x]), jnp.stack([w, w]), jnp.array([[0.0], [1.0]]), jnp.array([[1.0], [-1.0]]),
            mat, m_theta[:, None], m_z[:, None])


def _ref_kinematics(q, params):
    """(w, lam_r, lam_theta, lam_z, gamma, m_theta, m_z, mat) at every point of q (5,) (the general F)."""
    x, w, top, sgn, mat, m_theta, m_z = _ref_points(params)
    c, a, b, k, t = q[0], q[1], q[2], q[3], q[4]
    share = 2.0 * top + sgn * k
    theta = jnp.pi * top + share * (jnp.pi / 2.0) * x
    lam_t = share * a + 0.0 * x
    lam_z = b * (1.0 - a * c * jnp.cos(theta)) / (1.0 + a * c)
    gamma = a * t * b / (1.0 + a * c)
    return w, 1.0 / (lam_t * lam_z), lam_t, lam_z, gamma, m_theta, m_z, mat


def _ref_law_fields(q, params):
    w, lr, lt, lz, gamma, m_theta, m_z, mat = _ref_kinematics(q, params)
    I1 = lr * lr + lt * lt + lz * lz + gamma * gamma
    f_theta, f_z = m_theta * lt + m_z * gamma, m_z * lz
    return w, lr, lt, lz, gamma, mat, I1, f_theta * f_theta + f_z * f_z, f_theta


def ref_energy_integral(q, params):
    """int W dTheta (MPa rad) of q (5,): every point, the law per point."""
    w, *_, mat, I1, I4, _ = _ref_law_fields(q, params)
    W = jax.vmap(jax.vmap(lambda i1, i4, C, k1, k2: hgo(i1, i4[None], HGO(C, k1, k2))))(
        I1, I4, *(jnp.broadcast_to(v, I1.shape) for v in mat))
    return jnp.sum(w * W)


def ref_hoop_pressure(q, params):
    """P_hoop (MPa) of q (5,): 1/(2 pi) int sigma_thth ln(1 + lam_r T/ri) dTheta, the sheared F."""
    w, lr, lt, lz, gamma, mat, I1, I4, f_theta = _ref_law_fields(q, params)
    W4 = mat.k1 * (I4 - 1.0) * jnp.exp(mat.k2 * (I4 - 1.0) ** 2)
    sig = 2.0 * mat.C * (lt * lt + gamma * gamma - lr * lr) + 2.0 * W4 * f_theta * f_theta
    Ri = params.W / jnp.pi
    return jnp.sum(w * sig * jnp.log1p(lr * params.T / (q[1] * Ri))) / (2.0 * jnp.pi)


def ref_stationarity(y, params):
    """grad U/U_s - lam_hat grad V/V_s on (c, a, b, k, t) of y (6,) by jax.grad of the reference energy."""
    _, _, P_s = model.scales(params)
    csum = params.top.C + params.bottom.C
    gU = jax.grad(lambda q: ref_energy_integral(q, params))(y[:5]) / csum
    gV = jax.grad(model.volume_ratio)(y[:5])
    return gU - y[5] * gV


def ref_residual(y5, params, control, kind):
    """The untwisted residual (5,) of y5 = (c, a, b, k, lam_hat): the reference at t = 0, its t row
    dropped (the previous twist=False system)."""
    y6 = tx.unknowns(y5)
    st = ref_stationarity(y6, params)[:4]
    _, _, P_s = model.scales(params)
    if kind == "hoop":
        last = (ref_hoop_pressure(y6[:5], params) - control) / P_s
    elif kind == "energy":
        last = y5[4] - control / P_s
    else:
        last = model.volume_ratio(y5) - control
    return jnp.concatenate([st, last[None]])


def new_residual(y5, params, control, kind):
    if kind == "volume":
        return model.volume_residual(y5, (params, control), twist=False)
    return model.pressure_residual(y5, (params, control), kind, twist=False)


CONTROL = {"hoop": 0.05, "energy": 0.05, "volume": 1.7}


def _close(a, b, rtol=1e-10, what=""):
    """|a - b| <= rtol max(|b|, scale): relative, entries near 0 against the array's own scale."""
    a, b = np.asarray(a), np.asarray(b)
    scale = max(float(np.nanmax(np.abs(b))), 1e-300)
    np.testing.assert_allclose(a, b, rtol=rtol, atol=rtol * scale, err_msg=what)


@functools.partial(jax.jit, static_argnames="kind")
def _both(Y, params, kind):
    c = CONTROL[kind]
    f_new = jax.vmap(lambda y: (new_residual(y, params, c, kind),
                                jax.jacfwd(lambda y_: new_residual(y_, params, c, kind))(y)))
    f_ref = jax.vmap(lambda y: (ref_residual(y, params, c, kind),
                                jax.jacfwd(lambda y_: ref_residual(y_, params, c, kind))(y)))
    return f_new(Y), f_ref(Y)


# ------------------------------------------------------------------------------------ the tests
def test_folded_rule_integrates_even_polynomials_exactly():
    # the folded rule on x >= 0 with doubled weights is the full rule for every even integrand; both are
    # exact for x^(2p) up to degree 2n - 1: int_{-1}^{1} x^(2p) dx = 2/(2p + 1)
    for n in (5, 8, 16, 17):
        phi, w = kernel.folded_rule(n)
        x = phi / (np.pi / 2.0)
        assert x.shape == ((n + 1) // 2,) and np.all(x >= 0.0)
        np.testing.assert_allclose(np.sum(w), np.pi, rtol=1e-15)
        for p in range(n):
            if 2 * p <= 2 * n - 1:
                np.testing.assert_allclose(np.sum(w * x ** (2 * p)) / (np.pi / 2.0), 2.0 / (2 * p + 1),
                                           rtol=1e-13)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_untwisted_residual_and_jacobian_equal_the_reference(layout, kind):
    params = tx.make_params(**LAYOUTS[layout])
    (r, J), (r_ref, J_ref) = _both(_grid(), params, kind)
    for i in range(r.shape[0]):
        _close(r[i], r_ref[i], what=f"{layout} {kind} residual {i}")
        _close(J[i], J_ref[i], what=f"{layout} {kind} jacobian {i}")


def test_closed_form_jacobian_is_the_derivative_of_the_plain_residual():
    # the custom JVP's Jacobian against forward mode through the kernel's own residual (no custom rule)
    for layout in ("w20", "wales at 20/-35"):
        params = tx.make_params(**LAYOUTS[layout])
        rule = model.untwisted_rule(params)
        for kind in KINDS:
            c = CONTROL[kind]
            J = jax.jit(jax.vmap(jax.jacfwd(functools.partial(kernel.system, r=rule, control=c, kind=kind))))(
                _grid())
            J_plain = jax.jit(jax.vmap(jax.jacfwd(
                functools.partial(kernel.residual, r=rule, control=c, kind=kind))))(_grid())
            _close(J, J_plain, rtol=1e-12, what=f"{layout} {kind}")


def _leaf_tangents(params):
    """Unit tangents of every differentiable leaf of params (W, L, T, both HGO laws, angles), stacked on
    a leading axis (one direction per leaf)."""
    flat, tree = jax.tree_util.tree_flatten(params)
    n = len(flat)
    return n, tree.unflatten([jnp.eye(n)[i] for i in range(n)])


@pytest.mark.parametrize("kind", KINDS)
def test_parameter_derivatives_equal_the_reference_in_every_mode(kind):
    # forward (the implicit solves' dF/dtheta), reverse (jax.grad through the residual) and second order
    # (d(dF/dy) along (dy, dtheta): the solver's higher derivatives) w.r.t. every parameter leaf
    params = tx.make_params(width=17.0, top_wale_angle=30.0, bottom_wale_angle=-20.0)
    c = CONTROL[kind]
    Y = _grid(6, seed=11)
    n, dps = _leaf_tangents(params)
    w = jnp.array([0.3, -1.1, 0.7, 2.0, -0.4])
    dy = jnp.array([0.01, -0.02, 0.03, 0.005, 0.1])
    dp2 = jax.tree_util.tree_map(lambda v: 0.01 * jnp.ones_like(v), params)

    @functools.partial(jax.jit, static_argnums=0)
    def all_modes(res):
        def fwd(y, dp):
            return jax.jvp(lambda p_, P_: res(y, p_, P_, kind), (params, jnp.asarray(c)),
                           (dp, jnp.asarray(0.3)))[1]

        J_p = jax.vmap(lambda y: jax.vmap(lambda dp: fwd(y, dp))(dps))(Y)  # (states, leaves, 5)
        grad = jax.grad(lambda p_: jnp.sum(jax.vmap(lambda y: w @ res(y, p_, c, kind))(Y)))(params)
        jac = lambda y_, p_: jax.jacfwd(lambda z: res(z, p_, c, kind))(y_)  # noqa: E731
        second = jax.vmap(lambda y: jax.jvp(jac, (y, params), (dy, dp2))[1])(Y)
        return J_p, jnp.stack(jax.tree_util.tree_leaves(grad)), second

    new, ref = all_modes(new_residual), all_modes(ref_residual)
    for i in range(Y.shape[0]):
        _close(new[0][i], ref[0][i], what=f"jvp, state {i}")  # (leaves, 5) against the largest entry
    _close(new[1], ref[1], what="grad")  # L enters only through rounding (an entry ~1e-17)
    for i in range(Y.shape[0]):
        _close(new[2][i], ref[2][i], what=f"d(dF/dy), state {i}")
    assert n == len(jax.tree_util.tree_leaves(params))


def test_derivatives_match_central_differences():
    # float64 central differences of the residual in y and in the parameters (h = 1e-6 relative)
    params = tx.make_params(width=20.0)
    y = jnp.array([0.21, 1.6, 1.25, 0.97, 1.3])
    for kind in KINDS:
        c = CONTROL[kind]
        f = jax.jit(lambda y_, p_, kind=kind, c=c: new_residual(y_, p_, c, kind))
        J = np.asarray(jax.jacfwd(f)(y, params))
        for j in range(5):
            h = 1e-6 * max(1.0, abs(float(y[j])))
            e = jnp.zeros(5).at[j].set(h)
            fd = (np.asarray(f(y + e, params)) - np.asarray(f(y - e, params))) / (2 * h)
            np.testing.assert_allclose(J[:, j], fd, rtol=1e-6, atol=1e-7 * np.max(np.abs(J)))
        setters = [(float(getattr(params, n)), functools.partial(lambda x, n: params._replace(**{n: x}), n=n))
                   for n in ("W", "T")]
        for layer in ("top", "bottom"):
            mat = getattr(params, layer)
            for field in ("C", "k1", "k2"):
                setters.append((float(getattr(mat, field)), functools.partial(
                    lambda x, layer, field, mat: params._replace(**{layer: mat._replace(**{field: x})}),
                    layer=layer, field=field, mat=mat)))
        for v, set_ in setters:
            h = 1e-6 * v
            d = jax.jit(lambda x, f=f, set_=set_: jax.jvp(lambda x_: f(y, set_(x_)), (x,),
                                                          (jnp.ones_like(x),))[1])(jnp.asarray(v))
            up, down = (np.asarray(f(y, set_(jnp.asarray(v + d_)))) for d_ in (h, -h))
            fd = (up - down) / (2 * h)
            np.testing.assert_allclose(d, fd, rtol=1e-6, atol=1e-7 * np.max(np.abs(fd)))


@pytest.mark.parametrize("layout", ["w20", "wales at 20/-35", "wale 40, T 0.3"])
def test_general_model_on_the_folded_rule_equals_the_full_rule(layout):
    # energy, hoop pressure and the twisting stationarity with t != 0 (the sheared F), folded vs full
    params = tx.make_params(**LAYOUTS[layout])
    Y6 = jnp.concatenate([_grid(8)[:, :4], jnp.linspace(-1.0, 1.5, 8)[:, None], _grid(8)[:, 4:]], axis=1)
    u, u_ref = (jax.jit(jax.vmap(f))(Y6[:, :5]) for f in (
        lambda q: model.energy_integral(q, params), lambda q: ref_energy_integral(q, params)))
    _close(u, u_ref, rtol=1e-12)
    p, p_ref = (jax.jit(jax.vmap(f))(Y6[:, :5]) for f in (
        lambda q: model.hoop_pressure(q, params), lambda q: ref_hoop_pressure(q, params)))
    _close(p, p_ref, rtol=1e-12)
    s, s_ref = (jax.jit(jax.vmap(f))(Y6) for f in (
        lambda y: model.stationarity(y, params), lambda y: ref_stationarity(y, params)))
    for i in range(Y6.shape[0]):
        _close(s[i], s_ref[i])


def test_untwisted_hessian_is_the_energy_hessian_and_the_twist_stiffness_its_t_entry():
    # the kernel's closed-form Hessian of U/U_s on (c, a, b, k) and d2(U/U_s)/dt2 at t = 0 against
    # jax.hessian of the reference energy in (c, a, b, k, t); the (q, t) block is exactly 0 on the axes
    for layout in ("w9", "glove", "wales at 90"):
        params = tx.make_params(**LAYOUTS[layout])
        csum = params.top.C + params.bottom.C

        @jax.jit
        def both(y, params=params, csum=csum):
            q5 = tx.unknowns(y)[:5]
            u_ref = functools.partial(ref_energy_integral, params=params)
            p_ref = functools.partial(ref_hoop_pressure, params=params)
            ref = (jax.hessian(u_ref)(q5) / csum, jax.grad(u_ref)(q5)[:4] / csum, p_ref(q5),
                   jax.grad(p_ref)(q5)[:4])
            return kernel.terms(y[:4], model.untwisted_rule(params)), ref

        t, (H_ref, g_ref, p_ref, dp_ref) = jax.vmap(both)(_grid(6, seed=3))
        for i in range(H_ref.shape[0]):
            _close(t.HU[i], H_ref[i, :4, :4])
            _close(t.gU[i], g_ref[i])
            _close(t.dp_hoop[i], dp_ref[i])
        _close(t.twist, H_ref[:, 4, 4])
        _close(t.p_hoop, p_ref)
        assert np.all(np.asarray(H_ref[:, 4, :4]) == 0.0)


def test_stability_equals_the_reference_eigenvalues_and_the_flags_the_cholesky_test():
    params = tx.make_params(width=20.0)
    states = tx.volume_path(params, jnp.linspace(1.0, 6.0, 26), opts=tx.Options(twist=False))

    @jax.jit
    def reference(y6):
        H = jax.jacfwd(lambda q: ref_stationarity(jnp.concatenate([q, y6[5:]]), params))(y6[:5])
        H = 0.5 * (H + H.T)
        g = jax.grad(model.volume_ratio)(y6[:5])
        g = g / jnp.linalg.norm(g)
        Pm = jnp.eye(5) - jnp.outer(g, g)
        shift = 1.0 + jnp.linalg.norm(H)
        e_proj = jnp.linalg.eigvalsh(Pm @ H @ Pm + shift * jnp.outer(g, g))[0]
        return e_proj, jnp.linalg.eigvalsh(H)[0], 1e-9 * shift

    def new(y, twist):
        return model.stability(y, params, twist=twist), model._stability_flags(y, params, model.N_QUAD, twist)

    new_jit = jax.jit(jax.vmap(new, in_axes=(0, None)), static_argnums=1)
    e_proj, e_full, tol = jax.vmap(reference)(states.y)
    for twist, Y in ((False, jax.vmap(tx.untwisted_unknowns)(states.y)), (True, states.y)):
        (cmin, spc, ep, ef), flags = new_jit(Y, twist)
        _close(ep, e_proj, rtol=1e-9)
        _close(ef, e_full, rtol=1e-9)
        np.testing.assert_array_equal(cmin, e_proj > tol)
        np.testing.assert_array_equal(spc, e_full > tol)
        np.testing.assert_array_equal(flags[0], cmin)
        np.testing.assert_array_equal(flags[1], spc)
    assert 0 < int(jnp.sum(e_full > tol)) < len(states.y)  # both outcomes of the test are exercised


def test_smallest_eigenvalue_test_is_sylvesters_criterion():
    # M - tol I positive definite (every Cholesky pivot > 0) <=> lambda_min(M) > tol, random symmetric M
    rng = np.random.default_rng(5)
    Ms, lo = [], []
    for _ in range(400):
        Q, _ = np.linalg.qr(rng.normal(size=(5, 5)))
        lam = rng.uniform(-2.0, 3.0, 5)
        lam[np.argmin(lam)] = rng.choice([-1e-3, 1e-3, 0.5])  # close to the tolerance on either side
        Ms.append((Q * lam) @ Q.T)
        lo.append(np.min(lam))
    tol = 1e-4
    above = jax.jit(jax.vmap(lambda M: model._smallest_eigenvalue_above(M, tol)))(jnp.asarray(np.array(Ms)))
    np.testing.assert_array_equal(above, np.array(lo) > tol)
    assert 0 < int(jnp.sum(above)) < len(Ms)


def test_make_state_flags_and_pressures_equal_the_separate_functions():
    # the fused untwisted make_state (one kernel pass) against hoop_pressure, stability and admissible
    params = tx.make_params(width=12.0)
    states = tx.volume_path(params, jnp.linspace(1.0, 8.0, 15), opts=tx.Options(twist=False))
    bad = jnp.array([[0.9, 1.5, 1.0, 1.0, 0.0, 0.0]])  # a c > 1: lam_z = b (1 - a c cos theta)/(1 + a c) < 0
    Y6 = jnp.concatenate([states.y, bad])
    Y5 = jax.vmap(tx.untwisted_unknowns)(Y6)

    @jax.jit
    def fields(y6, y5):
        s = model.make_state(y5, params, True, 0.0, 1, True, twist=False)
        cmin, spc, _, _ = model.stability(y5, params, twist=False)
        lam = tx.section_stretches(y6[:5], params)
        return (s, ref_hoop_pressure(y6[:5], params), cmin & spc, cmin, model.admissible(y6, params),
                jnp.all(lam > 0.0) & (y6[3] > 0.0) & (y6[3] < 2.0))

    s, p_ref, stable, cmin, adm, positive = jax.vmap(fields)(Y6, Y5)
    _close(s.p_hoop[:-1], p_ref[:-1])
    np.testing.assert_array_equal(s.stable, stable)
    np.testing.assert_array_equal(s.constrained_min, cmin)
    np.testing.assert_array_equal(s.admissible, adm)
    np.testing.assert_array_equal(adm, positive)
    assert bool(adm[0]) and not bool(adm[-1])  # the reference is admissible, the folded-over state is not
