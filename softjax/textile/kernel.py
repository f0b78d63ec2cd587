"""The untwisted textile kernel: residual and Jacobian of the 5-unknown system in closed form, one pass.

The untwisted system of :mod:`softjax.textile.model` (``twist=False``: t held at 0, unknowns
``y = (c, a, b, k, lam_hat)``) integrates the reduced energy ``w(lam_theta, lam_z) = W(I1, I4)`` of the
law ``W`` (:func:`law`) with ``lam_r = 1/(lam_theta lam_z)`` eliminated,

    I1 = lam_r^2 + lam_theta^2 + lam_z^2,   I4 = m_theta^2 lam_theta^2 + m_z^2 lam_z^2,

over both textile halves. ``(W_1, W_4)`` come from ``jax.grad`` of the scalar law and their derivatives
along the stretches from one forward-mode pass through that gradient
(:func:`softjax.materials.quantity.invariant_derivatives`); the invariants' stretch derivatives are
written out. The kinematics have a structure that keeps the per-point work independent of the number
of unknowns. On a half of share ``s`` (``k`` bottom, ``2 - k`` top; ``sgn = ds/dk = +-1``) with
``u = a c``, ``D = 1 + u``, ``theta = pi top + s phi`` (``phi = (pi/2) x``, ``dtheta/dk = sgn phi``):

    lam_theta = s a                          (uniform on the half)
    lam_z     = b (1 - u cos theta)/D
    d lam_z/dq    = v0 + e1 v1 + e2 v2       e1 = 1 + cos theta, e2 = phi sin theta, e3 = phi^2 cos theta
    d2 lam_z/dq2  = e1 Q1 + e2 Q2 + e3 Q3    (v_i (4,), Q_i (4, 4): functions of the state only)

so the gradient and Hessian of ``U`` on ``q = (c, a, b, k)`` (and of the hoop pressure) are small
state-only combinations of a few weighted moments ``sum_j w_j f_j e_j...`` of per-point scalars
(``dw/dlam_z``, ``d2w/dlam_z2``, ...): :func:`terms`. :func:`system` is the residual with that closed-form
Jacobian attached as its ``jax.custom_jvp`` (forward mode through it costs one matrix-vector product;
reverse mode and higher derivatives differentiate the closed form as ordinary JAX).

Folded quadrature: every integrand depends on the point of a half only through ``cos theta`` and
``phi sin theta`` (``e1, e2, e3``), all even in ``x``, and the Gauss-Legendre nodes are symmetric
(``x_j = -x_{n-1-j}``, equal weights: exactly, as NumPy's rule is symmetrised), so each half is summed
on its nodes ``x >= 0`` with doubled weights (the middle node of an odd rule once): half the points,
the same integral to rounding (:func:`folded_rule`).

Everything that depends on the parameters only (the folded nodes, weights, stiff directions, the law
parameters per half, ``T/Ri``, ``P_s``) is a :class:`Rule`, built once per residual call by
:func:`softjax.textile.model.untwisted_rule`. Internal units (mm, MPa, rad), float64.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.custom_derivatives import SymbolicZero

from softjax.core.quadrature import reference_rule
from softjax.materials import HGO, hgo
from softjax.materials.quantity import invariant_derivatives

KINDS = ("hoop", "energy", "volume")  # the last equation: P_hoop = P, lam_hat = P/P_s, or V = v0 V_s


def law(I1, I4, p: HGO):
    """The HGO law W (MPa) at one point: scalar ``I1``, ``I4`` (one stiff direction)."""
    return hgo(I1, I4[None], p)


@functools.cache
def folded_rule(n_quad: int):
    """The ``n_quad``-point Gauss-Legendre rule of one half, folded onto ``x >= 0`` (module docstring).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``phi = (pi/2) x`` (m,) rad, the nodes ``x >= 0``, and their weights in dTheta (m,) rad, doubled
        except at ``x = 0``; ``m = ceil(n_quad/2)``. Their sum is pi (the half's Theta range).
    """
    x, w = reference_rule(n_quad)
    if not (np.array_equal(x, -x[::-1]) and np.array_equal(w, w[::-1])):  # never for NumPy's rule
        raise ValueError(f"the {n_quad}-point rule is not symmetric: it cannot be folded")
    keep = x >= 0.0
    return (np.pi / 2.0) * x[keep], (np.pi / 2.0) * np.where(x > 0.0, 2.0, 1.0)[keep] * w[keep]


class Rule(NamedTuple):
    """The parameter-only constants of the untwisted kernel (leaves (2,): one per half, bottom then top).

    phi : (m,) folded node angles (pi/2) x >= 0, rad; w : (m,) their weights in dTheta, rad; c2, s2 : (m,)
    cos 2 phi, sin 2 phi (the top half's angle from the bottom's, :func:`_moments`); mt2, mz2 : (2,) the
    squared components m_theta^2, m_z^2 of each knit's stiff direction; mat : HGO with (2,) leaves
    (C, k1 MPa; k2); csum : C_top + C_bottom (MPa), the scale of U; t_ri : T/Ri; p_s : P_s (MPa).
    """

    phi: jax.Array
    w: jax.Array
    c2: jax.Array
    s2: jax.Array
    mt2: jax.Array
    mz2: jax.Array
    mat: HGO
    csum: jax.Array
    t_ri: jax.Array
    p_s: jax.Array


def make_rule(m_theta, m_z, mat: HGO, T_over_Ri, P_s, n_quad: int) -> Rule:
    """The :class:`Rule` of stiff directions ``(m_theta, m_z)`` (2,) each, the law parameters ``mat``
    ((2,) leaves), T/Ri and P_s (MPa) (bottom, then top), on the folded ``n_quad``-point rule."""
    phi, w = folded_rule(n_quad)
    return Rule(jnp.asarray(phi), jnp.asarray(w), jnp.asarray(np.cos(2.0 * phi)),
                jnp.asarray(np.sin(2.0 * phi)), m_theta * m_theta, m_z * m_z, mat, mat.C[0] + mat.C[1],
                T_over_Ri, P_s)


class Terms(NamedTuple):
    """Integrals of an untwisted shape q (4,) (:func:`terms`), in the model's normalisation.

    gU : (4,) d(U/U_s)/dq; HU : (4, 4) d2(U/U_s)/dq2; p_hoop : () the hoop pressure (MPa); dp_hoop : (4,)
    its q-gradient (MPa); twist : () d2(U/U_s)/dt2 at t = 0 on a layout without shear coupling;
    positive : () bool, every stretch (lam_r, lam_theta, lam_z) positive at every point of both halves.
    """

    gU: jax.Array
    HU: jax.Array
    p_hoop: jax.Array
    dp_hoop: jax.Array
    twist: jax.Array
    positive: jax.Array


def _law_derivatives(I1, I4, dI1, dI4, p: HGO):
    """(W_1, W_4) and their derivatives along each tangent ``(dI1[i], dI4[i])`` (arrays (m,), ``p`` of one
    half): ``jax.grad`` of the scalar law per point, one JVP per direction (XLA shares the primal)."""
    def point(i1, i4, di1, di4):  # scalars i1, i4; (n_dir,) tangents
        grad = lambda x1, x4: invariant_derivatives(law, x1, x4, p)  # noqa: E731
        W, dW = zip(*(jax.jvp(grad, (i1, i4), (di1[j], di4[j])) for j in range(di1.shape[0])))
        return W[0], dW

    return jax.vmap(point, in_axes=(0, 0, 1, 1))(I1, I4, jnp.stack(dI1), jnp.stack(dI4))


def _reduce_points(sums, mins, w):
    """``(sum_j w_j x_j for x in sums, min_j x_j for x in mins)`` over the last axis (points), in ONE
    variadic reduction.

    Why: XLA's CPU fusion inlines a per-point producer (cos, exp, log1p, a division) into every
    consumer that is not in the same loop; with one reduction per moment (or a stack of them) it
    evaluated the cosine 26 times per point. One variadic reduce is one loop over the points in which
    every shared producer is evaluated once. Its JVP is the plain sums (linear; transposable), so the
    kernel stays differentiable to any order; the minima get zero tangents (they only feed tests).
    """
    return _reduce_points_impl(tuple(sums), tuple(mins), w)


@jax.custom_jvp
def _reduce_points_impl(sums, mins, w):
    shape = jnp.broadcast_shapes(*(jnp.shape(x) for x in sums + mins))
    ops = (tuple(jnp.broadcast_to(w * x, shape) for x in sums)
           + tuple(jnp.broadcast_to(x, shape) for x in mins))
    n = len(sums)

    def combine(xs, ys):
        return tuple(jax.lax.add(x, y) if i < n else jax.lax.min(x, y)
                     for i, (x, y) in enumerate(zip(xs, ys)))

    init = (tuple(jnp.zeros((), x.dtype) for x in ops[:n])
            + tuple(jnp.full((), jnp.inf, x.dtype) for x in ops[n:]))
    out = jax.lax.reduce(ops, init, combine, (len(shape) - 1,))
    return out[:n], out[n:]


@_reduce_points_impl.defjvp
def _reduce_points_jvp(primals, tangents):
    sums, mins, w = primals
    dsums, _, dw = tangents
    out = _reduce_points_impl(sums, mins, w)
    d = tuple(jnp.sum(w * dx + dw * x, axis=-1) for x, dx in zip(sums, dsums))
    return out, (d, tuple(jnp.zeros_like(m) for m in out[1]))


def _moments(q, r: Rule, second: bool):
    """Per-half weighted moments of the per-point scalars of the shape q (4,) and whether every stretch
    is positive. ``second`` (static): also the moments the Jacobian needs.

    Returns a list of two dicts (bottom, top) of scalars: the share ``s``, ``sgn = ds/dk`` and the
    moments ``sum_j w_j f_j`` named as in :func:`terms` (``St``: f = dw/dlam_theta; ``Sz0..Sz3``: dw/dlam_z
    times 1, e1, e2, e3; ``SL``: the hoop integrand; ``Stt``, ``Stz0..2``, ``Zpr``: the second
    derivatives of w times e_p e_r (e0 = 1); ``S4``: W_4; ``Ht``, ``Hz0..2``, ``Sr``: the hoop
    integrand's stretch derivatives).

    Each half's per-point arrays have shape (m,) (not a stacked (2, m)), so that both halves' rows are
    indexed alike and share one cos and sin per point: the bottom's ``theta = k phi``, the top's
    ``theta = pi + (2 - k) phi``, whose cosine and sine follow from k phi and the constants cos 2 phi,
    sin 2 phi (:class:`Rule`)."""
    c, a, b, k = q[0], q[1], q[2], q[3]
    ck, sk = jnp.cos(k * r.phi), jnp.sin(k * r.phi)
    trig = ((ck, sk), (-(r.c2 * ck + r.s2 * sk), -(r.s2 * ck - r.c2 * sk)))  # (cos, sin) theta per half
    u = a * c
    iD = 1.0 / (1.0 + u)
    e3w = r.phi * r.phi
    sums, mins, shares = [], [], []
    for h, (cth, sth) in enumerate(trig):
        sgn = 1.0 - 2.0 * h  # ds/dk
        s = 2.0 * h + sgn * k
        mt2, mz2 = r.mt2[h], r.mz2[h]
        p = jax.tree_util.tree_map(lambda v, h=h: v[h], r.mat)
        e1, e2 = 1.0 + cth, r.phi * sth
        lt = s * a  # uniform on the half
        ilt = 1.0 / lt
        lz = b * (1.0 - u * cth) * iD
        ilz = 1.0 / lz
        lr = ilt * ilz
        lr2 = lr * lr
        lt2, lz2 = lt * lt, lz * lz
        I1 = lr2 + lt2 + lz2
        I4 = mt2 * lt2 + mz2 * lz2
        # the invariants' stretch derivatives (lam_r = 1/(lam_theta lam_z) eliminated)
        I1_t, I1_z = 2.0 * (lt - lr2 * ilt), 2.0 * (lz - lr2 * ilz)
        I4_t, I4_z = jnp.broadcast_to(2.0 * mt2 * lt, I1.shape), 2.0 * mz2 * lz
        dirs = ((I1_t, I1_z), (I4_t, I4_z)) if second else ((I1_t,), (I4_t,))
        (W1, W4), dW = _law_derivatives(I1, I4, *dirs, p)
        wt = W1 * I1_t + W4 * I4_t  # dw/dlam_theta
        wz = W1 * I1_z + W4 * I4_z  # dw/dlam_z
        g = r.t_ri * lr / a  # the wall's (ro - ri)/ri = lam_r T/(a Ri)
        Lg = jnp.log1p(g)
        sig = lt * wt  # sigma_thth - sigma_rr = lam_theta dw/dlam_theta
        rows = {"St": wt, "Sz0": wz, "Sz1": wz * e1, "Sz2": wz * e2, "SL": sig * Lg}
        if second:
            (dW1_t, dW4_t), (dW1_z, dW4_z) = dW
            wtt = dW1_t * I1_t + dW4_t * I4_t + W1 * (2.0 + 6.0 * lr2 * ilt * ilt) + W4 * 2.0 * mt2
            wtz = dW1_z * I1_t + dW4_z * I4_t + W1 * 4.0 * lr2 * ilt * ilz
            wzz = dW1_z * I1_z + dW4_z * I4_z + W1 * (2.0 + 6.0 * lr2 * ilz * ilz) + W4 * 2.0 * mz2
            srho = sig * g / (1.0 + g)  # sig d log1p(g)/d log g
            hz = lt * wtz * Lg - srho * ilz  # d(sig Lg)/dlam_z
            ht = (wt + lt * wtt) * Lg - srho * ilt  # d(sig Lg)/dlam_theta
            rows.update(Sz3=wz * e3w * cth, Stt=wtt, Stz0=wtz, Stz1=wtz * e1, Stz2=wtz * e2,
                        Z00=wzz, Z01=wzz * e1, Z02=wzz * e2, Z11=wzz * e1 * e1, Z12=wzz * e1 * e2,
                        Z22=wzz * e2 * e2, S4=W4, Ht=ht, Hz0=hz, Hz1=hz * e1, Hz2=hz * e2, Sr=srho)
        names = list(rows)
        sums += list(rows.values())
        mins.append(jnp.minimum(lt, lz))  # lam_r = 1/(lam_theta lam_z) > 0 follows
        shares.append(s)
    S, low = _reduce_points(sums, mins, r.w)
    n = len(names)
    halves = [dict(zip(names, S[i * n:(i + 1) * n]), s=shares[i], sgn=1.0 - 2.0 * i) for i in range(2)]
    return halves, (low[0] > 0.0) & (low[1] > 0.0)


def terms(q, r: Rule, second: bool = True) -> Terms:
    """The :class:`Terms` of the untwisted shape q = (c, a, b, k) (4,) (module docstring).

    Per half (share ``s``, ``sgn = ds/dk``): ``d lam_theta/dq = (0, s, 0, sgn a)``, ``d2 lam_theta/da dk =
    sgn``, and ``d lam_z/dq = v0 + e1 v1 + sgn e2 v2`` with ``v0 = (0, 0, 1, 0)``,
    ``v1 = (al_c, al_a, al_b, 0) = (-a b, -b c, -u D, 0)/D^2``, ``v2 = (0, 0, 0, be)``, ``be = b u/D``;
    ``d2 lam_z/dq2`` from ``f_uu = 2 e1/D^3``, ``f_u theta = sin theta/D^2``,
    ``f_theta theta = u cos theta/D`` (``lam_z = b f(u, theta)``, ``f = (1 - u cos theta)/D``). The
    gradient and Hessian of ``U`` are these vectors contracted with the moments of :func:`_moments`,
    written entry by entry (symmetric, the zeros left out): per-state scalar arithmetic only.

    ``second`` (static) False: only what the residual needs (``gU``, ``p_hoop``, ``positive``; ``HU``,
    ``dp_hoop`` and ``twist`` are then None), no second derivatives of the law.
    """
    c, a, b = q[0], q[1], q[2]
    halves, positive = _moments(q, r, second)
    u = a * c
    iD = 1.0 / (1.0 + u)
    iD2 = iD * iD
    al_c, al_a, al_b, be = -a * b * iD2, -b * c * iD2, -u * iD, b * u * iD
    g = [0.0] * 4
    for m in halves:
        s, sg = m["s"], m["sgn"]
        g[0] += al_c * m["Sz1"]
        g[1] += s * m["St"] + al_a * m["Sz1"]
        g[2] += m["Sz0"] + al_b * m["Sz1"]
        g[3] += sg * (a * m["St"] + be * m["Sz2"])
    gU = jnp.stack(g) / r.csum
    p_hoop = (halves[0]["SL"] + halves[1]["SL"]) / (2.0 * jnp.pi)
    if not second:
        return Terms(gU, None, p_hoop, None, None, positive)
    b_iD3 = b * iD2 * iD
    H = {key: 0.0 for key in ("cc", "ca", "cb", "ck", "aa", "ab", "ak", "bb", "bk", "kk")}
    dp = [0.0] * 4
    twist = 0.0
    for h, m in enumerate(halves):
        s, sg, St, Stt = m["s"], m["sgn"], m["St"], m["Stt"]
        S1, S2, S3 = m["Sz1"], m["Sz2"], m["Sz3"]
        Z00, Z01, Z02, Z11, Z12, Z22 = (m[k] for k in ("Z00", "Z01", "Z02", "Z11", "Z12", "Z22"))
        # m_tz = sum_j w d2w/dlam_theta dlam_z d lam_z/dq
        mc, ma, mb, mk = al_c * m["Stz1"], al_a * m["Stz1"], m["Stz0"] + al_b * m["Stz1"], sg * be * m["Stz2"]
        Zb = Z01 + al_b * Z11  # sum w d2w/dlam_z2 e1 d lam_z/db
        # lam_theta lam_theta, lam_theta lam_z (both orders), lam_z lam_z, then d2 lam_z/dq2 and d2 lam_theta
        H["cc"] += al_c * al_c * Z11 + 2.0 * a * a * b_iD3 * S1
        H["ca"] += s * mc + al_c * al_a * Z11 + (u - 1.0) * b_iD3 * S1
        H["cb"] += al_c * Zb - a * iD2 * S1
        H["ck"] += sg * (a * mc + al_c * be * Z12 + a * b * iD2 * S2)
        H["aa"] += s * s * Stt + 2.0 * s * ma + al_a * al_a * Z11 + 2.0 * c * c * b_iD3 * S1
        H["ab"] += s * mb + al_a * Zb - c * iD2 * S1
        H["ak"] += sg * (s * a * Stt + a * ma + al_a * be * Z12 + b * c * iD2 * S2 + St) + s * mk
        H["bb"] += Z00 + al_b * (Z01 + Zb)
        H["bk"] += sg * (a * mb + be * (Z02 + al_b * Z12) + u * iD * S2)
        H["kk"] += a * a * Stt + 2.0 * sg * a * mk + be * be * Z22 + b * u * iD * S3
        # the hoop pressure's gradient: d lam_theta/dq, d lam_z/dq and d log(1/a)/dq = -e_a/a
        dp[0] += al_c * m["Hz1"]
        dp[1] += s * m["Ht"] + al_a * m["Hz1"] - m["Sr"] / a
        dp[2] += m["Hz0"] + al_b * m["Hz1"]
        dp[3] += sg * (a * m["Ht"] + be * m["Hz2"])
        # d2W/dgamma2 = 2 W_1 + 2 W_4 m_z^2 at gamma = 0 (no shear coupling)
        twist += 2.0 * r.mat.C[h] * jnp.sum(r.w) + 2.0 * r.mz2[h] * m["S4"]
    row = lambda *k: jnp.stack([H[x] for x in k])  # noqa: E731
    HU = jnp.stack([row("cc", "ca", "cb", "ck"), row("ca", "aa", "ab", "ak"), row("cb", "ab", "bb", "bk"),
                    row("ck", "ak", "bk", "kk")]) / r.csum
    g_t = a * b * iD  # d gamma/dt
    return Terms(gU, HU, p_hoop, jnp.stack(dp) / (2.0 * jnp.pi), g_t * g_t * twist / r.csum, positive)


def volume_ratio_derivatives(q):
    """(v, dv/dq (4,), d2v/dq2 (4, 4)) of v = a^2 b/(1 + a c) (independent of k)."""
    c, a, b = q[0], q[1], q[2]
    iD = 1.0 / (1.0 + a * c)
    iD2 = iD * iD
    iD3 = iD2 * iD
    z = jnp.zeros_like(a)
    g = jnp.stack([-a * a * a * b * iD2, a * b * (2.0 + a * c) * iD2, a * a * iD, z])
    h_ca = -a * a * b * (3.0 + a * c) * iD3
    h_cb = -a * a * a * iD2
    h_ab = a * (2.0 + a * c) * iD2
    H = jnp.stack([jnp.stack([2.0 * a**4 * b * iD3, h_ca, h_cb, z]),
                   jnp.stack([h_ca, 2.0 * b * iD3, h_ab, z]),
                   jnp.stack([h_cb, h_ab, z, z]), jnp.stack([z, z, z, z])])
    return a * a * b * iD, g, H


def _last(y, t: Terms, r: Rule, control, kind):
    """The last equation's value of ``kind`` (:data:`KINDS`) and, where the Terms carry them, its row."""
    v, gV, _ = volume_ratio_derivatives(y[:4])
    if kind == "hoop":
        return (t.p_hoop - control) / r.p_s, (None if t.dp_hoop is None else
                                             jnp.concatenate([t.dp_hoop / r.p_s, jnp.zeros(1)]))
    if kind == "energy":
        return y[4] - control / r.p_s, jnp.zeros(5).at[4].set(1.0)
    return v - control, jnp.concatenate([gV, jnp.zeros(1)])


def residual(y, r: Rule, control, kind: str):
    """The untwisted residual (5,) of y = (c, a, b, k, lam_hat) (5,), without the custom derivative:
    stationarity ``dU/dq/U_s - lam_hat dV/dq/V_s`` (4,) and the ``kind`` equation, ``control`` = P (MPa)
    for "hoop" and "energy", v0 = V/(pi Ri^2 L) for "volume"."""
    t = terms(y[:4], r, second=False)
    _, gV, _ = volume_ratio_derivatives(y[:4])
    last, _ = _last(y, t, r, control, kind)
    return jnp.concatenate([t.gU - y[4] * gV, last[None]])


def residual_and_jacobian(y, r: Rule, control, kind: str):
    """(residual (5,), its Jacobian d/dy (5, 5)) of :func:`residual` in closed form, one pass."""
    t = terms(y[:4], r)
    _, gV, HV = volume_ratio_derivatives(y[:4])
    last, row = _last(y, t, r, control, kind)
    res = jnp.concatenate([t.gU - y[4] * gV, last[None]])
    top = jnp.concatenate([t.HU - y[4] * HV, -gV[:, None]], axis=1)
    return res, jnp.concatenate([top, row[None]], axis=0)


@functools.partial(jax.custom_jvp, nondiff_argnums=(3,))
def system(y, r: Rule, control, kind: str):
    """:func:`residual` with its closed-form Jacobian as the JVP (forward mode: one mat-vec per tangent;
    the parameters' tangents: one forward pass through :func:`residual`)."""
    return residual(y, r, control, kind)


def _is_zero(t):
    return isinstance(t, SymbolicZero)


def _system_jvp(kind, primals, tangents):
    y, r, control = primals
    dy, dr, dcontrol = tangents
    res, J = residual_and_jacobian(y, r, control, kind)
    out = jnp.zeros_like(res)
    if not _is_zero(dy):
        out = out + J @ dy
    if not _is_zero(dcontrol):  # the control enters the last equation only, linearly
        scale = 1.0 if kind == "volume" else 1.0 / r.p_s
        out = out - jnp.zeros_like(res).at[4].set(scale * dcontrol)
    leaves = jax.tree_util.tree_leaves(dr, is_leaf=_is_zero)
    if not all(_is_zero(x) for x in leaves):  # the parameters' tangents: differentiate the plain residual
        dr = jax.tree_util.tree_map(lambda t, p: jnp.zeros_like(p) if _is_zero(t) else t, dr, r,
                                    is_leaf=_is_zero)
        out = out + jax.jvp(lambda r_: residual(y, r_, control, kind), (r,), (dr,))[1]
    return res, out


system.defjvp(_system_jvp, symbolic_zeros=True)
