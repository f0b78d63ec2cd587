"""A textile actuator that bends and twists (docs/physics.md section 4.7): knits laid with their wale at an
angle theta to the axis, the twisted torus segment (a tube about a circular helix), the shear it adds to F.

* theta = 0 reproduces the states of the untwisted model exactly (golden numbers recorded from the code
  before the twist, commit 99d51f9), with the twist exactly 0;
* mirroring both knits (theta -> -theta) flips the twist and keeps everything else;
* the energy, the hoop pressure and the volume agree with a brute-force 3-D deformation gradient of the
  twisted-torus position field (jax.jacfwd), at random states and at two places along the length;
* implicit derivatives w.r.t. theta, width, length and pressure against central differences (float64),
  and the first-order twist response at theta = 0 against its closed form;
* the source's 10 deg case (glove width, 28 mm segment, 0..240 kPa): small but nonzero twist of the
  predicted sign.
"""

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax import textile as tx
from softjax.core.quadrature import reference_rule
from softjax.materials import HGO, hgo
from softjax.materials.quantity import cauchy_deviatoric, energy_of_F

W_GLOVE, L_SEG = 11.019, 28.0  # designs/glove.toml, source requirement set: W = 11.019 mm, 28 mm segments
CASES = {"glove": dict(width=W_GLOVE, length=L_SEG), "w20": dict(width=20.0, length=110.0)}
P_GOLD = {"glove": [0.03, 0.12, 0.2], "w20": [0.03, 0.08, 0.12]}  # MPa, below P_crit

ramp_jit = jax.jit(tx.ramp, static_argnames="opts")
solve_jit = jax.jit(tx.solve, static_argnames="opts")


def _knits(theta_top, theta_bottom, **kw):
    return tx.make_params(**kw, top_wale_angle=theta_top, bottom_wale_angle=theta_bottom)


# Recorded with the code before the twist (softjax.textile at commit 99d51f9): tx.ramp states
# y = (c, a, b, k, lam_hat) at P_GOLD, the limit point, tx.volume_path and tx.solve_width.
GOLDEN = {
    ('glove', 'hoop'): dict(
        y=[
            [0.0016613969522377586, 1.0301818836569239, 1.0034877290971205, 0.995197253937259,
             0.3645242269741531],
            [0.015637125108321773, 1.1500295673893428, 1.0423392751192584, 0.9786241985713368,
             1.4356145239344607],
            [0.059394278993933194, 1.3398983640596371, 1.20461029427337, 0.970805074580865,
             2.343930442766611],
        ],
        limit=0.24709573496221393, control=4.229875377645953,
        limit_y=(
            [0.08963293474607402, 1.7135655834232317, 1.6617983100852207, 1.0739109823287494,
             2.830928906247649])),
    ('glove', 'energy'): dict(
        y=[
            [0.0013582213358759238, 1.025539890775642, 1.0027990232427675, 0.995924044415408,
             0.31137370020019894],
            [0.011575759353336238, 1.123924294139028, 1.0301872458638832, 0.9817844506556136,
             1.2454948008007958],
            [0.04037774760355993, 1.2672455410796033, 1.1264670144588194, 0.9697103798212972,
             2.0758246680013266],
        ],
        limit=0.27276370156523416, control=4.167149990162128,
        limit_y=(
            [0.09071082206044516, 1.7051217636862042, 1.6549594105744887, 1.0706273066322896,
             2.831048101222325])),
    ('w20', 'hoop'): dict(
        y=[
            [0.003639379936195265, 1.0556810622896862, 1.0082905820850232, 0.9912933622137922,
             0.6389761790360471],
            [0.022869558168113823, 1.189671410342541, 1.065172205448072, 0.9745064378319241,
             1.687551495105448],
            [0.07337524626758547, 1.393791742599157, 1.2738278815082567, 0.9761350065709526,
             2.4973390697270634],
        ],
        limit=0.13736824610392304, control=4.140085847071091,
        limit_y=(
            [0.09116501696325026, 1.7014597767877426, 1.6519263243355375, 1.069204699235002,
             2.831024572088328])),
    ('w20', 'energy'): dict(
        y=[
            [0.0031973288425752016, 1.0505342768433314, 1.0071800763673182, 0.9920685176462829,
             0.5858876284737058],
            [0.018969174925675906, 1.1691576550216813, 1.0526773210137035, 0.9765241379271884,
             1.5623670092632156],
            [0.059362384361357705, 1.3397788019122354, 1.2044661773242202, 0.9707977910063419,
             2.343550513894823],
        ],
        limit=0.14496200108871463, control=4.167149990162133,
        limit_y=(
            [0.09071082206044495, 1.7051217636862048, 1.6549594105744887, 1.07062730663229,
             2.831048101222326])),
}
GOLDEN_PATH = {  # volume_path at V/(pi Ri^2 L) = 1.5, 3.0 (the shape does not depend on W, L)
    'glove': [
        [0.025036206526658555, 1.2003802447935163, 1.0722921778455554, 0.9735607189891201,
         1.748791273015732],
        [0.09726064631640328, 1.5327852489002034, 1.4672657382081284, 1.0082346567749358,
         2.7479974569661594],
    ],
    'w20': [
        [0.025036206526658424, 1.2003802447935163, 1.0722921778455552, 0.9735607189891199,
         1.7487912730157322],
        [0.09726064631640324, 1.5327852489002034, 1.4672657382081287, 1.0082346567749358,
         2.7479974569661607],
    ],
}
GOLDEN_WIDTH = dict(  # solve_width at 240 kPa, 2 deg/mm, from 10.8 mm and the state y0 at 11.019 mm
    W=10.842056894891547,
    y=(
        [0.09560345672794526, 1.5144560932549795, 1.4425150613637712, 1.002689996222435, 2.7258610668610945]),
    y0=(
        [0.09821242468470409, 1.5473107353656474, 1.486383124759779, 1.0128474980528264, 2.7633881007083785]))


