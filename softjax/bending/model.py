"""Fibre-reinforced bending tube: the physics of docs/physics.md section 3 (thesis A.4.3), internal units.

Kinematics (section 3.1): no radial expansion, no twist, ``sigma_rr = 0``; a material point at radius
``rho`` and angle ``phi`` (``phi = 0`` on the strain-limited side) has the deformation
``F = diag(1/lambda, 1, lambda)`` in (r, theta, z) with

    lambda = 1 + kappa d,     d = Ri cos(phi_bar) - rho cos(phi),

``kappa`` the bend angle per unit length of the neutral line (rad/mm), ``phi_bar`` the neutral-axis angle.
Axial stress (A.33-A.34): ``sigma_zz = sigma'_zz - sigma'_rr`` (``sigma_rr = 0`` removes ``p``) from the
laws' invariant derivatives ``W_1, W_4`` (``jax.grad`` of the scalar law ``W(I1, I4)``,
:func:`softjax.materials.quantity.invariant_derivatives`) and the kinematics, ``I1 = lam^-2 + 1 + lam^2``,
``I4_k = cos^2 alpha_k + lam^2 sin^2 alpha_k`` (:func:`axial_stress`; no 3 x 3 F is formed). The
kappa-independent part of ``M_mat`` (points, weights, moduli, cap factor, bounds) is a :class:`Section`
built once per parameters; the root solves evaluate only :func:`moment_integrand`.

Layers (section 3.1): the elastomer fills ``rho in [Ri, Ro]``; the effective fibre layer of thickness
``t_f`` fills ``rho in [Ro, Ro + t_f]`` with ``W = c1 mu/2 (I1 - 3) + c2 sum_k E/2 (sqrt(I4_k) - 1)^2``.
Every family holds the same fibre volume per unit length ``V = density pi r_f^2``, so
``c2 = V / (V_L + n_fam V)`` and ``c1 = V_L / (V_L + n_fam V)`` with ``V_L = pi ((Ro + t_f)^2 - Ro^2)``.
Two elastomers: ``mu_limited`` for ``|phi| < 90 deg`` and ``mu_extensible`` for ``|phi| > 90 deg``; the
source's results use one effective ``mu_bar = 78 kPa`` for both.

Moments (N mm, section 3.2): material moment (A.32, with the factor 2 of the two mirror halves)

    M_mat(kappa) = int_{-pi}^{pi} int sigma_zz / lambda * d * rho drho dphi

by Gauss-Legendre quadrature (:func:`softjax.core.quadrature.gauss_legendre`) on phi in [0, pi/2] and
[pi/2, pi] (doubled by symmetry; the split keeps the two-elastomer jump on a panel edge) times
Gauss-Legendre in rho per layer; cap moment (A.31) ``M_cap(P) = 2 P Ri^3 J`` in closed form, ``J`` with
the source's absolute lever arm (``Options.cap = "absolute"``, default) or the signed one (``"signed"``).
Equilibrium ``M_mat(kappa) = M_cap(P)``: :func:`inverse_pressure` is the explicit ``P(kappa)``;
:func:`residual` is the root solve's residual in the unknown ``u`` of :func:`curvature_of_unknown`.

Admissibility (section 3.3): the stretch is smallest at ``phi = 0``, ``rho = Ro + t_f`` and reaches zero
at :func:`max_curvature` ``kappa_0 = 1 / (Ro + t_f - Ri cos(phi_bar))``; states need
``kappa <= (1 - Options.kappa_margin) kappa_0`` (:func:`admissible_curvature`, the end of the range the
limit search covers). The quadrature never samples the zero-stretch point, so :func:`inverse_pressure`
evaluates to finite numbers beyond ``kappa_0``: callers must check.

Everything here is pure JAX (jittable, vmappable, differentiable) and assumes validated input.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.bending.options import CAPS, OPTIONS, QUAD, Options, Quadrature, check_options  # noqa: F401
from softjax.core.quadrature import gauss_legendre
from softjax.materials import LinearFibre, NeoHookean, linear_fibre, neo_hookean
from softjax.materials.kinematics import hoop_axial_direction
from softjax.materials.quantity import invariant_derivatives


class BendingParams(NamedTuple):
    """Bending-tube parameters, internal units; every field is a differentiable leaf.

    Attributes
    ----------
    Ri, Ro : float
        Elastomer inner / outer radius, mm.
    fibre_layer : float
        Effective fibre-layer thickness outside ``Ro``, mm.
    phi_bar : float
        Neutral-axis angle, rad, in (0, pi/2).
    mu_limited, mu_extensible : float
        Neo-Hookean moduli of the strain-limited / extensible halves, MPa.
    E : float
        Fibre Young's modulus, MPa.
    r_f : float
        Fibre radius, mm.
    density : float
        Fibres per family per unit ``sin|alpha|`` (a family has ``density sin|alpha|`` fibres).
    alpha : jax.Array, shape (n_fam,)
        Fibre angles from the hoop direction, rad.
    """

    Ri: float
    Ro: float
    fibre_layer: float
    phi_bar: float
    mu_limited: float
    mu_extensible: float
    E: float
    r_f: float
    density: float
    alpha: jax.Array


def mu_bar(params: BendingParams):
    """Mean modulus of the two halves (MPa): the residual scale; equals mu_bar for one elastomer."""
    return 0.5 * (params.mu_limited + params.mu_extensible)


def fibre_fractions(params: BendingParams):
    """Elastomer and per-family fibre volume fractions of the fibre layer (docs/physics.md section 2.1).

    Returns
    -------
    c1, c2 : jax.Array
        ``c1 + n_fam c2 = 1``.
    """
    V = params.density * jnp.pi * params.r_f**2
    ro = params.Ro + params.fibre_layer
    VL = jnp.pi * (ro**2 - params.Ro**2)
    tot = VL + params.alpha.shape[0] * V
    return VL / tot, V / tot


class _Layer(NamedTuple):
    """The fibre-layer mixture: elastomer modulus ``mu`` (MPa), fractions ``c1``, ``c2`` and the
    fibre law's parameters (leaves scalar or per point, shape (N,))."""

    mu: jax.Array
    c1: float
    c2: float
    fibre: LinearFibre


