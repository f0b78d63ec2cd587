"""Fibre-reinforced tube (docs/physics.md section 2): identities, symmetries, energy form, magic angle,
implicit derivatives, blocked states, batching, admissibility, the touch state, the model contract
(Options, status fields, OUTPUTS, SWEEPABLE), input validation."""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax import tube
from softjax.core.contract import STATUS_FIELDS, Model
from softjax.core.solver import solve_unrolled
from softjax.tube.model import (
    admissible,
    energy_gradient,
    is_stable,
    physical,
    potential_energy,
    residual_function,
    scaled,
    solved_equations,
    unknowns,
    wall_integrals,
)

KPA = 1e-3  # MPa
P2 = tube.make_params((40.0, -25.0))  # asymmetric two-family tube: twists, used for most checks
SYM = tube.make_params((40.0, -40.0))
ONE = tube.make_params((30.0,))
# the single family as two coincident half-density families (same physics, see test below): lets
# the batched checks share one compiled (n_fam = 2) program
ONE2 = ONE._replace(alpha=jnp.concatenate([ONE.alpha, ONE.alpha]), density=ONE.density / 2)

SOLVE = jax.jit(tube.solve, static_argnames=("opts",))
N_BATCH = 8
_BATCH = {m: jax.jit(jax.vmap(lambda p, P, c, m=m: tube.solve(p, P, opts=tube.Options(mode=m), constraint=c)))
          for m in tube.MODES}
_REF = jax.jit(jax.vmap(lambda p, P: tube.solve(p, P, opts=tube.Options(quad=(40, 8)))))


def _stack(params):
    return jax.tree_util.tree_map(lambda *x: jnp.stack([jnp.asarray(v, float) for v in x]), *params)


def many(mode, params, pressures, constraints=None, fn=None):
    """Batched solves of (params[i], pressures[i]) padded to N_BATCH (one compile per mode)."""
    n = len(params)
    pad = N_BATCH - n
    params = list(params) + [params[-1]] * pad
    pressures = jnp.asarray(list(pressures) + [pressures[-1]] * pad, float)
    cs = jnp.asarray(list(constraints if constraints is not None else [1.0 * (mode != "blocked_twist")] * n)
                     + [0.0] * pad, float)
    out = (fn or _BATCH[mode])(_stack(params), pressures, *(() if fn else (cs,)))
    return jax.tree_util.tree_map(lambda x: x[:n], out)


def test_reference_state_at_zero_pressure():
    for s, p in ((SOLVE(P2, 0.0), P2), (SOLVE(ONE, 0.0), ONE)):
        assert bool(s.converged & s.stable & s.admissible & s.ok)
        assert abs(float(s.lambda_z) - 1.0) < 1e-14
        assert abs(float(s.ri) - p.Ri) < 1e-13
        assert abs(float(s.tau)) < 1e-14
    b = many("free", [SYM, ONE2, P2], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(b.lambda_z, 1.0, atol=1e-14)
    np.testing.assert_allclose(b.ri, 6.35, atol=1e-13)
    np.testing.assert_allclose(b.tau, 0.0, atol=1e-14)


def test_twist_signs():
    one = SOLVE(ONE, 20 * KPA)
    flipped = SOLVE(ONE._replace(alpha=-ONE.alpha), 20 * KPA)
    b = many("free", [SYM, P2, P2._replace(alpha=-P2.alpha)], [20 * KPA] * 3)
    assert bool(one.converged & flipped.converged) and bool(jnp.all(b.converged))
    assert float(one.tau) < -1e-3  # single family at +alpha: tau < 0
    np.testing.assert_allclose(flipped.tau, -one.tau, rtol=1e-12)
    np.testing.assert_allclose(flipped.lambda_z, one.lambda_z, rtol=1e-13)
    assert abs(float(b.tau[0])) < 1e-14  # +-alpha: no twist
    assert float(b.tau[1]) < 0 and abs(float(b.tau[1] + b.tau[2])) < 1e-13


def test_single_family_equals_two_coincident_half_density_families():
    a, b = SOLVE(ONE, 15 * KPA), many("free", [ONE2], [15 * KPA])
    for f in ("lambda_z", "ri", "tau"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f)[0], rtol=1e-11)


