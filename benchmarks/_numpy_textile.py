"""Batched NumPy baseline of the textile map (issue 24): softjax's ramp for every width of a width x
pressure grid at once -- the volume path, P_crit and all the pressure states, the same flags.

The equations softjax solves with ``Options(twist=False)`` (softjax/textile/model.py and kernel.py: the
untwisted system, the same states as the twisting solve for knits on the axes), in plain NumPy, vectorised
over every state and every Gauss-Legendre point of both textiles (the quadrature of
softjax.core.quadrature.reference_rule, folded onto its nodes x >= 0 as softjax folds it: the integrands
are even in x). With y = (c, a, b, k, lam_hat), u = int W dTheta, v = V/(pi Ri^2 L) = a^2 b/(1 + a c):

    r_i = (du/dq_i)/(C_top + C_bot) - lam_hat dv/dq_i      (i: c, a, b, k; stationarity of U - lam V)
    r_4 = v(q) - v0                                       (volume control: the volume path)
    r_4 = (P_hoop(q) - P)/P_s  ("hoop")  |  lam_hat - P/P_s  ("energy")   (pressure control)

with the analytic Jacobian: the reduced HGO energy W(lam_theta, lam_z) (lam_r = 1/(lam_theta lam_z)) and its
first and second derivatives in closed form, the stretches' first and second derivatives in (c, a, b, k),
the volume's by hand, and the hoop pressure's gradient by the chain rule (no automatic or complex-step
differentiation). Every Newton step solves all its 5 x 5 systems in one ``np.linalg.solve``; Newton stops
at softjax's ||r|| <= 1e-10 (softjax.core.solver.SolverOptions().tol).

:func:`solve_grid` does softjax.textile.ramp's work (softjax/textile/equilibrium.py: ``_context``,
``_limit``, ``_solve_on_branch``) for all widths at once:

1. **Volume path** (:func:`volume_path`) at softjax's samples V/(pi Ri^2 L) = ``linspace(*Options().v_path)``
   from the reference (0, 1, 1, 1, 0), all widths in one batched Newton per sample, each started from
   softjax's quadratic predictor (the tangent dy/dv from the converged state's own Jacobian, J dy/dv =
   -dr/dv = e_5, and the curvature through the sample before). Each width's march stops at its first
   sampled decrease of the pressure or at its first unconverged sample, where its path ends for softjax
   too (softjax's ``lax.scan`` goes on to v = 8, but nothing past the bracket of the maximum enters its
   results); ``full_path=True`` marches every sample. The path states are not polished (they are
   predictors; their pressure and slope dP/dv = grad P . dy/dv come from the evaluation at the returned
   iterate).
2. **P_crit** (:func:`first_maximum`): the first sampled decrease brackets the maximum by the samples
   around the peak sample (softjax.core.continuation.first_maximum's bracket), the peak sample's slope
   halves it, and the maximum is refined as the root of dP/dv: each trip takes the maximum of the cubic
   Hermite interpolant of P (values and slopes) through the two latest evaluated points (the secant root
   of dP/dv once their pressures agree to 1e-8, where the cubic would fit rounding) when it lies inside
   the bracket, else the same estimate from the bracket ends, else the midpoint; it solves the
   volume-controlled state there (started from the Hermite interpolant of y in v; polished and evaluated
   once more, so that the slope is that of the root to rounding), until the next estimate lies within
   softjax's XTOL = 1e-12 times the initial bracket's width of the last point (or the bracket is that
   narrow, or dP/dv = 0, or n_bisect + 2 trips): 3-4 trips, against softjax's regula falsi (Illinois)
   with its two end solves. P_crit is the pressure of the evaluated point with the smallest |dP/dv|;
   ``found`` as softjax's (a decrease and a converged refined state; else P_crit is the largest sampled
   pressure and the path's last sample its end -- with ``full_path`` False, for a width whose refinement
   failed, of the samples marched).
3. **Pressure states**: the path as softjax's ``_context`` (the samples below the limit's volume, then the
   limit point); each pressure takes the two path nodes bracketing it, inverts the cubic Hermite of P(v)
   there for v (three Newton steps on the cubic) and starts from the cubic Hermite of y(v) (values and
   tangents); one batched Newton for all feasible states (softjax's stopping rule, then one polishing
   step). As softjax's ``_solve_on_branch``: a pressure above the path's maximum is not solved
   (``converged`` False); a state whose volume lies past the limit's (+1e-8) is off the branch
   (``below_limit`` False); every state not kept (not converged or off the branch or above P_crit) reports
   the limit state, its ``y``, psi/L and flags.

Flags as softjax's (softjax.textile.model.make_state): converged; stable (the 5 x 5 Hessian of
(U - lam V)/U_s in (c, a, b, k, t) at t = 0 positive definite, and projected on grad V^perp: the twist row
is its closed-form stiffness, the rest 0 by symmetry; the same pivot tests and tolerances); admissible
(finite, every stretch positive at every point, a, b > 0, 0 < k < 2, V/(pi Ri^2 L) <= v_max, and the
pressure inside the range the limit search covered); below_limit (on the branch, above). ok = all four.

:func:`solve_grid_march` is the earlier, cheaper baseline kept for reference: no volume path and no P_crit,
a coarse pressure march with a Hermite fill and the local branch test dP/dV > 0 (it does not find
P_crit: it is right only where every pressure lies below P_crit of its width).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from softjax.core.quadrature import reference_rule

_TOL = 1e-10  # softjax.core.solver.SolverOptions().tol
_POLISH_ABOVE = 1e-13  # softjax.core.solver.SolverOptions().polish_above
_V_PATH = (1.0, 8.0, 57)  # softjax.textile.Options().v_path
_V_TOL = 1e-8  # softjax.textile.equilibrium._V_TOL
XTOL = 1e-12  # softjax.core.continuation.XTOL
# the nonzero entries (i, j), i <= j, of d2 lam_z/dq2 in (c, a, b, k) (D2's rows in BatchedTextile.evaluate)
_D2_I = np.array([0, 0, 0, 0, 1, 1, 1, 2, 3])
_D2_J = np.array([0, 1, 2, 3, 1, 2, 3, 3, 3])
_OFF = np.nonzero(_D2_I != _D2_J)[0]
N_BISECT = 32  # softjax.textile.Options().n_bisect


def _on_axes_cos_sin(alpha):
    """cos, sin exactly 0/+-1 at multiples of pi/2 (softjax.textile.model._axis_exact_cos_sin)."""
    n = np.round(alpha / (np.pi / 2))
    r = alpha - n * (np.pi / 2)
    c, s = np.cos(r), np.sin(r)
    m = np.mod(n, 4.0)
    cq = np.where(m == 0, 1.0, np.where(m == 2, -1.0, 0.0))
    sq = np.where(m == 1, 1.0, np.where(m == 3, -1.0, 0.0))
    return cq * c - sq * s, sq * c + cq * s


class Evaluation(NamedTuple):
    """Of N states (:meth:`BatchedTextile.evaluate`): r (N, 5), J (N, 5, 5), ex (N, 2) (the twist stiffness
    d^2(U/U_s)/dt^2 at t = 0, whether every stretch is positive at every point), load (N,) the definition's
    pressure (MPa) and dload (N, 5) its gradient in y."""

    r: np.ndarray
    J: np.ndarray
    ex: np.ndarray
    load: np.ndarray
    dload: np.ndarray


class BatchedTextile:
    """The untwisted textile equations of one textile pair (materials, stiff directions, wale angles,
    thickness) for many states at once; the width (``Ri``) and the control (pressure or volume) per state."""

    def __init__(self, params, n_quad=16, definition="hoop"):
        # every integrand is even in x on each half and the rule is symmetric: its nodes x >= 0 with
        # doubled weights (the middle node of an odd rule once) give the same sums on half the points
        # (softjax.textile.kernel.folded_rule)
        X, WQ = reference_rule(n_quad)
        keep = X >= 0.0
        X, WQ = X[keep], np.where(X > 0.0, 2.0, 1.0)[keep] * WQ[keep]
        top = np.arange(2 * len(X)) >= len(X)
        self.definition = definition
        self.x = np.concatenate([X, X])
        self.w = np.pi / 2 * np.concatenate([WQ, WQ])
        self.top = top.astype(float)
        self.sgn = np.where(top, -1.0, 1.0)
        self.halfpi_x = 0.5 * np.pi * self.x
        self.tau = self.sgn * self.halfpi_x  # dtheta/dk
        self.two_top, self.pi_top = 2.0 * self.top, np.pi * self.top
        self.C, self.k1, self.k2 = (np.where(top, float(t), float(b))
                                    for t, b in zip(params.top, params.bottom))
        ca, sa = _on_axes_cos_sin(np.array([float(params.bottom_alpha), float(params.top_alpha)]))
        cw, sw = _on_axes_cos_sin(np.array([float(params.bottom_wale), float(params.top_wale)]))
        m_t, m_z = ca * cw + sa * sw, sa * cw - ca * sw
        if np.any(m_t * m_z != 0.0):
            raise ValueError("a layout that twists: this baseline solves the untwisted system only")
        self.mt2 = np.where(top, m_t[1] ** 2, m_t[0] ** 2)
        self.mz2 = np.where(top, m_z[1] ** 2, m_z[0] ** 2)
        self.Csum = float(params.top.C) + float(params.bottom.C)
        self.T = float(params.T)

    def p_scale(self, Ri):
        return ((Ri + self.T) ** 2 - Ri**2) * self.Csum / (2.0 * np.pi * Ri**2)

    # ------------------------------------------------------------------------------------------
    def evaluate(self, Y, Ri, control, kind="pressure"):
        """:class:`Evaluation` of states Y (N, 5) = (c, a, b, k, lam_hat) at inner radii Ri (N,): the
        pressure-controlled system (``kind`` "pressure", ``control`` P (N,) MPa, the ``definition``'s last
        equation) or the volume-controlled one ("volume", ``control`` v0 (N,) = V/(pi Ri^2 L)). Every sum
        over the points is a weighted contraction (one matmul per group of sums)."""
        n = Y.shape[0]
        c, a, b, k, lh = (Y[:, j:j + 1] for j in range(5))
        P_s = self.p_scale(Ri)
        sgn, tau, w, C, mt2, mz2 = self.sgn, self.tau, self.w, self.C, self.mt2, self.mz2
        s = self.two_top + sgn * k
        theta = self.pi_top + s * self.halfpi_x
        cth, sth = np.cos(theta), np.sin(theta)
        u = a * c
        iD = 1.0 / (1.0 + u)
        f = (1.0 - u * cth) * iD
        lt = s * a
        lz = b * f
        ilt, ilz = 1.0 / lt, 1.0 / lz
        lr = ilt * ilz
        lr2 = lr * lr
        lt2, lz2 = lt * lt, lz * lz
        e = mt2 * lt2 + mz2 * lz2 - 1.0
        ex = np.exp(self.k2 * e * e)
        W4 = self.k1 * e * ex
        W44 = self.k1 * ex * (1.0 + 2.0 * self.k2 * e * e)
        # reduced energy derivatives (lam_r eliminated), weighted
        pt, pz = 2.0 * mt2 * lt, 2.0 * mz2 * lz  # dI4/dlt, dI4/dlz
        wWt = w * (2.0 * C * (lt - lr2 * ilt) + W4 * pt)
        wWz = w * (2.0 * C * (lz - lr2 * ilz) + W4 * pz)
        wWtt = w * (C * (2.0 + 6.0 * lr2 * ilt * ilt) + W44 * pt * pt + 2.0 * mt2 * W4)
        wWzz = w * (C * (2.0 + 6.0 * lr2 * ilz * ilz) + W44 * pz * pz + 2.0 * mz2 * W4)
        wWtz = w * (4.0 * C * lr2 * ilt * ilz + W44 * pt * pz)
        # kinematics: f(u, theta) = (1 - u cos theta)/(1 + u), u = a c, theta(k); first derivatives of
        # (lam_theta, lam_z) in (c, a, b, k) as the rows of A, Z (N, 4, n), the second ones of lam_z in D2
        iD2 = iD * iD
        f_u = -(1.0 + cth) * iD2
        bf_u = b * f_u
        bf_uu = -2.0 * bf_u * iD
        f_th_tau = u * sth * iD * tau
        bf_uth_tau = b * sth * iD2 * tau
        A = np.zeros((n, 4, s.shape[1]))
        A[:, 1], A[:, 3] = s, a * sgn
        Z = np.empty_like(A)
        Z[:, 0], Z[:, 1], Z[:, 2], Z[:, 3] = bf_u * a, bf_u * c, f, b * f_th_tau
        D2 = np.empty((n, 9, s.shape[1]))  # the entries _D2_I, _D2_J of d2 lam_z/dq2 ((b, b) is 0)
        D2[:, 0], D2[:, 1], D2[:, 2] = bf_uu * a * a, bf_uu * u + bf_u, f_u * a
        D2[:, 3], D2[:, 4], D2[:, 5] = bf_uth_tau * a, bf_uu * c * c, f_u * c
        D2[:, 6], D2[:, 7], D2[:, 8] = bf_uth_tau * c, f_th_tau, (b * u * cth * iD) * tau * tau
        wWz_ = wWz[:, :, None]
        G = (A @ wWt[:, :, None] + Z @ wWz_)[:, :, 0]
        At, Zt = A.transpose(0, 2, 1), Z.transpose(0, 2, 1)
        HU = (A * wWtt[:, None] + Z * wWtz[:, None]) @ At + (A * wWtz[:, None] + Z * wWzz[:, None]) @ Zt
        d2 = (D2 @ wWz_)[:, :, 0]
        HU[:, _D2_I, _D2_J] += d2
        HU[:, _D2_J[_OFF], _D2_I[_OFF]] += d2[:, _OFF]
        v = wWt @ sgn  # d2 lam_theta/da dk = sgn
        HU[:, 1, 3] += v
        HU[:, 3, 1] += v
        # volume ratio v = a^2 b/D and its derivatives (softjax.textile.kernel.volume_ratio_derivatives)
        a0, b0, c0, iD0, lh0 = a[:, 0], b[:, 0], c[:, 0], iD[:, 0], lh[:, 0]
        iD02 = iD0 * iD0
        a2 = a0 * a0
        gV = np.zeros((n, 4))
        gV[:, 0], gV[:, 1], gV[:, 2] = -a2 * a0 * b0 * iD02, a0 * b0 * (2.0 + a0 * c0) * iD02, a2 * iD0
        HV = np.zeros((n, 4, 4))
        HV[:, 0, 0] = 2.0 * a2 * a2 * b0 * iD02 * iD0
        HV[:, 0, 1] = HV[:, 1, 0] = -a2 * b0 * (3.0 + a0 * c0) * iD02 * iD0
        HV[:, 0, 2] = HV[:, 2, 0] = -a2 * a0 * iD02
        HV[:, 1, 1] = 2.0 * b0 * iD02 * iD0
        HV[:, 1, 2] = HV[:, 2, 1] = a0 * (2.0 + a0 * c0) * iD02
        r = np.empty((n, 5))
        J = np.zeros((n, 5, 5))
        r[:, :4] = G / self.Csum - lh * gV
        J[:, :4, :4] = HU / self.Csum - lh0[:, None, None] * HV
        J[:, :4, 4] = -gV
        dload = np.zeros((n, 5))
        if self.definition == "hoop":
            sig = 2.0 * C * (lt2 - lr2) + 2.0 * W4 * mt2 * lt2
            sig_t = 4.0 * C * (lt + lr2 * ilt) + 2.0 * mt2 * (W44 * pt * lt2 + 2.0 * W4 * lt)
            sig_z = 4.0 * C * lr2 * ilz + 2.0 * mt2 * lt2 * W44 * pz
            g = (self.T / (a * Ri[:, None])) * lr
            Lg = np.log1p(g)
            wsig_q = w * sig * (g / (1.0 + g))
            dP = (A @ (w * sig_t * Lg - wsig_q * ilt)[:, :, None]
                  + Z @ (w * sig_z * Lg - wsig_q * ilz)[:, :, None])[:, :, 0]
            dP[:, 1] -= wsig_q.sum(1) / a0
            load = (w * sig * Lg).sum(1) / (2.0 * np.pi)
            dload[:, :4] = dP / (2.0 * np.pi)
        else:
            load = lh0 * P_s
            dload[:, 4] = P_s
        if kind == "volume":
            r[:, 4] = a2 * b0 * iD0 - control
            J[:, 4, :4] = gV
        elif self.definition == "hoop":
            r[:, 4] = (load - control) / P_s
            J[:, 4, :4] = dload[:, :4] / P_s[:, None]
        else:
            r[:, 4] = lh0 - control / P_s
            J[:, 4, 4] = 1.0
        gt = a0 * b0 * iD0
        ext = np.empty((n, 2))
        ext[:, 0] = gt * gt * ((2.0 * C + 2.0 * mz2 * W4) @ w) / self.Csum
        ext[:, 1] = np.all((lt > 0) & (lz > 0), 1)  # then lam_r = 1/(lam_theta lam_z) > 0 too
        return Evaluation(r, J, ext, load, dload)

    def flags(self, Y, J, ex, v_max=_V_PATH[1] + _V_TOL):
        """(stable, admissible) of solved states Y (N, 5) with their Jacobians J and extras ``ex``
        (:meth:`evaluate`; the (c, a, b, k) block of J is the Hessian of (U - lam V)/U_s under either
        control), as softjax.textile.model.make_state (``covered`` is the caller's); ``v_max``: softjax's
        ``v_max(opts)``, the traced path's end + 1e-8."""
        n = len(Y)
        c, a, b, k = Y[:, 0], Y[:, 1], Y[:, 2], Y[:, 3]
        D = 1.0 + a * c
        gV = -J[:, :4, 4]
        # stability: the 5 x 5 Hessian in (c, a, b, k, t) at t = 0 (the t row: the twist stiffness)
        H = np.zeros((n, 5, 5))
        H[:, :4, :4] = J[:, :4, :4]
        H = 0.5 * (H + H.transpose(0, 2, 1))
        H[:, 4, 4] = ex[:, 0]
        gv = np.concatenate([gV, np.zeros((n, 1))], 1)
        gv /= np.linalg.norm(gv, axis=1, keepdims=True)
        shift = 1.0 + np.sqrt(np.sum(H * H, (1, 2)))
        Hg = H @ gv[..., None]  # Pm H Pm = H - g (Hg)^T - (Hg) g^T + (g^T H g) g g^T
        gHg = np.sum(gv * Hg[..., 0], 1)
        gg = gv[:, :, None] * gv[:, None, :]
        Hp = (H - gv[:, :, None] * Hg.transpose(0, 2, 1) - Hg * gv[:, None, :]
              + (gHg + shift)[:, None, None] * gg)
        tol = 1e-9 * shift
        stable = _min_eig_above(Hp, tol) & _min_eig_above(H, tol)
        adm = (np.all(np.isfinite(Y), 1) & (ex[:, 1] > 0) & (a > 0) & (b > 0) & (k > 0) & (k < 2)
               & (a * a * b / D <= v_max))
        return stable, adm

    def path_slope(self, Y, ev: Evaluation):
        """dP/dv along the volume path at states Y with their evaluation ``ev`` (either control): the
        volume-control Jacobian Jv dy/dv = e_5, slope = grad P . dy/dv (the old baseline's branch test)."""
        Jv = ev.J.copy()
        Jv[:, 4, :4], Jv[:, 4, 4] = -ev.J[:, :4, 4], 0.0
        return np.einsum("ni,ni->n", ev.dload, volume_tangent(Jv))

    # ------------------------------------------------------------------------------------------
    def _evaluate(self, Y, Ri, control, kind, chunk):
        """:meth:`evaluate` in chunks of ``chunk`` states (the temporaries stay in cache)."""
        if len(Y) <= chunk:
            return self.evaluate(Y, Ri, control, kind)
        parts = [self.evaluate(Y[i:i + chunk], Ri[i:i + chunk], control[i:i + chunk], kind)
                 for i in range(0, len(Y), chunk)]
        return Evaluation(*(np.concatenate(x) for x in zip(*parts)))

    def newton(self, Y, Ri, control, kind="pressure", max_iter=30, chunk=512, polish=True):
        """Newton on every state at once (the unconverged ones only after the first trip), softjax's
        stopping rule (||r|| <= 1e-10), then (``polish``) one polishing step from the last Jacobian (every
        converged state above 1e-13, a start already within the tolerance too; at ||r|| <= 1e-10 it
        lowers the residual to round-off). Returns (Y, converged, Evaluation at the returned Y before the
        polishing step, iterations (N,))."""
        Y = Y.copy()
        ev = self._evaluate(Y, Ri, control, kind, chunk)
        r, J = ev.r, ev.J
        rn = np.sqrt(np.sum(r * r, 1))
        it = np.zeros(len(Y), int)
        act = np.nonzero(rn > _TOL)[0]
        for _ in range(max_iter):
            if act.size == 0:
                break
            Y[act] -= np.linalg.solve(J[act], r[act][..., None])[..., 0]
            it[act] += 1
            new = self._evaluate(Y[act], Ri[act], control[act], kind, chunk)
            for old, x in zip(ev, new):
                old[act] = x
            rn[act] = np.sqrt(np.sum(new.r * new.r, 1))
            act = act[np.isfinite(rn[act]) & (rn[act] > _TOL)]
        conv = np.isfinite(rn) & (rn <= _TOL)
        pol = np.nonzero(conv & (rn > _POLISH_ABOVE))[0] if polish else np.zeros(0, int)
        if pol.size:
            Y[pol] -= np.linalg.solve(J[pol], r[pol][..., None])[..., 0]
        return Y, conv, ev, it

    def tangent(self, J, Ri):
        """dy/dP (N, 5) at solved pressure-controlled states: J dy/dP = -dr/dP = e_5/P_s."""
        rhs = np.zeros((len(Ri), 5, 1))
        rhs[:, 4, 0] = 1.0 / self.p_scale(Ri)
        return np.linalg.solve(J, rhs)[..., 0]


def volume_tangent(J):
    """dy/dv (N, 5) at solved volume-controlled states: J dy/dv = -dr/dv = e_5."""
    rhs = np.zeros((len(J), 5, 1))
    rhs[:, 4, 0] = 1.0
    return np.linalg.solve(J, rhs)[..., 0]


def _min_eig_above(M, tol):
    """Whether the smallest eigenvalue of each symmetric M (N, n, n) exceeds tol (N,): M - tol I positive
    definite (Sylvester), by an unpivoted Cholesky elimination vectorised over N (all pivots > 0)."""
    A = M - tol[:, None, None] * np.eye(M.shape[-1])
    ok = np.ones(len(M), bool)
    for j in range(M.shape[-1]):
        d = A[:, j, j]
        ok &= d > 0
        d = np.where(d > 0, d, 1.0)
        l = A[:, j + 1:, j] / d[:, None]  # noqa: E741
        A[:, j + 1:, j + 1:] -= l[:, :, None] * A[:, None, j, j + 1:]
    return ok


def _hermite(y0, m0, y1, m1, t):
    """Cubic Hermite interpolant of values y0, y1 and (interval-scaled) slopes m0, m1 at t (broadcast)."""
    t2 = t * t
    t3 = t2 * t
    return ((2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * y1 + (t3 - t2) * m1)


def _hermite_slope(y0, m0, y1, m1, t):
    """d/dt of :func:`_hermite`."""
    t2 = t * t
    return ((6 * t2 - 6 * t) * (y0 - y1) + (3 * t2 - 4 * t + 1) * m0 + (3 * t2 - 2 * t) * m1)


def _next_point(x0, p0, g0, x1, p1, g1):
    """The next estimate of the maximum of p from two points (x, p, dp/dx = g): the local maximum of the
    cubic Hermite interpolant of p through them (the root of its derivative A t^2 + B t + C,
    t = (x - x0)/(x1 - x0), where 2 A t + B < 0; the two roots taken stably) while their pressures differ
    by more than 1e-8 relative (P carries ~16 digits: closer, its differences are rounding and the cubic
    noise), else the secant root of g. NaN where none."""
    h = x1 - x0
    A = 6.0 * (p0 - p1) + 3.0 * h * (g0 + g1)
    B = 6.0 * (p1 - p0) - h * (4.0 * g0 + 2.0 * g1)
    C = h * g0
    disc = B * B - 4.0 * A * C
    sq = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(B <= 0.0, 2.0 * C / (sq - B), (-B - sq) / (2.0 * A))
        t = np.where(np.abs(p1 - p0) > 1e-8 * np.abs(p1), t, g0 / (g0 - g1))
    return x0 + t * h


def _inside(x, lo, hi):
    return np.isfinite(x) & (x > lo) & (x < hi)


class Path(NamedTuple):
    """The volume path of every width (:func:`volume_path`): at the samples ``v`` (m,) the states y
    (m, nw, 5), their tangents dy/dv (m, nw, 5), pressures (m, nw) MPa and slopes dP/dv (m, nw) (NaN where not
    marched), ``n_valid`` (nw,) the converged samples before the first failure (or the march's stop),
    ``i_dec`` (nw,) the peak sample (load[i + 1] < load[i], the first decrease; -1 none), and the Newton
    iterations of the march (total over states)."""

    v: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    load: np.ndarray
    slope: np.ndarray
    n_valid: np.ndarray
    i_dec: np.ndarray
    iterations: int


def volume_path(model: BatchedTextile, Ri, v=None, full_path=False) -> Path:
    """The volume-controlled states of every width (inner radii ``Ri`` (nw,)) at ``v`` (default
    ``linspace(*Options().v_path)``), marched from the reference with softjax's quadratic predictor
    (softjax.core.continuation.path), one batched Newton per sample for the widths still marching; a
    width stops at its first decrease of the pressure (unless ``full_path``) or at its first unconverged
    sample."""
    v = np.linspace(*_V_PATH) if v is None else np.asarray(v, float)
    nw, m = len(Ri), len(v)
    Y = np.full((m, nw, 5), np.nan)
    dY = np.full((m, nw, 5), np.nan)
    L = np.full((m, nw), np.nan)
    G = np.full((m, nw), np.nan)
    n_valid = np.zeros(nw, int)
    i_dec = np.full(nw, -1)
    act = np.arange(nw)
    iters = 0
    for k in range(m):
        if k == 0:
            guess = np.tile([0.0, 1.0, 1.0, 1.0, 0.0], (nw, 1))
        elif k == 1:
            guess = Y[0, act] + (v[1] - v[0]) * dY[0, act]
        else:  # y1 + t1 h + c h^2 through the sample before (softjax.core.continuation._predict)
            y1, t1, y2 = Y[k - 1, act], dY[k - 1, act], Y[k - 2, act]
            h, d = v[k] - v[k - 1], v[k - 2] - v[k - 1]
            guess = y1 + t1 * h + (y2 - y1 - t1 * d) * (h * h / (d * d))
        y, conv, ev, it = model.newton(guess, Ri[act], np.full(len(act), v[k]), "volume", polish=False)
        iters += int(it.sum())
        t = volume_tangent(ev.J)
        conv &= np.all(np.isfinite(t), 1)
        Y[k, act], dY[k, act], L[k, act] = y, t, ev.load
        G[k, act] = np.einsum("ni,ni->n", ev.dload, t)
        n_valid[act[conv]] += 1
        dec = conv & (k >= 1) & (ev.load < L[k - 1, act])
        first = dec & (i_dec[act] < 0)
        i_dec[act[first]] = k - 1
        act = act[conv & (~dec if not full_path else True)]
        if act.size == 0:
            break
    return Path(v, Y, dY, L, G, n_valid, i_dec, iters)


class Limit(NamedTuple):
    """P_crit of every width (:func:`first_maximum`): found (nw,), control v* (nw,), load P_crit (nw,) MPa,
    y (nw, 5) the limit state (polished), its evaluation ``ev`` (the volume-controlled system), the
    refinement's trips (nw,) and Newton iterations (total)."""

    found: np.ndarray
    control: np.ndarray
    load: np.ndarray
    y: np.ndarray
    ev: Evaluation
    trips: np.ndarray
    iterations: int


def first_maximum(model: BatchedTextile, Ri, path: Path, n_bisect=N_BISECT) -> Limit:
    """The first maximum of the pressure along every width's ``path``, refined as the root of dP/dv (the
    module docstring, item 2), all widths at once; the widths without a decrease get softjax's
    not-found answer (the largest sampled pressure, the last valid sample)."""
    nw = len(Ri)
    v = path.v
    wi = np.arange(nw)
    last = np.maximum(path.n_valid - 1, 0)
    found = np.zeros(nw, bool)
    control, load = v[last].copy(), np.nanmax(np.where(np.arange(len(v))[:, None] < path.n_valid, path.load,
                                                       -np.inf), 0)
    y_end = path.y[last, wi].copy()
    trips = np.zeros(nw, int)
    iters = 0
    F = np.nonzero(path.i_dec >= 0)[0]
    ev_end = None
    if F.size:
        i = path.i_dec[F]
        lo, hi = np.maximum(i - 1, 0), i + 1
        xtol = XTOL * (v[hi] - v[lo])
        pick = lambda j: (v[j], path.load[j, F], path.slope[j, F], path.y[j, F], path.dy[j, F])  # noqa: E731
        a, b, pm = list(pick(lo)), list(pick(hi)), pick(i)
        up, down = pm[2] > 0, pm[2] < 0  # the peak sample halves the bracket
        for e in range(5):
            a[e] = np.where(up if a[e].ndim == 1 else up[:, None], pm[e], a[e])
            b[e] = np.where(down if b[e].ndim == 1 else down[:, None], pm[e], b[e])
        p0, p1 = [x.copy() for x in a], [x.copy() for x in b]  # the two latest points (the ends first)
        best = [np.full(len(F), np.inf), np.full(len(F), np.nan), np.full(len(F), np.nan),
                np.full((len(F), 5), np.nan), np.zeros(len(F), bool)]  # |g|, s, P, y, converged
        ev_best = None
        act = np.arange(len(F))
        for trip in range(n_bisect + 2):
            A, B, q0, q1 = ([x[act] for x in p] for p in (a, b, p0, p1))
            # the next point: from the latest two points, else from the ends, else the midpoint
            s = _next_point(*q0[:3], *q1[:3])
            if trip > 0:  # the next estimate within xtol of the last point: done
                stop = np.abs(s - q1[0]) <= xtol[act]
                act, s = act[~stop], s[~stop]
                A, B, q0, q1 = ([x[~stop] for x in p] for p in (A, B, q0, q1))
                if act.size == 0:
                    break
            s_e = _next_point(*A[:3], *B[:3])
            brk = (A[2] > 0) & (B[2] < 0)
            s = np.where(_inside(s, A[0], B[0]), s,
                         np.where(brk & _inside(s_e, A[0], B[0]), s_e, 0.5 * (A[0] + B[0])))
            h = np.where(q1[0] != q0[0], q1[0] - q0[0], 1.0)
            guess = _hermite(q0[3], q0[4] * h[:, None], q1[3], q1[4] * h[:, None], ((s - q0[0]) / h)[:, None])
            RiF = Ri[F[act]]
            y, conv, _, it = model.newton(guess, RiF, s, "volume")
            ev = model.evaluate(y, RiF, s, "volume")  # at the polished root: its slope to rounding
            iters += int(it.sum()) + len(act)
            t = volume_tangent(ev.J)
            g = np.einsum("ni,ni->n", ev.dload, t)
            g = np.where(conv & np.isfinite(g), g, 0.0)  # a failed solve ends the search (found False)
            trips[F[act]] += 1
            better = np.abs(g) < best[0][act]
            bi = act[better]
            for dst, src in zip(best, (np.abs(g), s, ev.load, y, conv)):
                dst[bi] = src[better]
            if ev_best is None:
                ev_best = Evaluation(*(np.zeros((len(F),) + x.shape[1:]) for x in ev))
            for dst, src in zip(ev_best, ev):
                dst[bi] = src[better]
            new = (s, ev.load, g, y, t)
            rising = g > 0
            for e in range(5):
                r_ = rising if new[e].ndim == 1 else rising[:, None]
                a[e][act] = np.where(r_, new[e], a[e][act])
                b[e][act] = np.where(r_, b[e][act], new[e])
                p0[e][act] = q1[e]
                p1[e][act] = new[e]
            done = (g == 0.0) | (b[0][act] - a[0][act] <= xtol[act])
            act = act[~done]
            if act.size == 0:
                break
        ok = best[4]
        found[F] = ok
        control[F[ok]], load[F[ok]], y_end[F[ok]] = best[1][ok], best[2][ok], best[3][ok]
        ev_end = (F[ok], Evaluation(*(x[ok] for x in ev_best)))
    # the evaluation at every end state (the limit state, or the last valid sample): reused where refined
    ev_all = Evaluation(np.zeros((nw, 5)), np.zeros((nw, 5, 5)), np.zeros((nw, 2)), np.zeros(nw),
                        np.zeros((nw, 5)))
    rest = np.setdiff1d(wi, ev_end[0]) if ev_end is not None else wi
    if rest.size:
        ev_r = model.evaluate(y_end[rest], Ri[rest], control[rest], "volume")
        iters += len(rest)
        for dst, src in zip(ev_all, ev_r):
            dst[rest] = src
    if ev_end is not None:
        for dst, src in zip(ev_all, ev_end[1]):
            dst[ev_end[0]] = src
    return Limit(found, control, load, y_end, ev_all, trips, iters)


def _branch_nodes(path: Path, lim: Limit):
    """softjax's ``_context``: per width the samples below the end volume (the limit's, else the last valid
    sample's), then the end itself (the limit state, slope 0 at a found maximum); padded with the end to a
    common length K. Returns (v, P, dP/dv, y, dy/dv) of shapes (nw, K) and (nw, K, 5)."""
    m, nw = path.load.shape
    idx = np.arange(m)[:, None]
    rising = (idx < path.n_valid) & (path.v[:, None] < lim.control)  # (m, nw): a prefix per width
    n_r = rising.sum(0)
    K = int(n_r.max()) + 1
    t_end = volume_tangent(lim.ev.J)
    g_end = np.einsum("ni,ni->n", lim.ev.dload, t_end)  # ~0 at a found maximum
    keep = (np.arange(K)[:, None] < n_r)  # (K, nw)
    j = np.minimum(np.arange(K), m - 1)
    sel = lambda x, end: np.where(keep if x.ndim == 2 else keep[..., None], x[j], end[None])  # noqa: E731
    nodes = (sel(np.broadcast_to(path.v[:, None], (m, nw)), lim.control), sel(path.load, lim.load),
             sel(path.slope, g_end), sel(path.y, lim.y), sel(path.dy, t_end))
    return tuple(np.moveaxis(x, 0, 1) for x in nodes)


def solve_grid(model: BatchedTextile, widths, pressures_mpa, full_path=False, n_bisect=N_BISECT,
               v_path=_V_PATH):
    """softjax.textile.ramp's work for every width of ``widths`` (mm) at ``pressures_mpa`` (ascending):
    the volume path, P_crit, the pressure states and their flags (the module docstring). Returns a dict:
    (n_w, n_p) arrays y (.., 5), psi_per_L, converged, stable, admissible, below_limit, ok; (n_w,) arrays
    p_crit (MPa), v_crit, found; and ``work`` (Newton iterations and refinement trips per phase).
    ``full_path``: march every path sample (as softjax's ``lax.scan``; the results are the same);
    ``n_bisect``, ``v_path``: softjax's ``Options.n_bisect``, ``Options.v_path``."""
    widths, P = np.asarray(widths, float), np.asarray(pressures_mpa, float)
    nw, npr = len(widths), len(P)
    Ri_w = widths / math.pi
    path = volume_path(model, Ri_w, np.linspace(*v_path), full_path)
    v_max = float(v_path[1]) + _V_TOL
    lim = first_maximum(model, Ri_w, path, n_bisect)
    Vn, Pn, Gn, Yn, Tn = _branch_nodes(path, lim)
    K = Vn.shape[1]
    # the bracketing nodes of every pressure (softjax: the first node at or above it, and the one before)
    above = Pn[:, :, None] >= P[None, None, :]  # (nw, K, np)
    feas = np.any(above, 1) & (P[None, :] <= lim.load[:, None])
    j = np.argmax(above, 1)
    i = np.maximum(j - 1, 0)
    take = lambda x, ix: np.take_along_axis(x, ix, 1)  # noqa: E731
    v0, v1, p0, p1, g0, g1 = take(Vn, i), take(Vn, j), take(Pn, i), take(Pn, j), take(Gn, i), take(Gn, j)
    h = v1 - v0
    seg = h > 0
    hs = np.where(seg, h, 1.0)
    # v of the pressure: the cubic Hermite P(v) on the segment inverted by Newton from the linear estimate
    dp = p1 - p0
    t = np.clip(np.where(dp > 0, (P[None, :] - p0) / np.where(dp > 0, dp, 1.0), 1.0), 0.0, 1.0)
    m0, m1 = g0 * hs, g1 * hs
    for _ in range(3):
        f = _hermite(p0, m0, p1, m1, t) - P[None, :]
        df = _hermite_slope(p0, m0, p1, m1, t)
        t = np.clip(t - f / np.where(df > 0, df, np.inf), 0.0, 1.0)
    t = np.where(seg, t, 1.0)[..., None]
    ii, jj = i[..., None], j[..., None]
    Yi, Yj = np.take_along_axis(Yn, ii, 1), np.take_along_axis(Yn, jj, 1)
    Ti, Tj = np.take_along_axis(Tn, ii, 1), np.take_along_axis(Tn, jj, 1)
    guess = _hermite(Yi, Ti * hs[..., None], Yj, Tj * hs[..., None], t)
    # one batched Newton on the feasible states (a pressure above the path's maximum is not solved)
    fw, fp = np.nonzero(feas)
    Y, conv, ev, it = model.newton(guess[fw, fp], Ri_w[fw], P[fp])
    D = 1.0 + Y[:, 1] * Y[:, 0]
    on_branch = Y[:, 1] ** 2 * Y[:, 2] / D <= lim.control[fw] + _V_TOL
    kept = conv & on_branch
    stable_k, adm_k = model.flags(Y[kept], ev.J[kept], ev.ex[kept], v_max)
    # every state not kept reports the limit state (softjax: y = where(keep, sol.y, limit.y))
    stable_l, adm_l = model.flags(lim.y, lim.ev.J, lim.ev.ex, v_max)
    shape = (nw, npr)
    y_out = np.broadcast_to(lim.y[:, None], shape + (5,)).copy()
    stable = np.broadcast_to(stable_l[:, None], shape).copy()
    adm = np.broadcast_to(adm_l[:, None], shape).copy()
    converged = np.zeros(shape, bool)
    below = np.zeros(shape, bool)
    kw, kp = fw[kept], fp[kept]
    y_out[kw, kp] = Y[kept]
    stable[kw, kp], adm[kw, kp] = stable_k, adm_k
    converged[fw, fp] = conv
    below[fw, fp] = on_branch
    covered = lim.found[:, None] | (P[None, :] <= lim.load[:, None])
    adm &= covered
    c, a, b = y_out[..., 0], y_out[..., 1], y_out[..., 2]
    psi = b * c / (Ri_w[:, None] * (1.0 + a * c))
    out = dict(y=y_out, psi_per_L=psi, converged=converged, stable=stable, admissible=adm, below_limit=below,
               p_crit=lim.load, v_crit=lim.control, found=lim.found)
    out["ok"] = converged & stable & adm & below
    out["work"] = dict(path_samples=int(path.n_valid.sum()), path_iterations=path.iterations,
                       refine_trips=int(lim.trips.sum()), refine_iterations=lim.iterations,
                       states_solved=len(fw), state_iterations=int(it.sum()), nodes=K)
    return out


def solve_grid_march(model: BatchedTextile, widths, pressures_mpa, stride=15):
    """The earlier baseline (no volume path, no P_crit): a coarse pressure march (every ``stride``-th
    pressure, all widths at once, each level started from the previous one along its tangent
    dy/dP = J^-1 e_5/P_s), every state from the cubic Hermite interpolant of the two coarse states that
    bracket its pressure, one batched Newton on all states, the flags with the local branch test
    dP/dV > 0 for below_limit. Only right where every pressure lies below P_crit of its width."""
    widths, P = np.asarray(widths, float), np.asarray(pressures_mpa, float)
    nw, npr = len(widths), len(P)
    Ri_w = widths / math.pi
    lev = sorted(set(range(0, npr, stride)) | {npr - 1})
    Pc = np.concatenate([[0.0], P[lev]])
    Yc = np.empty((len(Pc), nw, 5))
    Tc = np.empty((len(Pc), nw, 5))
    Yc[0] = np.array([0.0, 1.0, 1.0, 1.0, 0.0])
    ok_c = np.ones(nw, bool)
    Tc[0] = model.tangent(model.evaluate(Yc[0], Ri_w, np.zeros(nw)).J, Ri_w)
    for j in range(1, len(Pc)):
        guess = Yc[j - 1] + (Pc[j] - Pc[j - 1]) * Tc[j - 1]
        Yc[j], conv, ev, _ = model.newton(guess, Ri_w, np.full(nw, Pc[j]), polish=False)
        ok_c &= conv
        Tc[j] = model.tangent(ev.J, Ri_w)
    jj = np.clip(np.searchsorted(Pc, P, side="left"), 1, len(Pc) - 1)  # Pc[jj-1] < P <= Pc[jj]
    h = (Pc[jj] - Pc[jj - 1])[None, :, None]
    t = ((P - Pc[jj - 1]) / (Pc[jj] - Pc[jj - 1]))[None, :, None]
    y0, y1 = Yc[jj - 1].transpose(1, 0, 2), Yc[jj].transpose(1, 0, 2)  # (nw, np, 5)
    m0, m1 = Tc[jj - 1].transpose(1, 0, 2) * h, Tc[jj].transpose(1, 0, 2) * h
    guess = _hermite(y0, m0, y1, m1, t)
    Ri = np.repeat(Ri_w, npr)
    Y, conv, ev, _ = model.newton(guess.reshape(-1, 5), Ri, np.tile(P, nw))
    stable, adm = model.flags(Y, ev.J, ev.ex)
    below = model.path_slope(Y, ev) > 0
    c, a, b = Y[:, 0], Y[:, 1], Y[:, 2]
    psi = b * c / (Ri * (1.0 + a * c))
    shape = (nw, npr)
    out = dict(y=Y.reshape(nw, npr, 5), psi_per_L=psi.reshape(shape), converged=conv.reshape(shape),
               stable=stable.reshape(shape), admissible=adm.reshape(shape), below_limit=below.reshape(shape))
    out["ok"] = out["converged"] & out["stable"] & out["admissible"] & out["below_limit"]
    out["march_ok"] = ok_c
    return out
