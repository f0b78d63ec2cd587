"""Bending tube (docs/physics.md section 3): stresses vs oracles, cap moment, kappa(P) round trip,
monotonicity, small-kappa slope, implicit derivatives vs central finite differences, batching, input
validation, and the contract: admissibility (zero stretch at kappa_0, the covered range), stability,
ramp, limit search."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import quad

from softjax import bending as b
from softjax.core.continuation import LimitPoint
from softjax.core.contract import STATUS_FIELDS
from softjax.core.errors import InadmissibleError
from softjax.core.solver import solve as root_solve
from softjax.materials import LinearFibre, NeoHookean, linear_fibre, neo_hookean
from softjax.materials.kinematics import hoop_axial_direction
from softjax.materials.quantity import cauchy_deviatoric

P0 = b.make_params()
SIGNED = b.Options(cap="signed")
solve_j = jax.jit(b.solve, static_argnames="opts")
solve_many = jax.jit(jax.vmap(lambda p, P: b.solve(p, P), in_axes=(None, 0)))
ramp_j = jax.jit(b.ramp, static_argnames="opts")
limit_j = jax.jit(b.limit_pressure, static_argnames="opts")
P_GRID = jnp.linspace(0.0, 0.1, 21)  # MPa, 0..100 kPa
K0_DEG = 18.193332262722247  # kappa_0 of the thesis geometry, deg/mm: 1 / (8.35 + 8.89e-4 - 6.35 cos 35 deg)

# numbers of the code before the contract refactor (signed cap as a float leaf, quad positional)
OLD_KAPPA = [0.004501641877428094, 0.015529554308517395, 0.038367832507039505]  # 10, 30, 60 kPa
OLD_SIGNED_KAPPA = [0.004463538852673956, 0.029521411203393202]  # 10, 50 kPa, signed cap
OLD_J = [1.2970056597213993, 1.2867210222556786]  # absolute, signed
OLD_GRAD = [-0.08861223707935902, -0.19117162673440116, 0.41837053421943454, 0.00015564819098779284]
OLD_P_FOR_90_DEG_22_MM = 92.06818422856774  # kPa


def sym(p, a):
    return p._replace(alpha=jnp.stack([a, -a]))


def old_newton(p, P):
    """The solve before issue 11: Newton in y = kappa Ri from the linearised kappa = P / P'(0)."""
    slope0 = jax.grad(b.pressure_of_curvature, argnums=1)(p, 0.0)

    def res(y, a):
        return jnp.atleast_1d((b.inverse_pressure(a[0], y[0] / a[0].Ri) - a[1]) / b.mu_bar(a[0]))

    sol = root_solve(res, jnp.atleast_1d(P / slope0 * p.Ri), (p, P))
    return sol.converged, sol.y[0] / p.Ri


def test_sigma_zz_from_energy_matches_cauchy_and_hand_oracle():
    lam = jnp.linspace(0.8, 1.6, 9)
    mu = 0.078 * jnp.ones_like(lam)
    F = jax.vmap(lambda l: jnp.diag(jnp.array([1.0 / l, 1.0, l])))(lam)
    s_nh = jax.vmap(lambda f: cauchy_deviatoric(neo_hookean, f, jnp.zeros((0, 3)), NeoHookean(0.078)))(F)
    np.testing.assert_allclose(b.sigma_zz_elastomer(lam, mu), s_nh[:, 2, 2] - s_nh[:, 0, 0], rtol=1e-13)
    np.testing.assert_allclose(b.sigma_zz_elastomer(lam, mu), 0.078 * (lam**2 - lam**-2), rtol=1e-13)
    p = b.make_params(alpha_deg=(30.0, -30.0, 60.0))
    c1, c2 = b.fibre_fractions(p)
    S = hoop_axial_direction(p.alpha)

    def W(I1, I4, _):
        fib = LinearFibre(p.E, 0.1)
        return c1 * neo_hookean(I1, I4, NeoHookean(0.078)) + c2 * linear_fibre(I1, I4, fib)

    s_l = jax.vmap(lambda f: cauchy_deviatoric(W, f, S, None))(F)
    got = b.sigma_zz_fibre_layer(lam, mu, p)
    np.testing.assert_allclose(got, s_l[:, 2, 2] - s_l[:, 0, 0], rtol=1e-12)
    I4 = jnp.cos(p.alpha) ** 2 + lam[:, None] ** 2 * jnp.sin(p.alpha) ** 2
    oracle = c1 * 0.078 * (lam**2 - lam**-2) + jnp.sum(
        c2 * p.E * (jnp.sqrt(I4) - 1) / jnp.sqrt(I4) * lam[:, None] ** 2 * jnp.sin(p.alpha) ** 2, axis=1)
    np.testing.assert_allclose(got, oracle, rtol=1e-12)
    # fractions: c1 + n c2 = 1, one family's fibre volume is 13 pi r_f^2 per unit length
    np.testing.assert_allclose(c1 + 3 * c2, 1.0, rtol=1e-14)


