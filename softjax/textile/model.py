"""Textile bending actuator (docs/physics.md section 4, thesis B.4): parameters, energy, volume, pressures.

Reference: a cylinder of inner radius Ri = W/pi, outer Ro = Ri + T, length L; the bottom (low-stretch)
textile on Theta in [-pi/2, pi/2), the top (high-stretch) on [pi/2, 3pi/2). Deformed: a torus segment
described by ``q = (c, a, b, k)`` with the curvature ``c = Ri/rho``, ``a = ri/Ri``, ``b = l_t/L`` and the
bottom's share ``k`` of the circumference; the reference state is ``q = (0, 1, 1, 1)`` and the straight
tube (``c = 0``) is a regular point: every geometric quantity is written in terms of ``c``.

    theta = k Theta (bottom),  theta = pi + (2 - k) (pi/2) x  (top, Theta = pi + (pi/2) x)     (B.23)
    lam_z = b (1 - a c cos theta) / (1 + a c),   lam_theta = k a | (2 - k) a,   lam_r = 1/(lam_theta lam_z)
    U = L (Ro^2 - Ri^2)/2 int W dTheta   (B.18),        V = pi Ri^2 L a^2 b / (1 + a c)

The stiff direction of each textile is an angle ``alpha`` from the hoop direction (the convention of
docs/physics.md): ``I4 = cos^2 alpha lam_theta^2 + sin^2 alpha lam_z^2`` (the deformation is principal in
(r, theta, z), so no shear enters). ``alpha = 0``: course = circumferential (the top textile),
``alpha = pi/2``: wale = axial (the bottom). Keeping it an array leaf keeps the params differentiable.

The integrals over Theta use the ``n_quad``-point Gauss-Legendre rule of
:func:`softjax.core.quadrature.reference_rule` on each textile half (a static Python int, default
:data:`N_QUAD`). The pressure ``definition`` ("hoop" | "energy") is a static string.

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
from softjax.materials import HGO, hgo
from softjax.materials.quantity import invariant_derivatives

N_QUAD = 16  # Gauss-Legendre points per textile half (the integrand is smooth in Theta)
DEFINITIONS = ("hoop", "energy")


class TextileParams(NamedTuple):
    """Textile actuator parameters, internal units; every leaf is a differentiable array.

    W: flat chamber width (mm), Ri = W/pi; L: length (mm); T: composite thickness (mm);
    top, bottom: :class:`softjax.materials.HGO` (C, k1 MPa; k2); top_alpha, bottom_alpha: stiff
    direction of each textile, rad from the hoop direction (0 = course/circumferential,
    pi/2 = wale/axial).
    """

    W: jax.Array
    L: jax.Array
    T: jax.Array
    top: HGO
    bottom: HGO
    top_alpha: jax.Array
    bottom_alpha: jax.Array


def check_definition(definition: str) -> str:
    """Return ``definition`` if it is "hoop" or "energy", else raise ``ValueError`` naming it."""
    if definition not in DEFINITIONS:
        raise ValueError(f"definition = {definition!r} must be 'hoop' or 'energy'")
    return definition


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


def _points(params: TextileParams, n_quad: int = N_QUAD):
    """Gauss points of both halves at once: (x (2n,), weights (2n,) in dTheta, is_top (2n,) bool,
    per-point HGO params, per-point stiff angle). Bottom: Theta = (pi/2) x; top: Theta = pi + (pi/2) x."""
    X, WQ = reference_rule(n_quad)
    x = jnp.concatenate([jnp.asarray(X), jnp.asarray(X)])
    w = (jnp.pi / 2.0) * jnp.concatenate([jnp.asarray(WQ), jnp.asarray(WQ)])
    top = jnp.arange(2 * n_quad) >= n_quad
    mat = HGO(*(jnp.where(top, t, b) for t, b in zip(params.top, params.bottom)))
    alpha = jnp.where(top, params.top_alpha, params.bottom_alpha)
    return x, w, top, mat, alpha


class _Halves(NamedTuple):
    """Both textile halves at their Gauss points, stacked on a leading axis of 2 (bottom, top):
    reference points ``x`` (2, n) in [-1, 1], weights ``w`` (2, n) in dTheta (rad), ``top`` (2,)
    0 / 1, ``sgn`` (2,) = dtheta-share / dk (+1 bottom, -1 top), the HGO law parameters and stiff
    angles (2,). One material per half: the per-point work carries no per-point material selects."""

    x: jax.Array
    w: jax.Array
    top: jax.Array
    sgn: jax.Array
    mat: HGO
    alpha: jax.Array


def _halves(params: TextileParams, n_quad: int = N_QUAD) -> _Halves:
    """The :class:`_Halves` of ``params`` (the same points and weights as :func:`_points`)."""
    X, WQ = reference_rule(n_quad)
    x, w = jnp.asarray(X), (jnp.pi / 2.0) * jnp.asarray(WQ)
    two = lambda b, t: jnp.stack([jnp.asarray(b, float), jnp.asarray(t, float)])  # noqa: E731
    return _Halves(jnp.stack([x, x]), jnp.stack([w, w]), jnp.array([0.0, 1.0]), jnp.array([1.0, -1.0]),
                   HGO(*(two(b, t) for b, t in zip(params.bottom, params.top))),
                   two(params.bottom_alpha, params.top_alpha))


def _half_stretches(q, h: _Halves):
    """(lam_r (n,), lam_theta (scalar: uniform on a half), lam_z (n,)) on ONE half (``h`` unstacked,
    as under ``vmap``): the share ``s = 2 top + sgn k`` (``k`` bottom, ``2 - k`` top) and
    ``theta = pi top + s (pi/2) x`` reproduce :func:`stretches` to the last bit."""
    c, a, b, k = q[0], q[1], q[2], q[3]
    share = 2.0 * h.top + h.sgn * k
    theta = jnp.pi * h.top + share * (jnp.pi / 2.0) * h.x
    lam_t = share * a
    lam_z = b * (1.0 - a * c * jnp.cos(theta)) / (1.0 + a * c)
    return 1.0 / (lam_t * lam_z), lam_t, lam_z


def stretches(q, x, top):
    """(lam_r, lam_theta, lam_z) at reference points ``x`` (n,) of the bottom (top False) or top half.

    Parameters
    ----------
    q : array, shape (4,)
        (c, a, b, k).
    x : array, shape (n,)
        Reference points in [-1, 1] of each half (Theta = (pi/2) x bottom, pi + (pi/2) x top).
    top : array of bool, shape (n,)
        Which half each point lies on.

    Returns
    -------
    array, shape (n, 3)
        Principal stretches (lam_r, lam_theta, lam_z), dimensionless.
    """
    c, a, b, k = q[0], q[1], q[2], q[3]
    theta = jnp.where(top, jnp.pi + (2.0 - k) * (jnp.pi / 2.0) * x, k * (jnp.pi / 2.0) * x)
    lam_t = jnp.where(top, 2.0 - k, k) * a
    lam_z = b * (1.0 - a * c * jnp.cos(theta)) / (1.0 + a * c)
    return jnp.stack([1.0 / (lam_t * lam_z), lam_t, lam_z], axis=-1)


def section_stretches(q, params: TextileParams, n_quad: int = N_QUAD):
    """Principal stretches (2 n_quad, 3) at the quadrature points of both layers (bottom, then top)."""
    lam = jax.vmap(lambda h: jnp.stack(jnp.broadcast_arrays(*_half_stretches(q, h)), axis=-1))(
        _halves(params, n_quad))
    return jnp.reshape(lam, (-1, 3))


def _invariants(lam_r, lam_t, lam_z, alpha):
    """I1 and I4 (arrays of the stretches' shape) of the principal deformation, stiff direction at
    ``alpha`` from the hoop direction: ``I4 = cos^2 alpha lam_theta^2 + sin^2 alpha lam_z^2``."""
    I1 = lam_r * lam_r + lam_t * lam_t + lam_z * lam_z
    return I1, jnp.cos(alpha) ** 2 * lam_t**2 + jnp.sin(alpha) ** 2 * lam_z**2


def _law(I1, I4, p: HGO):
    """The HGO law at one point (scalar ``I1``, ``I4``; one stiff direction)."""
    return hgo(I1, I4[None], p)


def _w_of_stretches(lam, p_alpha):
    """HGO energy (MPa) of principal stretches lam = (lam_r, lam_theta, lam_z) (3,)."""
    p, alpha = p_alpha
    return _law(*_invariants(lam[0], lam[1], lam[2], alpha), p)


def _half_energy(q, h: _Halves):
    """int W dTheta over one half (MPa rad): Gauss-Legendre sum of the law at the points' invariants."""
    I1, I4 = _invariants(*_half_stretches(q, h), h.alpha)
    return jnp.sum(h.w * jax.vmap(_law, in_axes=(0, 0, None))(I1, I4, h.mat))


def energy_integral(q, params: TextileParams, n_quad: int = N_QUAD):
    """u = int_{-pi/2}^{3pi/2} W(Theta) dTheta (MPa*rad), Gauss-Legendre per half."""
    return jnp.sum(jax.vmap(lambda h: _half_energy(q, h))(_halves(params, n_quad)))


def energy(q, params: TextileParams, n_quad: int = N_QUAD):
    """Stored energy U (N*mm) of the state q = (c, a, b, k) (4,): U = L (Ro^2 - Ri^2)/2 int W dTheta."""
    Ri, Ro = radii(params)
    return params.L * (Ro**2 - Ri**2) / 2.0 * energy_integral(q, params, n_quad)


def volume_ratio(q):
    """v = V/(pi Ri^2 L) = a^2 b/(1 + a c) (dimensionless; 1 at the reference)."""
    c, a, b = q[0], q[1], q[2]
    return a * a * b / (1.0 + a * c)


def volume(q, params: TextileParams):
    """Enclosed volume V = pi ri^2 l_t rho/(rho + ri) = pi Ri^2 L a^2 b/(1 + a c) (mm^3)."""
    Ri, _ = radii(params)
    return jnp.pi * Ri**2 * params.L * volume_ratio(q)


def bend_per_length(W, y):
    """omega = psi/L (rad/mm) of unknowns y = (c, a, b, k, ...) at width W (mm).

    psi/L = b c/(Ri (1 + a c)), Ri = W/pi (docs/physics.md section 4); it does not depend on L.
    """
    c, a, b = y[0], y[1], y[2]
    return b * c * jnp.pi / (W * (1.0 + a * c))


def _hoop_stress(lam_r, lam_t, lam_z, alpha, p: HGO):
    """sigma_thth - sigma_rr (MPa) of principal stretches (arrays of one shape), shared law params:
    ``2 W_1 (lam_theta^2 - lam_r^2) + 2 W_4 cos^2 alpha lam_theta^2`` with ``(W_1, W_4) = jax.grad``
    of the law at the invariants (:func:`softjax.materials.quantity.invariant_derivatives`)."""
    I1, I4 = _invariants(lam_r, lam_t, lam_z, alpha)
    W1, W4 = jax.vmap(lambda i1, i4: invariant_derivatives(_law, i1, i4, p))(jnp.ravel(I1), jnp.ravel(I4))
    W1, W4 = jnp.reshape(W1, jnp.shape(I1)), jnp.reshape(W4, jnp.shape(I4))
    lt2 = lam_t * lam_t
    return 2.0 * W1 * (lt2 - lam_r * lam_r) + 2.0 * W4 * jnp.cos(alpha) ** 2 * lt2


def hoop_stress(lam, p_alpha):
    """sigma_thth (MPa) with sigma_rr = 0 at principal stretches lam (3,) = (lam_r, lam_theta, lam_z).

    ``sigma'_thth - sigma'_rr = 2 W_1 (lam_theta^2 - lam_r^2) + 2 W_4 cos^2 alpha lam_theta^2``, the
    invariant derivatives ``W_i = dW/dI_i`` by ``jax.grad`` of the scalar law (equal to
    ``lam_theta dW~/dlam_theta`` with ``lam_r`` eliminated). ``p_alpha = (HGO params, alpha rad)``.
    """
    p, alpha = p_alpha
    return _hoop_stress(lam[0], lam[1], lam[2], alpha, p)


def hoop_pressure(q, params: TextileParams, n_quad: int = N_QUAD):
    """"hoop" pressure (MPa), B.25/5.4 with its 1/(2 pi) on both terms:

    P = 1/(2 pi) sum_layers int sigma_thth ln(ro/ri) dTheta,  ro = ri + lam_r T (local current thickness).
    """
    Ri, _ = radii(params)

    def half(h):
        lam_r, lam_t, lam_z = _half_stretches(q, h)
        sig = _hoop_stress(lam_r, lam_t, lam_z, h.alpha, h.mat)
        return jnp.sum(h.w * sig * jnp.log1p(lam_r * params.T / (q[1] * Ri)))

    return jnp.sum(jax.vmap(half)(_halves(params, n_quad))) / (2.0 * jnp.pi)


# ------------------------------------------------------------------------------------------------
# Residuals (y = (c, a, b, k, lam_hat); lam_hat = energy pressure / P_s)
# ------------------------------------------------------------------------------------------------


def stationarity(y, params: TextileParams, n_quad: int = N_QUAD):
    """grad U/U_s - lam_hat grad V/V_s (4,): stationarity of U - P V on the family, P = lam_hat P_s."""
    U_s, V_s, _ = scales(params)
    q = y[:4]
    gU = jax.grad(lambda q_: energy(q_, params, n_quad))(q) / U_s
    gV = jax.grad(volume)(q, params) / V_s
    return gU - y[4] * gV


def volume_residual(y, args, n_quad: int = N_QUAD):
    """Volume control, args = (params, v0): stationarity and V/(pi Ri^2 L) = v0. (5,)"""
    params, v0 = args
    _, V_s, _ = scales(params)
    return jnp.concatenate([stationarity(y, params, n_quad), (volume(y[:4], params) / V_s - v0)[None]])


def pressure_residual(y, args, definition: str = "hoop", n_quad: int = N_QUAD):
    """Pressure control, args = (params, P MPa); ``definition`` static. (5,)

    "hoop": stationarity (the volume-path equations) and P_hoop(q) = P, the volume free;
    "energy": stationarity and lam = P, i.e. grad (U - P V) = 0.
    """
    params, P = args
    _, _, P_s = scales(params)
    if check_definition(definition) == "hoop":
        last = (hoop_pressure(y[:4], params, n_quad) - P) / P_s
    else:
        last = y[4] - P / P_s
    return jnp.concatenate([stationarity(y, params, n_quad), last[None]])


def pressures(y, params: TextileParams, n_quad: int = N_QUAD):
    """(p_hoop, p_energy) in MPa of a state y (5,)."""
    _, _, P_s = scales(params)
    return hoop_pressure(y[:4], params, n_quad), y[4] * P_s


def load(y, params: TextileParams, definition: str = "hoop", n_quad: int = N_QUAD):
    """The pressure (MPa) of state y (5,) under ``definition`` (static)."""
    if check_definition(definition) == "hoop":
        return hoop_pressure(y[:4], params, n_quad)
    _, _, P_s = scales(params)
    return y[4] * P_s


def stability(y, params: TextileParams, n_quad: int = N_QUAD):
    """(constrained_min, stable_pc, min_eig_projected, min_eig_full).

    H = Hessian of (U - lam V)/U_s on q (the Jacobian of :func:`stationarity`, symmetrised).
    constrained_min: H projected on the tangent space of V (grad V)^perp is positive definite (a
    minimum of U at fixed V, i.e. stable under volume control); stable_pc: H itself is positive
    definite (a minimum of U - lam V: stable under pressure control at the state's work-conjugate
    pressure lam; on a path it is constrained_min plus dlam/dV > 0).
    """
    H = jax.jacfwd(lambda q: stationarity(jnp.concatenate([q, y[4:5]]), params, n_quad))(y[:4])
    H = 0.5 * (H + H.T)
    _, V_s, _ = scales(params)
    g = jax.grad(volume)(y[:4], params) / V_s
    g = g / jnp.linalg.norm(g)
    Pm = jnp.eye(4) - jnp.outer(g, g)
    shift = 1.0 + jnp.linalg.norm(H)
    e_proj = jnp.linalg.eigvalsh(Pm @ H @ Pm + shift * jnp.outer(g, g))
    e_full = jnp.linalg.eigvalsh(H)
    tol = 1e-9 * shift
    return e_proj[0] > tol, e_full[0] > tol, e_proj[0], e_full[0]


def admissible(y, params: TextileParams, v_max=jnp.inf, n_quad: int = N_QUAD):
    """Whether the state y (5,) is physically possible and inside the traced volume range.

    True when y is finite, a > 0, b > 0, 0 < k < 2, every principal stretch (lam_r, lam_theta,
    lam_z) is positive at every quadrature point of both layers, and V/(pi Ri^2 L) <= ``v_max``.
    Jittable; a bool array.
    """
    q = y[:4]
    lam = section_stretches(q, params, n_quad)
    a, b, k = q[1], q[2], q[3]
    return (jnp.all(jnp.isfinite(y)) & jnp.all(lam > 0.0) & (a > 0.0) & (b > 0.0) & (k > 0.0) & (k < 2.0)
            & (volume_ratio(q) <= v_max))


class TextileState(NamedTuple):
    """One textile actuator state, internal units (batched: leading axes on every field).

    c, a, b, k: the unknowns (c = Ri/rho, a = ri/Ri, b = l_t/L, k); rho (mm, +inf when straight);
    ri (mm); l_t (mm, outer line theta = pi); psi (rad) = l_t/(rho + ri) = b L c/(Ri (1 + a c));
    psi_per_L (rad/mm); ri_over_Ri; volume (mm^3); v_ratio = V/(pi Ri^2 L); p_hoop, p_energy (MPa);
    constrained_min (minimum of U at fixed V); y: (5,) the raw unknowns (c, a, b, k, lam_hat) for
    warm starts; and the status fields of :data:`softjax.core.contract.STATUS_FIELDS`: converged,
    residual_norm, iterations (of the root solve), stable (stable under pressure control, see
    :func:`stability`), admissible (:func:`admissible`, and inside the range the limit search
    covered), ok (all of these and below the limit point, see :mod:`softjax.textile.api`).
    """

    c: jax.Array
    a: jax.Array
    b: jax.Array
    k: jax.Array
    rho: jax.Array
    ri: jax.Array
    l_t: jax.Array
    psi: jax.Array
    psi_per_L: jax.Array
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
               covered=True, n_quad: int = N_QUAD) -> TextileState:
    """Assemble a :class:`TextileState` from unknowns y (5,) (single state; vmap for batches).

    Parameters
    ----------
    y : array, shape (5,)
        (c, a, b, k, lam_hat).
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

    Returns
    -------
    TextileState
        With ``stable`` and ``admissible`` evaluated at ``y`` and
        ``ok = ok_flag(converged, stable, admissible, below_limit)``.
    """
    Ri, _ = radii(params)
    c, a, b, k = y[0], y[1], y[2], y[3]
    straight = c == 0.0
    c_safe = jnp.where(straight, 1.0, c)
    rho = jnp.where(straight, jnp.inf, Ri / c_safe)
    psi = b * params.L * c / (Ri * (1.0 + a * c))
    p_h, p_e = pressures(y, params, n_quad)
    cmin, stable_pc, _, _ = stability(y, params, n_quad)
    stable = stable_pc & cmin
    converged = jnp.asarray(converged, bool)
    adm = admissible(y, params, v_max, n_quad) & jnp.asarray(covered, bool)
    ok = ok_flag(converged, stable, adm, below_limit)
    return TextileState(
        c, a, b, k, rho, a * Ri, b * params.L, psi, psi / params.L, a, volume(y[:4], params),
        volume_ratio(y[:4]), p_h, p_e, cmin, y, converged, jnp.asarray(residual_norm, float),
        jnp.asarray(iterations, jnp.int32), stable, adm, ok,
    )