GRAD_PI = jax.jit(jax.grad(potential_energy, argnums=(0, 1, 2)))
WALL = jax.jit(wall_integrals)


def _grad_pi_scaled(p, lam, ri, tau, P):
    g = GRAD_PI(lam, ri, tau, P, p)
    mu, Ri = p.mu, p.Ri
    return np.array([g[0] / (mu * Ri**2), g[1] / (mu * Ri), g[2] / (mu * Ri**3)])


def test_energy_gradient_vanishes_at_free_state():
    P = 25 * KPA
    b = many("free", [P2, ONE2], [P, P])
    worst = 0.0
    for i, p in enumerate((P2, ONE2)):
        g = _grad_pi_scaled(p, b.lambda_z[i], b.ri[i], b.tau[i], P)
        worst = max(worst, np.max(np.abs(g)))
    print("max |grad Pi| / natural scale at solved free states:", worst)
    assert worst < 1e-8


def test_residuals_are_energy_gradient_combination():
    # exact at any state: dPi/dlam = R2 + pi ri^2 R1 + tau R3, dPi/dri = 2 pi lam ri R1, dPi/dtau = lam R3
    rng = np.random.default_rng(1)
    for _ in range(3):
        lam, ri, tau, P = 1 + 0.2 * rng.standard_normal(), 6.35 * (1 + 0.3 * rng.random()), \
            0.03 * rng.standard_normal(), 0.02 * rng.random()
        radial, R2, R3 = WALL(lam, ri, tau, P2)
        R1 = radial - P
        g = GRAD_PI(lam, ri, tau, P, P2)
        combo = [R2 + np.pi * ri**2 * R1 + tau * R3, 2 * np.pi * lam * ri * R1, lam * R3]
        scale = [P2.mu * P2.Ri**2, P2.mu * P2.Ri, P2.mu * P2.Ri**3]
        for gi, ci, si in zip(g, combo, scale):
            assert abs(float(gi - ci)) < 1e-11 * si
        assert max(abs(float(c)) / s for c, s in zip(combo, scale)) > 1e-3  # non-trivial state


def test_stability_hessian_is_energy_hessian():
    v = scaled(1.1, 7.3, -0.02, 0.02, P2)

    def pi_scaled(y):
        lam, ri, tau, P = physical(v.at[:3].set(y), P2)
        return potential_energy(lam, ri, tau, P, P2) / (P2.mu * P2.Ri**2)

    H_energy = jax.jit(jax.hessian(pi_scaled))(v[:3])
    H_resid = jax.jit(jax.jacfwd(lambda y: energy_gradient(v.at[:3].set(y), P2)))(v[:3])
    np.testing.assert_allclose(H_resid, H_energy, rtol=1e-9, atol=1e-11 * np.abs(H_energy).max())


@pytest.mark.parametrize("mode, constraint", [("free", None), ("blocked_extension", 1.02),
                                              ("blocked_twist", 0.004)])
def test_stability_from_the_solve_jacobian_is_the_energy_hessian(mode, constraint):
    # at an equilibrium the Hessian of Pi is M J with the solve's own Jacobian J (docs/physics.md §2.3):
    # the Hessian of the energy form (generic 3 x 3 F, jax.hessian) agrees, and so does the stability flag
    st = SOLVE(P2, 20 * KPA, opts=tube.Options(mode=mode), constraint=constraint)
    assert bool(st.converged)
    kin = list(unknowns(mode, "pressure"))
    v = scaled(st.lambda_z, st.ri, st.tau, 20 * KPA, P2)

    def pi_scaled(y):
        lam, ri, tau, P = physical(v.at[np.array(kin)].set(y), P2)
        return potential_energy(lam, ri, tau, P, P2) / (P2.mu * P2.Ri**2)

    H_energy = np.asarray(jax.jit(jax.hessian(pi_scaled))(v[np.array(kin)]))
    res = residual_function(mode, "pressure")
    J = jax.jacfwd(lambda y: res(y, (P2, v)))(v[np.array(kin)])
    lam, a, t = (float(x) for x in v[:3])
    M = np.array([[np.pi * a**2, 1.0, t], [2 * np.pi * lam * a, 0.0, 0.0], [0.0, 0.0, lam]])
    eqs = list(solved_equations(mode))
    H_mj = M[np.ix_(kin, eqs)] @ np.asarray(J)
    if mode == "blocked_twist":  # the unsolved torque equation enters the lambda_z row as t R3
        e2 = lambda y: residual_function("free", "pressure")(v.at[np.array(kin)].set(y)[:3], (P2, v))[2]
        H_mj[0] += t * np.asarray(jax.grad(e2)(v[np.array(kin)]))
    scale = np.abs(H_energy).max()
    np.testing.assert_allclose(H_mj, H_energy, rtol=1e-7, atol=1e-9 * scale)
    assert bool(is_stable(v, P2, mode)) == bool(np.all(np.linalg.eigvalsh(0.5 * (H_energy + H_energy.T)) > 0))
    assert bool(st.stable) == bool(is_stable(v, P2, mode))