def _elastomer_law(I1, I4, mu):
    """W(I1) (MPa) of the neo-Hookean wall at one point, modulus ``mu`` (MPa)."""
    return neo_hookean(I1, I4, NeoHookean(mu))


def _layer_law(I1, I4, p: _Layer):
    """W(I1, I4) (MPa) of the fibre-layer mixture at one point: c1 neo-Hookean + c2 sum_k linear fibre,
    ``I4`` shape (n_fam,)."""
    return p.c1 * neo_hookean(I1, I4, NeoHookean(p.mu)) + p.c2 * linear_fibre(I1, I4, p.fibre)


def _invariants(lam, S):
    """I1 (N,) and I4 (n_fam, N) of F = diag(1/lam, 1, lam) for ``lam`` (N,), fibres ``S`` (n_fam, 3)
    in (r, theta, z); also ``1/lam^2`` and ``lam^2`` (N,) for the stress."""
    l2 = lam * lam
    il2 = 1.0 / l2
    I1 = il2 + 1.0 + l2
    I4 = S[:, 0:1] ** 2 * il2 + S[:, 1:2] ** 2 + S[:, 2:3] ** 2 * l2
    return I1, I4, il2, l2


def axial_stress(law, lam, S, params):
    """``sigma_zz - sigma_rr`` (MPa) along ``F = diag(1/lam, 1, lam)`` from the law's invariant
    derivatives: ``2 W_1 (lam^2 - lam^-2) + 2 sum_k W_4k (S_kz^2 lam^2 - S_kr^2 lam^-2)``
    (docs/physics.md sections 1.2 and 3.1).

    ``(W_1, W_4) = jax.grad`` of the scalar law ``W(I1, I4)`` per point
    (:func:`softjax.materials.quantity.invariant_derivatives`); the kinematics' structure supplies
    the rest (no 3 x 3 F is formed).

    Parameters
    ----------
    law : callable
        ``law(I1, I4, p) -> W`` (MPa) at one point, ``I4`` shape (n_fam,).
    lam : jax.Array, shape (N,)
        Axial stretches.
    S : jax.Array, shape (n_fam, 3)
        Reference fibre directions in (r, theta, z) (``n_fam`` may be 0).
    params : pytree
        The law's parameters; a leaf is per point if it has a leading (N,) axis, else shared.

    Returns
    -------
    jax.Array, shape (N,)
        ``sigma_zz`` with ``sigma_rr = 0``, MPa.
    """
    I1, I4, il2, l2 = _invariants(lam, S)
    axes = jax.tree_util.tree_map(lambda x: 0 if jnp.ndim(x) else None, params)
    W1, W4 = jax.vmap(lambda i1, i4, p: invariant_derivatives(law, i1, i4, p), in_axes=(0, 1, axes),
                      out_axes=(0, 1))(I1, I4, params)
    return 2.0 * W1 * (l2 - il2) + 2.0 * jnp.sum(W4 * (S[:, 2:3] ** 2 * l2 - S[:, 0:1] ** 2 * il2), axis=0)