# ------------------------------------------------------------------------------------------------
# theta = 0: the untwisted model, exactly
# ------------------------------------------------------------------------------------------------


def _untwisted(y):
    """(c, a, b, k, lam_hat) of y = (c, a, b, k, t, lam_hat), the layout before the twist."""
    return np.delete(np.asarray(y), 4, axis=-1)


@pytest.mark.parametrize("definition", ["hoop", "energy"])
@pytest.mark.parametrize("case", ["glove", "w20"])
def test_wale_along_the_axis_reproduces_the_untwisted_states(case, definition):
    params = tx.make_params(**CASES[case])
    gold = GOLDEN[(case, definition)]
    states, lp = ramp_jit(params, jnp.array(P_GOLD[case]), opts=tx.Options(definition=definition))
    assert bool(jnp.all(states.ok)) and bool(lp.found)
    np.testing.assert_allclose(_untwisted(states.y), gold["y"], rtol=1e-10, atol=0)
    np.testing.assert_allclose(float(lp.load), gold["limit"], rtol=1e-10)
    np.testing.assert_allclose(float(lp.control), gold["control"], rtol=1e-10)
    np.testing.assert_allclose(_untwisted(lp.y), gold["limit_y"], rtol=1e-10)
    # the twist is exactly zero (not round-off): the shear decouples exactly on the axes
    for f in (states.t, states.tau, states.twist, states.twist_per_L, states.y[:, 4], lp.y[4:5]):
        assert np.all(np.asarray(f) == 0.0)


@pytest.mark.parametrize("case", ["glove", "w20"])
def test_wale_along_the_axis_reproduces_the_untwisted_path_and_width(case):
    params = tx.make_params(**CASES[case])
    path = jax.jit(tx.volume_path, static_argnames="opts")(params, jnp.array([1.5, 3.0]))
    np.testing.assert_allclose(_untwisted(path.y), GOLDEN_PATH[case], rtol=1e-10)
    assert np.all(np.asarray(path.t) == 0.0)
    if case == "glove":  # the glove's design equation, from an untwisted (5,) warm start as before
        g = GOLDEN_WIDTH
        ws = jax.jit(tx.solve_width, static_argnames="opts")(
            params._replace(W=jnp.asarray(10.8)), 0.24, math.radians(2.0), y0=jnp.array(g["y0"]) * (1 + 1e-3))
        assert bool(ws.state.ok)
        np.testing.assert_allclose(float(ws.W), g["W"], rtol=1e-10)
        np.testing.assert_allclose(_untwisted(ws.state.y), g["y"], rtol=1e-10)
        assert float(ws.state.t) == 0.0


