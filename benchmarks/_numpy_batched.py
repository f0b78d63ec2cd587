"""Batched NumPy baselines (issue 24): what a careful user writes instead of softjax -- plain NumPy
vectorised over *all* states at once, analytic Jacobians, closed-form 3x3 solves.

Sections (one concept each):

1. tube constants: fibre-layer quadrature and per-design numbers, built once (outside the timing);
2. tube residual and analytic Jacobian, batched over states (``(3, n)`` residuals, ``(3, 3, n)``
   Jacobians), everything written in ``q = r^2`` (no square root but ``sqrt(I4)`` of the fibres):
   softjax.tube.QUAD's formulation, the neo-Hookean (matrix) terms of both layers in closed form
   and the fibre terms by Gauss-Legendre on the fibre layer (2 points);
3. batched damped Newton (softjax.core.solver's rule: Armijo backtracking, ``||r||_2 <= 1e-10``,
   one polishing step) with Cramer's-rule 3x3 solves;
4. batched path: coarse march every ``stride``-th sample (quadratic predictor from the tangent),
   then ONE Newton solve of all remaining samples from a cubic Hermite predictor
   (``dy/ds = -J^{-1} dR/ds``);
5. tube limit curve: ``ri`` prescribed (unknowns lambda_z, tau, P), first pressure maximum refined as
   the root of dP/dri by regula falsi (Illinois), all angles at once (softjax.core.continuation);
6. tube stability (Hessian = M J at equilibrium, Sylvester) and admissibility, and the map driver;
7. bending kappa(P), the work of softjax.bending.ramp: per-angle limit search (samples of P(kappa),
   a first maximum refined by Newton on dM/dkappa = 0 with the analytic d2M/dkappa2; all angles at
   once), then all states at once by Newton with the analytic dM/dkappa from Hermite predictors
   (cache-sized chunks), with softjax's flags including below_limit.

Not yet here: the textile map (its row still uses the per-state baseline of benchmarks/textile.py).

Cost of the tube kernel (:func:`tube_eval`, residual + full Jacobian, closed-form wall + 2 fibre-layer
points, two families): about 650 flops per state (neo-Hookean part of both layers ~130 in closed form
with two log1p and three divisions -- it was ~340 with 6 + 2 Gauss points --, fibre part ~100 per
fibre row x 4 rows plus one (4,) x (12, 4, n) mat-mul); a map cell costs 2-3 evaluations plus a 3x3
Cramer solve (~60 flops) per Newton step. Bending (:func:`bend_moment`, 144 + 48
points): about 3500 flops per evaluation; its limit search evaluates the 48 fibre-term points per
(angle, sample) and the angle-free rest once per sample (48 samples).

Run ``python benchmarks/_numpy_batched.py`` to check the baselines against softjax: :func:`tube_eval`
against softjax's residual and Jacobian and central differences at random states
(:func:`check_tube_eval`), then the maps on small grids.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

QUAD = (0, 2)  # softjax.tube.QUAD: closed-form wall, 2 Gauss points for the fibre terms
TOL = 1e-10
MAX_ITER = 60
MAX_HALVINGS = 12
TINY = 1e-200  # |tau| below this is flushed to 0 (subnormals make NumPy several times slower)


# ============================================================================ 1. tube constants
class TubeConsts(NamedTuple):
    """Per-design constants of the free +-alpha tube (internal units mm, MPa).

    Attributes
    ----------
    Ri, mu : float
        Inner radius (mm), elastomer shear modulus (MPa).
    mw, mf : float
        2 W1 of the elastomer wall (mu) and of the fibre layer's matrix (c1 mu), MPa.
    Dw, Df : float
        Rm^2 - Ri^2 and Ro^2 - Rm^2 (from the thicknesses, no difference of squares), mm^2.
    ML, MD : float
        mw ln(Rm/Ri) + mf ln(Ro/Rm) (log1p) and mw Dw + mf Df.
    Radm : ndarray, shape (3 + nf, 1)
        Radii the admissibility check looks at: the faces Ri, Rm, Ro and the fibre-layer points.
    iRf, dR2f, sgn : ndarray, shape (nfam nf, 1)
        One row per fibre family and fibre-layer point: 1/R, R^2 - Ri^2, sign of the family's angle.
    wg : ndarray, shape (nfam nf,)
        Folded weights w R c2 E of those rows.
    """

    Ri: float
    mu: float
    mw: float
    mf: float
    Dw: float
    Df: float
    ML: float
    MD: float
    Radm: np.ndarray
    iRf: np.ndarray
    dR2f: np.ndarray
    sgn: np.ndarray
    wg: np.ndarray


def tube_consts(params, quad=QUAD) -> TubeConsts:
    """:class:`TubeConsts` of a :class:`softjax.tube.TubeParams` (its angles give only the signs).

    Parameters
    ----------
    params : softjax.tube.TubeParams
        Geometry and materials (internal units).
    quad : tuple of int
        (0, n_fibre): softjax.tube.QUAD's closed-form wall with ``n_fibre`` Gauss-Legendre points on
        the fibre layer for the fibre terms (the only formulation implemented here).

    Returns
    -------
    TubeConsts
    """
    if quad[0] != 0 or quad[1] < 1:
        raise ValueError(f"quad = {quad!r}: the batched baseline implements the closed-form wall, "
                         "(0, n_fibre >= 1)")
    Ri, mu, E = float(params.Ri), float(params.mu), float(params.E)
    wall, layer = float(params.wall), float(params.fibre_layer)
    Rm = Ri + wall
    Ro = Rm + layer
    alpha = np.atleast_1d(np.asarray(params.alpha, float))
    VL, Vk = math.pi * (Ro**2 - Rm**2), float(params.density) * math.pi * float(params.r_f) ** 2
    c1f, c2f = VL / (VL + alpha.size * Vk), Vk / (VL + alpha.size * Vk)
    x, wx = np.polynomial.legendre.leggauss(quad[1])
    R = Rm + 0.5 * (Ro - Rm) * (1.0 + x)
    w = 0.5 * (Ro - Rm) * wx
    mw, mf = mu, mu * c1f
    Dw, Df = wall * (2.0 * Ri + wall), layer * (2.0 * Rm + layer)
    dR2 = R**2 - Ri**2
    sg = np.where(alpha < 0, -1.0, 1.0)
    rows = lambda v: np.ascontiguousarray(np.tile(v, sg.size)[:, None])  # noqa: E731
    return TubeConsts(Ri, mu, mw, mf, Dw, Df, mw * math.log1p(wall / Ri) + mf * math.log1p(layer / Rm),
                      mw * Dw + mf * Df, np.concatenate([[Ri, Rm, Ro], R])[:, None], rows(1.0 / R), rows(dR2),
                      np.repeat(sg, quad[1])[:, None], np.tile(w * R * c2f * E, sg.size))


# ============================================================================ 2. tube residual + Jacobian
def tube_eval(tc: TubeConsts, y, p, ca, sa, cols=(0, 1, 2), ncol=3):
    """Scaled residuals and their analytic Jacobian at many states at once.

    Parameters
    ----------
    tc : TubeConsts
    y : ndarray, shape (3, n)
        Scaled unknowns (lambda_z, ri/Ri, tau Ri).
    p : ndarray, shape (n,)
        Scaled pressure P/mu.
    ca, sa : ndarray, shape (n,)
        cos(alpha), sin|alpha| of each state's fibres.
    cols, ncol : tuple of int, int
        The derivatives by (y0, y1, y2) go to these columns of a (3, ncol, n) J (the other columns
        are left for the caller to fill).

    Returns
    -------
    e : ndarray, shape (3, n)
        (R1/mu, R2/(mu Ri^2), R3/(mu Ri^3)) as softjax.tube.model.equations.
    J : ndarray, shape (3, ncol, n)
        d e / d y in the columns ``cols``.

    Notes
    -----
    ``e = c lam^-1 S`` with ``S = (S1, S2/pi, S3/(2 pi))`` the integrals times lambda. The neo-Hookean
    (matrix) part is softjax.tube.model._matrix_integrals summed over both layers: with the faces'
    ``s_k = r^2`` (s0 = ri^2, s1 = s0 + Dw/lam, so = s1 + Df/lam), ``a = ri^2 - Ri^2/lam``,
    ``A = mw ln(s1/s0) + mf ln(so/s1)`` (log1p), ``G = mw (1/s0 - 1/s1) + mf (1/s1 - 1/so)`` and
    ``Q = int 2 W1 R s dR = (mw Dw (s0 + s1) + mf Df (s1 + so))/4``::

        S1 = ML - A/2 + a G/2 + tau^2 lam^2 MD/2
        S2 = (lam^2 - 1/lam) MD + a (A/2 - ML) - tau^2 lam^2 Q
        S3 = tau lam^2 Q

    differentiated by hand. The fibre terms by Gauss-Legendre on the fibre-layer points (one row per
    point and family): ``S1 += sum wR g_k u_k^2``, ``S2 += sum wR g_k (2 lam^2 s^2 - q u_k^2)``,
    ``S3 += sum wR g_k q u_k lam s_k`` with ``q = r^2``, ``u = cos(a)/R + tau lambda sin(a_k)``,
    ``g_k = c2 E (1 - I4_k^{-1/2})``, ``I4_k = q u_k^2 + lam^2 s^2``, and one mat-mul of their values
    and derivatives with the weights.
    """
    lam, y1, y2 = y[0], y[1], y[2]
    Ri = tc.Ri
    mw, mf, MD, ML = tc.mw, tc.mf, tc.MD, tc.ML
    ri, tau = y1 * Ri, y2 / Ri
    il = 1.0 / lam
    il2 = il * il
    L2 = lam * lam
    tl = tau * lam
    T2L2 = tl * tl
    ri2 = ri * ri
    # ---- neo-Hookean part of both layers: closed form in the faces' s = r^2 (tube_eval's Notes)
    dw, df = tc.Dw * il, tc.Df * il           # s1 - s0, so - s1
    s1 = ri2 + dw
    so = s1 + df
    i0, i1, i2 = 1.0 / ri2, 1.0 / s1, 1.0 / so  # 1/s at Ri, Rm, Ro
    gw, gf = dw * i0 * i1, df * i1 * i2       # 1/s0 - 1/s1, 1/s1 - 1/so
    A = mw * np.log1p(dw * i0) + mf * np.log1p(df * i1)
    Gm = mw * gw + mf * gf
    Q = 0.25 * (tc.mw * tc.Dw * (ri2 + s1) + tc.mf * tc.Df * (s1 + so))
    a = ri2 - Ri * Ri * il
    al = Ri * Ri * il2                        # da/dlam (da/dri = 2 ri)
    s1l = -dw * il                            # ds1/dlam; ds2/dlam = s1l - df il, ds0/dlam = 0
    fl = df * il
    Al = mw * s1l * i1 - mf * (s1l * gf + fl * i2)
    Gl = mw * s1l * i1 * i1 - mf * (s1l * gf * (i1 + i2) + fl * i2 * i2)
    Gr = -2.0 * ri * (mw * gw * (i0 + i1) + mf * gf * (i1 + i2))
    Ql = 0.25 * (tc.mw * tc.Dw * s1l + tc.mf * tc.Df * (2.0 * s1l - fl))
    hA = 0.5 * A - ML
    t2 = tau * tau
    dQ = 2.0 * lam * Q + L2 * Ql              # d(lam^2 Q)/dlam
    S1 = 0.5 * (a * Gm - A + T2L2 * MD) + ML
    S1l = 0.5 * (al * Gm + a * Gl - Al) + tau * tl * MD
    S1r = 2.0 * ri * Gm + 0.5 * a * Gr
    S1t = tau * L2 * MD
    S2 = (L2 - il) * MD + a * hA - T2L2 * Q
    S2l = (2.0 * lam + il2) * MD + al * hA + 0.5 * a * Al - t2 * dQ
    S2r = ri * (2.0 * hA - a * Gm - T2L2 * MD)
    S2t = -2.0 * tau * L2 * Q
    S3 = tau * L2 * Q
    S3l = tau * dQ
    S3r = tau * L2 * ri * MD
    S3t = L2 * Q
    # ---- fibre part (fibre-layer points x families, one row each)
    qf = ri2 + tc.dR2f * il                   # (nfam nf, n)
    dqfl = -tc.dR2f * il2
    ss = tc.sgn * sa                          # sin(alpha_k), (nfam nf, n)
    s2 = sa * sa
    L2s2 = L2 * s2
    two_ri = 2.0 * ri
    ul, ut = tau * ss, lam * ss               # du/dlam, du/dtau
    u = tc.iRf * ca + tl * ss
    u2 = u * u
    qu = qf * u
    qu2 = qu * u
    I4 = qu2 + L2s2
    rs = 1.0 / np.sqrt(I4)
    h = 1.0 - rs
    hp = 0.5 * rs * rs * rs
    hl = hp * (dqfl * u2 + 2.0 * qu * ul + 2.0 * lam * s2)
    hr = hp * (two_ri * u2)
    ht = hp * (2.0 * qu * ut)
    hu = h * u
    V = 2.0 * L2s2 - qu2
    lss = lam * ss
    Wt = qu * lss
    F = np.empty((12,) + u.shape, u.dtype)
    F[0] = h * u2                              # F1 = h u^2 and its derivatives
    F[1] = hl * u2 + 2.0 * hu * ul
    F[2] = hr * u2
    F[3] = ht * u2 + 2.0 * hu * ut
    F[4] = h * V                               # F2 = h V
    F[5] = hl * V + h * (4.0 * lam * s2 - dqfl * u2) - 2.0 * hu * qf * ul
    F[6] = hr * V - h * (two_ri * u2)
    F[7] = ht * V - 2.0 * hu * qf * ut
    F[8] = h * Wt                              # F3 = h q u lam s_k
    F[9] = hl * Wt + h * ss * (dqfl * u * lam + qf * (ul * lam + u))
    F[10] = hr * Wt + hu * (two_ri * lss)
    F[11] = ht * Wt + h * qf * ut * lss
    G = tc.wg @ F                              # (12, n)
    S1, S1l, S1r, S1t = S1 + G[0], S1l + G[1], S1r + G[2], S1t + G[3]
    S2, S2l, S2r, S2t = S2 + G[4], S2l + G[5], S2r + G[6], S2t + G[7]
    S3, S3l, S3r, S3t = S3 + G[8], S3l + G[9], S3r + G[10], S3t + G[11]
    c1, c2, c3 = 1.0 / tc.mu, math.pi / (tc.mu * Ri**2), 2.0 * math.pi / (tc.mu * Ri**3)
    n = lam.shape[0]
    e = np.empty((3, n), np.result_type(lam, tau))
    J = np.empty((3, ncol, n), e.dtype)
    j0, j1, j2 = cols
    for i, (c, S, Sl, Sr, St) in enumerate(((c1, S1, S1l, S1r, S1t), (c2, S2, S2l, S2r, S2t),
                                           (c3, S3, S3l, S3r, S3t))):
        cil = c * il
        e[i] = cil * S
        J[i, j0] = cil * (Sl - il * S)
        J[i, j1] = cil * Sr * Ri
        J[i, j2] = cil * St / Ri
    e[0] -= p
    return e, J


# ============================================================================ 3. batched damped Newton
def solve3(J, b):
    """x with J x = b for stacks of 3x3 systems: J (3, >=3, n) (its first three columns), b (3, n) ->
    (3, n) (Cramer's rule)."""
    a00, a01, a02 = J[0, 0], J[0, 1], J[0, 2]
    a10, a11, a12 = J[1, 0], J[1, 1], J[1, 2]
    a20, a21, a22 = J[2, 0], J[2, 1], J[2, 2]
    c00 = a11 * a22 - a12 * a21
    c01 = a12 * a20 - a10 * a22
    c02 = a10 * a21 - a11 * a20
    idet = 1.0 / (a00 * c00 + a01 * c01 + a02 * c02)
    b0, b1, b2 = b
    x = np.empty_like(b)
    x[0] = (c00 * b0 + (a02 * a21 - a01 * a22) * b1 + (a01 * a12 - a02 * a11) * b2) * idet
    x[1] = (c01 * b0 + (a00 * a22 - a02 * a20) * b1 + (a02 * a10 - a00 * a12) * b2) * idet
    x[2] = (c02 * b0 + (a01 * a20 - a00 * a21) * b1 + (a00 * a11 - a01 * a10) * b2) * idet
    return x


def _norm(r):
    return np.sqrt(np.einsum("ij,ij->j", r, r))


def newton(fun, y0, tol=TOL, max_iter=MAX_ITER, max_halvings=MAX_HALVINGS, flush=None):
    """Damped Newton on many independent 3x3 systems at once (softjax.core.solver._newton's rule).

    Parameters
    ----------
    fun : callable
        ``fun(y, sel) -> (r (3, k), J (3, c, k))`` at the states ``sel`` (an index array, or None for
        all) of the batch; the first three columns of J are d r / d y (further columns, e.g. d r / d s
        along a path, are carried along).
    y0 : ndarray, shape (3, n)
        Start.
    tol, max_iter, max_halvings
        As softjax.core.solver.SolverOptions.
    flush : int, optional
        Row of y whose entries below :data:`TINY` in magnitude are set to 0 after every step.

    Returns
    -------
    y : ndarray (3, n)
    r : ndarray (3, n)
    J : ndarray (3, c, n)
        At the returned y.
    converged : ndarray of bool (n,)
    iterations : ndarray of int (n,)
    """
    y = np.array(y0, float)
    r, J = fun(y, None)
    rn = _norm(r)
    n = y.shape[1]
    it = np.zeros(n, int)
    took = np.zeros(n, bool)
    act = np.flatnonzero((rn > tol) & np.isfinite(rn))
    while act.size:
        dy = -solve3(J[:, :, act], r[:, act])
        dy[:, ~np.all(np.isfinite(dy), 0)] = 0.0
        t = np.ones(act.size)
        pend = np.arange(act.size)  # positions in act still looking for a step
        for k in range(max_halvings + 1):
            sel = act[pend]
            yt = y[:, sel] + t[pend] * dy[:, pend]
            if flush is not None:
                yt[flush, np.abs(yt[flush]) < TINY] = 0.0
            rt, Jt = fun(yt, sel)
            rnt = _norm(rt)
            acc = np.isfinite(rnt) & (rnt <= (1.0 - 1e-4 * t[pend]) * rn[sel])
            if k == max_halvings:
                acc[:] = True
            s = sel[acc]
            y[:, s], r[:, s], J[:, :, s], rn[s] = yt[:, acc], rt[:, acc], Jt[:, :, acc], rnt[acc]
            pend = pend[~acc]
            if not pend.size:
                break
            t[pend] *= 0.5
        it[act] += 1
        took[act] = True
        act = act[(rn[act] > tol) & (it[act] < max_iter) & np.isfinite(rn[act])]
    # one polishing step where a Newton step was taken and the state converged (kept if it helps)
    pol = np.flatnonzero(took & (rn <= tol))
    if pol.size:
        dy = -solve3(J[:, :, pol], r[:, pol])
        yt = y[:, pol] + np.where(np.all(np.isfinite(dy), 0), dy, 0.0)
        if flush is not None:
            yt[flush, np.abs(yt[flush]) < TINY] = 0.0
        rt, Jt = fun(yt, pol)
        rnt = _norm(rt)
        acc = np.isfinite(rnt) & (rnt < rn[pol])
        s = pol[acc]
        y[:, s], r[:, s], J[:, :, s], rn[s] = yt[:, acc], rt[:, acc], Jt[:, :, acc], rnt[acc]
    conv = (rn <= tol) & np.isfinite(rn) & np.all(np.isfinite(y), 0)
    return y, r, J, conv, it


# ============================================================================ 4. batched path
class Path(NamedTuple):
    """States along a path, every field with axes (..., n_states, m).

    y: (3, n, m) unknowns; J: (3, 4, n, m) [d r / d y | d r / d s] there; tangent: (3, n, m)
    dy/ds = -J^{-1} dr/ds; converged: (n, m); iterations: (n, m) Newton steps; repaired: states whose
    path was re-marched sample by sample (a batched fill failed where it mattered).
    """

    y: np.ndarray
    J: np.ndarray
    tangent: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    repaired: int


def _quad_predict(y1, s1, t1, y0, s0, two, s):
    """y1 + t1 h + c h^2 through (s0, y0) where ``two`` (else the tangent line), h = s - s1."""
    h = s - s1
    H = np.where(two, s1 - s0, 1.0)
    c = np.where(two, (y0 - y1 + t1 * H) / (H * H), 0.0)
    return y1 + h * (t1 + c * h)


def path(fun, y_start, s_vals, n, stride=8, s_max=None, flush=None):
    """Solve ``n`` independent problems along the same path values ``s_vals`` (m,) at once.

    Parameters
    ----------
    fun : callable
        ``fun(y, s, sel) -> (r (3, k), J (3, 4, k))`` at path values ``s`` (k,) of the states ``sel``
        (indices into 0..n-1); ``J[:, 3]`` = d r / d s.
    y_start : ndarray, shape (3, n)
        Start of the first solve (at ``s_vals[0]``).
    s_vals : ndarray, shape (m,)
        Ascending path values.
    n : int
        Number of problems.
    stride : int
        Every ``stride``-th sample (and the last) is solved in a march, one sample after the other,
        each from a quadratic predictor (last two converged samples and the tangent); then every other
        sample is solved in ONE batched Newton from the cubic Hermite predictor between its coarse
        neighbours (from the last converged coarse sample where the next one failed or lies beyond
        ``s_max``).
    s_max : ndarray, shape (n,), optional
        Per problem, samples above it are not needed (e.g. beyond a limit pressure): a failure there
        triggers no repair.
    flush : int, optional
        Row of y flushed to 0 below :data:`TINY` (see :func:`newton`).

    Returns
    -------
    Path
    """
    s_vals = np.asarray(s_vals, float)
    m = s_vals.size
    coarse = list(range(0, m, stride))
    if coarse[-1] != m - 1:
        coarse.append(m - 1)
    nc = len(coarse)
    Y = np.full((3, n, m), np.nan)
    JJ = np.full((3, 4, n, m), np.nan)
    conv = np.zeros((n, m), bool)
    iters = np.zeros((n, m), int)
    allidx = np.arange(n)

    def solve_at(y0, s, sel):
        return newton(lambda y, sub: fun(y, s if sub is None else s[sub], sel if sub is None else sel[sub]),
                      y0, flush=flush)

    # ---- coarse march
    y1 = np.array(y_start, float)
    s1 = np.full(n, s_vals[0])
    t1 = np.zeros((3, n))
    y0, s0, n_ok = y1.copy(), s1.copy(), np.zeros(n, int)
    for k, j in enumerate(coarse):
        s = np.full(n, s_vals[j])
        guess = y1 if k == 0 else _quad_predict(y1, s1, t1, y0, s0, n_ok >= 2, s)
        guess = np.where(np.isfinite(guess), guess, y1)
        y, _, J, c, it = solve_at(guess, s, allidx)
        Y[:, :, j], JJ[:, :, :, j], conv[:, j], iters[:, j] = y, J, c, it
        t = -solve3(J, J[:, 3])
        ok = c & np.all(np.isfinite(t), 0)
        y0, s0 = np.where(ok, y1, y0), np.where(ok, s1, s0)
        y1, s1, t1 = np.where(ok, y, y1), np.where(ok, s, s1), np.where(ok, t, t1)
        n_ok += ok
    T = np.full((3, n, m), np.nan)
    cj = np.array(coarse)
    T[:, :, cj] = np.stack([-solve3(JJ[:, :, :, j], JJ[:, 3, :, j]) for j in coarse], -1)
    cok = conv[:, cj] & np.all(np.isfinite(T[:, :, cj]), 0)  # (n, nc)
    # ---- fill: every other sample from the cubic Hermite predictor, in one Newton solve
    fine = np.setdiff1d(np.arange(m), cj)
    if fine.size:
        kR = np.searchsorted(cj, fine)                        # coarse interval (kR-1, kR)
        last = np.maximum.accumulate(np.where(cok, np.arange(nc), -1), axis=1)  # last ok coarse <= k
        kb = last[:, kR - 1]                                   # (n, nf) base coarse index
        kb = np.maximum(kb, 0)
        prev = np.where(kb > 0, last[allidx[:, None], np.maximum(kb - 1, 0)], -1)
        jb, jR = cj[kb], cj[kR][None, :].repeat(n, 0)
        sR = s_vals[jR]
        goodR = cok[:, kR] & (kb == kR - 1)
        if s_max is not None:
            goodR &= sR <= s_max[:, None]
        ii = allidx[:, None].repeat(fine.size, 1)
        s = s_vals[fine][None, :].repeat(n, 0)
        yb, tb, sb = Y[:, ii, jb], T[:, ii, jb], s_vals[jb]
        yR, tR = Y[:, ii, jR], T[:, ii, jR]
        H = np.where(goodR, sR - sb, 1.0)
        th = (s - sb) / H
        th2 = th * th
        th3 = th2 * th
        herm = ((2 * th3 - 3 * th2 + 1) * yb + (th3 - 2 * th2 + th) * H * tb + (3 * th2 - 2 * th3) * yR
                + (th3 - th2) * H * tR)
        jp = cj[np.maximum(prev, 0)]
        quad = _quad_predict(yb, sb, tb, Y[:, ii, jp], s_vals[jp], prev >= 0, s)
        guess = np.where(goodR, np.where(np.isfinite(herm), herm, quad), quad)
        guess = np.where(np.isfinite(guess), guess, yb)
        g = guess.reshape(3, -1)
        y, _, J, c, it = solve_at(g, s.ravel(), ii.ravel())
        Y[:, :, fine] = y.reshape(3, n, -1)
        JJ[:, :, :, fine] = J.reshape(3, 4, n, -1)
        conv[:, fine] = c.reshape(n, -1)
        iters[:, fine] = it.reshape(n, -1)
    # ---- repair: problems with a failure where it matters are marched sample by sample
    need = ~conv
    if s_max is not None:
        need &= s_vals[None, :] <= s_max[:, None]
    bad = np.flatnonzero(need.any(1))
    if bad.size:
        yb1 = np.array(y_start, float)[:, bad]
        yb2 = yb1.copy()
        sb1 = np.full(bad.size, s_vals[0])
        sb2 = sb1.copy()
        nok = np.zeros(bad.size, int)
        for j in range(m):
            s = np.full(bad.size, s_vals[j])
            use = (nok >= 2) & (sb1 != sb2)
            ex = yb1 + (yb1 - yb2) * ((s - sb1) / np.where(use, sb1 - sb2, 1.0))
            guess = np.where(use & np.all(np.isfinite(ex), 0), ex, yb1)
            y, _, J, c, it = solve_at(guess, s, bad)
            Y[:, bad, j], JJ[:, :, bad, j], conv[bad, j], iters[bad, j] = y, J, c, it
            yb2, sb2 = np.where(c, yb1, yb2), np.where(c, sb1, sb2)
            yb1, sb1 = np.where(c, y, yb1), np.where(c, s, sb1)
            nok += c
    T = -solve3(JJ.reshape(3, 4, -1), JJ[:, 3].reshape(3, -1)).reshape(3, n, m)
    return Path(Y, JJ, T, conv, iters, int(bad.size))


# ============================================================================ 5. tube limit curve
class Limit(NamedTuple):
    """First pressure maximum per angle (softjax.core.continuation.LimitPoint, batched).

    found: (n,) bool; control: ri at the maximum / Ri (or the last valid sample); load: P_max / mu
    (or the largest valid sampled load); y: (3, n) (lambda_z, tau Ri, P/mu) there.
    """

    found: np.ndarray
    control: np.ndarray
    load: np.ndarray
    y: np.ndarray


def _radius_fun(tc, ca, sa):
    """Residual with ri prescribed: y = (lambda_z, tau Ri, P/mu), s = ri/Ri; J (3, 4) with d r/d s."""

    def fun(z, s, sel):
        e, J = tube_eval(tc, np.stack([z[0], s, z[1]]), z[2], ca[sel], sa[sel], cols=(0, 3, 1), ncol=4)
        J[0, 2], J[1, 2], J[2, 2] = -1.0, 0.0, 0.0
        return e, J

    return fun


def limit_curve(tc, ca, sa, ri_max_ratio=4.0, n_steps=48, n_bisect=40, xtol=1e-12, stride=8):
    """First pressure maximum of every tube (softjax.tube.limit_pressure, free mode), all at once.

    Path: ri from Ri to ``ri_max_ratio`` Ri in ``n_steps`` samples (:func:`path`), unknowns (lambda_z,
    tau, P); the first decrease of P is bracketed by the samples around it and refined as the root of
    dP/dri = -[J^{-1} dR/dri]_P by regula falsi with the Illinois modification (midpoint fallback)
    to ``xtol`` of the bracket, exactly softjax.core.continuation.first_maximum, vectorised.

    Parameters
    ----------
    tc : TubeConsts
    ca, sa : ndarray, shape (n,)
        cos(alpha), sin|alpha| of each tube.

    Returns
    -------
    Limit
    """
    n = ca.size
    s_vals = np.linspace(1.0, ri_max_ratio, n_steps)
    fun = _radius_fun(tc, ca, sa)
    pth = path(fun, np.stack([np.ones(n), np.zeros(n), np.zeros(n)]), s_vals, n, stride=stride, flush=1)
    loads = pth.y[2]
    valid = np.cumprod(pth.converged, 1).astype(bool)
    dec = (loads[:, 1:] < loads[:, :-1]) & valid[:, 1:]
    has = dec.any(1)
    i_dec = np.argmax(dec, 1)
    lo = s_vals[np.maximum(i_dec - 1, 0)]
    hi = s_vals[np.minimum(i_dec + 1, n_steps - 1)]
    best_s, best_load = lo.copy(), np.zeros(n)
    best_y, best_conv = np.zeros((3, n)), np.zeros(n, bool)
    act = np.flatnonzero(has)
    if act.size:
        a, b = lo[act], hi[act]
        ga, gb = np.zeros(act.size), np.zeros(act.size)
        side = np.zeros(act.size, int)
        g_best = np.full(act.size, np.inf)
        sb, lb = a.copy(), np.zeros(act.size)
        yb, cb = np.zeros((3, act.size)), np.zeros(act.size, bool)
        xt = xtol * (b - a)
        i = 0
        live = np.arange(act.size)  # positions in act still refining
        h = s_vals[1] - s_vals[0]
        while live.size and i < n_bisect + 2:
            aa, bb, gaa, gbb = a[live], b[live], ga[live], gb[live]
            rf = (aa * gbb - bb * gaa) / np.where(gbb != gaa, gbb - gaa, 1.0)
            use = (gaa > 0) & (gbb < 0) & (rf > aa) & (rf < bb)
            s = aa if i == 0 else bb if i == 1 else np.where(use, rf, 0.5 * (aa + bb))
            # start: the cubic Hermite of the path samples around s
            idx = act[live]
            k = np.clip(((s - s_vals[0]) / h).astype(int), 0, n_steps - 2)
            th = (s - s_vals[k]) / h
            th2, th3 = th * th, th * th * th
            ya, yb_ = pth.y[:, idx, k], pth.y[:, idx, k + 1]
            ta, tb = pth.tangent[:, idx, k], pth.tangent[:, idx, k + 1]
            y0 = ((2 * th3 - 3 * th2 + 1) * ya + (th3 - 2 * th2 + th) * h * ta + (3 * th2 - 2 * th3) * yb_
                  + (th3 - th2) * h * tb)
            y0 = np.where(np.isfinite(y0), y0, pth.y[:, idx, k])
            y, _, J, c, _ = newton(lambda z, sub, s=s, idx=idx: fun(z, s if sub is None else s[sub],
                                                                   idx if sub is None else idx[sub]),
                                   y0, flush=1)
            g = -solve3(J, J[:, 3])[2]
            g = np.where(np.isfinite(g), g, 0.0)
            ends = i < 2
            rising = g > 0
            a_n = aa if ends else np.where(rising, s, aa)
            b_n = bb if ends else np.where(rising, bb, s)
            ga_new = np.where(rising, g, np.where(side[live] < 0, 0.5 * gaa, gaa))
            gb_new = np.where(rising, np.where(side[live] > 0, 0.5 * gbb, gbb), g)
            ga[live] = g if i == 0 else gaa if ends else ga_new
            gb[live] = g if i == 1 else gbb if ends else gb_new
            side[live] = 0 if ends else np.where(rising, 1, -1)
            better = np.abs(g) < g_best[live]
            bl = live[better]
            sb[bl], g_best[bl], lb[bl], yb[:, bl], cb[bl] = s[better], np.abs(g[better]), y[2, better], \
                y[:, better], c[better]
            a[live], b[live] = a_n, b_n
            done = (i >= 1) & ((b_n - a_n <= xt[live]) | (g == 0.0))
            live = live[~done]
            i += 1
        best_s[act], best_load[act], best_y[:, act], best_conv[act] = sb, lb, yb, cb
    found = has & best_conv
    last = np.where(valid, np.arange(n_steps), 0).max(1)
    load = np.where(found, best_load, np.where(valid, loads, -np.inf).max(1))
    control = np.where(found, best_s, s_vals[last])
    return Limit(found, control, load, best_y)


# ============================================================================ 6. tube flags and maps
def tube_stable(y, J):
    """Pressure-controlled stability of free-tube equilibria (softjax.tube.model.is_stable), batched.

    At an equilibrium the Hessian of the potential energy in the scaled unknowns is H = M J with
    M = d(grad Pi)/d(e) from the energy-gradient identity (softjax.tube.model.energy_gradient):
    grad Pi = (e2 + pi y1^2 e1 + y2 e3, 2 pi lam y1 e1, lam e3). H is symmetrised and tested by
    Sylvester's criterion (leading minors > 0; the diagonal scaling softjax applies does not change
    their signs).

    Parameters
    ----------
    y : ndarray, shape (3, n)
    J : ndarray, shape (3, >=3, n)

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    lam, y1, y2 = y
    a, b = math.pi * y1 * y1, 2.0 * math.pi * lam * y1
    H0 = [a * J[0, j] + J[1, j] + y2 * J[2, j] for j in range(3)]
    H1 = [b * J[0, j] for j in range(3)]
    H2 = [lam * J[2, j] for j in range(3)]
    h00, h11, h22 = H0[0], H1[1], H2[2]
    h01, h02, h12 = 0.5 * (H0[1] + H1[0]), 0.5 * (H0[2] + H2[0]), 0.5 * (H1[2] + H2[1])
    m2 = h00 * h11 - h01 * h01
    m3 = h00 * (h11 * h22 - h12 * h12) - h01 * (h01 * h22 - h12 * h02) + h02 * (h01 * h12 - h11 * h02)
    return (h00 > 0) & (m2 > 0) & (m3 > 0)


def tube_admissible(tc, params, y, ri_max_ratio=4.0):
    """softjax.tube.model.admissible, batched: finite, lambda_z > 0, 0 < ri < ro, the principal stretches
    R/(r lam), r/R, lam finite and positive at the faces Ri, Rm, Ro and the fibre-layer points (exact
    for the whole wall: r^2 is affine in R^2), ri <= ratio Ri.

    Parameters
    ----------
    tc : TubeConsts
    params : softjax.tube.TubeParams
    y : ndarray, shape (3, n)

    Returns
    -------
    ok : ndarray of bool (n,)
    ro : ndarray (n,)
        Outer radius, mm.
    """
    lam, ri, tau = y[0], y[1] * tc.Ri, y[2] / tc.Ri
    Ri = tc.Ri
    R = tc.Radm                                # Ri, Rm, Ro, fibre points
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.sqrt(ri * ri + (R * R - Ri * Ri) / lam)
        F = np.stack([R / (r * lam), r / R])
        ro = r[2]
        good = np.all(np.isfinite(F) & (F > 0), (0, 1))
    fin = np.isfinite(lam) & np.isfinite(ri) & np.isfinite(tau) & np.isfinite(ro)
    return fin & (lam > 0) & (ri > 0) & (ro > ri) & good & (ri <= ri_max_ratio * Ri), ro


class TubeMap(NamedTuple):
    """A +-alpha tube map (angles x pressures), internal units; fields (n_alpha, n_p) unless noted.

    lambda_z, ri (mm), tau (rad/mm): NaN where not ok; ok: converged & stable & admissible & below the
    limit (& covered); converged, stable, admissible; limit_kpa (n_alpha,): P_max where found, else NaN;
    path: the :class:`Path` of the pressure march; limit: the :class:`Limit` (None without).
    """

    lambda_z: np.ndarray
    ri: np.ndarray
    tau: np.ndarray
    ok: np.ndarray
    converged: np.ndarray
    stable: np.ndarray
    admissible: np.ndarray
    limit_kpa: np.ndarray
    path: Path
    limit: Limit | None


def tube_map(params, alpha_rad, pressures_mpa, with_limit=True, stride=8, ri_max_ratio=4.0):
    """The +-alpha free-tube map of softjax.maps.extension_map (or the states of vmapped
    ``tube.ramp(..., Options(check_limit=False))`` with ``with_limit=False``), in batched NumPy.

    Parameters
    ----------
    params : softjax.tube.TubeParams
        Geometry and materials; the signs of its angles give the families (+-alpha).
    alpha_rad : ndarray, shape (n_alpha,)
        |alpha| of every tube, rad.
    pressures_mpa : ndarray, shape (n_p,)
        Ascending pressures, MPa.
    with_limit : bool
        Compute the limit curve and mask the states beyond it (and those the limit search did not
        cover), as softjax's map; False: states only (ok = converged & stable & admissible).
    stride : int
        Coarse-march stride of :func:`path`.

    Returns
    -------
    TubeMap
    """
    tc = tube_consts(params)
    alpha = np.asarray(alpha_rad, float)
    ca, sa = np.cos(alpha), np.abs(np.sin(alpha))
    n = alpha.size
    p = np.asarray(pressures_mpa, float) / tc.mu
    lim = limit_curve(tc, ca, sa, ri_max_ratio) if with_limit else None

    def fun(y, s, sel):
        e, J = tube_eval(tc, y, s, ca[sel], sa[sel], ncol=4)
        J[0, 3], J[1, 3], J[2, 3] = -1.0, 0.0, 0.0
        return e, J

    pth = path(fun, np.stack([np.ones(n), np.ones(n), np.zeros(n)]), p, n, stride=stride,
               s_max=None if lim is None else lim.load, flush=2)
    y = pth.y.reshape(3, -1)
    stable = tube_stable(y, pth.J.reshape(3, 4, -1)).reshape(n, -1)
    adm = tube_admissible(tc, params, y, ri_max_ratio)[0].reshape(n, -1)
    ok = pth.converged & stable & adm
    limit_kpa = np.full(n, np.nan)
    if lim is not None:
        ok &= p[None, :] <= lim.load[:, None]
        limit_kpa = np.where(lim.found, lim.load * tc.mu * 1e3, np.nan)
    nan = lambda v: np.where(ok, v, np.nan)  # noqa: E731
    return TubeMap(nan(pth.y[0]), nan(pth.y[1] * tc.Ri), nan(pth.y[2] / tc.Ri), ok, pth.converged, stable,
                   adm, limit_kpa, pth, lim)


# ============================================================================ 7. bending kappa(P)
RTOL_BEND = 1e-9  # softjax.bending.equilibrium.RTOL: rounding allowance of the covered-range comparisons


class BendConsts(NamedTuple):
    """Per-design constants of the +-alpha bending tube (softjax.bending.model), angle-free.

    d_e, wm_e: (Ne, 1) lever arms and weights w rho mu d of the elastomer points; d_f, wm_f, wd_f:
    (Nf, 1) the fibre-layer points, weights w rho c1 mu d and w rho d; E2: 2 c2 E; cap: 2 Ri^3 J (N mm
    per MPa); mu_bar: residual scale; k0: kappa_0; k_cov: (1 - margin) kappa_0; d_lo, d_hi: lever arms
    of the outer fibre-layer surface at phi = 0 and pi (min_stretch); margin, n_limit: the limit
    search's ``Options.kappa_margin`` and ``Options.n_limit``.
    """

    d_e: np.ndarray
    wm_e: np.ndarray
    d_f: np.ndarray
    wm_f: np.ndarray
    wd_f: np.ndarray
    E2: float
    cap: float
    mu_bar: float
    k0: float
    k_cov: float
    d_lo: float
    d_hi: float
    margin: float
    n_limit: int


def bend_consts(params, opts=None) -> BendConsts:
    """:class:`BendConsts` from a :class:`softjax.bending.BendingParams` (tables from softjax's own
    quadrature points, built once outside the timing)."""
    import jax.numpy as jnp

    from softjax import bending

    opts = bending.Options() if opts is None else opts
    q = opts.quad
    p = params._replace(alpha=jnp.array([0.5, -0.5]))  # fractions depend on the family count only
    col = lambda x: np.ascontiguousarray(np.asarray(x, float)[:, None])  # noqa: E731
    d_e, w_e, mu_e = (np.asarray(x) for x in bending.quadrature_points(p, p.Ri, p.Ro, q.n_rho, q.n_phi))
    d_f, w_f, mu_f = (np.asarray(x) for x in bending.quadrature_points(
        p, p.Ro, p.Ro + p.fibre_layer, q.n_layer, q.n_phi))
    c1, c2 = (float(c) for c in bending.fibre_fractions(p))
    cap = 2.0 * float(p.Ri) ** 3 * float(bending.cap_integral(p, opts=opts))
    k0 = float(bending.max_curvature(p))
    rho = float(p.Ro) + float(p.fibre_layer)
    arm = float(p.Ri) * math.cos(float(p.phi_bar))
    return BendConsts(col(d_e), col(w_e * mu_e * d_e), col(d_f), col(w_f * c1 * mu_f * d_f), col(w_f * d_f),
                      2.0 * c2 * float(p.E), cap, 0.5 * (float(p.mu_limited) + float(p.mu_extensible)), k0,
                      k0 * (1.0 - float(opts.kappa_margin)), arm - rho, arm + rho, float(opts.kappa_margin),
                      int(opts.n_limit))


def bend_moment(bc: BendConsts, kappa, c2a, s2, chunk=256):
    """(M_mat, dM_mat/dkappa) at many states: kappa, c2a = cos^2 alpha, s2 = sin^2 alpha, all (n,).

    ``M = sum wm (lam - lam^-3) + E2 s2 sum wd lam (1 - 1/sqrt(c2a + lam^2 s2))``, lam = 1 + kappa d
    (softjax.bending.model.material_moment with sigma_zz written out), derivative analytic. The
    (192 points, n) temporaries are processed ``chunk`` states at a time so they stay in cache (about
    4x faster than one pass over 7371 states).
    """
    n = kappa.size
    if n > chunk:
        m, dm = np.empty(n), np.empty(n)
        for i in range(0, n, chunk):
            sl = slice(i, i + chunk)
            m[sl], dm[sl] = _bend_moment(bc, kappa[sl], c2a[sl], s2[sl])
        return m, dm
    return _bend_moment(bc, kappa, c2a, s2)


def _bend_moment(bc: BendConsts, kappa, c2a, s2):
    lam = 1.0 + kappa * bc.d_e
    il = 1.0 / lam
    il3 = il * il * il
    m = bc.wm_e[:, 0] @ (lam - il3)
    dm = (bc.wm_e * bc.d_e)[:, 0] @ (1.0 + 3.0 * il3 * il)
    lam = 1.0 + kappa * bc.d_f
    il = 1.0 / lam
    il3 = il * il * il
    l2s2 = lam * lam * s2
    isq = 1.0 / np.sqrt(c2a + l2s2)
    m += bc.wm_f[:, 0] @ (lam - il3) + bc.E2 * s2 * (bc.wd_f[:, 0] @ (lam * (1.0 - isq)))
    dm += ((bc.wm_f * bc.d_f)[:, 0] @ (1.0 + 3.0 * il3 * il)
           + bc.E2 * s2 * ((bc.wd_f * bc.d_f)[:, 0] @ (1.0 - isq + l2s2 * isq * isq * isq)))
    return m, dm


def bend_slope_curvature(bc: BendConsts, kappa, c2a, s2):
    """(dM_mat/dkappa, d2M_mat/dkappa2) at many states (n,), analytic: with ``q = c2a + lam^2 s2``,
    ``dM = sum wm d (1 + 3 lam^-4) + E2 s2 sum wd d (1 - c2a q^-3/2)`` and
    ``d2M = -12 sum wm d^2 lam^-5 + 3 E2 s2^2 c2a sum wd d^2 lam q^-5/2`` (the limit refinement's
    Newton on dM/dkappa = 0, only at angles whose samples decrease; and the quintic predictor's
    d2kappa/dP2 at the coarse cells of :func:`_bend_march`)."""
    wd_e = (bc.wm_e * bc.d_e)[:, 0]
    lam = 1.0 + kappa * bc.d_e
    il = 1.0 / lam
    il4 = (il * il) ** 2
    dm = wd_e @ (1.0 + 3.0 * il4)
    d2 = -12.0 * ((wd_e * bc.d_e[:, 0]) @ (il4 * il))
    wd_m, wd_p = (bc.wm_f * bc.d_f)[:, 0], (bc.wd_f * bc.d_f)[:, 0]
    lam = 1.0 + kappa * bc.d_f
    il = 1.0 / lam
    il4 = (il * il) ** 2
    isq = 1.0 / np.sqrt(c2a + lam * lam * s2)
    i3 = isq * isq * isq
    dm += wd_m @ (1.0 + 3.0 * il4) + bc.E2 * s2 * (wd_p @ (1.0 - c2a * i3))
    d2 += (-12.0 * ((wd_m * bc.d_f[:, 0]) @ (il4 * il))
           + 3.0 * bc.E2 * s2 * s2 * c2a * ((wd_p * bc.d_f[:, 0]) @ (lam * i3 * isq * isq)))
    return dm, d2


class BendLimit(NamedTuple):
    """Limit search of every angle (softjax.bending.limit_pressure; fields (n_alpha,) unless noted).

    found: P(kappa) has a first maximum on the covered range; control: kappa there (else the end of
    the covered range); load: P there (else the largest sample, P at the covered end); kappa_lim,
    kappa_cov, p_cov: what the states are checked against (softjax.bending.equilibrium._bounds);
    kappas (m,), loads, slopes (n_alpha, m): the samples of P(kappa) and dP/dkappa; iterations: Newton
    steps of the refinement (0 where nothing decreases)."""

    found: np.ndarray
    control: np.ndarray
    load: np.ndarray
    kappa_lim: np.ndarray
    kappa_cov: np.ndarray
    p_cov: np.ndarray
    kappas: np.ndarray
    loads: np.ndarray
    slopes: np.ndarray
    iterations: np.ndarray


def bend_limit(bc: BendConsts, c2a, s2, max_iter=MAX_ITER) -> BendLimit:
    """First maximum of P(kappa) on ``kappa in [0, k_cov]`` for every angle at once (c2a, s2 (n_alpha,)).

    softjax's rule (softjax.bending.equilibrium._limit_search): ``n_limit`` samples at
    ``k0 (1 - margin^t)``, t equally spaced in [0, 1] (the covered end last), valid up to the first
    non-finite one; no decrease among them: not found, ``load`` the largest sample, ``control`` the last
    valid sample. The samples' curvatures are the same for every angle, so the angle-free terms (the
    elastomer and the fibre layer's matrix, 3/4 of the points) are evaluated once per sample and only the
    fibre term per (angle, sample). Where the samples decrease, the maximum is bracketed by the samples
    around the first decrease (as softjax.core.continuation.first_maximum) and refined by Newton on
    dM/dkappa = 0 with the analytic d2M/dkappa2 (:func:`bend_slope_curvature`), bisection when a step
    leaves the bracket or the curve is not concave, to rounding (softjax: regula falsi to 1e-12 of the
    bracket); those angles only.
    """
    na = c2a.size
    kap = bc.k0 * (1.0 - bc.margin ** np.linspace(0.0, 1.0, bc.n_limit))  # (m,)
    lam = 1.0 + kap * bc.d_e  # (Ne, m)
    il = 1.0 / lam
    il3 = il * il * il
    m0 = bc.wm_e[:, 0] @ (lam - il3)
    dm0 = (bc.wm_e * bc.d_e)[:, 0] @ (1.0 + 3.0 * il3 * il)
    lam = 1.0 + kap * bc.d_f  # (Nf, m)
    il = 1.0 / lam
    il3 = il * il * il
    m0 += bc.wm_f[:, 0] @ (lam - il3)
    dm0 += (bc.wm_f * bc.d_f)[:, 0] @ (1.0 + 3.0 * il3 * il)
    isq = 1.0 / np.sqrt(c2a[:, None, None] + (lam * lam) * s2[:, None, None])  # (na, Nf, m)
    es = bc.E2 * s2[:, None]
    loads = (m0 + es * np.einsum("f,afm->am", bc.wd_f[:, 0], lam * (1.0 - isq))) / bc.cap
    slopes = (dm0 + es * np.einsum("f,afm->am", (bc.wd_f * bc.d_f)[:, 0],
                                   1.0 - c2a[:, None, None] * isq * isq * isq)) / bc.cap
    n = kap.size
    valid = np.cumprod(np.isfinite(loads), axis=1).astype(bool)
    dec = (loads[:, 1:] < loads[:, :-1]) & valid[:, 1:]
    found = dec.any(axis=1)
    control = kap[np.max(np.where(valid, np.arange(n), 0), axis=1)]
    load = np.max(np.where(valid, loads, -np.inf), axis=1)
    iters = np.zeros(na, int)
    sel = np.flatnonzero(found)
    if sel.size:
        i_dec = np.argmax(dec[sel], axis=1)  # first i with P_{i+1} < P_i
        a, b = kap[np.maximum(i_dec - 1, 0)], kap[np.minimum(i_dec + 1, n - 1)]
        x, ca, sa = kap[i_dec], c2a[sel], s2[sel]  # start: the peak sample
        act = np.arange(sel.size)
        while act.size:
            g, h = bend_slope_curvature(bc, x[act], ca[act], sa[act])
            up = g > 0
            a[act], b[act] = np.where(up, x[act], a[act]), np.where(up, b[act], x[act])
            step = g / h
            xn = x[act] - step
            newton = (xn >= a[act]) & (xn <= b[act]) & (h < 0)
            tol = 4.0 * np.finfo(float).eps * np.abs(x[act])
            done = (newton & (np.abs(step) <= tol)) | (g == 0.0) | (b[act] - a[act] <= tol)
            x[act] = np.where(g == 0.0, x[act], np.where(newton, xn, 0.5 * (a[act] + b[act])))
            iters[sel[act]] += 1
            act = act[~done & (iters[sel[act]] < max_iter)]
        control[sel] = x
        load[sel] = bend_moment(bc, x, ca, sa)[0] / bc.cap
    kappa_lim = np.where(found, control, np.inf)
    kappa_cov = np.where(found, bc.k_cov, np.minimum(bc.k_cov, control))
    p_cov = np.where(found, np.inf, load)
    return BendLimit(found, control, load, kappa_lim, kappa_cov, p_cov, kap, loads, slopes, iters)


def _bend_newton(bc, k, P, c2a, s2, k_hi=None, tol=TOL, max_iter=MAX_ITER):
    """Newton on (P(kappa) - P)/mu_bar = 0 for many states at once (analytic slope), every iterate kept
    inside [0, k_hi) (default kappa_0) by halving towards the bound; a converged state takes the
    polishing step of softjax.core.solver (from the evaluation that converged: no extra one).
    Returns (kappa, slope at the converged iterate, converged, iterations)."""
    k = np.array(k, float)
    hi = np.full(k.size, bc.k0) if k_hi is None else k_hi
    sc = 1.0 / (bc.cap * bc.mu_bar)
    m, dm = bend_moment(bc, k, c2a, s2)
    r = m * sc - P / bc.mu_bar
    it = np.zeros(k.size, int)
    act = np.flatnonzero(np.abs(r) > tol)
    while act.size:
        ka = k[act]
        kn = ka - r[act] / (dm[act] * sc)
        kn = np.where(kn < hi[act], kn, 0.5 * (ka + hi[act]))
        kn = np.where(kn >= 0.0, kn, 0.5 * ka)
        mm, dd = bend_moment(bc, kn, c2a[act], s2[act])
        k[act], m[act], dm[act] = kn, mm, dd
        r[act] = mm * sc - P[act] / bc.mu_bar
        it[act] += 1
        act = act[(np.abs(r[act]) > tol) & (it[act] < max_iter) & np.isfinite(r[act])]
    conv = np.abs(r) <= tol
    return np.where(conv, k - r / (dm * sc), k), dm, conv, it


def _bend_predict(lim: BendLimit, P):
    """kappa at every (angle, pressure) from the limit search's samples that bracket P on their rising
    part: the cubic Hermite interpolant of kappa(P) with the tangents 1 / (dP/dkappa) of the samples,
    linear where a bracketing slope is not positive; past the rising part the last rising sample;
    clamped to the covered range (softjax.bending.starts.guess_from_samples, all cells at once)."""
    kap, L, S = lim.kappas, lim.loads, lim.slopes
    n = kap.size
    up = np.concatenate([np.ones((L.shape[0], 1), bool), L[:, 1:] >= L[:, :-1]], axis=1)
    rising = np.cumprod(np.isfinite(L) & up, axis=1).astype(bool)
    n_rise = rising.sum(axis=1)  # the rising samples are a prefix, nondecreasing
    j = np.sum(rising[:, None, :] & (L[:, None, :] < P[None, :, None]), axis=2)  # first rising sample >= P
    inside = j < n_rise[:, None]
    j = np.minimum(j, n - 1)
    i = np.maximum(j - 1, 0)
    li, lj = np.take_along_axis(L, i, 1), np.take_along_axis(L, j, 1)
    si, sj = np.take_along_axis(S, i, 1), np.take_along_axis(S, j, 1)
    ki, kj = kap[i], kap[j]
    dp = lj - li
    pos = dp > 0
    t = np.clip(np.where(pos, (P[None, :] - li) / np.where(pos, dp, 1.0), 1.0), 0.0, 1.0)
    herm = (si > 0) & (sj > 0) & np.isfinite(si) & np.isfinite(sj) & pos
    ti = np.where(herm, dp / np.where(herm, si, 1.0), 0.0)
    tj = np.where(herm, dp / np.where(herm, sj, 1.0), 0.0)
    k = ki + t * t * (3.0 - 2.0 * t) * (kj - ki) + t * (1.0 - t) * ((1.0 - t) * ti - t * tj)
    k = np.where(herm & np.isfinite(k), k, ki + t * (kj - ki))
    k = np.where(inside, k, kap[np.maximum(n_rise - 1, 0)][:, None])
    return np.minimum(k, lim.kappa_cov[:, None])


class BendMap(NamedTuple):
    """Bending map, fields (n_alpha, n_p): kappa (rad/mm, NaN where not ok), ok, converged, stable,
    admissible, below_limit, iterations; limit: the :class:`BendLimit` of every angle (None without the
    limit search)."""

    kappa: np.ndarray
    ok: np.ndarray
    converged: np.ndarray
    stable: np.ndarray
    admissible: np.ndarray
    below_limit: np.ndarray
    iterations: np.ndarray
    limit: BendLimit | None


def bend_map(bc: BendConsts, alpha_rad, pressures_mpa, stride=None, limit=True):
    """kappa(P) of every (angle, pressure) at once, with softjax.bending.ramp's limit search and flags.

    ``limit=True`` (the benchmark's baseline, the work of softjax.bending.ramp): the limit search of
    every angle (:func:`bend_limit`); the coarse pressures (every ``stride``-th, default 16, and the
    last) all at once by Newton from the cubic Hermite inverse of the search's samples
    (:func:`_bend_predict`), then ONE Newton over all remaining cells from the quintic Hermite
    predictor between the coarse neighbours (kappa, dkappa/dP = cap / M' and
    d2kappa/dP2 = -M'' cap^2 / M'^3 there, :func:`_bend_march`); about 0.33 Newton steps per state on
    the benchmark grid. Newton's iterates stay below the limit curvature where a maximum was found
    and P is at most its load (else below kappa_0). Flags as softjax: stable = dM/dkappa > 0 at the
    converged iterate; admissible = finite, min stretch > 0, kappa <= kappa_cov (1 + 1e-9) and
    P <= p_cov (1 + 1e-9) (:class:`BendLimit`: with no maximum found p_cov is the largest sample, P at
    the covered end); below_limit = no maximum found, or stable and kappa <= kappa_lim; ok = converged
    & stable & admissible & below_limit.

    ``limit=False`` (the baseline before the limit search, softjax.bending.solve without ``limit=``):
    no limit search, the coarse pressures (default every 8th) by a march (tangent predictor), the rest
    from the cubic Hermite predictor, admissible against P(kappa_cov), below_limit all True.
    """
    a = np.asarray(alpha_rad, float)
    P = np.asarray(pressures_mpa, float)
    na, npr = a.size, P.size
    c2a, s2 = np.cos(a) ** 2, np.sin(a) ** 2
    stride = (16 if limit else 8) if stride is None else stride
    if limit:
        lim = bend_limit(bc, c2a, s2)
        k_cov, p_cov, k_lim = lim.kappa_cov[:, None], lim.p_cov[:, None], lim.kappa_lim[:, None]
        # Newton's upper bound per cell: the limit curvature below a found maximum, else kappa_0
        k_hi = np.where(lim.found[:, None] & (P[None, :] <= lim.load[:, None]), k_lim, bc.k0)
    else:
        lim = None
        k_cov = np.full((na, 1), bc.k_cov)
        p_cov = (bend_moment(bc, np.full(na, bc.k_cov), c2a, s2)[0] / bc.cap)[:, None]
        k_lim = np.full((na, 1), np.inf)
        k_hi = np.full((na, npr), bc.k0)
    K, D, conv, iters = _bend_march(bc, P, c2a, s2, stride, k_cov[:, 0], k_hi, lim)
    stable = D > 0
    smin = 1.0 + np.minimum(K * bc.d_lo, K * bc.d_hi)
    adm = (np.isfinite(K) & (smin > 0) & (K <= k_cov * (1.0 + RTOL_BEND))
           & (P[None, :] <= p_cov * (1.0 + RTOL_BEND)))
    below = ~np.isfinite(k_lim) | (stable & (K <= k_lim))
    ok = conv & stable & adm & below
    return BendMap(np.where(ok, K, np.nan), ok, conv, stable, adm, below, iters, lim)


def _below(g, k_lo, k_hi):
    """The predictor ``g`` kept strictly below Newton's bound ``k_hi``: half-way from ``k_lo`` (the last
    converged curvature) where it reaches it."""
    return np.where(g < k_hi, g, 0.5 * (k_lo + k_hi))


def _bend_march(bc, P, c2a, s2, stride, k_cov, k_hi, lim=None):
    """Every cell from predictors: the coarse pressures (every ``stride``-th and the last) by a march
    over them (all angles together, tangent predictor dkappa/dP = cap / M' from the last converged
    state) -- or, with ``lim``, all at once from the limit search's samples (:func:`_bend_predict`) --,
    then ONE Newton over all remaining cells from the Hermite predictor between the coarse neighbours:
    cubic (values and tangents), or with ``lim`` quintic (also the analytic second derivatives,
    :func:`bend_slope_curvature`). ``k_cov`` (n_alpha,): the predictors' clamp; ``k_hi``
    (n_alpha, n_p): Newton's bound.
    Returns (kappa, dM/dkappa, converged, iterations), each (n_alpha, n_p)."""
    na, npr = c2a.size, P.size
    K = np.zeros((na, npr))
    D = np.zeros((na, npr))
    conv = np.zeros((na, npr), bool)
    iters = np.zeros((na, npr), int)
    coarse = list(range(0, npr, stride))
    if coarse[-1] != npr - 1:
        coarse.append(npr - 1)
    cj = np.array(coarse)
    if lim is not None:
        nc = cj.size
        rep = lambda x: np.broadcast_to(x[:, None], (na, nc)).ravel()  # noqa: E731
        g = _bend_predict(lim, P[cj])
        k, dm, c, it = _bend_newton(bc, _below(g, 0.0, k_hi[:, cj]).ravel(),
                                    np.broadcast_to(P[cj], (na, nc)).ravel(), rep(c2a), rep(s2),
                                    k_hi=k_hi[:, cj].ravel())
        K[:, cj], D[:, cj] = k.reshape(na, nc), dm.reshape(na, nc)
        conv[:, cj], iters[:, cj] = c.reshape(na, nc), it.reshape(na, nc)
    else:
        k1, p1 = np.zeros(na), np.zeros(na)
        t1 = bc.cap / bend_moment(bc, np.zeros(na), c2a, s2)[1]
        for j in coarse:
            guess = _below(np.minimum(k1 + t1 * (P[j] - p1), k_cov), k1, k_hi[:, j])
            k, dm, c, it = _bend_newton(bc, guess, np.full(na, P[j]), c2a, s2, k_hi=k_hi[:, j])
            K[:, j], D[:, j], conv[:, j], iters[:, j] = k, dm, c, it
            k1, p1, t1 = np.where(c, k, k1), np.where(c, P[j], p1), np.where(c, bc.cap / dm, t1)
    fine = np.setdiff1d(np.arange(npr), cj)
    if fine.size:
        kR = np.searchsorted(cj, fine)
        jL, jR = cj[kR - 1], cj[kR]
        H = P[jR] - P[jL]
        th = (P[fine] - P[jL]) / H
        th2, th3 = th * th, th * th * th
        kl, kr = K[:, jL], K[:, jR]
        tl, tr = bc.cap / D[:, jL], bc.cap / D[:, jR]
        if lim is not None:
            # quintic Hermite: also d2kappa/dP2 = -M'' cap^2 / M'^3 at the coarse cells (analytic)
            nc = cj.size
            rep = lambda x: np.broadcast_to(x[:, None], (na, nc)).ravel()  # noqa: E731
            dmc, d2c = bend_slope_curvature(bc, K[:, cj].ravel(), rep(c2a), rep(s2))
            cc = np.zeros((na, npr))
            cc[:, cj] = (-d2c * bc.cap**2 / dmc**3).reshape(na, nc)
            cl, cr = cc[:, jL], cc[:, jR]
            th4, th5 = th3 * th, th3 * th2
            H2 = H * H
            g = ((1 - 10 * th3 + 15 * th4 - 6 * th5) * kl + (th - 6 * th3 + 8 * th4 - 3 * th5) * H * tl
                 + 0.5 * (th2 - 3 * th3 + 3 * th4 - th5) * H2 * cl + (10 * th3 - 15 * th4 + 6 * th5) * kr
                 + (-4 * th3 + 7 * th4 - 3 * th5) * H * tr + 0.5 * (th3 - 2 * th4 + th5) * H2 * cr)
        else:
            g = ((2 * th3 - 3 * th2 + 1) * kl + (th3 - 2 * th2 + th) * H * tl + (3 * th2 - 2 * th3) * kr
                 + (th3 - th2) * H * tr)
        good = conv[:, jL] & conv[:, jR]
        g = np.where(good & np.isfinite(g), g, np.minimum(kl + tl * (P[fine] - P[jL]), k_cov[:, None]))
        hi = k_hi[:, fine]
        rep = lambda x: np.broadcast_to(x[:, None], (na, fine.size)).ravel()  # noqa: E731
        k, dm, c, it = _bend_newton(bc, _below(g, kl, hi).ravel(),
                                    np.broadcast_to(P[fine], (na, fine.size)).ravel(), rep(c2a), rep(s2),
                                    k_hi=hi.ravel())
        K[:, fine], D[:, fine] = k.reshape(na, -1), dm.reshape(na, -1)
        conv[:, fine], iters[:, fine] = c.reshape(na, -1), it.reshape(na, -1)
    return K, D, conv, iters


# ============================================================================ self-check
def check_tube_eval(params=None, n=64, seed=0):
    """Max relative differences of :func:`tube_eval` at ``n`` random states (lambda 0.7..1.5, ri/Ri
    0.8..1.6, tau Ri -0.2..0.2, |alpha| 0..90 deg): residuals vs softjax.tube.model.equations (default
    QUAD) and vs the all-Gauss (40, 8) rule, Jacobian vs jax.jacfwd of softjax's and vs central
    differences of tube_eval itself. Returns a dict of the four numbers."""
    import jax
    import jax.numpy as jnp

    from softjax import tube
    from softjax.tube.model import equations

    params = tube.make_params((40.0, -40.0), elastomer="Smooth-Sil 950") if params is None else params
    rng = np.random.default_rng(seed)
    y = np.stack([rng.uniform(0.7, 1.5, n), rng.uniform(0.8, 1.6, n), rng.uniform(-0.2, 0.2, n)])
    alpha = rng.uniform(0.0, 0.5 * math.pi, n)
    P = rng.uniform(0.0, 0.1, n)
    tc = tube_consts(params)
    e, J = tube_eval(tc, y, P, np.cos(alpha), np.sin(alpha))

    def sj(quad):
        def one(yk, a, pk):
            prm = params._replace(alpha=jnp.stack([a, -a]))
            f = lambda z: equations(jnp.concatenate([z, pk[None]]), prm, quad)  # noqa: E731
            return f(yk), jax.jacfwd(f)(yk)
        return jax.jit(jax.vmap(one))(jnp.asarray(y.T), jnp.asarray(alpha), jnp.asarray(P))

    (e0, J0), (e1, _) = sj(tube.QUAD), sj((40, 8))
    e0, J0, e1 = np.asarray(e0).T, np.moveaxis(np.asarray(J0), 0, -1), np.asarray(e1).T
    h = 1e-6
    Jfd = np.stack([(tube_eval(tc, y + h * np.eye(3)[:, j:j + 1], P, np.cos(alpha), np.sin(alpha))[0]
                     - tube_eval(tc, y - h * np.eye(3)[:, j:j + 1], P, np.cos(alpha), np.sin(alpha))[0])
                    / (2 * h) for j in range(3)], 1)
    rel = lambda a, b: float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-3)))  # noqa: E731
    return {"e vs softjax": rel(e, e0), "e vs Gauss (40, 8)": rel(e, e1), "J vs softjax jacfwd": rel(J, J0),
            "J vs central differences": rel(J, Jfd)}


def main():
    """Compare the batched baselines with softjax on small grids and print max |difference|."""
    import time

    from softjax import bending, maps, tube

    d = check_tube_eval()
    print("tube_eval at 64 random states, max relative difference: "
          + ", ".join(f"{k} {v:.1e}" for k, v in d.items()))
    params = tube.make_params((40.0, -40.0), elastomer="Smooth-Sil 950")
    a_deg, p_kpa = np.linspace(0.0, 90.0, 46), np.linspace(0.0, 80.0, 81)
    t0 = time.perf_counter()
    m = tube_map(params, np.deg2rad(a_deg), p_kpa * 1e-3)
    t = time.perf_counter() - t0
    res = maps.extension_map(a_deg, p_kpa, params=params, progress=False)
    both = m.ok & ~res.mask
    lc, f = res.limit_curve, np.isfinite(res.limit_curve) & np.isfinite(m.limit_kpa)
    n_mask = int(np.sum(res.mask != ~m.ok))
    print(f"tube map 46x81: {1e6 * t / m.ok.size:.1f} us/state; mask differ {n_mask}, "
          f"max |lambda_z diff| {np.max(np.abs(m.lambda_z[both] - res.outputs['lambda_z'][both])):.1e}, "
          f"limit set equal {np.array_equal(np.isfinite(lc), np.isfinite(m.limit_kpa))}, max |limit diff| "
          f"{np.max(np.abs(lc[f] - m.limit_kpa[f])) if f.any() else 0.0:.1e} kPa")
    import jax
    import jax.numpy as jnp

    # bending: the thesis tube on 0..80 kPa (no maximum) and a tube whose P(kappa) has maxima
    # (phi_bar 89 deg, mu_limited 1 kPa) on 0..20 MPa, with states above the limits and the covered range
    al = np.deg2rad(np.linspace(0.0, 90.0, 19))
    cases = (("thesis tube, 0..80 kPa", bending.make_params(), np.linspace(0.0, 80.0, 81) / 1e3),
             ("phi_bar 89 deg, mu_limited 1 kPa, 0..20 MPa",
              bending.make_params(phi_bar_deg=89.0, mu_limited_kpa=1.0), np.linspace(0.0, 20.0, 81)))
    for name, bp, pr in cases:
        bm = bend_map(bend_consts(bp), al, pr)
        ramps = jax.jit(lambda a, p, bp=bp: jax.lax.map(  # noqa: E731
            lambda x: bending.ramp(bp._replace(alpha=jnp.stack([x, -x])), p), a))
        st, lp = jax.tree_util.tree_map(np.asarray, ramps(jnp.asarray(al), jnp.asarray(pr)))
        bo = st.ok & bm.ok & (pr[None, :] > 0)
        lim = bm.limit
        print(f"bending 19x81 ({name}): limits found {int(lim.found.sum())} (softjax {int(lp.found.sum())}, "
              f"same {np.array_equal(lim.found, lp.found)}), max rel limit diff kappa "
              f"{np.max(np.abs(lim.control / lp.control - 1)):.1e} P "
              f"{np.max(np.abs(lim.load / lp.load - 1)):.1e}; "
              f"ok {int(bm.ok.sum())} (softjax {int(st.ok.sum())}, {int(np.sum(st.ok != bm.ok))} differ), "
              f"max rel kappa diff {np.max(np.abs(bm.kappa[bo] / st.kappa[bo] - 1)):.1e}")

if __name__ == "__main__":
    main()