def sigma_zz_elastomer(lam, mu):
    """Axial Cauchy stress of the neo-Hookean wall along ``F = diag(1/lam, 1, lam)``, ``sigma_rr = 0``.

    :func:`axial_stress` of the neo-Hookean law (``W_1`` by ``jax.grad``): ``mu (lam^2 - lam^-2)``.

    Parameters
    ----------
    lam : jax.Array, shape (N,)
        Axial stretches.
    mu : jax.Array, shape (N,)
        Shear moduli, MPa.

    Returns
    -------
    jax.Array, shape (N,)
        ``sigma_zz``, MPa.
    """
    lam = jnp.asarray(lam, dtype=float)
    return axial_stress(_elastomer_law, lam, jnp.zeros((0, 3)), jnp.broadcast_to(mu, lam.shape))


def _layer(params: BendingParams, mu) -> _Layer:
    c1, c2 = fibre_fractions(params)
    return _Layer(mu, c1, c2, LinearFibre(params.E, params.r_f))


def sigma_zz_fibre_layer(lam, mu, params: BendingParams):
    """Axial Cauchy stress of the fibre layer (mixture with the families ``params.alpha``).

    :func:`axial_stress` of the mixture law ``c1 mu/2 (I1 - 3) + c2 sum_k E/2 (sqrt(I4_k) - 1)^2``.

    Parameters
    ----------
    lam, mu : jax.Array, shape (N,)
        Axial stretches and elastomer moduli (MPa).
    params : BendingParams
        Fibre modulus, radius, density and angles.

    Returns
    -------
    jax.Array, shape (N,)
        ``sigma_zz``, MPa.
    """
    lam = jnp.asarray(lam, dtype=float)
    layer = _layer(params, jnp.broadcast_to(mu, lam.shape))
    return axial_stress(_layer_law, lam, hoop_axial_direction(params.alpha), layer)


def lever_arm(params: BendingParams, rho, phi):
    """Lever arm about the neutral axis, ``d = Ri cos(phi_bar) - rho cos(phi)`` (mm, > 0 extensible side).

    Parameters
    ----------
    params : BendingParams
    rho : array_like
        Reference radius, mm.
    phi : array_like
        Angle from the middle of the strain-limited side, rad.

    Returns
    -------
    jax.Array
        ``d``, mm (broadcast of ``rho`` and ``phi``).
    """
    return params.Ri * jnp.cos(params.phi_bar) - rho * jnp.cos(phi)