def test_untwisted_warm_start_and_hand_made_layouts_still_work():
    # a (5,) y0 of the untwisted layout is read with t = 0; a (4,) shape is the untwisted torus
    params = _knits(10.0, 10.0, width=W_GLOVE, length=L_SEG)
    y6 = solve_jit(params, 0.1, opts=tx.Options()).y
    from_6 = solve_jit(params, 0.12, y0=y6, opts=tx.Options())
    from_5 = solve_jit(params, 0.12, y0=_untwisted(y6), opts=tx.Options())
    assert bool(from_6.ok) and bool(from_5.ok) and float(from_5.tau) > 0
    np.testing.assert_allclose(from_5.y, from_6.y, rtol=1e-9, atol=1e-13)
    q4 = jnp.array([0.05, 1.2, 1.1, 0.98])
    assert float(tx.energy(q4, params)) == float(tx.energy(jnp.append(q4, 0.0), params))
    np.testing.assert_array_equal(tx.unknowns(jnp.array([1.0, 2, 3, 4, 5])), [1.0, 2, 3, 4, 0, 5])
    # a TextileParams built by hand without wale angles has them at 0
    hand = tx.TextileParams(*tx.make_params()[:7])
    assert hand.top_wale == 0.0 and hand.bottom_wale == 0.0 and tx.validate_params(hand) is hand


# ------------------------------------------------------------------------------------------------
# Mirror symmetry
# ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("definition", ["hoop", "energy"])
@pytest.mark.parametrize("angles", [(10.0, 10.0), (17.0, -6.0), (0.0, 25.0)])
def test_mirrored_knits_flip_the_twist_and_keep_the_bend(angles, definition):
    opts = tx.Options(definition=definition)
    P = jnp.array(P_GOLD["glove"])
    plus, lp_plus = ramp_jit(_knits(*angles, **CASES["glove"]), P, opts=opts)
    minus, lp_minus = ramp_jit(_knits(-angles[0], -angles[1], **CASES["glove"]), P, opts=opts)
    assert bool(jnp.all(plus.ok)) and bool(jnp.all(minus.ok))
    assert np.all(np.abs(np.asarray(plus.tau)) > 1e-6)  # rad/mm: it does twist
    for f in ("t", "tau", "twist", "twist_per_L"):
        np.testing.assert_allclose(getattr(minus, f), -np.asarray(getattr(plus, f)), rtol=1e-12, err_msg=f)
    for f in ("c", "a", "b", "k", "psi", "psi_per_L", "ri_over_Ri", "volume", "p_hoop", "p_energy"):
        np.testing.assert_allclose(getattr(minus, f), getattr(plus, f), rtol=1e-12, err_msg=f)
    np.testing.assert_allclose(float(lp_minus.load), float(lp_plus.load), rtol=1e-12)


# ------------------------------------------------------------------------------------------------
# A second formulation: the 3-D deformation gradient of the twisted-torus position field
# ------------------------------------------------------------------------------------------------


def _helix_frame(s, kappa, tau):
    """Centre line C(s) and Frenet frame (T, N, B) of the circular helix of curvature kappa, torsion tau
    (arc length s, closed form; N points to the axis of the helix, i.e. towards the bend centre)."""
    w2 = kappa**2 + tau**2
    w, rh, h = jnp.sqrt(w2), kappa / w2, tau / w2
    C = jnp.array([rh * jnp.cos(w * s), rh * jnp.sin(w * s), h * w * s])
    T = jnp.array([-rh * w * jnp.sin(w * s), rh * w * jnp.cos(w * s), h * w])
    N = jnp.array([-jnp.cos(w * s), -jnp.sin(w * s), 0.0])
    return C, T, N, jnp.cross(T, N)


def _position(Theta, Z, q, Ri, top):
    """Current position of the mid-surface point (Theta, Z): the section angle of B.23 in the Frenet
    frame, at radius ri = a Ri, centre-line arc length s = b/(1 + a c) Z."""
    c, a, b, k, t = q
    theta = jnp.where(top, k * jnp.pi / 2 + (2 - k) * (Theta - jnp.pi / 2), k * Theta)
    C, _, N, B = _helix_frame(b / (1 + a * c) * Z, c / Ri, t / Ri)
    return C + a * Ri * (jnp.cos(theta) * N + jnp.sin(theta) * B)


