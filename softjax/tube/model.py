"""Fibre-reinforced tube: extend, expand, twist (docs/physics.md section 2, thesis A.4.2) -- physics core.

Reference annulus ``R in [Ri, Ro]`` split at ``Rm = Ri + wall`` (elastomer) and ``Ro = Rm +
fibre_layer`` (fibre layer). Kinematics (A.11), unknowns ``lambda_z``, ``ri``, ``tau`` (rad per
*deformed* mm)::

    r^2 = ri^2 + (R^2 - Ri^2)/lambda_z,  theta = Theta + tau z,  z = lambda_z Z
    F = [[R/(r lambda_z), 0, 0], [0, r/R, r tau lambda_z], [0, 0, lambda_z]]   in (r, theta, z)

Inner layer: neo-Hookean ``mu``; outer layer: ``W = c1 mu/2 (I1 - 3) + c2 sum_k E/2 (sqrt(I4_k) - 1)^2``
(:func:`composite_energy`) with the mixture fractions of :func:`volume_fractions`. Stresses come from
``jax.grad`` of the law w.r.t. its invariants (:func:`invariants`, everything in r^2) and the structure
of this F (:func:`_layer_integrals`, the compact kernel; no generic 3 x 3 F). Equilibrium (integrals
over the deformed wall, written in the reference ``R`` per layer, ``dr = R dR / (r lambda_z)``)::

    R1 = int (s'_tt - s'_rr)/r dr - P            (radial, A.14; MPa)
    R2 = pi int (2 s'_zz - s'_rr - s'_tt) r dr    (reduced axial load, closed ends, A.19; N)
    R3 = 2 pi int s'_tz r^2 dr                    (end torque, A.16; N mm)

``quad = (n_wall, n_fibre)`` picks how they are evaluated. The default ``(0, 2)`` (:data:`QUAD`):
the matrix terms 2 W_1 B of both layers (the whole elastomer wall, and the c1 mu/2 (I1 - 3) part
of the fibre layer) in closed form (:func:`_matrix_integrals`: W_1 is constant for a matrix law
linear in I1, and the integrands are then rational in R^2), and only the fibre terms (W_4) by
``n_fibre`` Gauss-Legendre points on the fibre layer. ``n_wall > 0``: everything by Gauss-Legendre,
``n_wall`` points on the elastomer wall and ``n_fibre`` on the fibre layer (the general reference
formulation, valid for any law; the tests use (40, 8)).

Energy form (independent check, :func:`potential_energy`): with
``Pi = 2 pi int W R dR - P pi ri^2 lambda_z`` per unit reference length, exactly (any state)::

    dPi/dlambda_z = R2 + pi ri^2 R1 + tau R3,   dPi/dri = 2 pi lambda_z ri R1,   dPi/dtau = lambda_z R3.

Solver variables are scaled to O(1): ``v = (lambda_z, ri/Ri, tau Ri, P/mu)`` and the equations are
``(R1/mu, R2/(mu Ri^2), R3/(mu Ri^3))``. Everything here is jittable and assumes validated input.

Admissibility (:func:`admissible`): a state is physically possible when every diagonal entry of F
(the principal stretches R/(r lambda_z), r/R, lambda_z of the unsheared part) is finite and positive
through the section, lambda_z > 0 and 0 < ri < ro -- a root with lambda_z < 0 solves the equations
but is the tube turned inside out -- and it lies inside the range the limit search covers,
``ri <= ri_max_ratio * Ri``.

The outer-radius (touch) state (:func:`touch_residual`) prescribes ``ro`` and solves for the
pressure: unknowns all four of v, equations R1 = R2 = R3 = 0 and (ro - ro_target)/Ri = 0.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.core.quadrature import gauss_legendre
from softjax.materials import LinearFibre, NeoHookean, linear_fibre, neo_hookean
from softjax.materials.kinematics import hoop_axial_direction
from softjax.materials.quantity import energy_of_F, invariant_derivatives

QUAD = (0, 2)  # (elastomer wall, fibre layer): 0 = matrix terms in closed form, 2 Gauss points for the
#                fibre terms; (n_wall > 0, n_fibre) = all Gauss-Legendre (the (40, 8) reference, tested)
ENERGY_WALL_POINTS = 12  # Gauss points on the wall of the energy form (potential_energy) when n_wall = 0
MODES = ("free", "blocked_extension", "blocked_twist")
# which of v = (lambda_z, ri, tau, P) are unknown under pressure control, and which equations hold
_KIN = {"free": (0, 1, 2), "blocked_extension": (1, 2), "blocked_twist": (0, 1)}
_EQS = {"free": (0, 1, 2), "blocked_extension": (0, 2), "blocked_twist": (0, 1)}


class TubeParams(NamedTuple):
    """Tube parameters in internal units (all differentiable leaves).

    Ri, wall, fibre_layer, r_f: mm; mu, E: MPa; density: fibres per family per unit sin|alpha|
    (continuous); alpha: (n_fam,) rad from the hoop direction.
    """

    Ri: float
    wall: float
    fibre_layer: float
    mu: float
    E: float
    r_f: float
    density: float
    alpha: jax.Array


class TubeState(NamedTuple):
    """An equilibrium state (internal units; batched solves give every field leading axes).

    lambda_z: axial stretch; ri, ro: current inner/outer radius, mm; tau: twist, rad per deformed
    mm; force: axial force carried by a blocked-extension constraint, N (tension +), 0 otherwise;
    torque: torque carried by a blocked-twist constraint, N mm, 0 otherwise. Status fields
    (:data:`softjax.core.contract.STATUS_FIELDS`): converged, residual_norm (scaled equations),
    iterations: from the Newton solve; stable: Hessian of the potential energy positive definite
    (:func:`is_stable`); admissible: physically possible and inside the searched range
    (:func:`admissible`); ok: converged & stable & admissible & below the limit pressure (where
    checked) -- the only states that are answers.
    """

    lambda_z: jax.Array
    ri: jax.Array
    ro: jax.Array
    tau: jax.Array
    force: jax.Array
    torque: jax.Array
    converged: jax.Array
    residual_norm: jax.Array
    iterations: jax.Array
    stable: jax.Array
    admissible: jax.Array
    ok: jax.Array


class LayerParams(NamedTuple):
    """Per-point parameters of :func:`composite_energy`: matrix fraction c1, per-family fibre
    fraction c2 (inner layer: c1 = 1, c2 = 0), matrix NeoHookean, fibre LinearFibre."""

    c1: float
    c2: float
    matrix: NeoHookean
    fibre: LinearFibre


def composite_energy(I1, I4, p: LayerParams):
    """W = c1 mu/2 (I1 - 3) + c2 sum_k E/2 (sqrt(I4_k) - 1)^2, MPa (docs/physics.md section 2)."""
    return p.c1 * neo_hookean(I1, I4, p.matrix) + p.c2 * linear_fibre(I1, I4, p.fibre)


def radii(params: TubeParams):
    """Reference radii (Ri, Rm, Ro), mm."""
    Rm = params.Ri + params.wall
    return params.Ri, Rm, Rm + params.fibre_layer


def volume_fractions(params: TubeParams):
    """(c1, c2): V_L = pi (Ro^2 - Rm^2), V_k = n pi r_f^2 / sin|alpha| = density pi r_f^2 per family,
    c2 = V_k / (V_L + sum_j V_j), c1 = V_L / (V_L + sum_j V_j)."""
    _, Rm, Ro = radii(params)
    VL = jnp.pi * (Ro**2 - Rm**2)
    Vk = params.density * jnp.pi * params.r_f**2
    total = VL + params.alpha.shape[-1] * Vk
    return VL / total, Vk / total


def _gauss(n: int, a, b):
    """:func:`softjax.core.quadrature.gauss_legendre` on [a, b]; n = 0: no points (empty arrays)."""
    if n == 0:
        return jnp.zeros((0,)), jnp.zeros((0,))
    return gauss_legendre(n, a, b)


def gauss_quad(quad=QUAD):
    """The all-Gauss rule standing in for ``quad`` where every layer needs points (the energy form):
    ``quad`` itself when n_wall > 0, else (:data:`ENERGY_WALL_POINTS`, n_fibre)."""
    return quad if quad[0] > 0 else (ENERGY_WALL_POINTS, quad[1])


def quadrature(params: TubeParams, quad=QUAD):
    """Reference nodes R (nq,), weights w (nq,), c1 (nq,), c2 (nq,) for both layers.

    Gauss-Legendre (:func:`softjax.core.quadrature.gauss_legendre`) with ``quad = (n_wall, n_fibre)``
    points on [Ri, Rm] (elastomer, c1 = 1, c2 = 0) and [Rm, Ro] (fibre layer), nq = n_wall + n_fibre
    (n_wall = 0, the closed-form wall: the fibre-layer points only).
    """
    Ri, Rm, Ro = radii(params)
    c1, c2 = volume_fractions(params)
    out = [_gauss(n, a, b) for (a, b, n) in ((Ri, Rm, quad[0]), (Rm, Ro, quad[1]))]
    R = jnp.concatenate([out[0][0], out[1][0]])
    w = jnp.concatenate([out[0][1], out[1][1]])
    n0, n1 = quad
    c1s = jnp.concatenate([jnp.ones(n0), jnp.full(n1, 1.0) * c1])
    c2s = jnp.concatenate([jnp.zeros(n0), jnp.full(n1, 1.0) * c2])
    return R, w, c1s, c2s


def deformation_gradient(R, r, lam, tau):
    """F (3, 3) in (r, theta, z) at reference radius R, current radius r (A.11)."""
    z = jnp.zeros_like(R)
    return jnp.array([[R / (r * lam), z, z], [z, r / R, r * tau * lam], [z, z, lam]])


def current_radius(R, lam, ri, Ri):
    """r(R) = sqrt(ri^2 + (R^2 - Ri^2)/lambda_z), mm."""
    return jnp.sqrt(ri**2 + (R**2 - Ri**2) / lam)


def _layer(params, c1, c2):
    return LayerParams(c1, c2, NeoHookean(params.mu), LinearFibre(params.E, params.r_f))


def layers(params: TubeParams, quad=QUAD):
    """The wall's two layers as (R (nq,), w (nq,), LayerParams, alpha (n_fam,)) per layer.

    Gauss-Legendre (:func:`softjax.core.quadrature.gauss_legendre`) with ``quad = (n_wall, n_fibre)``
    points on [Ri, Rm] (elastomer: c1 = 1, c2 = 0, no fibres, ``alpha`` of shape (0,); no points
    when n_wall = 0) and [Rm, Ro] (fibre layer: the mixture fractions of :func:`volume_fractions`,
    every fibre family).
    """
    Ri, Rm, Ro = radii(params)
    c1, c2 = volume_fractions(params)
    R0, w0 = _gauss(quad[0], Ri, Rm)
    R1, w1 = _gauss(quad[1], Rm, Ro)
    alpha = jnp.asarray(params.alpha, float)
    return ((R0, w0, _layer(params, 1.0, 0.0), alpha[:0]), (R1, w1, _layer(params, c1, c2), alpha))


def invariants(R, lam, ri, tau, Ri, ca, sa):
    """Invariants of F (A.11) at one reference radius R for fibres with direction cosines ca, sa.

    Everything is written in r^2 = ri^2 + (R^2 - Ri^2)/lambda_z (no square root): with F_rr = R/(r lam),
    F_tt = r/R, F_tz = r tau lam, F_zz = lam and the fibre image s_k = F S_k = (0, r q_k, lam sin a_k),
    q_k = cos a_k / R + tau lam sin a_k::

        I1 = F_rr^2 + F_tt^2 + F_tz^2 + lam^2,     I4_k = r^2 q_k^2 + lam^2 sin^2 a_k

    Parameters: R, lam, ri (mm), tau (rad/mm), Ri (mm) scalars; ca, sa: sequences (n_fam,) of
    cos a_k, sin a_k. Returns (rr, Brr, Btt, I1, I4, q): r^2 mm^2, F_rr^2, F_tt^2 + F_tz^2, I1, and
    the lists I4 (n_fam,), q (n_fam,) 1/mm.
    """
    rr = ri * ri + (R * R - Ri * Ri) / lam
    tl = tau * lam
    Brr = R * R / (rr * lam * lam)
    Btt = rr / (R * R) + rr * tl * tl
    q = [c / R + tl * s for c, s in zip(ca, sa)]
    I4 = [rr * qk * qk + (lam * s) ** 2 for qk, s in zip(q, sa)]
    return rr, Brr, Btt, Brr + Btt + lam * lam, I4, q


def _layer_integrals(R, w, layer: LayerParams, alpha, lam, ri, tau, Ri, matrix=True):
    """One layer's share of (radial MPa, axial N, torque N mm), Gauss-Legendre in the reference R.

    ``matrix`` (static): with False only the fibre (W_4) terms are integrated, the 2 W_1 B terms
    being left to the closed form :func:`_matrix_integrals`.

    sigma' = 2 W_1 B + sum_k 2 W_4k s_k (x) s_k (A.12) with (W_1, W_4) = grad of the layer's law
    :func:`composite_energy` w.r.t. its invariants (:func:`softjax.materials.quantity.
    invariant_derivatives`), and the components this F gives (B_rr = F_rr^2, B_tt = F_tt^2 + F_tz^2,
    B_zz = lam^2, B_tz = F_tz lam)::

        s'_tt - s'_rr           = 2 W_1 (B_tt - B_rr) + sum 2 W_4k r^2 q_k^2
        2 s'_zz - s'_rr - s'_tt = 2 W_1 (2 lam^2 - B_rr - B_tt) + sum 2 W_4k (2 lam^2 sin^2 a_k - r^2 q_k^2)
        s'_tz r                 = r^2 (2 W_1 tau lam^2 + sum 2 W_4k q_k lam sin a_k)

    and with dr = R dR / (r lam): radial = sum w R/(lam r^2) (s'_tt - s'_rr), axial = pi sum w R/lam
    (2 s'_zz - s'_rr - s'_tt), torque = 2 pi sum w R/lam (s'_tz r).

    The quadrature points (a handful) and fibre families are unrolled: every operation is then a scalar
    one, which ``vmap`` turns into one elementwise operation over the whole batch of states (on a CPU
    about 4x faster than arrays over points whose short axis ends up innermost).
    """
    nf = alpha.shape[0]
    ca = [jnp.cos(alpha[j]) for j in range(nf)]
    sa = [jnp.sin(alpha[j]) for j in range(nf)]
    lam2 = lam * lam
    radial = axial = torque = 0.0
    for k in range(R.shape[0]):
        rr, Brr, Btt, I1, I4, q = invariants(R[k], lam, ri, tau, Ri, ca, sa)
        W1, W4 = invariant_derivatives(composite_energy, I1, jnp.stack(I4) if nf else jnp.zeros((0,)), layer)
        f_tt = sum(2.0 * W4[j] * rr * q[j] * q[j] for j in range(nf))
        f_zz = sum(2.0 * W4[j] * lam2 * sa[j] * sa[j] for j in range(nf))
        f_tz = sum(2.0 * W4[j] * q[j] * lam * sa[j] for j in range(nf))
        wR = w[k] * R[k] / lam
        if matrix:
            radial = radial + wR / rr * (2.0 * W1 * (Btt - Brr) + f_tt)
            axial = axial + wR * (2.0 * W1 * (2.0 * lam2 - Brr - Btt) + 2.0 * f_zz - f_tt)
            torque = torque + wR * rr * (2.0 * W1 * tau * lam2 + f_tz)
        else:
            radial = radial + wR / rr * f_tt
            axial = axial + wR * (2.0 * f_zz - f_tt)
            torque = torque + wR * rr * f_tz
    return jnp.stack([radial, jnp.pi * axial, 2.0 * jnp.pi * torque])


def matrix_W1(layer: LayerParams, n_fam: int):
    """W_1 = dW/dI1 of the layer's law :func:`composite_energy` (:func:`softjax.materials.quantity.
    invariant_derivatives`) at the reference invariants I1 = 3, I4_k = 1. The closed form
    :func:`_matrix_integrals` takes it as the constant of the whole layer: exact for a matrix linear
    in I1 (neo-Hookean, W_1 = c1 mu/2) whose fibre part does not depend on I1 (linear fibres)."""
    return invariant_derivatives(composite_energy, jnp.asarray(3.0, float), jnp.ones((n_fam,)), layer)[0]


def _matrix_integrals(W1, Ra, h, dR2a, lam, ri, tau, Ri):
    """Closed-form share of the matrix terms 2 W_1 B of one layer [Ra, Rb = Ra + h] (W_1 constant)
    in (radial MPa, axial N, torque N mm); ``dR2a`` = Ra^2 - Ri^2 (0 for the wall).

    With s = r^2 = a + R^2/lambda, a = ri^2 - Ri^2/lambda, D = Rb^2 - Ra^2 = h (2 Ra + h),
    d = s_b - s_a = D/lambda, the integrands (:func:`_layer_integrals`) are rational in u = R^2::

        radial = 2 W1 int (R/(lam s)) (B_tt - B_rr) dR
               = 2 W1 [ (2 ln(Rb/Ra) - ln(s_b/s_a) + a d/(s_a s_b)) / (2 lam) + tau^2 lam D/2 ]
        axial  = pi 2 W1/lam int R (2 lam^2 - B_rr - B_tt) dR
               = pi 2 W1/lam [ lam^2 D - D/lam + a (ln(s_b/s_a)/2 - ln(Rb/Ra)) - tau^2 lam^2 D (s_a + s_b)/4 ]
        torque = 2 pi 2 W1 tau lam int R s dR = 2 pi 2 W1 tau lam D (s_a + s_b)/4

    from int dR/R = ln(Rb/Ra), int R^3/s^2 dR = lam^2/2 [ln(s_b/s_a) + a (1/s_b - 1/s_a)],
    int R^3/s dR = lam^2/2 [d - a ln(s_b/s_a)], int s/R dR = a ln(Rb/Ra) + D/(2 lam) and
    int R s dR = D (s_a + s_b)/4. Conditioned for a thin layer: D and d from h without differences
    of squares, both logarithms as log1p (ln(Rb/Ra) = log1p(h/Ra), ln(s_b/s_a) = log1p(d/s_a)),
    1/s_a - 1/s_b as d/(s_a s_b). Scalar operations only.
    """
    il = 1.0 / lam
    ri2 = ri * ri
    D = h * (2.0 * Ra + h)
    d = D * il
    sa = ri2 + dR2a * il
    sb = sa + d
    a = ri2 - Ri * Ri * il
    LR = jnp.log1p(h / Ra)
    Ls = jnp.log1p(d / sa)
    m = 2.0 * W1
    t2l2 = tau * tau * lam * lam
    q = 0.25 * D * (sa + sb)  # int R s dR
    radial = m * (0.5 * il * (2.0 * LR - Ls + a * d / (sa * sb)) + 0.5 * t2l2 * il * D)
    axial = m * il * (lam * lam * D - d + a * (0.5 * Ls - LR) - t2l2 * q)
    torque = m * tau * lam * q
    return jnp.stack([radial, jnp.pi * axial, 2.0 * jnp.pi * torque])


def wall_integrals(lam, ri, tau, params: TubeParams, quad=QUAD):
    """(int (s'_tt - s'_rr)/r dr [MPa], R2 [N], R3 [N mm]) at the state (lam, ri mm, tau rad/mm).

    The compact kernel every solve, stability check and limit search evaluates; :func:`potential_energy`
    is the independent energy form. ``quad = (0, n_fibre)`` (the default): the matrix terms of both
    layers in closed form (:func:`_matrix_integrals`, W_1 from the law by :func:`matrix_W1`) plus the
    fibre terms by ``n_fibre`` Gauss points on the fibre layer (:func:`_layer_integrals` with
    ``matrix=False``); n_wall > 0: both layers' :func:`_layer_integrals` (all Gauss, any law).
    """
    if quad[0] > 0:
        total = sum(_layer_integrals(R, w, layer, a, lam, ri, tau, params.Ri)
                    for R, w, layer, a in layers(params, quad))
        return total[0], total[1], total[2]
    (_, _, wall, _), (Rf, wf, fib, alpha) = layers(params, quad)
    Ri, Rm, _ = radii(params)
    total = (_matrix_integrals(matrix_W1(wall, 0), Ri, params.wall, 0.0, lam, ri, tau, Ri)
             + _matrix_integrals(matrix_W1(fib, alpha.shape[0]), Rm, params.fibre_layer,
                                 params.wall * (Ri + Rm), lam, ri, tau, Ri)
             + _layer_integrals(Rf, wf, fib, alpha, lam, ri, tau, Ri, matrix=False))
    return total[0], total[1], total[2]


def physical(v, params: TubeParams):
    """Scaled v = (lambda_z, ri/Ri, tau Ri, P/mu) -> (lambda_z, ri mm, tau rad/mm, P MPa)."""
    return v[0], v[1] * params.Ri, v[2] / params.Ri, v[3] * params.mu


def scaled(lam, ri, tau, P, params: TubeParams):
    """Inverse of :func:`physical`: (4,) solver variables."""
    f = lambda x: jnp.asarray(x, float)
    return jnp.stack([f(lam), f(ri) / params.Ri, f(tau) * params.Ri, f(P) / params.mu])


def equations(v, params: TubeParams, quad=QUAD):
    """Scaled (R1/mu, R2/(mu Ri^2), R3/(mu Ri^3)) at v (4,), shape (3,)."""
    lam, ri, tau, P = physical(v, params)
    radial, axial, torque = wall_integrals(lam, ri, tau, params, quad)
    mu, Ri = params.mu, params.Ri
    return jnp.stack([(radial - P) / mu, axial / (mu * Ri**2), torque / (mu * Ri**3)])


def unknowns(mode: str, control: str = "pressure"):
    """Indices into v of the unknowns: pressure control solves the free kinematic variables;
    radius control (``ri`` prescribed) swaps ``ri`` for ``P``."""
    kin = _KIN[mode]
    return kin if control == "pressure" else tuple(3 if i == 1 else i for i in kin)


# the kernel as one nested jit: traced once per shapes and reused by every solve, Jacobian and tangent
# of a program (its jaxpr is cached), instead of re-running the unrolled Python at each of them
_equations_jit = jax.jit(lambda v, params, quad: equations(v, params, quad), static_argnums=2)


def solved_equations(mode: str):
    """Indices of the equations (R1, R2, R3) a mode solves (the others carry its reported load)."""
    return _EQS[mode]


@functools.cache
def residual_function(mode: str = "free", control: str = "pressure", quad=QUAD):
    """``residual(y, (params, fixed)) -> r`` for :func:`softjax.core.solver.solve`.

    ``fixed`` (4,) holds the scaled v; the entries listed by :func:`unknowns` are replaced by ``y``.
    """
    unk = np.array(unknowns(mode, control))
    eqs = np.array(_EQS[mode])

    def residual(y, args):
        params, fixed = args
        return _equations_jit(fixed.at[unk].set(y), params, quad)[eqs]

    return residual


def potential_energy(lam, ri, tau, P, params: TubeParams, quad=QUAD):
    """Pi = 2 pi int_{Ri}^{Ro} W(F) R dR - P pi ri^2 lambda_z, N (energy per reference length).

    Strain energy from the energies directly (no stress); pressure work on the closed cavity
    (wall and end caps) of current volume pi ri^2 lambda_z per reference length. Gauss-Legendre by
    :func:`gauss_quad` (``quad``; with the closed-form wall, n_wall = 0, :data:`ENERGY_WALL_POINTS`
    points on the wall): an independent formulation of the same physics.
    """
    R, w, c1, c2 = quadrature(params, gauss_quad(quad))
    r = current_radius(R, lam, ri, params.Ri)
    S = hoop_axial_direction(params.alpha)

    def W(Rk, rk, c1k, c2k):
        return energy_of_F(composite_energy, deformation_gradient(Rk, rk, lam, tau), S,
                           _layer(params, c1k, c2k))

    strain = 2.0 * jnp.pi * jnp.sum(w * R * jax.vmap(W)(R, r, c1, c2))
    return strain - P * jnp.pi * ri**2 * lam


def energy_gradient(v, params: TubeParams, quad=QUAD):
    """grad Pi w.r.t. the scaled (lambda_z, ri/Ri, tau Ri), over mu Ri^2, from the residuals (exact
    identity of the module docstring): (R2 + pi ri^2 R1 + tau R3, Ri 2 pi lam ri R1, lam R3 / Ri)."""
    lam, ri, tau, P = physical(v, params)
    radial, R2, R3 = wall_integrals(lam, ri, tau, params, quad)
    R1 = radial - P
    g = jnp.stack([R2 + jnp.pi * ri**2 * R1 + tau * R3, params.Ri * 2.0 * jnp.pi * lam * ri * R1,
                   lam * R3 / params.Ri])
    return g / (params.mu * params.Ri**2)


def _positive_definite(H):
    """Sylvester's criterion for a symmetric (n, n) matrix, n <= 3 (closed form, batches cheaply)."""
    n = H.shape[0]
    ok = H[0, 0] > 0
    if n >= 2:
        ok &= H[0, 0] * H[1, 1] - H[0, 1] * H[1, 0] > 0
    if n == 3:
        ok &= (H[0, 0] * (H[1, 1] * H[2, 2] - H[1, 2] * H[2, 1])
               - H[0, 1] * (H[1, 0] * H[2, 2] - H[1, 2] * H[2, 0])
               + H[0, 2] * (H[1, 0] * H[2, 1] - H[1, 1] * H[2, 0])) > 0
    return ok


def is_stable(v, params: TubeParams, mode: str, quad=QUAD, jacobian=None):
    """Pressure-controlled stability at an equilibrium v (4,): the Hessian of Pi in the mode's free
    kinematic variables (scaled) is positive definite (true on the loaded branch up to its first
    limit point).

    The scaled energy gradient is g = M e with the scaled equations e = (R1/mu, R2/(mu Ri^2),
    R3/(mu Ri^3)) and, in v = (lambda_z, a = ri/Ri, t = tau Ri, .)::

        M = [[pi a^2, 1, t], [2 pi lambda_z a, 0, 0], [0, 0, lambda_z]]

    (the identity of the module docstring, :func:`energy_gradient`). At an equilibrium every equation
    a row of M[kin] multiplies by a non-constant factor vanishes, so the Hessian is H = M[kin] J with
    J = de/dv[kin] (one residual + Jacobian evaluation of the compact kernel); it equals the Hessian
    of :func:`potential_energy` there (tested). H is symmetrised and Sylvester's criterion applied to
    its diagonally scaled form (scale invariant). Meaningless away from an equilibrium (such a state is
    not ``converged``, hence never ``ok``).

    ``jacobian``: the pressure-control solve's own Jacobian at v (``Solution.jacobian``, the mode's
    equations w.r.t. its unknowns), reused in the free and blocked-extension modes (there M[kin] has
    no entry on the unsolved equation); otherwise (and always in blocked twist, where M[kin] carries
    t times the torque equation) J is evaluated here.
    """
    kin, eqs = np.array(_KIN[mode]), np.array(_EQS[mode])
    lam, a, t = v[0], v[1], v[2]
    zero = jnp.zeros_like(lam)
    M = jnp.stack([jnp.stack([jnp.pi * a**2, zero + 1.0, t]),
                   jnp.stack([2.0 * jnp.pi * lam * a, zero, zero]),
                   jnp.stack([zero, zero, lam])])
    if jacobian is not None and mode != "blocked_twist":
        H = M[kin][:, eqs] @ jacobian
    else:
        H = M[kin] @ jax.jacfwd(lambda y: equations(v.at[kin].set(y), params, quad))(v[kin])
    H = 0.5 * (H + H.T)
    d = 1.0 / jnp.sqrt(jnp.abs(jnp.diag(H)) + 1e-300)
    return _positive_definite(H * d[:, None] * d[None, :])


def admissible(v, params: TubeParams, quad=QUAD, ri_max_ratio=4.0):
    """Physically possible and inside the searched range, at the full scaled variables v (4,).

    True when lambda_z, ri, tau, ro are finite, lambda_z > 0, 0 < ri < ro, every diagonal entry
    of F (R/(r lambda_z), r/R, lambda_z) is finite and positive at the faces R = Ri, Rm, Ro and at
    the quadrature points of ``quad`` (no layer compressed through zero stretch: a root with
    lambda_z < 0 is the tube turned inside out), and ``ri <= ri_max_ratio * Ri`` (the range
    :func:`softjax.tube.limit_pressure` searches). Checking the faces is exact for the whole section:
    r^2 is affine in R^2, so it is positive through [Ri, Ro] when it is at both ends. Boolean
    scalar, jittable.
    """
    lam, ri, tau, _ = physical(v, params)
    Ri, Rm, Ro = radii(params)
    faces = [jnp.atleast_1d(jnp.asarray(x, float)) for x in (Ri, Rm)]
    R = jnp.concatenate(faces + [jnp.asarray(quadrature(params, quad)[0], float),
                                 jnp.atleast_1d(jnp.asarray(Ro, float))])
    r = current_radius(R, lam, ri, params.Ri)
    F = jnp.stack([R / (r * lam), r / R, jnp.broadcast_to(lam, R.shape)])
    ro = r[-1]
    finite = jnp.isfinite(lam) & jnp.isfinite(ri) & jnp.isfinite(tau) & jnp.isfinite(ro)
    stretches = jnp.all(jnp.isfinite(F) & (F > 0))
    return finite & (lam > 0) & (ri > 0) & (ro > ri) & stretches & (ri <= ri_max_ratio * params.Ri)


@functools.cache
def touch_residual(quad=QUAD):
    """``residual(v, (params, ro_target)) -> (4,)`` of the free tube with a prescribed outer radius.

    Unknowns: the full scaled v = (lambda_z, ri/Ri, tau Ri, P/mu); equations: :func:`equations`
    (R1 = R2 = R3 = 0, scaled) and (ro(lambda_z, ri) - ro_target)/Ri = 0 (ro_target in mm).
    """

    def residual(v, args):
        p, ro_target = args
        lam, ri, _, _ = physical(v, p)
        ro = current_radius(radii(p)[2], lam, ri, p.Ri)
        return jnp.concatenate([equations(v, p, quad), jnp.atleast_1d((ro - ro_target) / p.Ri)])

    return residual


def to_state(v, params: TubeParams, mode: str, converged, residual_norm, iterations, stable, admissible_,
             ok, quad=QUAD) -> TubeState:
    """Assemble a :class:`TubeState` from the full scaled variables v (4,) and the status flags."""
    lam, ri, tau, _ = physical(v, params)
    _, _, Ro = radii(params)
    ro = current_radius(Ro, lam, ri, params.Ri)
    zero = jnp.zeros_like(lam * ri)
    force = torque = zero
    if mode != "free":
        _, axial, twist = wall_integrals(lam, ri, tau, params, quad)
        force = axial if mode == "blocked_extension" else zero
        torque = twist if mode == "blocked_twist" else zero
    return TubeState(lam, ri, ro, tau, force, torque, converged, residual_norm, iterations, stable,
                     admissible_, ok)


def magic_angle() -> float:
    """Thin-wall magic angle from the hoop direction, rad: tan^2 alpha = 1/2 (35.26 deg)."""
    return math.atan(math.sqrt(0.5))