def quadrature_points(params: BendingParams, rho_lo, rho_hi, n_rho, n_phi):
    """Points of the half annulus ``phi in [0, pi]`` (two Gauss-Legendre panels split at pi/2), weights
    doubled for the mirror half.

    Parameters
    ----------
    params : BendingParams
    rho_lo, rho_hi : float
        Radial extent of the layer, mm.
    n_rho, n_phi : int
        Gauss-Legendre points in rho and per phi panel (static).

    Returns
    -------
    d : jax.Array, shape (N,)
        Lever arms, mm (``N = 2 n_rho n_phi``).
    w : jax.Array, shape (N,)
        Weights times rho, mm^2.
    mu : jax.Array, shape (N,)
        Elastomer modulus at each point (limited / extensible half), MPa.
    """
    rho, w_rho = gauss_legendre(n_rho, rho_lo, rho_hi)
    phi_l, w_phi = gauss_legendre(n_phi, 0.0, 0.5 * np.pi)
    phi = np.concatenate([phi_l, phi_l + 0.5 * np.pi])
    w_phi = 2.0 * np.concatenate([w_phi, w_phi])
    side = np.concatenate([np.zeros(n_phi), np.ones(n_phi)])
    d = lever_arm(params, rho[:, None], phi[None, :]).ravel()
    w = ((w_rho * rho)[:, None] * w_phi[None, :]).ravel()
    mu = jnp.where(np.broadcast_to(side, (n_rho, 2 * n_phi)).ravel() > 0.5, params.mu_extensible,
                   params.mu_limited)
    return d, w, mu


class Section(NamedTuple):
    """Everything of ``P(kappa)`` that does not depend on ``kappa``, built once per parameters
    (:func:`section`) so that a root solve, a stability slope or a limit search evaluates only the
    compact moment integrand per point (docs/physics.md section 3.2). A pytree of arrays: its leaves
    stay differentiable functions of the :class:`BendingParams` it was built from.

    Attributes
    ----------
    d_wall, wd_wall, mu_wall : jax.Array, shape (2 n_rho n_phi,)
        Elastomer quadrature points: lever arm ``d`` (mm), weight times ``d`` (mm^3) and modulus (MPa).
    d_layer, wd_layer : jax.Array, shape (2 n_layer n_phi,)
        Fibre-layer points: lever arm (mm) and weight times ``d`` (mm^3).
    layer : _Layer
        The fibre-layer law's parameters (``mu`` per point, MPa; fractions; fibre modulus and radius).
    S : jax.Array, shape (n_fam, 3)
        Reference fibre directions in (r, theta, z).
    cap : jax.Array
        ``2 Ri^3 J`` (mm^3): ``M_cap = P cap``.
    mu_bar : jax.Array
        Residual scale (:func:`mu_bar`), MPa.
    kappa_0, kappa_rev : jax.Array
        :func:`max_curvature` and the reverse bound ``1 / d_max`` (rad/mm) of
        :func:`curvature_of_unknown`.
    """

    d_wall: jax.Array
    wd_wall: jax.Array
    mu_wall: jax.Array
    d_layer: jax.Array
    wd_layer: jax.Array
    layer: _Layer
    S: jax.Array
    cap: jax.Array
    mu_bar: jax.Array
    kappa_0: jax.Array
    kappa_rev: jax.Array


def section(params: BendingParams, *, opts: Options = OPTIONS) -> Section:
    """The :class:`Section` tables of ``params`` (quadrature ``opts.quad``, cap ``opts.cap``).

    Parameters
    ----------
    params : BendingParams
    opts : Options
        Uses ``opts.quad`` and ``opts.cap`` (static).

    Returns
    -------
    Section
        Jittable, differentiable in ``params``.
    """
    quad = opts.quad
    d_e, w_e, mu_e = quadrature_points(params, params.Ri, params.Ro, quad.n_rho, quad.n_phi)
    d_f, w_f, mu_f = quadrature_points(params, params.Ro, params.Ro + params.fibre_layer, quad.n_layer,
                                       quad.n_phi)
    return Section(d_e, w_e * d_e, mu_e, d_f, w_f * d_f, _layer(params, mu_f),
                   hoop_axial_direction(params.alpha), 2.0 * params.Ri**3 * cap_integral(params, opts=opts),
                   mu_bar(params), max_curvature(params), _reverse_curvature(params))


