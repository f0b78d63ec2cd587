"""Textile bending actuator (docs/physics.md section 4, thesis B.4): parameters, energy, volume, pressures.

Reference: a cylinder of inner radius Ri = W/pi, outer Ro = Ri + T, length L; the bottom (low-stretch)
textile on Theta in [-pi/2, pi/2), the top (high-stretch) on [pi/2, 3pi/2). Deformed: a twisted torus
segment (docs/physics.md section 4.7) described by ``q = (c, a, b, k, t)`` with the curvature
``c = Ri/rho``, ``a = ri/Ri``, ``b = l_t/L``, the bottom's share ``k`` of the circumference and the twist
``t = tau Ri`` (tau: turn of the cross-section about the centre line per unit deformed centre-line
length, rad/mm, right-handed); the reference state is ``q = (0, 1, 1, 1, 0)`` and the straight tube
(``c = 0``) is a regular point: every geometric quantity is written in terms of ``c``. The centre line is
a circular helix of curvature 1/rho and torsion tau, the cross-section carried by its Frenet frame (the
bottom stays on the inside of the bend); ``t = 0`` is the torus segment of B.4.

    theta = k Theta (bottom),  theta = pi + (2 - k) (pi/2) x  (top, Theta = pi + (pi/2) x)     (B.23)
    lam_z = b (1 - a c cos theta) / (1 + a c),   lam_theta = k a | (2 - k) a,   lam_r = 1/(lam_theta lam_z)
    gamma = a t b / (1 + a c)   (= ri tau x centre-line stretch: the shear F_theta_z)
    F = [[lam_r, 0, 0], [0, lam_theta, gamma], [0, 0, lam_z]]  in (r, theta, z),  det F = 1
    U = L (Ro^2 - Ri^2)/2 int W dTheta   (B.18),        V = pi Ri^2 L a^2 b / (1 + a c)  (no t)

The stiff direction of each textile is ``alpha`` from the hoop direction with the knit's wale along the
actuator axis (0 = course/circumferential: the top textile; pi/2 = wale/axial: the bottom), and each knit
may be laid with its wale at an angle ``wale`` from the axis, positive towards the hoop direction: the
knit turns rigidly, so its stiff direction lies at ``alpha - wale`` from the hoop direction,
``M = (0, m_theta, m_z) = (0, cos(alpha - wale), sin(alpha - wale))``, and

    I1 = lam_r^2 + lam_theta^2 + lam_z^2 + gamma^2,   I4 = (m_theta lam_theta + m_z gamma)^2 + (m_z lam_z)^2.

``m_theta m_z`` (the shear coupling) is exactly 0 for ``alpha`` on an axis and ``wale = 0``
(:func:`stiff_direction`): the untwisted state is then an exact solution (``t = 0`` to the last bit).
Keeping the angles array leaves keeps the params differentiable.

Unknown vectors: ``y = (c, a, b, k, t, lam_hat)`` (6,), ``lam_hat`` the energy pressure over ``P_s``.
For backward compatibility every function also takes the untwisted layouts of before the twist: a shape
``q = (c, a, b, k)`` (4,) and unknowns ``y = (c, a, b, k, lam_hat)`` (5,), read with ``t = 0``
(:func:`shape_vector`, :func:`unknowns`; shapes are static, so this is decided at trace time).

The untwisted system (``twist=False`` of the residuals, ``Options.twist`` of the API): with no shear
coupling (:func:`untwisted_layout`: every knit's stiff direction on an axis) ``t = 0`` solves the twist
equation exactly and the Jacobian is block diagonal in ``t`` (every t-derivative of the other equations
carries a factor ``gamma = 0`` or ``m_theta m_z = 0``), so the 5 unknowns ``(c, a, b, k, lam_hat)`` with
``t`` held at 0 and the twist equation dropped give the same states as the 6-unknown solve, with a
smaller Jacobian and no shear in the per-point work. A (4,) shape skips the shear terms altogether
(adding an exact 0 would not change a bit). With a coupling it would be the wrong answer (the knit
twists): the API flags such states not admissible and its eager functions refuse them.

The integrals over Theta use the ``n_quad``-point Gauss-Legendre rule of
:func:`softjax.core.quadrature.reference_rule` on each textile half (a static Python int, default
:data:`N_QUAD`), folded onto its nodes x >= 0 (every integrand is even in x on a half:
:func:`softjax.textile.kernel.folded_rule`; :func:`section_stretches` still reports every point). The
untwisted system's residual, Jacobian, hoop pressure and Hessian are the closed-form kernel of
:mod:`softjax.textile.kernel` (:func:`untwisted_rule`). The pressure ``definition`` ("hoop" | "energy")
is a static string.

All functions here are pure JAX in internal units (mm, MPa, rad) and assume validated input. This
module is private to :mod:`softjax.textile`: everything outside the package uses the public names of
:mod:`softjax.textile` (the model contract, :mod:`softjax.core.contract`).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from softjax.core.contract import ok_flag
from softjax.core.quadrature import reference_rule
from softjax.materials import HGO
from softjax.materials.quantity import invariant_derivatives
from softjax.textile import kernel

N_QUAD = 16  # Gauss-Legendre points per textile half (the integrand is smooth in Theta)
DEFINITIONS = ("hoop", "energy")
N_SHAPE = 5  # shape unknowns q = (c, a, b, k, t)


class TextileParams(NamedTuple):
    """Textile actuator parameters, internal units; every leaf is a differentiable array.

    W: flat chamber width (mm), Ri = W/pi; L: length (mm); T: composite thickness (mm);
    top, bottom: :class:`softjax.materials.HGO` (C, k1 MPa; k2); top_alpha, bottom_alpha: stiff
    direction of each textile with its wale along the axis, rad from the hoop direction (0 =
    course/circumferential, pi/2 = wale/axial); top_wale, bottom_wale: the angle of each knit's wale
    from the actuator axis, rad, positive towards the hoop direction (default 0: wale along the axis).
    A knit laid at ``wale`` has its stiff direction at ``alpha - wale`` from the hoop direction.
    """

    W: jax.Array
    L: jax.Array
    T: jax.Array
    top: HGO
    bottom: HGO
    top_alpha: jax.Array
    bottom_alpha: jax.Array
    top_wale: jax.Array = 0.0
    bottom_wale: jax.Array = 0.0


def check_definition(definition: str) -> str:
    """Return ``definition`` if it is "hoop" or "energy", else raise ``ValueError`` naming it."""
    if definition not in DEFINITIONS:
        raise ValueError(f"definition = {definition!r} must be 'hoop' or 'energy'")
    return definition


def shape_vector(q):
    """The shape ``(c, a, b, k, t)`` (5,) of ``q``: a (5,) ``q`` itself, an untwisted (4,) one with t = 0."""
    q = jnp.asarray(q)
    if q.shape[-1] == N_SHAPE - 1:
        return jnp.concatenate([q, jnp.zeros(q.shape[:-1] + (1,), q.dtype)], axis=-1)
    return q


def unknowns(y):
    """The unknowns ``(c, a, b, k, t, lam_hat)`` (6,) of ``y``: a (6,) ``y`` itself, a (5,) one of the
    untwisted layout ``(c, a, b, k, lam_hat)`` with ``t = 0`` inserted."""
    y = jnp.asarray(y)
    if y.shape[-1] == N_SHAPE:
        return jnp.concatenate([y[..., :4], jnp.zeros(y.shape[:-1] + (1,), y.dtype), y[..., 4:]], axis=-1)
    return y


def untwisted_unknowns(y):
    """The untwisted unknowns ``(c, a, b, k, lam_hat)`` (5,) of ``y``: a (5,) ``y`` itself, a (6,) one with
    its twist entry dropped (the inverse of :func:`unknowns` where ``t = 0``)."""
    y = jnp.asarray(y)
    if y.shape[-1] == N_SHAPE + 1:
        return jnp.concatenate([y[..., :4], y[..., 5:]], axis=-1)
    return y


def radii(params: TextileParams):
    """(Ri, Ro) in mm: Ri = W/pi, Ro = Ri + T."""
    Ri = params.W / jnp.pi
    return Ri, Ri + params.T


def scales(params: TextileParams):
    """(U_s N*mm, V_s mm^3, P_s MPa): U_s = L (Ro^2 - Ri^2)/2 (C_top + C_bottom), V_s = pi Ri^2 L,
    P_s = U_s/V_s. They make every residual O(1)."""
    Ri, Ro = radii(params)
    U_s = params.L * (Ro**2 - Ri**2) / 2.0 * (params.top.C + params.bottom.C)
    V_s = jnp.pi * Ri**2 * params.L
    return U_s, V_s, U_s / V_s


def _axis_exact_cos_sin(alpha):
    """(cos alpha, sin alpha), exactly (0, +-1) or (+-1, 0) at integer multiples of pi/2 (any shape).

    The angle is reduced by the nearest multiple n pi/2 (n piecewise constant, so the derivative is
    that of cos and sin) and the remainder's cosine and sine are turned by n quarter turns exactly;
    ``jnp.cos(pi/2)`` would give 6e-17 and a spurious shear coupling of an axial stiff direction."""
    n = jnp.round(alpha / (jnp.pi / 2.0))
    r = alpha - n * (jnp.pi / 2.0)
    c, s = jnp.cos(r), jnp.sin(r)
    m = jnp.mod(n, 4.0)
    cq = jnp.where(m == 0.0, 1.0, jnp.where(m == 2.0, -1.0, 0.0))
    sq = jnp.where(m == 1.0, 1.0, jnp.where(m == 3.0, -1.0, 0.0))
    return cq * c - sq * s, sq * c + cq * s


def stiff_direction(alpha, wale=0.0):
    """In-plane components (m_theta, m_z) of the stiff direction of a knit laid with its wale at ``wale``.

    Parameters
    ----------
    alpha : array
        Stiff direction of the knit with its wale along the axis, rad from the hoop direction.
    wale : array
        Angle of the wale from the actuator axis, rad, positive towards the hoop direction.

    Returns
    -------
    (array, array)
        ``(cos(alpha - wale), sin(alpha - wale))`` (broadcast shape): the stiff direction at
        ``alpha - wale`` from the hoop direction, the knit turned rigidly by ``-wale`` about the outward
        normal. Exact on the axes at ``wale = 0`` (:func:`_axis_exact_cos_sin`), so that an untwisted
        layout has no shear coupling at all.
    """
    ca, sa = _axis_exact_cos_sin(alpha)
    cw, sw = _axis_exact_cos_sin(wale)  # exact at wale = 0 and +-pi/2 too (bit-identical below pi/4)
    return ca * cw + sa * sw, sa * cw - ca * sw


def _two(bottom, top):
    """(2,) float array (bottom, top) of two per-knit parameters."""
    return jnp.stack([jnp.asarray(bottom, float), jnp.asarray(top, float)])


def untwisted_layout(params: TextileParams):
    """Whether neither knit couples stretch and shear: ``m_theta m_z == 0`` exactly for both (bool array).

    True for stiff directions on the axes with the wales on the axes (0 or +-90 deg; exact by
    :func:`stiff_direction`): then the twist is exactly 0 by symmetry and the untwisted system
    (``twist=False``) gives the same states as the twisting one. Jittable (the angles may be traced).
    """
    m_theta, m_z = stiff_direction(_two(params.bottom_alpha, params.top_alpha),
                                   _two(params.bottom_wale, params.top_wale))
    return jnp.all(m_theta * m_z == 0.0)


class _Halves(NamedTuple):
    """Both textile halves at their Gauss points, stacked on a leading axis of 2 (bottom, top):
    reference points ``x`` (2, n) in [-1, 1], weights ``w`` (2, n) in dTheta (rad), ``top`` (2,)
    0 / 1, ``sgn`` (2,) = dtheta-share / dk (+1 bottom, -1 top), the HGO law parameters and the stiff
    direction ``(m_theta, m_z)`` (2,) each (:func:`stiff_direction`). One material per half: the per-point
    work carries no per-point material selects."""

    x: jax.Array
    w: jax.Array
    top: jax.Array
    sgn: jax.Array
    mat: HGO
    m_theta: jax.Array
    m_z: jax.Array


def _halves(params: TextileParams, n_quad: int = N_QUAD, folded: bool = True) -> _Halves:
    """The :class:`_Halves` of ``params``: bottom Theta = (pi/2) x, top Theta = pi + (pi/2) x.

    ``folded`` (static, default): the rule of each half folded onto its nodes x >= 0 with doubled
    weights (:func:`softjax.textile.kernel.folded_rule`: every integrand is even in x), half the points
    for the same integrals; False: all ``n_quad`` points (:func:`section_stretches`)."""
    if folded:
        phi, w = kernel.folded_rule(n_quad)
        x, w = jnp.asarray(phi / (jnp.pi / 2.0)), jnp.asarray(w)
    else:
        X, WQ = reference_rule(n_quad)
        x, w = jnp.asarray(X), (jnp.pi / 2.0) * jnp.asarray(WQ)
    m_theta, m_z = stiff_direction(_two(params.bottom_alpha, params.top_alpha),
                                   _two(params.bottom_wale, params.top_wale))
    return _Halves(jnp.stack([x, x]), jnp.stack([w, w]), jnp.array([0.0, 1.0]), jnp.array([1.0, -1.0]),
                   HGO(*(_two(b, t) for b, t in zip(params.bottom, params.top))), m_theta, m_z)


def untwisted_rule(params: TextileParams, n_quad: int = N_QUAD) -> kernel.Rule:
    """The parameter-only constants (:class:`softjax.textile.kernel.Rule`) of the untwisted kernel.

    Parameters
    ----------
    params : TextileParams
        Internal units (every leaf may be traced: the rule is differentiable in them).
    n_quad : int
        Gauss-Legendre points per textile half (static), folded onto ceil(n_quad/2) points.

    Returns
    -------
    softjax.textile.kernel.Rule
        Per-half leaves (2,) (bottom, top), the folded nodes and weights, C_top + C_bottom (MPa),
        T/Ri and P_s (MPa).
    """
    m_theta, m_z = stiff_direction(_two(params.bottom_alpha, params.top_alpha),
                                   _two(params.bottom_wale, params.top_wale))
    Ri, _ = radii(params)
    _, _, P_s = scales(params)
    mat = HGO(*(_two(b, t) for b, t in zip(params.bottom, params.top)))
    return kernel.make_rule(m_theta, m_z, mat, params.T / Ri, P_s, n_quad)


def _half_kinematics(q, h: _Halves):
    """(lam_r (n,), lam_theta (scalar: uniform on a half), lam_z (n,), gamma (scalar)) on ONE half (``h``
    unstacked, as under ``vmap``) of the shape q (5,): the share ``s = 2 top + sgn k`` (``k`` bottom,
    ``2 - k`` top) and ``theta = pi top + s (pi/2) x`` reproduce :func:`stretches` to the last bit;
    ``gamma = a t b/(1 + a c)`` is the shear F_theta_z, uniform over the section. An untwisted (4,) q
    gives ``gamma = None``: no shear terms at all (static, decided at trace time)."""
    c, a, b, k = q[0], q[1], q[2], q[3]
    share = 2.0 * h.top + h.sgn * k
    theta = jnp.pi * h.top + share * (jnp.pi / 2.0) * h.x
    lam_t = share * a
    lam_z = b * (1.0 - a * c * jnp.cos(theta)) / (1.0 + a * c)
    gamma = None if q.shape[-1] == N_SHAPE - 1 else a * q[4] * b / (1.0 + a * c)
    return 1.0 / (lam_t * lam_z), lam_t, lam_z, gamma


def stretches(q, x, top):
    """(lam_r, lam_theta, lam_z) at reference points ``x`` (n,) of the bottom (top False) or top half.

    Parameters
    ----------
    q : array, shape (4,) or (5,)
        (c, a, b, k) or (c, a, b, k, t); the twist does not change these entries.
    x : array, shape (n,)
        Reference points in [-1, 1] of each half (Theta = (pi/2) x bottom, pi + (pi/2) x top).
    top : array of bool, shape (n,)
        Which half each point lies on.

    Returns
    -------
    array, shape (n, 3)
        The diagonal of F in (r, theta, z), dimensionless: the principal stretches when untwisted;
        the shear F_theta_z is :func:`shear`.
    """
    c, a, b, k = q[0], q[1], q[2], q[3]
    theta = jnp.where(top, jnp.pi + (2.0 - k) * (jnp.pi / 2.0) * x, k * (jnp.pi / 2.0) * x)
    lam_t = jnp.where(top, 2.0 - k, k) * a
    lam_z = b * (1.0 - a * c * jnp.cos(theta)) / (1.0 + a * c)
    return jnp.stack([1.0 / (lam_t * lam_z), lam_t, lam_z], axis=-1)


def shear(q):
    """The shear F_theta_z = gamma = a t b/(1 + a c) of the shape q (5,) (0 for an untwisted (4,) q).

    ``gamma = ri tau lam_c``: a material line along the axis is carried round the centre line by
    ri tau per unit centre-line length, and lam_c = b/(1 + a c) of that length per unit reference length.
    """
    q = shape_vector(q)
    c, a, b, t = q[0], q[1], q[2], q[4]
    return a * t * b / (1.0 + a * c)


def section_stretches(q, params: TextileParams, n_quad: int = N_QUAD):
    """Diagonal stretches (2 n_quad, 3) (lam_r, lam_theta, lam_z) at the quadrature points of both layers
    (bottom, then top); q (4,) or (5,)."""
    q = jnp.asarray(q)
    lam = jax.vmap(lambda h: jnp.stack(jnp.broadcast_arrays(*_half_kinematics(q, h)[:3]), axis=-1))(
        _halves(params, n_quad, folded=False))
    return jnp.reshape(lam, (-1, 3))


def _invariants(lam_r, lam_t, lam_z, gamma, m_theta, m_z):
    """I1 and I4 (arrays of the stretches' shape) of F = [[lam_r, 0, 0], [0, lam_t, gamma], [0, 0, lam_z]]
    with the stiff direction M = (0, m_theta, m_z): ``I1 = tr F^T F``, ``I4 = |F M|^2``; ``gamma = None``:
    no shear (the same numbers as ``gamma = 0``, without the terms)."""
    I1 = lam_r * lam_r + lam_t * lam_t + lam_z * lam_z
    f_theta = m_theta * lam_t
    if gamma is not None:
        I1 = I1 + gamma * gamma
        f_theta = f_theta + m_z * gamma
    f_z = m_z * lam_z
    return I1, f_theta * f_theta + f_z * f_z


_law = kernel.law  # the HGO law at one point (scalar I1, I4; one stiff direction)


def _half_energy(q, h: _Halves):
    """int W dTheta over one half (MPa rad): Gauss-Legendre sum of the law at the points' invariants."""
    I1, I4 = _invariants(*_half_kinematics(q, h), h.m_theta, h.m_z)
    return jnp.sum(h.w * jax.vmap(_law, in_axes=(0, 0, None))(I1, I4, h.mat))


def energy_integral(q, params: TextileParams, n_quad: int = N_QUAD):
    """u = int_{-pi/2}^{3pi/2} W(Theta) dTheta (MPa*rad) of the shape q (4,) or (5,), Gauss-Legendre
    per half (a (4,) q: without the shear terms, the same numbers as t = 0)."""
    q = jnp.asarray(q)
    return jnp.sum(jax.vmap(lambda h: _half_energy(q, h))(_halves(params, n_quad)))


def energy(q, params: TextileParams, n_quad: int = N_QUAD):
    """Stored energy U (N*mm) of the shape q = (c, a, b, k[, t]): U = L (Ro^2 - Ri^2)/2 int W dTheta."""
    Ri, Ro = radii(params)
    return params.L * (Ro**2 - Ri**2) / 2.0 * energy_integral(q, params, n_quad)


def volume_ratio(q):
    """v = V/(pi Ri^2 L) = a^2 b/(1 + a c) (dimensionless; 1 at the reference; independent of t)."""
    c, a, b = q[0], q[1], q[2]
    return a * a * b / (1.0 + a * c)


def volume(q, params: TextileParams):
    """Enclosed volume V = pi ri^2 l_t rho/(rho + ri) = pi Ri^2 L a^2 b/(1 + a c) (mm^3).

    The twist does not enter: the volume of a tube about a helix is its cross-section times its
    centre-line length (docs/physics.md section 4.7).
    """
    Ri, _ = radii(params)
    return jnp.pi * Ri**2 * params.L * volume_ratio(q)


def bend_per_length(W, y):
    """omega = psi/L (rad/mm) of unknowns y = (c, a, b, ...) at width W (mm).

    psi/L = b c/(Ri (1 + a c)), Ri = W/pi (docs/physics.md section 4); it does not depend on L.
    """
    c, a, b = y[0], y[1], y[2]
    return b * c * jnp.pi / (W * (1.0 + a * c))


def _hoop_stress(lam_r, lam_t, lam_z, gamma, m_theta, m_z, p: HGO):
    """sigma_thth - sigma_rr (MPa) of F with shear (arrays of one shape), shared law params:
    ``2 W_1 (lam_theta^2 + gamma^2 - lam_r^2) + 2 W_4 (F M)_theta^2`` (the (theta, theta) entry of
    ``sigma' = 2 W_1 F F^T + 2 W_4 (F M)(F M)`` less its (r, r) entry), with ``(W_1, W_4) = jax.grad`` of
    the law at the invariants (:func:`softjax.materials.quantity.invariant_derivatives`)."""
    I1, I4 = _invariants(lam_r, lam_t, lam_z, gamma, m_theta, m_z)
    W1, W4 = jax.vmap(lambda i1, i4: invariant_derivatives(_law, i1, i4, p))(jnp.ravel(I1), jnp.ravel(I4))
    W1, W4 = jnp.reshape(W1, jnp.shape(I1)), jnp.reshape(W4, jnp.shape(I4))
    if gamma is None:  # untwisted: no shear terms
        f_theta = m_theta * lam_t
        return 2.0 * W1 * (lam_t * lam_t - lam_r * lam_r) + 2.0 * W4 * f_theta * f_theta
    f_theta = m_theta * lam_t + m_z * gamma
    return 2.0 * W1 * (lam_t * lam_t + gamma * gamma - lam_r * lam_r) + 2.0 * W4 * f_theta * f_theta


def hoop_stress(lam, p_alpha, gamma=0.0, wale=0.0):
    """sigma_thth (MPa) with sigma_rr = 0 at stretches lam (3,) = (lam_r, lam_theta, lam_z) and shear gamma.

    Untwisted (``gamma = 0``, ``wale = 0``): ``sigma'_thth - sigma'_rr = 2 W_1 (lam_theta^2 - lam_r^2) +
    2 W_4 cos^2 alpha lam_theta^2``, equal to ``lam_theta dW~/dlam_theta`` with ``lam_r`` eliminated; in
    general :func:`_hoop_stress`. The invariant derivatives ``W_i = dW/dI_i`` come from ``jax.grad`` of the
    scalar law. ``p_alpha = (HGO params, alpha rad)``; ``wale`` rad (:func:`stiff_direction`).
    """
    p, alpha = p_alpha
    m_theta, m_z = stiff_direction(alpha, wale)
    return _hoop_stress(lam[0], lam[1], lam[2], gamma, m_theta, m_z, p)


def hoop_pressure(q, params: TextileParams, n_quad: int = N_QUAD):
    """"hoop" pressure (MPa) of the shape q (4,) or (5,), B.25/5.4 with its 1/(2 pi) on both terms:

    P = 1/(2 pi) sum_layers int sigma_thth ln(ro/ri) dTheta,  ro = ri + lam_r T (local current thickness),
    sigma_thth the Cauchy hoop stress of the sheared F (:func:`_hoop_stress`).
    """
    q = jnp.asarray(q)
    Ri, _ = radii(params)

    def half(h):
        lam_r, lam_t, lam_z, gamma = _half_kinematics(q, h)
        sig = _hoop_stress(lam_r, lam_t, lam_z, gamma, h.m_theta, h.m_z, h.mat)
        return jnp.sum(h.w * sig * jnp.log1p(lam_r * params.T / (q[1] * Ri)))

    return jnp.sum(jax.vmap(half)(_halves(params, n_quad))) / (2.0 * jnp.pi)


# ------------------------------------------------------------------------------------------------
# The untwisted system (t = 0, the twist equation dropped): the closed-form kernel of kernel.py
# ------------------------------------------------------------------------------------------------


def _untwisted_stationarity(y, params: TextileParams, n_quad: int = N_QUAD):
    """:func:`stationarity` of the untwisted unknowns y = (c, a, b, k, lam_hat) (4,): grad U/U_s on
    (c, a, b, k) by the chain rule through the stretches, less lam_hat grad V/V_s (closed form), with
    the closed-form Jacobian (:func:`softjax.textile.kernel.system`)."""
    return kernel.system(y, untwisted_rule(params, n_quad), 0.0, "energy")[:4]


def _untwisted_hoop_pressure(q, params: TextileParams, n_quad: int = N_QUAD):
    """:func:`hoop_pressure` of an untwisted shape q (4,) (:func:`softjax.textile.kernel.terms`)."""
    return kernel.terms(q, untwisted_rule(params, n_quad), second=False).p_hoop


def _untwisted_twist_stiffness(q, params: TextileParams, n_quad: int = N_QUAD):
    """d^2(U/U_s)/dt^2 at t = 0 of an untwisted shape q (4,) on a layout without shear coupling: the
    t-t entry of the Hessian of :func:`stability` (its t row and column are otherwise exactly 0 there).

    ``gamma = a t b/(1 + a c)``; at gamma = 0 and m_theta m_z = 0, dI1/dgamma = dI4/dgamma = 0,
    d^2I1/dgamma^2 = 2 and d^2I4/dgamma^2 = 2 m_z^2, so d^2W/dt^2 = (2 W_1 + 2 W_4 m_z^2) (ab/(1+ac))^2."""
    return kernel.terms(q, untwisted_rule(params, n_quad)).twist


def _untwisted_hessian(y, params: TextileParams, n_quad: int = N_QUAD):
    """(H (5, 5) symmetric, g (5,)) of the untwisted unknowns y (5,): the Hessian of (U - lam V)/U_s on
    (c, a, b, k, t) at t = 0 (the (c, a, b, k) block in closed form, the twist stiffness, exact zeros
    between) and grad V/V_s (t entry 0); :func:`kernel.terms` once for both."""
    q, lam = y[:4], y[4]
    t = kernel.terms(q, untwisted_rule(params, n_quad))
    _, gV, HV = kernel.volume_ratio_derivatives(q)
    H4 = t.HU - lam * HV
    H = jnp.zeros((N_SHAPE, N_SHAPE), H4.dtype).at[:4, :4].set(0.5 * (H4 + H4.T)).at[4, 4].set(t.twist)
    return H, jnp.concatenate([gV, jnp.zeros(1, H4.dtype)]), t


# ------------------------------------------------------------------------------------------------
# Residuals (y = (c, a, b, k, t, lam_hat); lam_hat = energy pressure / P_s)
# ------------------------------------------------------------------------------------------------


def _checked(y, twist: bool):
    """The unknowns of the system: (6,) for ``twist`` (an untwisted (5,) read with t = 0), else the
    untwisted (5,) (a (6,) y is refused: its twist would be dropped silently)."""
    if twist:
        return unknowns(y)
    y = jnp.asarray(y)
    if y.shape[-1] != N_SHAPE:
        raise ValueError(f"twist=False takes the untwisted unknowns (c, a, b, k, lam_hat) (5,), got shape "
                         f"{y.shape}")
    return y


def stationarity(y, params: TextileParams, n_quad: int = N_QUAD, twist: bool = True):
    """grad U/U_s - lam_hat grad V/V_s (5,): stationarity of U - P V on the family, P = lam_hat P_s.

    Its t entry is the end torque (over U_s): zero, the ends free to turn (the pressure does no work
    on the twist, V does not depend on t). ``twist=False`` (static): y the untwisted (5,), t held at 0,
    the gradient on (c, a, b, k) only (4,) (the module docstring: the same numbers where
    :func:`untwisted_layout`)."""
    y = _checked(y, twist)
    if not twist:
        return _untwisted_stationarity(y, params, n_quad)
    U_s, V_s, _ = scales(params)
    q = y[:-1]
    gU = jax.grad(lambda q_: energy(q_, params, n_quad))(q) / U_s
    gV = jax.grad(volume)(q, params) / V_s
    return gU - y[-1] * gV


def volume_residual(y, args, n_quad: int = N_QUAD, twist: bool = True):
    """Volume control, args = (params, v0): stationarity and V/(pi Ri^2 L) = v0. (6,); ``twist=False``
    (static): the untwisted system (5,) in y (5,) (:func:`stationarity`), its Jacobian in closed form
    (:func:`softjax.textile.kernel.system`)."""
    params, v0 = args
    y = _checked(y, twist)
    if not twist:
        return kernel.system(y, untwisted_rule(params, n_quad), v0, "volume")
    _, V_s, _ = scales(params)
    last = volume(y[:-1], params) / V_s - v0
    return jnp.concatenate([stationarity(y, params, n_quad, twist), last[None]])


def pressure_residual(y, args, definition: str = "hoop", n_quad: int = N_QUAD, twist: bool = True):
    """Pressure control, args = (params, P MPa); ``definition`` static. (6,); ``twist=False`` (static):
    the untwisted system (5,) in y (5,) (:func:`stationarity`), its Jacobian in closed form
    (:func:`softjax.textile.kernel.system`).

    "hoop": stationarity (the volume-path equations) and P_hoop(q) = P, the volume free;
    "energy": stationarity and lam = P, i.e. grad (U - P V) = 0.
    """
    params, P = args
    y = _checked(y, twist)
    check_definition(definition)
    if not twist:
        return kernel.system(y, untwisted_rule(params, n_quad), P, definition)
    _, _, P_s = scales(params)
    if definition == "hoop":
        last = (hoop_pressure(y[:-1], params, n_quad) - P) / P_s
    else:
        last = y[-1] - P / P_s
    return jnp.concatenate([stationarity(y, params, n_quad, twist), last[None]])


def pressures(y, params: TextileParams, n_quad: int = N_QUAD):
    """(p_hoop, p_energy) in MPa of a state y (6,) (or the untwisted (5,))."""
    y = unknowns(y)
    _, _, P_s = scales(params)
    return hoop_pressure(y[:N_SHAPE], params, n_quad), y[N_SHAPE] * P_s


def load(y, params: TextileParams, definition: str = "hoop", n_quad: int = N_QUAD):
    """The pressure (MPa) of state y (6,) (or the untwisted (5,): the hoop pressure by its closed-form
    kernel, :func:`_untwisted_hoop_pressure`) under ``definition`` (static)."""
    if check_definition(definition) == "hoop" and jnp.shape(y)[-1] == N_SHAPE:
        return _untwisted_hoop_pressure(jnp.asarray(y)[:4], params, n_quad)
    y = unknowns(y)
    if definition == "hoop":
        return hoop_pressure(y[:N_SHAPE], params, n_quad)
    _, _, P_s = scales(params)
    return y[N_SHAPE] * P_s


def _stability_matrices(y, params: TextileParams, n_quad: int, twist: bool):
    """(H (5, 5) symmetrised, g (5,) unit normal of the volume constraint) of :func:`stability`."""
    _, V_s, _ = scales(params)
    if twist:
        y = unknowns(y)
        lam = y[N_SHAPE:]
        H = jax.jacfwd(lambda q: stationarity(jnp.concatenate([q, lam]), params, n_quad))(y[:N_SHAPE])
        H = 0.5 * (H + H.T)
        g = jax.grad(volume)(y[:N_SHAPE], params) / V_s
    else:
        H, g, _ = _untwisted_hessian(_checked(y, False), params, n_quad)
    return H, g / jnp.linalg.norm(g)


def _projected(H, g):
    """(H projected on g^perp plus ``shift g g^T``, the eigenvalue tolerance) of :func:`stability`."""
    Pm = jnp.eye(N_SHAPE) - jnp.outer(g, g)
    shift = 1.0 + jnp.linalg.norm(H)
    return Pm @ H @ Pm + shift * jnp.outer(g, g), 1e-9 * shift


def stability(y, params: TextileParams, n_quad: int = N_QUAD, twist: bool = True):
    """(constrained_min, stable_pc, min_eig_projected, min_eig_full) of a state y (6,) (or (5,)).

    H = Hessian of (U - lam V)/U_s on q = (c, a, b, k, t) (the Jacobian of :func:`stationarity`,
    symmetrised). constrained_min: H projected on the tangent space of V (grad V)^perp is positive
    definite (a minimum of U at fixed V, i.e. stable under volume control); stable_pc: H itself is
    positive definite (a minimum of U - lam V: stable under pressure control at the state's
    work-conjugate pressure lam; on a path it is constrained_min plus dlam/dV > 0).

    ``twist=False`` (static): y the untwisted (5,) on a layout without shear coupling; the same 5 x 5 H,
    assembled from the untwisted kernel's closed-form Hessian on (c, a, b, k) and the twist stiffness
    (:func:`_untwisted_twist_stiffness`; the t row and column are exactly 0 otherwise), so the twist
    direction is still tested.
    """
    H, g = _stability_matrices(y, params, n_quad, twist)
    Hp, tol = _projected(H, g)
    e_proj = jnp.linalg.eigvalsh(Hp)
    e_full = jnp.linalg.eigvalsh(H)
    return e_proj[0] > tol, e_full[0] > tol, e_proj[0], e_full[0]


def _smallest_eigenvalue_above(M, tol):
    """Whether the smallest eigenvalue of the symmetric M (n, n) exceeds ``tol`` (bool): M - tol I is
    positive definite, i.e. every pivot of its unpivoted Cholesky (LDL^T) elimination is positive
    (Sylvester). The flags of :func:`stability` without an eigensolver: a few dozen flops against a
    LAPACK call per matrix (they can differ only where the smallest eigenvalue equals ``tol`` to
    rounding)."""
    A = M - tol * jnp.eye(M.shape[-1], dtype=M.dtype)
    ok = jnp.asarray(True)
    for j in range(M.shape[-1]):  # static size: unrolled
        d = A[j, j]
        ok = ok & (d > 0.0)
        l = A[j + 1:, j] / jnp.where(d > 0.0, d, 1.0)  # noqa: E741
        A = A.at[j + 1:, j + 1:].add(-l[:, None] * A[j, j + 1:][None, :])
    return ok


def _stability_flags(y, params: TextileParams, n_quad: int, twist: bool):
    """(constrained_min, stable_pc) of :func:`stability` (the same tests), by
    :func:`_smallest_eigenvalue_above`."""
    H, g = _stability_matrices(y, params, n_quad, twist)
    Hp, tol = _projected(H, g)
    return _smallest_eigenvalue_above(Hp, tol), _smallest_eigenvalue_above(H, tol)


def admissible(y, params: TextileParams, v_max=jnp.inf, n_quad: int = N_QUAD):
    """Whether the state y (6,) (or the untwisted (5,)) is physically possible and inside the traced range.

    True when y is finite, a > 0, b > 0, 0 < k < 2, every diagonal stretch (lam_r, lam_theta, lam_z)
    is positive at every quadrature point of both layers (then det F = 1 with the shear too), and
    V/(pi Ri^2 L) <= ``v_max``. Jittable; a bool array.
    """
    y = unknowns(y)
    q = y[:N_SHAPE]
    # the stretches are even in x on each half (the folded rule): its points are all the points' values
    lam = jax.vmap(lambda h: jnp.stack(jnp.broadcast_arrays(*_half_kinematics(q, h)[:3]), axis=-1))(
        _halves(params, n_quad))
    return _admissible(y, jnp.all(lam > 0.0), v_max)


def _admissible(y, positive, v_max):
    """:func:`admissible` of y (6,) given whether every stretch is positive at every point."""
    a, b, k = y[1], y[2], y[3]
    return (jnp.all(jnp.isfinite(y)) & positive & (a > 0.0) & (b > 0.0) & (k > 0.0) & (k < 2.0)
            & (volume_ratio(y) <= v_max))


class TextileState(NamedTuple):
    """One textile actuator state, internal units (batched: leading axes on every field).

    c, a, b, k, t: the unknowns (c = Ri/rho, a = ri/Ri, b = l_t/L, k, t = tau Ri); rho (mm, +inf when
    straight); ri (mm); l_t (mm, outer line theta = pi); psi (rad) = l_t/(rho + ri) =
    b L c/(Ri (1 + a c)), the bend (curvature times centre-line length); psi_per_L (rad/mm);
    tau (rad/mm): twist per unit deformed centre-line length (the torsion of the helical centre line,
    positive right-handed about the axis, as the tube's tau); twist (rad) = tau times the centre-line
    length = t b L/(Ri (1 + a c)), the turn of the far end section about the centre line; twist_per_L
    (rad/mm) = twist/L, per unit reference length (a segment of reference length l turns by
    twist_per_L l); ri_over_Ri; volume (mm^3); v_ratio = V/(pi Ri^2 L); p_hoop, p_energy (MPa);
    constrained_min (minimum of U at fixed V); y: (6,) the raw unknowns (c, a, b, k, t, lam_hat) for
    warm starts; and the status fields of :data:`softjax.core.contract.STATUS_FIELDS`: converged,
    residual_norm, iterations (of the root solve), stable (stable under pressure control, see
    :func:`stability`), admissible (:func:`admissible`, and inside the range the limit search
    covered), ok (all of these and below the limit point, see :mod:`softjax.textile.equilibrium`).
    """

    c: jax.Array
    a: jax.Array
    b: jax.Array
    k: jax.Array
    t: jax.Array
    rho: jax.Array
    ri: jax.Array
    l_t: jax.Array
    psi: jax.Array
    psi_per_L: jax.Array
    tau: jax.Array
    twist: jax.Array
    twist_per_L: jax.Array
    ri_over_Ri: jax.Array
    volume: jax.Array
    v_ratio: jax.Array
    p_hoop: jax.Array
    p_energy: jax.Array
    constrained_min: jax.Array
    y: jax.Array
    converged: jax.Array
    residual_norm: jax.Array
    iterations: jax.Array
    stable: jax.Array
    admissible: jax.Array
    ok: jax.Array


def make_state(y, params: TextileParams, converged, residual_norm, iterations, below_limit, v_max=jnp.inf,
               covered=True, n_quad: int = N_QUAD, twist: bool = True) -> TextileState:
    """Assemble a :class:`TextileState` from unknowns y (6,) (single state; vmap for batches).

    Parameters
    ----------
    y : array, shape (6,) or (5,)
        (c, a, b, k, t, lam_hat), or the untwisted (c, a, b, k, lam_hat) (read with t = 0).
    params : TextileParams
    converged, residual_norm, iterations
        Of the root solve that produced ``y``.
    below_limit : bool
        The state lies on the loaded branch below the limit point (part of ``ok``).
    v_max : float
        Largest V/(pi Ri^2 L) the limit search covered (part of ``admissible``).
    covered : bool
        The requested pressure lies inside the range the limit search covered (part of ``admissible``).
    n_quad : int
        Gauss-Legendre points per textile half (static).
    twist : bool
        Static: False when ``y`` came from the untwisted system (``twist=False`` of the residuals, t held
        at 0); then ``admissible`` also requires :func:`untwisted_layout` (a knit that couples stretch
        and shear twists, and its untwisted solution is not its state). ``stable`` always includes the
        twist direction (the 5 x 5 Hessian at t = 0).

    Returns
    -------
    TextileState
        With ``stable`` and ``admissible`` evaluated at ``y`` and
        ``ok = ok_flag(converged, stable, admissible, below_limit)``.
    """
    y5 = None if twist else _checked(y, False)
    y = unknowns(y)
    Ri, _ = radii(params)
    c, a, b, k, t = y[0], y[1], y[2], y[3], y[4]
    straight = c == 0.0
    c_safe = jnp.where(straight, 1.0, c)
    rho = jnp.where(straight, jnp.inf, Ri / c_safe)
    psi = b * params.L * c / (Ri * (1.0 + a * c))  # curvature c/Ri times the centre-line length
    turn = b * params.L * t / (Ri * (1.0 + a * c))  # torsion t/Ri times the centre-line length
    if twist:
        p_h, p_e = pressures(y, params, n_quad)
        cmin, stable_pc = _stability_flags(y, params, n_quad, True)
        positive = None
    else:
        # one pass of the untwisted kernel: the Hessian, the twist stiffness, the hoop pressure and the
        # stretches' signs
        H, g, terms = _untwisted_hessian(y5, params, n_quad)
        p_h, p_e = terms.p_hoop, y5[4] * scales(params)[2]
        Hp, tol = _projected(H, g / jnp.linalg.norm(g))
        cmin, stable_pc = _smallest_eigenvalue_above(Hp, tol), _smallest_eigenvalue_above(H, tol)
        positive = terms.positive
    stable = stable_pc & cmin
    converged = jnp.asarray(converged, bool)
    adm = (admissible(y, params, v_max, n_quad) if positive is None else _admissible(y, positive, v_max)) \
        & jnp.asarray(covered, bool)
    if not twist:
        adm = adm & untwisted_layout(params)
    ok = ok_flag(converged, stable, adm, below_limit)
    return TextileState(
        c, a, b, k, t, rho, a * Ri, b * params.L, psi, psi / params.L, t / Ri, turn, turn / params.L, a,
        volume(y[:N_SHAPE], params), volume_ratio(y), p_h, p_e, cmin, y, converged,
        jnp.asarray(residual_norm, float), jnp.asarray(iterations, jnp.int32), stable, adm, ok,
    )