def test_quadrature_default_matches_high_order_reference():
    ps, Ps = [P2, ONE2, SYM], [40 * KPA, 30 * KPA, 60 * KPA]
    a, b = many("free", ps, Ps), many("free", ps, Ps, fn=_REF)
    assert bool(jnp.all(a.converged & b.converged))
    worst = 0.0
    for f in ("lambda_z", "ri", "tau"):
        x, y = np.asarray(getattr(a, f)), np.asarray(getattr(b, f))
        worst = max(worst, np.max(np.abs(x - y) / np.maximum(np.abs(y), 1e-3)))
    print(f"quadrature {tube.QUAD} vs (40, 8): max relative difference", worst)
    assert worst < 1e-12


# ------------------------------------------------------- closed-form wall vs high-order Gauss ----

# (lam, ri mm, tau rad/mm): extension and contraction, ri > Ri and ri < Ri, twist of both signs and none
_STATES = np.array([(1.1, 7.3, -0.02), (0.8, 9.0, 0.05), (1.3, 6.0, 0.01), (0.9, 6.6, 0.0),
                    (1.02, 6.36, 1e-4), (1.0, 6.35, 0.0)])
_CASES = {"two families, Dragon Skin": P2, "one family": ONE,
          "+-55, Smooth-Sil": tube.make_params((55.0, -55.0), elastomer="Smooth-Sil 950"),
          "+-10, Smooth-Sil": tube.make_params((10.0, -10.0), elastomer="Smooth-Sil 950")}
_GAUSS_REF = (40, 8)


@functools.cache
def _wall(quad, jac):
    """jit(vmap) over states of (radial, R2, R3) (3,), or with ``jac`` of its Jacobian (3, 3) by
    jax.jacfwd in (lam, ri, tau)."""
    def f(lam, ri, tau, p):
        return jnp.stack(wall_integrals(lam, ri, tau, p, quad))

    if jac:
        g = jax.jacfwd(f, argnums=(0, 1, 2))
        return jax.jit(jax.vmap(lambda lam, ri, tau, p: jnp.stack(g(lam, ri, tau, p), -1), (0, 0, 0, None)))
    return jax.jit(jax.vmap(f, (0, 0, 0, None)))


def _natural(p):
    return np.array([p.mu, p.mu * p.Ri**2, p.mu * p.Ri**3])  # MPa, N, N mm


@pytest.mark.parametrize("name", list(_CASES))
def test_closed_form_wall_equals_high_order_gauss(name):
    # the default (matrix terms in closed form, fibre terms by 2 Gauss points on the fibre layer) is
    # the same integral as an all-Gauss (40, 8) rule, to rounding, in every component
    p = _CASES[name]
    x = [jnp.asarray(_STATES[:, i]) for i in range(3)]
    a = np.asarray(_wall(tube.QUAD, False)(*x, p))
    b = np.asarray(_wall(_GAUSS_REF, False)(*x, p))
    scale = _natural(p)
    # the last state is the undeformed one: no stress at all, both vanish to rounding
    rel = np.abs(a[:-1] - b[:-1]) / np.maximum(np.abs(b[:-1]), 1e-3 * scale)
    print(f"{name}: closed form vs {_GAUSS_REF}: max relative difference {rel.max():.1e}")
    assert rel.max() < 1e-12
    assert np.all(np.abs(b[:-1]).max(0) > 1e-3 * scale)  # non-trivial states
    assert np.all(np.abs(a[-1]) < 1e-13 * scale) and np.all(np.abs(b[-1]) < 1e-13 * scale)