def moment_integrand(sec: Section, kappa):
    """Axial force per unit reference area times its lever arm and weight, ``w d sigma_zz / lambda``
    (N mm per point), at every quadrature point of the wall and of the fibre layer.

    ``lambda = 1 + kappa d`` and ``sigma_zz`` from :func:`axial_stress` (the laws' invariant
    derivatives): the whole per-point work of ``M_mat``.

    Parameters
    ----------
    sec : Section
    kappa : jax.Array
        Curvature, rad/mm (scalar).

    Returns
    -------
    wall, layer : jax.Array, shapes (2 n_rho n_phi,), (2 n_layer n_phi,)
        Contributions to ``M_mat``, N mm.
    """
    lam = 1.0 + kappa * sec.d_wall
    wall = sec.wd_wall * axial_stress(_elastomer_law, lam, jnp.zeros((0, 3)), sec.mu_wall) / lam
    lam = 1.0 + kappa * sec.d_layer
    return wall, sec.wd_layer * axial_stress(_layer_law, lam, sec.S, sec.layer) / lam


def _stretch_derivatives(law, lam, S, params):
    """``dW/dlambda`` and ``d2W/dlambda2`` (MPa) at ONE point of ``W(lambda) = law(I1(lambda), I4(lambda))``
    along ``F = diag(1/lambda, 1, lambda)`` (docs/physics.md section 3.2).

    ``I1 = lambda^-2 + 1 + lambda^2`` and ``I4_k = cos^2 alpha_k + lambda^2 sin^2 alpha_k`` (fibres in
    the wall, ``S = (0, cos alpha, sin alpha)``, :func:`hoop_axial_direction`) with their
    lambda-derivatives in closed form; ``(W_1, W_4k)`` by ``jax.grad`` of the scalar law (every ``I4_k``
    its own scalar argument, so no family axis is formed) and their derivatives along
    ``(dI1/dlambda, dI4/dlambda)`` by one forward-mode pass through that gradient.

    Parameters
    ----------
    law : callable
        ``law(I1, I4, p) -> W`` (MPa) at one point, ``I4`` shape (n_fam,).
    lam : jax.Array
        Axial stretch at the point (scalar; :func:`moment_and_slope` vmaps over the points).
    S : jax.Array, shape (n_fam, 3)
        Reference fibre directions in (r, theta, z) with ``S_r = 0`` (``n_fam`` may be 0).
    params : pytree
        The law's parameters at the point.

    Returns
    -------
    first, second : jax.Array
        ``dW/dlambda`` and ``d2W/dlambda2``, MPa. ``lambda dW/dlambda = sigma_zz - sigma_rr`` (the
        stress of :func:`axial_stress`), so ``w d dW/dlambda`` is the moment integrand and
        ``w d^2 d2W/dlambda2`` its kappa-derivative.
    """
    n_fam = S.shape[0]
    il = 1.0 / lam
    il2 = il * il
    l2 = lam * lam
    I1 = il2 + 1.0 + l2
    dI1 = 2.0 * (lam - il2 * il)
    d2I1 = 2.0 + 6.0 * il2 * il2
    z2 = [S[k, 2] ** 2 for k in range(n_fam)]  # the fibres lie in the wall (S_r = 0)
    I4 = [S[k, 1] ** 2 + z2[k] * l2 for k in range(n_fam)]
    dI4 = [2.0 * z2[k] * lam for k in range(n_fam)]

    def energy(i1, *i4):
        return law(i1, jnp.stack(i4) if n_fam else jnp.zeros((0,)), params)

    def grads(*x):
        return jax.grad(energy, argnums=tuple(range(n_fam + 1)))(*x)

    W, dW = jax.jvp(grads, (I1, *I4), (dI1, *dI4))
    first = W[0] * dI1
    second = W[0] * d2I1 + dW[0] * dI1
    for k in range(n_fam):
        first = first + W[k + 1] * dI4[k]
        second = second + W[k + 1] * (2.0 * z2[k]) + dW[k + 1] * dI4[k]
    return first, second