@pytest.mark.parametrize("cap", ["absolute", "signed"])
def test_cap_moment_closed_form_vs_quadrature(cap):
    opts = b.Options(cap=cap)
    p = b.make_params(phi_bar_deg=35.0)
    c = np.cos(p.phi_bar)
    g = (lambda x: x) if cap == "signed" else abs
    f = lambda t: np.sin(t) ** 2 * g(c - np.cos(t))  # noqa: E731
    J = quad(f, 0.0, np.pi, points=[float(p.phi_bar)], epsabs=1e-13, epsrel=1e-13)[0]
    np.testing.assert_allclose(b.cap_moment(p, 0.05, opts=opts), 2 * 0.05 * 6.35**2 * 6.35 * J, rtol=1e-12)
    # the closed forms of the code before the refactor (float-leaf blend at 0 and 1), to the bit
    np.testing.assert_allclose(b.cap_integral(p, opts=opts), OLD_J[cap == "signed"], rtol=1e-15)
    if cap == "signed":
        np.testing.assert_allclose(b.cap_moment(p, 0.05, opts=opts), np.pi * 0.05 * 6.35**3 * c, rtol=1e-13)
    else:  # the source's |.| is about 1 % larger than the signed moment
        ratio = float(b.cap_integral(p) / b.cap_integral(p, opts=SIGNED))
        assert 1.005 < ratio < 1.012


def test_options_are_static_and_checked():
    assert hash(b.Options()) == hash(b.Options(quad=b.Quadrature(), cap="absolute"))
    with pytest.raises(ValueError, match=r"opts\.cap"):
        b.solve(P0, 0.01, opts=b.Options(cap="mirror"))
    with pytest.raises(ValueError, match=r"opts\.kappa_margin.*range"):
        b.limit_pressure(P0, opts=b.Options(kappa_margin=0.0))
    with pytest.raises(TypeError, match="Options"):
        b.state(P0, 10.0, opts=b.Quadrature())


def test_kappa_zero_monotone_and_round_trip():
    st = b.solve_batch(P0, P_GRID)
    assert bool(jnp.all(st.converged))
    assert float(st.kappa[0]) == 0.0
    assert bool(jnp.all(jnp.diff(st.kappa) > 0))
    back = jax.vmap(b.pressure_of_curvature, in_axes=(None, 0))(P0, st.kappa)
    np.testing.assert_allclose(back, P_GRID, rtol=1e-10, atol=1e-15)
    # M_mat monotonic in kappa over the whole covered range, at the extreme angles
    dM = jax.vmap(jax.vmap(jax.grad(b.material_moment, argnums=1), in_axes=(None, 0)), in_axes=(0, None))
    ps = [sym(P0, jnp.deg2rad(a)) for a in (0.0, 5.0, 35.0, 90.0)]
    ps = jax.tree_util.tree_map(lambda *x: jnp.stack(x), *ps)
    k_cov = float(b.admissible_curvature(P0))
    assert bool(jnp.all(dM(ps, jnp.linspace(0.0, k_cov, 41)) > 0))
    # the batched solve agrees with the scalar one
    np.testing.assert_allclose(solve_j(P0, P_GRID[7]).kappa, st.kappa[7], rtol=1e-13)


def test_old_numbers_unchanged():
    """States of the code before the refactor, absolute and signed cap (now ``Options.cap``)."""
    np.testing.assert_allclose(b.curvature(P0, [10.0, 30.0, 60.0]).kappa_rad_per_mm, OLD_KAPPA, rtol=1e-12)
    k_signed = [float(solve_j(P0, P, opts=SIGNED).kappa) for P in (0.01, 0.05)]
    np.testing.assert_allclose(k_signed, OLD_SIGNED_KAPPA, rtol=1e-12)
    np.testing.assert_allclose(b.pressure_for_bend_kpa(P0, 90.0, 22.0), OLD_P_FOR_90_DEG_22_MM, rtol=1e-12)