@pytest.mark.parametrize("name", ["two families, Dragon Skin", "one family", "+-55, Smooth-Sil"])
def test_closed_form_wall_jacobian_equals_high_order_gauss(name):
    # forward-mode Jacobian d(radial, R2, R3)/d(lam, ri, tau) of the closed form = that of (40, 8)
    p = _CASES[name]
    x = [jnp.asarray(_STATES[:, i]) for i in range(3)]
    a = np.asarray(_wall(tube.QUAD, True)(*x, p))
    b = np.asarray(_wall(_GAUSS_REF, True)(*x, p))
    # per entry scale: natural unit of the integral over that of the variable (1, Ri, 1/Ri)
    scale = _natural(p)[None, :, None] / np.array([1.0, p.Ri, 1.0 / p.Ri])[None, None, :]
    rel = np.abs(a - b) / np.maximum(np.abs(b), 1e-3 * scale)
    print(f"{name}: Jacobian closed form vs {_GAUSS_REF}: max relative difference {rel.max():.1e}")
    assert rel.max() < 1e-11
    assert np.all(np.isfinite(a))


def test_closed_form_equals_gauss_for_a_thin_and_a_thick_fibre_layer():
    # the log1p forms keep the fibre layer's closed form accurate however thin it is (here 1e-7 mm
    # and 0.5 mm): (0, 8), closed-form matrix and 8 Gauss points for the fibres (2 do not resolve a
    # 0.5 mm layer's fibre terms), against the all-Gauss (40, 8)
    x = [jnp.asarray(_STATES[:4, i]) for i in range(3)]
    for t in (1e-7, 0.5):
        p = P2._replace(fibre_layer=t)
        a = np.asarray(_wall((0, 8), False)(*x, p))
        b = np.asarray(_wall(_GAUSS_REF, False)(*x, p))
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15 * _natural(p).max())


@functools.cache
def _lambda_and_slope():
    def g(a, mu):
        p = SYM._replace(alpha=jnp.stack([a, -a]), mu=mu)
        return tube.solve(p, 10 * KPA).lambda_z - 1.0

    return jax.jit(jax.value_and_grad(g))


@pytest.mark.parametrize("name", ["Dragon Skin 10", "Smooth-Sil 950"])
def test_magic_angle_crossing(name):
    vg = _lambda_and_slope()
    mu = tube.make_params(elastomer=name).mu
    a = jnp.deg2rad(35.0)
    for _ in range(8):  # scalar Newton on alpha, slope by implicit differentiation
        v, d = vg(a, mu)
        a = a - v / d
    v, d = vg(a, mu)
    assert abs(float(v)) < 1e-12
    h = 1e-6  # the reverse-mode (VJP) slope agrees with central differences
    fd = (vg(a + h, mu)[0] - vg(a - h, mu)[0]) / (2 * h)
    assert abs(float(d - fd)) < 1e-6 * abs(float(d))
    crossing = float(jnp.rad2deg(a))
    print(f"lambda_z = 1 crossing at 10 kPa, {name}: {crossing:.4f} deg")
    assert abs(crossing - 35.264) < 0.5
    lo, hi = vg(a - jnp.deg2rad(5.0), mu)[0], vg(a + jnp.deg2rad(5.0), mu)[0]
    assert float(lo) > 0.0 > float(hi)  # extends below the crossing, contracts above


def _params_of(th):
    """theta = (alpha_0 rad, mu MPa, P MPa, Ri mm) -> (params, P)."""
    return P2._replace(alpha=P2.alpha.at[0].set(th[0]), mu=th[1], Ri=th[3]), th[2]