def _point(Theta, Z, q, params, top, mat, alpha, wale):
    """(W MPa, (sigma_thth - sigma_rr) ln(ro/ri)) at one point from the Cartesian F = dx/dX: the surface
    part by jax.jacfwd of the position field, the thickness stretch by incompressibility (det F = 1),
    I1 and I4 and the Cauchy stress by softjax.materials from that F."""
    Ri = params.W / jnp.pi
    J = jax.jacfwd(lambda v: _position(v[0], v[1], q, Ri, top))(jnp.array([Theta, Z]))
    a_T, a_Z = J[:, 0] / Ri, J[:, 1]  # F E_Theta, F E_Z
    n = jnp.cross(a_T, a_Z)
    a_R = n / jnp.dot(n, n)  # F E_R = lam_r e_r, lam_r = 1/|a_T x a_Z|
    E_R = jnp.array([jnp.cos(Theta), jnp.sin(Theta), 0.0])
    E_T = jnp.array([-jnp.sin(Theta), jnp.cos(Theta), 0.0])
    E_Z = jnp.array([0.0, 0.0, 1.0])
    F = jnp.outer(a_R, E_R) + jnp.outer(a_T, E_T) + jnp.outer(a_Z, E_Z)
    S = (jnp.cos(alpha - wale) * E_T + jnp.sin(alpha - wale) * E_Z)[None]
    sig = cauchy_deviatoric(hgo, F, S, mat)
    e_t, e_r = a_T / jnp.linalg.norm(a_T), a_R / jnp.linalg.norm(a_R)
    log_t = jnp.log1p(jnp.linalg.norm(a_R) * params.T / (q[1] * Ri))
    return energy_of_F(hgo, F, S, mat), (e_t @ sig @ e_t - e_r @ sig @ e_r) * log_t


@functools.partial(jax.jit, static_argnums=3)
def _brute_force(q, params, Z, n):
    """(U N mm, P_hoop MPa) by n-point Gauss-Legendre per textile at the cross-section Z."""
    X, WQ = np.polynomial.legendre.leggauss(n)
    u = ph = 0.0
    for top, mat, alpha, wale, start in ((False, params.bottom, params.bottom_alpha, params.bottom_wale, 0.0),
                                         (True, params.top, params.top_alpha, params.top_wale, jnp.pi)):
        at = functools.partial(_point, Z=Z, q=q, params=params, top=top, mat=mat, alpha=alpha, wale=wale)
        W, h = jax.vmap(at)(start + jnp.pi / 2 * X)
        u, ph = u + jnp.pi / 2 * jnp.sum(WQ * W), ph + jnp.pi / 2 * jnp.sum(WQ * h)
    Ri, Ro = tx.radii(params)
    return params.L * (Ro**2 - Ri**2) / 2 * u, ph / (2 * jnp.pi)


@jax.jit
def _solid_volume(q, params):
    """Enclosed volume from the solid map (r, theta, s) -> C(s) + r (cos theta N + sin theta B): the
    Jacobian determinant by jax.jacfwd, Gauss in r (exact: a polynomial), the trapezoid rule in theta
    (exact for its trigonometric polynomial), times the centre-line length (the integrand is uniform in s)."""
    c, a, b, k, t = q
    Ri = params.W / jnp.pi
    ri, length = a * Ri, b * params.L / (1 + a * c)

    def x(v):
        C, _, N, B = _helix_frame(v[2], c / Ri, t / Ri)
        return C + v[0] * (jnp.cos(v[1]) * N + jnp.sin(v[1]) * B)

    R, WR = np.polynomial.legendre.leggauss(4)
    TH = np.linspace(0.0, 2 * np.pi, 32, endpoint=False)
    r_pts = jnp.ravel(jnp.broadcast_to((ri / 2 * (R + 1))[:, None], (4, 32)))
    t_pts = jnp.ravel(jnp.broadcast_to(jnp.asarray(TH)[None, :], (4, 32)))
    det = jax.vmap(lambda r, th: jnp.abs(jnp.linalg.det(jax.jacfwd(x)(jnp.array([r, th, 0.3])))))(
        r_pts, t_pts)
    w = jnp.ravel(jnp.broadcast_to((ri / 2 * WR)[:, None], (4, 32))) * (2 * np.pi / 32)
    return length * jnp.sum(w * det)


def _random_states(n, seed=11):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = jnp.array([rng.uniform(0.02, 0.25), rng.uniform(0.9, 1.6), rng.uniform(0.95, 1.5),
                       rng.uniform(0.9, 1.1), rng.uniform(-0.3, 0.3)])
        params = _knits(rng.uniform(-40.0, 40.0), rng.uniform(-40.0, 40.0), width=rng.uniform(8.0, 25.0),
                        length=rng.uniform(20.0, 120.0))
        yield q, params