def _int_d2(A, a, bb, half):
    """Hand oracle: int d^2 rho drho dphi over rho in [a, bb], half = 'lim' (|phi| < pi/2), 'ext' or 'all'."""
    t = {"lim": -1.0, "ext": 1.0}
    if half == "all":
        return A**2 * np.pi * (bb**2 - a**2) + np.pi * (bb**4 - a**4) / 4
    return (A**2 * np.pi * (bb**2 - a**2) / 2 + t[half] * 4 * A * (bb**3 - a**3) / 3
            + np.pi * (bb**4 - a**4) / 8)


@pytest.mark.parametrize("mus", [(78.0, 78.0), (240.0, 85.0)])
def test_small_kappa_slope_matches_closed_form(mus):
    """dM/dkappa(0) = sum of 4 mu int d^2 dA (elastomer) + (4 c1 mu + sum_k c2 E sin^4 a_k) int d^2 layer."""
    p = b.make_params(alpha_deg=(20.0, -20.0), mu_limited_kpa=mus[0], mu_extensible_kpa=mus[1])
    slope = jax.grad(b.material_moment, argnums=1)(p, 0.0)
    Ri, Ro, t = 6.35, 8.35, 8.89e-4
    A = Ri * np.cos(np.deg2rad(35.0))
    c1, c2 = (float(c) for c in b.fibre_fractions(p))
    fib = 2 * c2 * float(p.E) * np.sin(np.deg2rad(20.0)) ** 4
    ml, me = mus[0] / 1000, mus[1] / 1000
    oracle = (4 * ml * _int_d2(A, Ri, Ro, "lim") + 4 * me * _int_d2(A, Ri, Ro, "ext")
              + (4 * c1 * ml + fib) * _int_d2(A, Ro, Ro + t, "lim")
              + (4 * c1 * me + fib) * _int_d2(A, Ro, Ro + t, "ext"))
    np.testing.assert_allclose(slope, oracle, rtol=1e-12)
    if mus[0] == mus[1]:
        both = _int_d2(A, Ri, Ro, "lim") + _int_d2(A, Ri, Ro, "ext")
        np.testing.assert_allclose(both, _int_d2(A, Ri, Ro, "all"))


def test_kappa_decreases_with_fibre_angle():
    a = jnp.deg2rad(jnp.linspace(0.0, 90.0, 19))
    st = jax.vmap(lambda x: solve_j(sym(P0, x), 0.05))(a)
    assert bool(jnp.all(st.ok))
    assert bool(jnp.all(jnp.diff(st.kappa) < 0))
    # signed cap moment is ~0.8 % smaller than the source's |.| one: kappa smaller
    k_signed = solve_j(P0, 0.05, opts=SIGNED).kappa
    assert 0.985 < float(k_signed / solve_j(P0, 0.05).kappa) < 0.997


def _kappa(theta):
    a, mu, P, phib = theta
    p = sym(P0, a)._replace(mu_limited=mu, mu_extensible=mu, phi_bar=phib)
    return solve_j(p, P).kappa


def test_implicit_derivatives_match_central_fd_and_old_code():
    theta = jnp.array([np.deg2rad(15.0), 0.078, 0.05, np.deg2rad(35.0)])
    g_rev = jax.grad(_kappa)(theta)
    np.testing.assert_allclose(g_rev, OLD_GRAD, rtol=1e-12)
    for i in range(4):
        h = 1e-5 * float(abs(theta[i]))
        e = jnp.zeros(4).at[i].set(h)
        fd = (_kappa(theta + e) - _kappa(theta - e)) / (2 * h)
        np.testing.assert_allclose(g_rev[i], fd, rtol=1e-6)
    # dkappa/dP = 1 / P'(kappa) from the explicit inverse model
    p = sym(P0, theta[0])
    k = solve_j(p, 0.05).kappa
    np.testing.assert_allclose(g_rev[2], 1.0 / jax.grad(b.pressure_of_curvature, argnums=1)(p, k), rtol=1e-10)