def moment_and_slope(sec: Section, kappa):
    """``(M_mat, dM_mat/dkappa)`` (N mm, N mm^2) at the scalar ``kappa`` in one pass: the moment as the
    derivative of the section's strain energy, ``M = dPi/dkappa = sum w d dW/dlambda`` and
    ``dM/dkappa = sum w d^2 d2W/dlambda2`` (:func:`_stretch_derivatives`; the same quadrature as
    :func:`section_moment`, equal to it to rounding). The compact kernel of the map solves
    (:func:`softjax.bending.ramp`).

    Written for XLA on CPU: every point's work is elementwise (no family axis, no 3 x 3 F), the sums
    are plain reductions (no ``dot``, which would materialise each integrand), and the weights
    ``w d`` and ``w d^2`` depend only on the :class:`Section` (computed once per section, also under
    ``vmap`` over ``kappa``)."""
    axes = jax.tree_util.tree_map(lambda x: 0 if jnp.ndim(x) else None, sec.layer)
    lam = 1.0 + kappa * sec.d_wall
    fw, sw = jax.vmap(lambda lm, mu: _stretch_derivatives(_elastomer_law, lm, jnp.zeros((0, 3)), mu))(
        lam, sec.mu_wall)
    lam = 1.0 + kappa * sec.d_layer
    fl, sl = jax.vmap(lambda lm, p: _stretch_derivatives(_layer_law, lm, sec.S, p), in_axes=(0, axes))(
        lam, sec.layer)
    m = jnp.sum(sec.wd_wall * fw) + jnp.sum(sec.wd_layer * fl)
    dm = jnp.sum((sec.wd_wall * sec.d_wall) * sw) + jnp.sum((sec.wd_layer * sec.d_layer) * sl)
    return m, dm


def pressure_and_slope(sec: Section, kappa):
    """``(P(kappa), dP/dkappa)`` (MPa, MPa mm) from :func:`moment_and_slope` (no admissibility check)."""
    m, dm = moment_and_slope(sec, jnp.asarray(kappa, dtype=float))
    return m / sec.cap, dm / sec.cap


def section_moment(sec: Section, kappa):
    """``M_mat(kappa)`` (N mm) from the tables: the sum of :func:`moment_integrand`."""
    wall, layer = moment_integrand(sec, jnp.asarray(kappa, dtype=float))
    return jnp.sum(wall) + jnp.sum(layer)


def section_pressure(sec: Section, kappa):
    """``P(kappa) = M_mat(kappa) / (2 Ri^3 J)`` (MPa) from the tables (no admissibility check)."""
    return section_moment(sec, kappa) / sec.cap


def material_moment(params: BendingParams, kappa, *, opts: Options = OPTIONS):
    """Material moment ``M_mat(kappa) = int sigma_zz / lambda * d dA`` (A.32 with the factor 2).

    No admissibility check: beyond :func:`max_curvature` the quadrature still gives a number.

    Parameters
    ----------
    params : BendingParams
    kappa : float
        Curvature, rad/mm (scalar).
    opts : Options
        Uses ``opts.quad``.

    Returns
    -------
    jax.Array
        ``M_mat``, N mm.
    """
    return section_moment(section(params, opts=opts), kappa)


def cap_integral(params: BendingParams, *, opts: Options = OPTIONS):
    """``J = int_0^pi sin^2(phi) |cos(phi_bar) - cos(phi)| dphi`` (``opts.cap = "absolute"``) or the
    signed integral (``"signed"``), in closed form (docs/physics.md section 3.2).

    Signed ``J_s = pi/2 cos(phi_bar)``; ``|.|`` adds ``-2 J_0`` with
    ``J_0 = int_0^phi_bar (< 0) = cos(phi_bar) (phi_bar/2 - sin(2 phi_bar)/4) - sin^3(phi_bar)/3``.

    Parameters
    ----------
    params : BendingParams
    opts : Options
        Uses ``opts.cap`` (static).

    Returns
    -------
    jax.Array
        ``J`` (dimensionless).
    """
    if opts.cap not in CAPS:
        raise ValueError(f"opts.cap = {opts.cap!r} is not one of {CAPS}")
    c, s, pb = jnp.cos(params.phi_bar), jnp.sin(params.phi_bar), params.phi_bar
    j_signed = 0.5 * jnp.pi * c
    if opts.cap == "signed":
        return j_signed
    j0 = c * (0.5 * pb - 0.25 * jnp.sin(2.0 * pb)) - s**3 / 3.0
    return j_signed - 2.0 * j0