def test_implicit_derivatives_vs_finite_differences_and_unrolled():
    th0 = jnp.array([P2.alpha[0], P2.mu, 20 * KPA, P2.Ri])

    def implicit(th):
        s = tube.solve(*_params_of(th))
        return jnp.stack([s.lambda_z, s.ri, s.tau])

    s0 = many("free", [P2], [th0[2]])
    y_star = jnp.array([s0.lambda_z[0], s0.ri[0] / P2.Ri, s0.tau[0] * P2.Ri])
    res = residual_function("free", "pressure")

    def unrolled(th):
        p, P = _params_of(th)
        y = solve_unrolled(res, y_star, (p, scaled(1.0, p.Ri, 0.0, P, p)), n_iter=6).y
        return jnp.stack([y[0], y[1] * p.Ri, y[2] / p.Ri])

    J = np.asarray(jax.jit(jax.jacfwd(implicit))(th0))
    Ju = np.asarray(jax.jit(jax.jacfwd(unrolled))(th0))
    hs = 1e-5 * np.abs(np.asarray(th0))
    ths = [th0 + sgn * jnp.zeros(4).at[i].set(hs[i]) for i in range(4) for sgn in (1, -1)]
    b = many("free", *zip(*[_params_of(t) for t in ths]))
    Y = np.stack([b.lambda_z, b.ri, b.tau])  # (3, 8)
    Jfd = (Y[:, 0::2] - Y[:, 1::2]) / (2 * hs)
    rel_fd = np.abs(J - Jfd) / (np.abs(J) + 1e-12 * np.abs(J).max())
    print("max relative |implicit - FD| =", rel_fd.max(), " |implicit - unrolled| / max|J| =",
          np.abs(J - Ju).max() / np.abs(J).max())
    assert rel_fd.max() < 1e-6
    np.testing.assert_allclose(J, Ju, rtol=1e-9, atol=1e-12 * np.abs(J).max())
    assert np.all(np.abs(J[2]) > 0)  # every parameter moves the twist


def test_blocked_extension_force_and_consistency():
    P = 20 * KPA
    p25 = tube.make_params((25.0, -25.0))
    free = many("free", [P2, SYM], [P, P])
    blk = many("blocked_extension", [P2, SYM, p25], [P] * 3, [free.lambda_z[0], 1.0, 1.0])
    assert bool(jnp.all(blk.converged))
    assert abs(float(blk.force[0])) < 1e-9 * P * P2.Ri**2  # blocked at the free stretch: no force
    np.testing.assert_allclose([blk.ri[0], blk.tau[0]], [free.ri[0], free.tau[0]], rtol=1e-9)
    assert float(jnp.max(jnp.abs(free.force))) == 0.0 and float(jnp.max(jnp.abs(free.torque))) == 0.0
    # blocked at lambda_z = 1: a contracting (+-40) tube pulls on the constraint, an extending one pushes
    assert float(free.lambda_z[1]) < 1.0 and float(blk.force[1]) > 0.0
    assert float(blk.force[2]) < 0.0
    assert abs(float(blk.lambda_z[1]) - 1.0) < 1e-15 and float(blk.torque[1]) == 0.0
    print(f"blocked-extension force at 20 kPa: +-40 deg {float(blk.force[1]):.4f} N, +-25 deg "
          f"{float(blk.force[2]):.4f} N")


def test_blocked_twist_torque_sign_and_consistency():
    P = 20 * KPA
    flip = ONE2._replace(alpha=-ONE2.alpha)
    free = many("free", [ONE2], [P])
    blk = many("blocked_twist", [ONE2, flip, ONE2, SYM], [P] * 4, [0.0, 0.0, free.tau[0], 0.0])
    assert bool(jnp.all(blk.converged)) and float(blk.tau[0]) == 0.0
    assert float(free.tau[0]) < 0.0 < float(blk.torque[0])  # torque opposes the free twist direction
    np.testing.assert_allclose(blk.torque[1], -blk.torque[0], rtol=1e-12)
    assert abs(float(blk.torque[2])) < 1e-9 * P * ONE.Ri**3  # blocked at the free twist: no torque
    np.testing.assert_allclose([blk.lambda_z[2], blk.ri[2]], [free.lambda_z[0], free.ri[0]], rtol=1e-9)
    assert abs(float(blk.torque[3])) < 1e-12 and float(blk.force[3]) == 0.0  # symmetric: no torque
    print(f"blocked-twist torque, single 30 deg family at 20 kPa: {float(blk.torque[0]):.4f} N mm")