def test_line_lengths_and_eager_api():
    c = b.curvature(P0, [0.0, 50.0])
    np.testing.assert_allclose(c.kappa_deg_per_mm, np.rad2deg(c.kappa_rad_per_mm), rtol=1e-14)
    k, l0 = c.kappa_rad_per_mm[1], 22.0
    lam_top = 1 + k * b.lever_arm(P0, 6.35, np.pi)
    lam_bot = 1 + k * b.lever_arm(P0, 6.35, 0.0)
    np.testing.assert_allclose(b.top_line_length(P0, k, l0), lam_top * l0, rtol=1e-14)
    np.testing.assert_allclose(b.bottom_line_length(P0, k, l0), lam_bot * l0, rtol=1e-14)
    seg = b.bend_segment(P0, 50.0, l0)
    np.testing.assert_allclose(seg.angle_deg, b.bend_angle_deg(P0, 50.0, l0), rtol=1e-14)
    np.testing.assert_allclose(seg.top_mm - seg.bottom_mm, 2 * 6.35 * np.deg2rad(seg.angle_deg), rtol=1e-13)
    np.testing.assert_allclose(b.pressure_for_bend_kpa(P0, seg.angle_deg, l0), 50.0, rtol=1e-10)
    r = b.state(P0, 50.0)
    assert isinstance(r, b.Result) and all(hasattr(r, f) for f in STATUS_FIELDS)
    assert r.ok and r.stable and r.admissible and r.converged and r.limit_kpa is None
    np.testing.assert_allclose(r.kappa_rad_per_mm, c.kappa_rad_per_mm[1], rtol=1e-13)
    np.testing.assert_allclose(r.max_kappa_deg_per_mm, K0_DEG * (1 - 1e-3), rtol=1e-12)
    np.testing.assert_allclose(r.min_stretch, 1 - r.kappa_deg_per_mm / K0_DEG, rtol=1e-12)


def test_min_stretch_identity_and_kappa0():
    """1 + kappa_0 d_min = 0 exactly, d_min over the whole section is at phi = 0, rho = Ro + t_f."""
    for kw in ({}, dict(phi_bar_deg=10.0), dict(Ri=3.0, Ro=5.5, fibre_layer=0.1)):
        p = b.make_params(**kw)
        k0 = b.max_curvature(p)
        np.testing.assert_allclose(b.min_stretch(p, k0), 0.0, atol=1e-15)
        rho = np.linspace(float(p.Ri), float(p.Ro + p.fibre_layer), 201)
        phi = np.linspace(-np.pi, np.pi, 721)
        d = np.asarray(b.lever_arm(p, rho[:, None], phi[None, :]))
        for k in (0.3 * k0, 0.999 * k0, -0.4 * k0):  # brute force over the section, both bend directions
            np.testing.assert_allclose(b.min_stretch(p, k), np.min(1 + float(k) * d), rtol=1e-12)
    np.testing.assert_allclose(np.rad2deg(b.max_curvature(P0)), K0_DEG, rtol=1e-13)
    np.testing.assert_allclose(b.admissible_curvature(P0), b.max_curvature(P0) * (1 - 1e-3), rtol=1e-15)


def test_ordinary_states_are_ok_admissible_stable():
    a = jnp.deg2rad(jnp.array([0.0, 5.0, 45.0, 90.0]))
    st = jax.vmap(lambda x: solve_many(sym(P0, x), P_GRID))(a)
    for f in ("ok", "admissible", "stable", "converged"):
        assert bool(jnp.all(getattr(st, f))), f
    np.testing.assert_allclose(st.min_stretch, 1.0 - st.kappa / b.max_curvature(P0), rtol=1e-14)
    assert bool(jnp.all(st.min_stretch > 0.3))
    # stable means dP/dkappa > 0 at the state
    dP = jax.vmap(lambda x, k: jax.grad(b.pressure_of_curvature, argnums=1)(sym(P0, x), k[5]))(a, st.kappa)
    assert bool(jnp.all(dP > 0))


def test_limit_search_covers_the_admissible_range_and_finds_no_maximum():
    lp = limit_j(P0)
    assert not bool(lp.found)
    k_cov = b.admissible_curvature(P0)
    np.testing.assert_allclose(lp.control, k_cov, rtol=1e-14)
    np.testing.assert_allclose(lp.load, b.pressure_of_curvature(P0, k_cov), rtol=1e-12)
    np.testing.assert_allclose(lp.y, [k_cov], rtol=1e-14)
    assert 10.0 < float(lp.load) < 15.0  # MPa: P(kappa) rises steeply towards kappa_0