@pytest.mark.parametrize("q, params", list(_random_states(4)))
def test_energy_and_hoop_pressure_agree_with_a_3d_deformation_gradient(q, params):
    U, P = tx.energy(q, params, 40), tx.hoop_pressure(q, params, 40)
    for Z in (0.0, 0.37 * float(params.L)):  # the strain field is uniform along the helix
        U_bf, P_bf = _brute_force(q, params, Z, 48)
        np.testing.assert_allclose(float(U_bf), float(U), rtol=1e-12)
        np.testing.assert_allclose(float(P_bf), float(P), rtol=1e-11)
    # and the shipped 16-point rule is converged
    np.testing.assert_allclose(float(tx.energy(q, params)), float(U), rtol=1e-11)
    # twist does not change the enclosed volume: V is the section times the centre-line length
    np.testing.assert_allclose(float(_solid_volume(q, params)), float(tx.volume(q, params)), rtol=1e-12)
    assert float(tx.volume(q.at[4].set(0.0), params)) == float(tx.volume(q, params))


def test_the_shear_is_the_twisted_frame_and_tube_sign_convention():
    # gamma = ri tau x centre-line stretch; a single stiff family at +alpha from the hoop twists tau < 0
    # under tension, as the tube (docs/physics.md conventions): the energy falls for gamma < 0
    q = jnp.array([0.1, 1.3, 1.2, 1.0, 0.2])
    np.testing.assert_allclose(float(tx.shear(q)), 1.3 * 0.2 * 1.2 / (1 + 0.13), rtol=1e-15)
    stiff = tx.make_params(top=HGO(0.01, 1.0, 0.5), bottom=HGO(0.01, 1.0, 0.5), top_stiff=30.0,
                           bottom_stiff=30.0)
    base = jnp.array([0.0, 1.2, 1.1, 1.0, 0.0])
    dU = jax.grad(lambda t: tx.energy(base.at[4].set(t), stiff))(0.0)
    assert float(dU) > 0  # so the free twist is negative
    m = tx.stiff_direction(jnp.array([0.0, math.pi / 2]), 0.0)
    np.testing.assert_array_equal(np.asarray(m), [[1.0, 0.0], [0.0, 1.0]])  # exact on the axes


# ------------------------------------------------------------------------------------------------
# Implicit derivatives
# ------------------------------------------------------------------------------------------------


def _outputs(s):
    return jnp.stack([s.psi, s.psi_per_L, s.tau, s.twist, s.ri_over_Ri, s.ok.astype(float)])


@functools.partial(jax.jit, static_argnames="opts")
def _fwd(params, P, y0, t_params, t_P, opts):
    return jax.jvp(lambda p, P_: _outputs(tx.solve(p, P_, y0=y0, opts=opts)), (params, P), (t_params, t_P))


def _zero(params):
    return jax.tree_util.tree_map(jnp.zeros_like, params)


def _ramped_y(params, P_mpa, opts):
    y = jnp.array(tx.REFERENCE)
    for P in np.linspace(0.03, P_mpa, 4):
        y = solve_jit(params, jnp.asarray(P, float), y0=y, opts=opts).y
    return y


INPUTS = {"top_wale": 1e-5, "bottom_wale": 1e-5, "W": 1e-4, "L": 1e-4}  # FD steps (rad, mm)