def cap_moment(params: BendingParams, pressure, *, opts: Options = OPTIONS):
    """Cap moment ``M_cap(P) = 2 P Ri^3 J`` (A.31).

    Parameters
    ----------
    params : BendingParams
    pressure : array_like
        Pressure, MPa.
    opts : Options
        Uses ``opts.cap``.

    Returns
    -------
    jax.Array
        ``M_cap``, N mm.
    """
    return 2.0 * pressure * params.Ri**3 * cap_integral(params, opts=opts)


def inverse_pressure(params: BendingParams, kappa, *, opts: Options = OPTIONS):
    """Explicit inverse model ``P(kappa) = M_mat(kappa) / (2 Ri^3 J)``, without an admissibility check.

    The root solve's residual uses it; :func:`softjax.bending.pressure_of_curvature` is the checked
    version (NaN outside the admissible range).

    Parameters
    ----------
    params : BendingParams
    kappa : float
        Curvature, rad/mm (scalar).
    opts : Options
        Uses ``opts.quad`` and ``opts.cap``.

    Returns
    -------
    jax.Array
        Pressure, MPa.
    """
    return section_pressure(section(params, opts=opts), kappa)


def max_curvature(params: BendingParams):
    """Curvature at which the stretch of the most compressed point (``phi = 0``, ``rho = Ro + t_f``)
    reaches zero: ``kappa_0 = 1 / (Ro + t_f - Ri cos(phi_bar))`` (docs/physics.md section 3.3).

    Parameters
    ----------
    params : BendingParams

    Returns
    -------
    jax.Array
        ``kappa_0``, rad/mm (jittable, differentiable). No state reaches it.
    """
    return 1.0 / (params.Ro + params.fibre_layer - params.Ri * jnp.cos(params.phi_bar))


def admissible_curvature(params: BendingParams, *, opts: Options = OPTIONS):
    """Largest admissible curvature ``(1 - opts.kappa_margin) kappa_0`` (rad/mm): the end of the range
    the limit search covers.

    Parameters
    ----------
    params : BendingParams
    opts : Options
        Uses ``opts.kappa_margin``.

    Returns
    -------
    jax.Array
        Curvature, rad/mm.
    """
    return max_curvature(params) * (1.0 - opts.kappa_margin)


def min_stretch(params: BendingParams, kappa):
    """Smallest axial stretch ``1 + kappa d`` over the section (the fibre-layer outer surface).

    For ``kappa >= 0`` it is at ``phi = 0``, ``rho = Ro + t_f``: ``1 - kappa / kappa_0``; for
    ``kappa < 0`` at ``phi = pi``, ``rho = Ro + t_f``.

    Parameters
    ----------
    params : BendingParams
    kappa : array_like
        Curvature, rad/mm.

    Returns
    -------
    jax.Array
        Stretch (dimensionless), shape of ``kappa``; ``<= 0`` means the section is compressed through zero.
    """
    kappa = jnp.asarray(kappa, dtype=float)
    rho = params.Ro + params.fibre_layer
    d_min = lever_arm(params, rho, 0.0)
    d_max = lever_arm(params, rho, jnp.pi)
    return 1.0 + jnp.minimum(kappa * d_min, kappa * d_max)


def _reverse_curvature(params: BendingParams):
    """``1 / d_max``: the (negative-direction) curvature at which the outermost point of the extensible
    side (``phi = pi``, ``rho = Ro + t_f``) reaches zero stretch, rad/mm."""
    return 1.0 / lever_arm(params, params.Ro + params.fibre_layer, jnp.pi)