def test_high_pressure_solve_finds_the_admissible_root_not_a_spurious_one():
    """Issue 11: the old start P / P'(0) = 1.9 kappa_0 at 800 kPa led Newton to a root past kappa_0
    (19.08 deg/mm, strain-limited side compressed through zero stretch), reported as converged."""
    P = 0.8
    conv, k_old = old_newton(P0, P)
    k_old = float(k_old)
    assert bool(conv) and np.rad2deg(k_old) > K0_DEG and float(b.min_stretch(P0, k_old)) < 0
    assert np.isnan(b.pressure_of_curvature(P0, k_old))  # the inverse model rejects that curvature
    st = solve_j(P0, P)
    assert bool(st.ok) and bool(st.admissible) and 0.0 < float(st.min_stretch) < 0.06
    np.testing.assert_allclose(b.pressure_of_curvature(P0, st.kappa), P, rtol=1e-12)
    # a finer quadrature resolves the compressed corner: the same state within 0.2 %
    fine = solve_j(P0, P, opts=b.Options(quad=b.Quadrature(24, 4, 48)))
    np.testing.assert_allclose(np.rad2deg(fine.kappa), 17.27065015, rtol=1e-8)
    np.testing.assert_allclose(st.kappa, fine.kappa, rtol=2e-3)
    r = b.state(P0, 800.0)
    assert r.ok and r.kappa_deg_per_mm < r.max_kappa_deg_per_mm


def test_concave_start_cannot_jump_past_kappa0():
    """phi_bar = 10 deg: P(kappa) is concave over most of the range, so the old Newton step from
    P / P'(0) (inside the covered range) jumped past kappa_0 and converged there. The unknown
    u = -log(1 - kappa / kappa_0) keeps every iterate below kappa_0."""
    p = b.make_params(alpha_deg=(0.0, 0.0), phi_bar_deg=10.0)
    P = 0.49
    conv, k_old = old_newton(p, P)
    assert bool(conv) and float(b.min_stretch(p, k_old)) < 0
    k = b.model.curvature_of_unknown(p, jnp.linspace(-30.0, 30.0, 61))
    assert bool(jnp.all(b.min_stretch(p, k) > 0)) and bool(jnp.all(jnp.diff(k) > 0))
    np.testing.assert_allclose(b.model.unknown_of_curvature(p, k[20:41]), np.linspace(-10.0, 10.0, 21),
                               rtol=1e-10, atol=1e-13)
    st = solve_j(p, P)
    assert bool(st.ok) and float(st.min_stretch) > 0
    np.testing.assert_allclose(b.pressure_of_curvature(p, st.kappa), P, rtol=1e-12)
    g = jax.grad(lambda x: solve_j(p, x).kappa)(P)
    np.testing.assert_allclose(g, 1.0 / jax.grad(b.pressure_of_curvature, argnums=1)(p, st.kappa), rtol=1e-10)


def test_pressures_above_the_covered_range_are_flagged_and_raise():
    lp = limit_j(P0)
    P_hi = jnp.array([1000.0, float(lp.load) * 1.01])  # 1e6 kPa and just above the covered range
    st = solve_many(P0, P_hi)
    assert not bool(jnp.any(st.admissible)) and not bool(jnp.any(st.ok))
    sts, lp_r = ramp_j(P0, jnp.concatenate([P_GRID, P_hi]))
    assert bool(jnp.all(sts.ok[:-2]))
    assert not bool(jnp.any(sts.ok[-2:])) and not bool(jnp.any(sts.admissible[-2:]))
    np.testing.assert_allclose(lp_r.load, lp.load, rtol=1e-14)
    for P_kpa in (1e6, 800.0 * 20):
        with pytest.raises(InadmissibleError, match="covered range"):
            b.state(P0, P_kpa)
    with pytest.raises(InadmissibleError, match=r"P = 1e\+06 kPa"):
        b.curvature(P0, [10.0, 1e6])
    with pytest.raises(InadmissibleError):
        b.bend_angle_deg(P0, 1e6, 10.0)