@pytest.mark.parametrize("definition", ["hoop", "energy"])
@pytest.mark.parametrize("theta", [0.0, 10.0])
def test_implicit_derivatives_match_central_differences(theta, definition):
    opts = tx.Options(definition=definition)
    params = jax.tree_util.tree_map(jnp.asarray, _knits(theta, theta, **CASES["glove"]))
    P = jnp.asarray(0.15, float)
    y0 = _ramped_y(params, 0.15, opts)
    yk = y0 * (1.0 + 1e-4)  # start the finite-difference solves off the root: Newton runs to full precision
    zero, z = _zero(params), jnp.asarray(0.0, float)
    base, _ = _fwd(params, P, y0, zero, z, opts)
    assert float(base[-1]) == 1.0
    # each output's size in the 10 deg case (the twist is 0 at theta = 0 but its derivatives are not)
    size = np.abs(np.asarray(_fwd(_knits(10.0, 10.0, **CASES["glove"]), P, y0, zero, z, opts)[0]))
    for name in ["P", *INPUTS] if theta else ["top_wale", "bottom_wale"]:
        if name == "P":
            _, d = _fwd(params, P, y0, zero, jnp.asarray(1.0, float), opts)
            h, x = 1e-6, float(P)
            fp = _fwd(params, P + h, yk, zero, z, opts)[0]
            fm = _fwd(params, P - h, yk, zero, z, opts)[0]
        else:
            x = float(getattr(params, name))
            _, d = _fwd(params, P, y0, zero._replace(**{name: jnp.asarray(1.0)}), z, opts)
            h = INPUTS[name] * max(abs(x), 1.0)
            fp = _fwd(params._replace(**{name: jnp.asarray(x + h)}), P, yk, zero, z, opts)[0]
            fm = _fwd(params._replace(**{name: jnp.asarray(x - h)}), P, yk, zero, z, opts)[0]
        assert float(fp[-1]) == 1.0 and float(fm[-1]) == 1.0
        fd = (fp - fm) / (2 * h)
        scale = max(abs(x), math.radians(10.0))  # the input's size
        err = np.abs(np.asarray(d - fd))[:-1] * scale
        assert np.all(err <= 2e-6 * size[:-1] + 1e-6 * np.abs(np.asarray(fd[:-1])) * scale), (name, d, fd)
        if theta == 0.0 and name.endswith("wale"):  # bend and expansion are even in theta, the twist odd
            np.testing.assert_allclose(np.asarray(d)[[0, 1, 4]], 0.0, atol=1e-12)
            # turning the top's course fibres twists tau > 0, the bottom's wale fibres tau < 0
            assert float(d[2]) * (1.0 if name == "top_wale" else -1.0) > 1e-5


def _fibre_tension(state, params):
    """(F_top, F_bottom) = int W_4 lam_theta dTheta over each textile (MPa rad) of an untwisted state, and
    the integrals int (2 C + 2 W_4 m_z^2) dTheta (MPa rad): the drive and the stiffness of the twist."""
    n = tx.N_QUAD
    lam = np.asarray(tx.section_stretches(state.y[:5], params))
    w = np.pi / 2 * np.asarray(reference_rule(n)[1])
    drive, stiff = [], []
    for half, mat, axial in ((slice(n, 2 * n), params.top, False), (slice(0, n), params.bottom, True)):
        lr, lt, lz = lam[half].T
        I4 = lz**2 if axial else lt**2  # wale along the axis: the top stiff along its course
        W4 = np.array([float(jax.grad(hgo, argnums=1)(i1, jnp.array([i4]), mat)[0])
                       for i1, i4 in zip(lr**2 + lt**2 + lz**2, I4)])
        drive.append(np.sum(w * W4 * lt))
        stiff.append(np.sum(w * (2 * float(mat.C) + 2 * W4 * axial)))
    return drive, sum(stiff)


@pytest.mark.parametrize("definition", ["hoop", "energy"])
def test_first_order_twist_response_has_its_closed_form(definition):
    # at theta = 0 the twist equation decouples (its cross-derivatives vanish on the axes), so
    # dt/dtheta = -u_t,theta / u_tt = 2 (F_top - F_bottom) / (g int (2 C + 2 W_4 m_z^2) dTheta),
    # g = d gamma/dt = a b/(1 + a c), F = int W_4 lam_theta dTheta: the top's course fibres, turned by
    # -theta, and the bottom's wale fibres, turned by -theta from the axis, pull the shear opposite ways
    opts = tx.Options(definition=definition)
    params = jax.tree_util.tree_map(jnp.asarray, tx.make_params(**CASES["glove"]))
    P = jnp.asarray(0.15, float)
    y0 = _ramped_y(params, 0.15, opts)
    s = solve_jit(params, P, y0=y0, opts=opts)
    (F_top, F_bot), stiff = _fibre_tension(s, params)
    g = float(s.a * s.b / (1 + s.a * s.c))
    dt_dtheta = 2 * (F_top - F_bot) / (g * stiff)
    Ri = W_GLOVE / math.pi
    zero = _zero(params)
    _, d = _fwd(params, P, y0, zero._replace(top_wale=jnp.asarray(1.0), bottom_wale=jnp.asarray(1.0)),
                jnp.asarray(0.0, float), opts)
    np.testing.assert_allclose(float(d[2]), dt_dtheta / Ri, rtol=1e-8)
    assert F_top > F_bot > 0 and float(d[2]) > 0  # the top textile wins: theta > 0 twists tau > 0