def test_vmap_equals_single_solves():
    Ps = [5.0 * KPA, 15.0 * KPA, 30.0 * KPA]
    ps = [P2._replace(alpha=jnp.deg2rad(jnp.array(a))) for a in ([20.0, -20.0], [40.0, -25.0], [60.0, -60.0])]
    batched = many("free", ps, Ps)
    assert bool(jnp.all(batched.converged))
    for i in range(3):
        s = SOLVE(ps[i], Ps[i])
        for f in ("lambda_z", "ri", "ro", "tau"):
            np.testing.assert_allclose(getattr(batched, f)[i], getattr(s, f), rtol=1e-12, atol=1e-15)
        for f in ("converged", "stable", "admissible", "ok"):
            assert bool(getattr(batched, f)[i]) == bool(getattr(s, f)), f


def test_unknowns_table():
    assert unknowns("free") == (0, 1, 2) and unknowns("free", "radius") == (0, 3, 2)
    assert unknowns("blocked_extension", "radius") == (3, 2)
    assert unknowns("blocked_twist", "radius") == (0, 3)


@pytest.mark.parametrize("kwargs,pattern", [
    ({"Ri": -1.0}, r"Ri = -1 mm .*\(0, 1000\]"),
    ({"Ri": float("nan")}, r"Ri = nan mm .*\(0, 1000\]"),
    ({"wall": 0.0}, r"wall = 0 mm .*\(0, 1000\]"),
    ({"fibre_layer": float("inf")}, r"fibre_layer = inf mm .*\(0, 1000\]"),
    ({"mu_kpa": -5.0}, r"mu_kpa = -5 kPa .*\(0, inf\)"),
    ({"E_mpa": 0.0}, r"E_mpa = 0 MPa .*\(0, inf\)"),
    ({"alpha_deg": (95.0, -40.0)}, r"alpha_deg = .*95.* deg .*\[-90, 90\]"),
    ({"alpha_deg": (float("nan"),)}, r"alpha_deg = .*nan.* \[-90, 90\]"),
    ({"fibre_density": -1.0}, r"fibre_density = -1 .*\[0, 1000\]"),
    ({"fibre_density": 1e9}, r"fibre_density = 1e\+09 .*\[0, 1000\]"),
    ({"elastomer": "Dragon Skin 99"}, r"unknown material 'Dragon Skin 99'.*Dragon Skin 10"),
    ({"elastomer": "Kevlar fibre"}, r"neo-hookean"),
    ({"fibre": "Dragon Skin 10"}, r"linear fibre"),
    ({"Ri": [6.0, 7.0]}, r"Ri must be a single number \(mm\)"),
    ({"mu_kpa": "soft"}, r"mu_kpa"),
])
def test_bad_params_raise(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        tube.make_params(**kwargs)


def test_make_params_units():
    p = tube.make_params((30.0,), mu_kpa=100.0, E_mpa=1000.0, Ri=5.0)
    assert p.mu == pytest.approx(0.1) and p.E == 1000.0 and p.Ri == 5.0
    np.testing.assert_allclose(p.alpha, [np.pi / 6], rtol=1e-15)
    assert tube.make_params(elastomer="smooth-sil 950").mu == pytest.approx(0.68)


# ---------------------------------------------------------------- admissibility, touch, contract ----


def test_admissible_checks_every_stretch_and_the_searched_range():
    Ri = ONE.Ri
    ok = [(1.1, 7.0, -0.01), (0.8, 6.5, 0.0), (1.0, 3.99 * Ri, 0.0)]
    bad = [(-0.48, 11.16, -0.065),  # the root of the inverted 5-deg tube: lambda_z < 0, ro < ri
           (1.0, -6.35, 0.0),       # ri < 0
           (0.0, 6.35, 0.0),        # lambda_z = 0: F_rr infinite
           (1.0, 4.01 * Ri, 0.0),   # beyond the limit search's range ri <= 4 Ri
           (float("nan"), 6.35, 0.0), (1.0, 6.35, float("inf"))]
    adm = jax.jit(admissible, static_argnames=("quad",))
    for lam, ri, tau in ok:
        assert bool(adm(scaled(lam, ri, tau, 0.01, ONE), ONE)), (lam, ri, tau)
    for lam, ri, tau in bad:
        assert not bool(adm(scaled(lam, ri, tau, 0.01, ONE), ONE)), (lam, ri, tau)
    # the range is Options.ri_max_ratio: a wider search admits more
    assert bool(adm(scaled(1.0, 4.01 * Ri, 0.0, 0.01, ONE), ONE, ri_max_ratio=5.0))


def test_inverted_root_is_flagged():
    # 200 kPa is twice the limit pressure of a single 5 deg family (100.7 kPa): Newton from the
    # undeformed state converges to a root of the equations with lambda_z < 0 (the tube turned inside
    # out); it must not come back as an answer
    p5 = tube.make_params((5.0,))
    s = SOLVE(p5, 200 * KPA)
    print(f"5 deg at 200 kPa: lambda_z = {float(s.lambda_z):.4f}, ri = {float(s.ri):.3f} mm, "
          f"ro = {float(s.ro):.3f} mm, converged {bool(s.converged)}")
    assert bool(s.converged) and float(s.residual_norm) < 1e-10
    assert float(s.lambda_z) < 0.0 and float(s.ro) < float(s.ri)
    assert not bool(s.admissible) and not bool(s.ok)
    ordinary = SOLVE(p5, 20 * KPA)
    assert bool(ordinary.admissible & ordinary.ok) and float(ordinary.lambda_z) > 1.0


def test_ordinary_states_are_admissible_and_ok():
    b = many("free", [SYM, P2, ONE2], [20 * KPA, 20 * KPA, 15 * KPA])
    for f in STATUS_FIELDS:
        assert f in b._fields
    assert bool(jnp.all(b.converged & b.stable & b.admissible & b.ok))
    assert np.all(np.asarray(b.residual_norm) < 1e-10) and np.all(np.asarray(b.iterations) >= 1)
    blk = many("blocked_extension", [SYM, P2], [20 * KPA] * 2)
    assert bool(jnp.all(blk.admissible & blk.ok))


def test_touch_state_reaches_the_prescribed_outer_radius():
    p = tube.make_params((60.0, -60.0))  # expands radially
    T = jax.jit(tube.touch_state)
    t = T(p, 9.5)
    print(f"+-60 deg touches ro = 9.5 mm at {float(t.pressure) / KPA:.4f} kPa, "
          f"lambda_z {float(t.lambda_z):.5f}")
    assert bool(t.converged & t.stable & t.admissible & t.ok) and float(t.pressure) > 0
    assert abs(float(t.ro) - 9.5) < 1e-12
    # an independent pressure-controlled solve at the touch pressure lands on the same state
    s = SOLVE(p, t.pressure)
    np.testing.assert_allclose([s.lambda_z, s.ri, s.ro], [t.lambda_z, t.ri, 9.5], rtol=1e-10)
    # started from a free state at another pressure (as the pipe crawler does): the same root
    t2 = T(p, 9.5, y0=SOLVE(p, 20 * KPA), p0=20 * KPA)
    np.testing.assert_allclose([t2.lambda_z, t2.ri, t2.pressure], [t.lambda_z, t.ri, t.pressure], rtol=1e-10)
    # dP_touch / dro by implicit differentiation agrees with central differences; P rises with ro
    g = float(jax.jit(jax.grad(lambda ro: tube.touch_state(p, ro).pressure))(9.5))
    h = 1e-4
    fd = float(T(p, 9.5 + h).pressure - T(p, 9.5 - h).pressure) / (2 * h)
    assert g > 0 and abs(g - fd) < 1e-6 * abs(g)
    with pytest.raises(ValueError, match=r"opts.mode = 'blocked_twist' must be 'free'"):
        tube.touch_state(p, 9.5, opts=tube.Options(mode="blocked_twist"))


def test_model_contract_names():
    assert isinstance(tube, Model)
    assert tube.Params is tube.TubeParams and tube.State is tube.TubeState and tube.Result is tube.TubeResult
    assert tube.State._fields[-6:] == STATUS_FIELDS and tube.Result._fields[-6:] == STATUS_FIELDS
    names = {"ri_mm", "ro_mm", "tau_deg_per_mm", "force_n", "torque_n_mm", "limit_kpa", "pressure_kpa"}
    assert names <= set(tube.Result._fields)
    for name in tube.__all__:
        assert hasattr(tube, name), name
    o = tube.Options(mode="blocked_twist")
    assert hash(o) == hash(tube.Options(mode="blocked_twist")) and o != tube.Options()
    assert tube.Options() == tube.Options("free", (0, 2), tube.Options().solver, 4.0, 48, True)
    assert tube.QUAD == (0, 2)
    with pytest.raises(ValueError, match=r"opts.mode = 'bent' is not one of"):
        tube.solve(ONE, 0.01, opts=tube.Options(mode="bent"))


@pytest.mark.parametrize("quad", [(6,), (6, 2, 1), (-1, 2), (0, 0), (6.0, 2), (True, 2)])
def test_bad_quad_raises_naming_the_field(quad):
    msg = r"opts\.quad = .* is outside the allowed range: .*n_wall >= 0 .*n_fibre >= 1"
    with pytest.raises(ValueError, match=msg):
        tube.solve(ONE, 0.01, opts=tube.Options(quad=quad))


def test_outputs_in_user_units():
    assert {k: o.unit for k, o in tube.OUTPUTS.items()} == {
        "lambda_z": "", "tau": "deg/mm", "ri": "mm", "ro": "mm", "force": "N", "torque": "N mm"}
    s = many("blocked_twist", [ONE2], [20 * KPA], [0.0])
    f = {k: np.asarray(o.fn(s))[0] for k, o in tube.OUTPUTS.items()}
    np.testing.assert_allclose(f["tau"], 0.0, atol=0)
    assert f["torque"] == float(s.torque[0]) > 0 and f["ri"] == float(s.ri[0]) and f["ro"] == float(s.ro[0])
    free = many("free", [ONE2], [20 * KPA])
    np.testing.assert_allclose(tube.OUTPUTS["tau"].fn(free), np.rad2deg(np.asarray(free.tau)), rtol=1e-15)
    assert all(o.label and "[" not in o.label for o in tube.OUTPUTS.values())  # the unit is separate


def test_sweepable_parameters_set_and_get_in_user_units():
    sw = tube.SWEEPABLE
    assert {"alpha", "Ri", "wall", "mu", "E", "fibre_density"} <= set(sw)
    # alpha keeps the base's sign pattern: +-alpha for +-40, +alpha for one family (traced values)
    set_a = jax.jit(lambda p, v: sw["alpha"].set(p, v))
    np.testing.assert_allclose(set_a(SYM, 25.0).alpha, np.deg2rad([25.0, -25.0]), rtol=1e-15)
    np.testing.assert_allclose(set_a(ONE, 50.0).alpha, np.deg2rad([50.0]), rtol=1e-15)
    assert sw["alpha"].get(SYM) == pytest.approx(40.0, rel=1e-14)
    assert sw["alpha"].get(ONE) == pytest.approx(30.0, rel=1e-14)
    assert sw["mu"].set(ONE, 100.0).mu == pytest.approx(0.1, rel=1e-15)  # kPa in, MPa inside
    assert sw["mu"].get(ONE) == pytest.approx(ONE.mu * 1e3, rel=1e-15)
    for name, value in (("Ri", 5.0), ("wall", 1.5), ("E", 1000.0), ("fibre_density", 7.0)):
        assert sw[name].get(sw[name].set(ONE, value)) == pytest.approx(value, rel=1e-15)
    for name, s in sw.items():
        assert s.lo <= s.get(SYM) <= s.hi, name
    assert (sw["alpha"].unit, sw["mu"].unit, sw["E"].unit, sw["Ri"].unit) == ("deg", "kPa", "MPa", "mm")
    assert sw["Ri"].lo > 0 and sw["alpha"].lo == -90.0 and sw["alpha"].hi == 90.0


def test_validate_params_names_the_field():
    assert tube.validate_params(ONE) is ONE
    for field, value, pattern in (("wall", 0.0, r"params.wall = 0 .*\(0, inf\)"),
                                  ("mu", float("nan"), r"params.mu = nan"),
                                  ("density", -1.0, r"params.density = -1 .*\[0, inf\)"),
                                  ("alpha", jnp.array([2.0]), r"params.alpha = .*\[-1.5708, 1.5708\]"),
                                  ("alpha", jnp.zeros((1, 2)), r"params.alpha must be a 1-D array")):
        with pytest.raises(ValueError, match=pattern):
            tube.validate_params(ONE._replace(**{field: value}))