def curvature_of_unknown(params: BendingParams, u):
    """Curvature of the root-solve unknown ``u``: ``kappa = kappa_0 (1 - exp(-u))`` for ``u >= 0`` and
    ``kappa = (exp(u) - 1) / d_max`` for ``u < 0`` (rad/mm).

    Every real ``u`` maps into the open range where every stretch is positive, so no Newton iterate
    can pass a zero-stretch bound (docs/physics.md section 3.3): ``u = 0`` is the straight tube,
    ``u -> inf`` approaches ``kappa_0``, ``u -> -inf`` the reverse bound ``-1 / d_max``.

    Parameters
    ----------
    params : BendingParams
    u : array_like
        Unknown (dimensionless).

    Returns
    -------
    jax.Array
        Curvature, rad/mm.
    """
    return kappa_of_u(max_curvature(params), _reverse_curvature(params), u)


def kappa_of_u(kappa_0, kappa_rev, u):
    """:func:`curvature_of_unknown` from the two bounds ``kappa_0`` and ``kappa_rev`` (rad/mm; e.g. a
    :class:`Section`'s): ``kappa_0 (1 - exp(-u))`` for ``u >= 0``, ``-kappa_rev (1 - exp(u))`` below."""
    return kappa_0 * -jnp.expm1(-jnp.maximum(u, 0.0)) + kappa_rev * jnp.expm1(jnp.minimum(u, 0.0))


def unknown_of_curvature(params: BendingParams, kappa):
    """Inverse of :func:`curvature_of_unknown` (``-1 / d_max < kappa < kappa_0``).

    Parameters
    ----------
    params : BendingParams
    kappa : array_like
        Curvature, rad/mm.

    Returns
    -------
    jax.Array
        ``u`` (dimensionless): ``-log(1 - kappa / kappa_0)`` for ``kappa >= 0``; NaN beyond the bounds.
    """
    return _u_of_kappa(max_curvature(params), _reverse_curvature(params), kappa)


def _u_of_kappa(kappa_0, kappa_rev, kappa):
    """The inverse of :func:`kappa_of_u` from the two bounds (rad/mm)."""
    return -jnp.log1p(-jnp.maximum(kappa, 0.0) / kappa_0) + jnp.log1p(jnp.minimum(kappa, 0.0) / kappa_rev)


def unknown_of_section_curvature(sec: Section, kappa):
    """:func:`unknown_of_curvature` from a :class:`Section`'s bounds (no parameters needed)."""
    return _u_of_kappa(sec.kappa_0, sec.kappa_rev, kappa)


def residual(y, args, opts: Options = OPTIONS):
    """Equilibrium residual ``(P(kappa) - P) / mu_bar`` in the unknown ``y = (u,)``,
    ``kappa = kappa_0 (1 - exp(-u))`` for ``u >= 0`` (:func:`curvature_of_unknown`).

    Parameters
    ----------
    y : jax.Array, shape (1,)
        ``u`` (dimensionless).
    args : tuple
        ``(params, pressure)``, pressure in MPa.
    opts : Options
        Static configuration (quadrature, cap).

    Returns
    -------
    jax.Array, shape (1,)
        Scaled residual; equal to :func:`section_residual` with ``section(params, opts=opts)``.
    """
    params, pressure = args
    return section_residual(y, (section(params, opts=opts), pressure))


def section_residual(y, args):
    """:func:`residual` from the tables: ``args = (sec, pressure)``, ``sec`` a :class:`Section`,
    pressure in MPa; ``y`` shape (1,) -> shape (1,). The root solves use it (the tables are built
    once per parameters, outside the Newton loop; implicit derivatives flow through them)."""
    sec, pressure = args
    kappa = kappa_of_u(sec.kappa_0, sec.kappa_rev, y[0])
    return jnp.atleast_1d((section_pressure(sec, kappa) - pressure) / sec.mu_bar)