# ------------------------------------------------------------------------------------------------
# The source's 10 deg case
# ------------------------------------------------------------------------------------------------

P_RAMP = jnp.array([0.04, 0.08, 0.12, 0.16, 0.2, 0.24])  # MPa, up to the glove's 240 kPa limit


def test_ten_degree_knits_twist_little_with_the_predicted_sign():
    opts = tx.Options()  # "hoop", the source's
    axial, _ = ramp_jit(tx.make_params(**CASES["glove"]), P_RAMP, opts=opts)
    off, lp = ramp_jit(_knits(10.0, 10.0, **CASES["glove"]), P_RAMP, opts=opts)
    # (the twist the top drives also stretches the bottom's tilted wale fibres and stiffens the section:
    # the hoop pressure has no maximum on the traced path, whose largest pressure is above 240 kPa)
    assert bool(jnp.all(axial.ok)) and bool(jnp.all(off.ok)) and float(lp.load) > 0.24
    twist_deg = np.rad2deg(np.asarray(off.twist_per_L)) * L_SEG  # over a 28 mm segment
    bend_deg = np.rad2deg(np.asarray(off.psi_per_L)) * L_SEG
    # nonzero, of the sign the fibre tensions of the untwisted state predict (top course wins: tau > 0)
    for i in range(P_RAMP.shape[0]):
        s = jax.tree_util.tree_map(lambda f: f[i], axial)  # noqa: B023
        (F_top, F_bot), _ = _fibre_tension(s, tx.make_params(**CASES["glove"]))
        assert np.sign(twist_deg[i]) == np.sign(F_top - F_bot) == 1.0
    assert np.all(twist_deg > 0.5) and np.all(np.diff(twist_deg) > 0)
    # small: a shear of a few per cent, less twist than bend, the bend changed by under 10 % (it is even
    # in theta), and the twist nearly linear in theta (twice that at 5 deg, to 5 %)
    gamma = np.asarray(jax.vmap(tx.shear)(off.y[:, :5]))
    assert np.all(np.abs(gamma) < 0.08)
    assert np.all(twist_deg < 0.6 * bend_deg)
    np.testing.assert_allclose(off.psi_per_L, axial.psi_per_L, rtol=0.1)
    half, _ = ramp_jit(_knits(5.0, 5.0, **CASES["glove"]), P_RAMP, opts=opts)
    np.testing.assert_allclose(np.asarray(off.twist) / np.asarray(half.twist), 2.0, rtol=0.05)
    # the numbers of the report (hoop, W = 11.019 mm): twist over 28 mm at 80, 160, 240 kPa
    np.testing.assert_allclose(twist_deg[[1, 3, 5]], [1.279, 4.129, 18.82], rtol=1e-3)


def test_eager_state_reports_the_twist():
    params = _knits(10.0, 10.0, **CASES["glove"])
    r = tx.state(params, 120.0)
    assert r.ok and r.tau_deg_per_mm > 0
    np.testing.assert_allclose(r.twist_per_L_deg_per_mm * L_SEG, r.twist_deg, rtol=1e-13)
    np.testing.assert_allclose(r.twist_deg / r.psi_deg, r.tau_deg_per_mm * r.rho_mm / 1.0 * math.pi / 180,
                               rtol=1e-12)  # twist/bend = tau rho (both over the centre-line length)
    assert tx.state(tx.make_params(**CASES["glove"]), 120.0).twist_deg == 0.0


@pytest.mark.parametrize("kwargs, name", [
    (dict(top_wale_angle=100.0), "top_wale_angle"), (dict(bottom_wale_angle=-91.0), "bottom_wale_angle"),
    (dict(top_wale_angle=float("nan")), "top_wale_angle"),
    (dict(bottom_wale_angle=[5.0, 6.0]), "bottom_wale_angle"),
])
def test_bad_wale_angles_name_the_argument(kwargs, name):
    with pytest.raises(ValueError, match=name):
        tx.make_params(**kwargs)
    with pytest.raises(ValueError, match="params.top_wale"):
        tx.validate_params(tx.make_params()._replace(top_wale=jnp.array([0.0, 0.1])))