def test_ramp_equals_solve_at_every_point():
    for p in (P0, sym(P0, jnp.deg2rad(60.0)), b.make_params(alpha_deg=(0.0, 0.0), phi_bar_deg=10.0)):
        load = float(limit_j(p).load)
        ps = jnp.concatenate([jnp.linspace(0.0, 0.1, 6), jnp.array([0.3, 0.8, 0.3 * load, 0.99 * load])])
        sts, lp = ramp_j(p, ps)
        one = solve_many(p, ps)
        assert bool(jnp.all(sts.ok)) and not bool(lp.found)
        np.testing.assert_allclose(sts.kappa, one.kappa, rtol=1e-12, atol=1e-300)
        for f in ("ok", "stable", "admissible"):
            np.testing.assert_array_equal(getattr(sts, f), getattr(one, f))
    sts, lp = ramp_j(P0, ps[:8], opts=b.Options(check_limit=False))
    assert bool(jnp.all(sts.ok)) and not bool(lp.found) and bool(jnp.isnan(lp.load))


def test_states_past_a_given_limit_point_are_not_ok():
    """The limit flag: with a (synthetic) maximum at kappa*, states beyond kappa* are not ok."""
    k_star = solve_j(P0, 0.05).kappa
    lp = LimitPoint(jnp.asarray(True), k_star, jnp.asarray(0.05), jnp.atleast_1d(k_star))
    st = jax.jit(jax.vmap(lambda P: b.solve(P0, P, limit=lp)))(jnp.array([0.04, 0.06]))
    np.testing.assert_array_equal(st.ok, [True, False])
    assert bool(jnp.all(st.admissible)) and bool(jnp.all(st.stable))


def test_pressure_for_a_bend_beyond_kappa0_raises():
    L = 10.0
    k_cov_deg = K0_DEG * (1 - 1e-3)
    assert np.isfinite(b.pressure_for_bend_kpa(P0, 0.99 * k_cov_deg * L, L))
    with pytest.raises(InadmissibleError, match=r"10 mm segment by 185 deg.*largest admissible bend of that "
                                                r"length is 181\.8 deg"):
        b.pressure_for_bend_kpa(P0, [90.0, 185.0], L)
    with pytest.raises(InadmissibleError):
        b.pressure_for_bend_kpa(P0, 90.0, 4.0)  # 22.5 deg/mm > kappa_0
    # the jittable helpers flag a curvature without a state with NaN
    for k in (float(b.max_curvature(P0)), 1.2 * float(b.max_curvature(P0))):
        assert np.isnan(b.pressure_of_curvature(P0, k))
        assert np.isnan(b.top_line_length(P0, k, L)) and np.isnan(b.bottom_line_length(P0, k, L))


def test_hand_built_params_are_validated():
    bad = P0._replace(mu_limited=jnp.asarray(-0.078))
    with pytest.raises(ValueError, match=r"params\.mu_limited = -0\.078 MPa.*range"):
        b.curvature(bad, 10.0)
    with pytest.raises(ValueError, match=r"params\.mu_limited"):
        b.state(bad, 10.0)
    with pytest.raises(ValueError, match=r"params\.Ro .*params\.Ri"):
        b.validate_params(P0._replace(Ro=jnp.asarray(6.0)))
    with pytest.raises(ValueError, match=r"params\.phi_bar"):
        b.pressure_for_bend_kpa(P0._replace(phi_bar=jnp.asarray(2.0)), 10.0, 10.0)
    assert b.validate_params(P0) is P0


def test_outputs_and_sweepable():
    assert set(b.SWEEPABLE) == {"alpha", "Ri", "Ro", "mu", "phi_bar", "E"}
    values = {"alpha": 30.0, "Ri": 5.0, "Ro": 9.0, "mu": 66.0, "phi_bar": 40.0, "E": 900.0}
    for name, value in values.items():
        sw = b.SWEEPABLE[name]
        assert sw.lo <= value <= sw.hi
        np.testing.assert_allclose(sw.get(sw.set(P0, value)), value, rtol=1e-14)
    p = b.SWEEPABLE["alpha"].set(P0, 30.0)
    np.testing.assert_allclose(p.alpha, np.deg2rad([30.0, -30.0]), rtol=1e-15)  # keeps the +- pattern
    st = jax.jit(lambda v: b.solve(b.SWEEPABLE["mu"].set(P0, v), 0.05))(78.0)  # traceable setter
    np.testing.assert_allclose(st.kappa, solve_j(P0, 0.05).kappa, rtol=1e-13)
    np.testing.assert_allclose(b.OUTPUTS["kappa"].fn(st), np.rad2deg(st.kappa), rtol=1e-15)
    np.testing.assert_allclose(b.OUTPUTS["min_stretch"].fn(st), b.min_stretch(P0, st.kappa), rtol=1e-15)


@pytest.mark.parametrize("kwargs, name", [
    (dict(Ri=8.5, Ro=8.35), "Ro"), (dict(Ro=6.0), "Ro"), (dict(phi_bar_deg=0.0), "phi_bar_deg"),
    (dict(phi_bar_deg=90.0), "phi_bar_deg"), (dict(mu_kpa=0.0), "mu_kpa"), (dict(mu_kpa=-5.0), "mu_kpa"),
    (dict(mu_limited_kpa=-1.0), "mu_limited_kpa"), (dict(E_mpa=0.0), "E_mpa"),
    (dict(alpha_deg=(95.0, -95.0)), "alpha_deg"), (dict(alpha_deg=(5.0, float("nan"))), "alpha_deg"),
    (dict(Ri=float("nan")), "Ri"),
])
def test_bad_parameters_raise_naming_argument_and_range(kwargs, name):
    with pytest.raises(ValueError, match=name) as e:
        b.make_params(**kwargs)
    assert "range" in str(e.value)


@pytest.mark.parametrize("P", [-1.0, float("nan"), [10.0, -0.5]])
def test_bad_pressure_raises(P):
    with pytest.raises(ValueError, match=r"pressure_kpa.*range.*\[0, inf\)"):
        b.curvature(P0, P)


def test_moment_and_slope_kernel_equals_the_stress_quadrature():
    """M = dPi/dkappa (the energy form of the map kernel) equals the stress quadrature and its
    forward-mode slope to rounding, at both fibre families and signs of kappa."""
    for a in (0.0, 0.3, 1.2, 0.5 * np.pi):
        sec = b.model.section(sym(P0, jnp.asarray(a)))
        for k in (-0.02, 0.0, 0.01, 0.1, 0.3):
            p, dp = b.model.pressure_and_slope(sec, k)
            p0, dp0 = jax.jvp(lambda x, s=sec: b.model.section_pressure(s, x), (jnp.asarray(k),),
                              (jnp.ones(()),))
            np.testing.assert_allclose(p, p0, rtol=1e-13, atol=1e-16)
            np.testing.assert_allclose(dp, dp0, rtol=1e-13)


def test_map_ramp_equals_independent_solves_on_an_angle_grid():
    """The map path (bending.ramp: Chebyshev start, one checked evaluation per state) gives the states
    of independent solves to 1e-10 with identical flags, every state from its start (no fallback)."""
    a = jnp.deg2rad(jnp.array([0.0, 5.0, 20.0, 45.0, 90.0]))
    ps = jnp.linspace(0.0, 0.08, 81)
    sts, lp = jax.jit(jax.vmap(lambda x: b.ramp(sym(P0, x), ps)))(a)
    one = jax.vmap(lambda x: solve_many(sym(P0, x), ps))(a)
    assert bool(jnp.all(sts.ok)) and not bool(jnp.any(lp.found))
    assert int(jnp.max(sts.iterations)) == 1
    np.testing.assert_allclose(sts.kappa[:, 1:], one.kappa[:, 1:], rtol=1e-10)
    np.testing.assert_allclose(sts.kappa[:, 0], 0.0, atol=1e-14)
    for f in ("ok", "converged", "stable", "admissible"):
        np.testing.assert_array_equal(getattr(sts, f), getattr(one, f))


def test_map_ramp_gradients_match_central_differences():
    """Implicit derivatives of a map state (through softjax.core.solver.attach) w.r.t. the fibre angle,
    the pressure and the modulus, against central differences in float64."""
    ps = jnp.linspace(0.01, 0.06, 6)

    def k(x, P, mu):
        prm = sym(P0, x)._replace(mu_limited=mu, mu_extensible=mu)
        return b.ramp(prm, ps * P)[0].kappa[-1]

    f = jax.jit(k)
    x0, s0, m0 = 0.3, 1.0, float(P0.mu_limited)
    g = jax.jit(jax.grad(k, argnums=(0, 1, 2)))(x0, s0, m0)
    for i, h in enumerate((1e-5, 1e-5, 1e-7)):
        e = np.eye(3)[i] * h
        fd = (f(x0 + e[0], s0 + e[1], m0 + e[2]) - f(x0 - e[0], s0 - e[1], m0 - e[2])) / (2 * h)
        np.testing.assert_allclose(g[i], fd, rtol=1e-6)
