"""Batched NumPy baseline of the textile map (issue 24): all states of a width x pressure grid at once.

The equations softjax solves with ``Options(twist=False)`` (softjax/textile/model.py: the untwisted system,
the same states as the twisting solve for knits on the axes), in plain NumPy, vectorised over every state
and every Gauss-Legendre point of both textiles (the quadrature of softjax.core.quadrature.reference_rule,
folded onto its nodes x >= 0 as softjax folds it: the integrands are even in x):

    r_i = (du/dq_i)/(C_top + C_bot) - lam_hat dv/dq_i   (i: c, a, b, k; u = int W dTheta, v = a^2 b/(1+ac))
    r_4 = (P_hoop(q) - P)/P_s                            ("hoop")  |  lam_hat - P/P_s  ("energy")

with the analytic Jacobian: the reduced HGO energy W(lam_theta, lam_z) (lam_r = 1/(lam_theta lam_z)) and its
first and second derivatives in closed form, the stretches' first and second derivatives in (c, a, b, k),
the volume's by hand, and the hoop pressure's gradient by the chain rule (no automatic or complex-step
differentiation). Newton steps solve all the 5 x 5 systems in one ``np.linalg.solve``.

Predictor: a coarse pressure march (every ``stride``-th pressure, all widths at once, each level started
from the previous one along its tangent dy/dP = J^-1 e_5/P_s), then every state from the cubic Hermite
interpolant of the two coarse states that bracket its pressure (values and tangents); one batched Newton
on all states (softjax's stopping rule: ||r|| <= 1e-10, then one polishing step).

Flags as softjax's (softjax.textile.model.make_state, with a warm-started solve's branch test):
converged; stable (the 5 x 5 Hessian of (U - lam V)/U_s in (c, a, b, k, t) at t = 0 positive definite,
and projected on grad V^perp: the twist row is its closed-form stiffness, the rest 0 by symmetry; the same
eigenvalue tests and tolerances); admissible (finite, every stretch positive at every point, a, b > 0,
0 < k < 2, V/(pi Ri^2 L) <= v_max); below_limit: dP/dV > 0 along the volume path at the state (the march
started at the reference, so that is the loaded branch). ok = all four.
"""

from __future__ import annotations

import math

import numpy as np

from softjax.core.quadrature import reference_rule

_TOL = 1e-10  # softjax.core.solver.SolverOptions().tol
_V_MAX = 8.0 + 1e-8  # softjax.textile.Options().v_path end + its tolerance


def _on_axes_cos_sin(alpha):
    """cos, sin exactly 0/+-1 at multiples of pi/2 (softjax.textile.model._axis_exact_cos_sin)."""
    n = np.round(alpha / (np.pi / 2))
    r = alpha - n * (np.pi / 2)
    c, s = np.cos(r), np.sin(r)
    m = np.mod(n, 4.0)
    cq = np.where(m == 0, 1.0, np.where(m == 2, -1.0, 0.0))
    sq = np.where(m == 1, 1.0, np.where(m == 3, -1.0, 0.0))
    return cq * c - sq * s, sq * c + cq * s


class BatchedTextile:
    """The untwisted textile equations of one textile pair (materials, stiff directions, wale angles,
    thickness) for many states at once; the width (``Ri``) and the pressure per state."""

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
    def evaluate(self, Y, Ri, P):
        """Residuals r (N, 5), Jacobians J (N, 5, 5) of states Y (N, 5) = (c, a, b, k, lam_hat) at inner
        radii Ri (N,) and pressures P (N,) MPa, and (N, 2) extras for the flags: the twist stiffness
        d^2(U/U_s)/dt^2 at t = 0 and whether every stretch is positive at every point."""
        col = lambda v: v[:, None]  # noqa: E731
        c, a, b, k, lh = (Y[:, j:j + 1] for j in range(5))
        Ri_, P_s = col(Ri), self.p_scale(Ri)
        top, sgn, tau, w, C = self.top, self.sgn, self.tau, self.w, self.C
        mt2, mz2 = self.mt2, self.mz2
        s = 2.0 * top + sgn * k
        theta = np.pi * top + s * self.halfpi_x
        cth, sth = np.cos(theta), np.sin(theta)
        u = a * c
        D = 1.0 + u
        iD = 1.0 / D
        num = 1.0 - u * cth
        f = num * iD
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
        # reduced energy derivatives (lam_r eliminated)
        pt, pz = 2.0 * mt2 * lt, 2.0 * mz2 * lz  # dI4/dlt, dI4/dlz
        Wt = 2.0 * C * (lt - lr2 * ilt) + W4 * pt
        Wz = 2.0 * C * (lz - lr2 * ilz) + W4 * pz
        Wtt = C * (2.0 + 6.0 * lr2 * ilt * ilt) + W44 * pt * pt + 2.0 * mt2 * W4
        Wzz = C * (2.0 + 6.0 * lr2 * ilz * ilz) + W44 * pz * pz + 2.0 * mz2 * W4
        Wtz = 4.0 * C * lr2 * ilt * ilz + W44 * pt * pz
        # kinematics: f(u, theta) = (1 - u cos theta)/(1 + u), u = a c, theta(k)
        iD2 = iD * iD
        f_u = -(1.0 + cth) * iD2
        f_uu = -2.0 * f_u * iD
        f_th = u * sth * iD
        f_thth = u * cth * iD
        f_uth = sth * iD2
        zero = np.zeros_like(theta)
        dlt = [zero, s + zero, zero, a * sgn + zero]
        dlz = [b * f_u * a, b * f_u * c, f, b * f_th * tau]
        bf_uth_tau = b * f_uth * tau
        d2lz = {(0, 0): b * f_uu * a * a, (0, 1): b * (f_uu * u + f_u), (0, 2): f_u * a,
                (0, 3): bf_uth_tau * a, (1, 1): b * f_uu * c * c, (1, 2): f_u * c, (1, 3): bf_uth_tau * c,
                (2, 3): f_th * tau, (3, 3): b * f_thth * tau * tau}
        A, Z = np.stack(dlt, 1), np.stack(dlz, 1)  # (N, 4, n)
        wWt, wWz = w * Wt, w * Wz
        G = np.einsum("nip,np->ni", A, wWt) + np.einsum("nip,np->ni", Z, wWz)
        HU = (np.matmul(A * (w * Wtt)[:, None] + Z * (w * Wtz)[:, None], A.transpose(0, 2, 1))
              + np.matmul(A * (w * Wtz)[:, None] + Z * (w * Wzz)[:, None], Z.transpose(0, 2, 1)))
        for (i, j), d in d2lz.items():
            v = np.sum(wWz * d, 1)
            HU[:, i, j] += v
            if i != j:
                HU[:, j, i] += v
        v = np.sum(wWt * sgn, 1)  # d2 lt/da dk = sgn
        HU[:, 1, 3] += v
        HU[:, 3, 1] += v
        # volume ratio v = a^2 b/D and its derivatives
        a0, b0, c0, D0 = a[:, 0], b[:, 0], c[:, 0], D[:, 0]
        iD0 = 1.0 / D0
        iD02, iD03 = iD0 * iD0, iD0 * iD0 * iD0
        zero0 = np.zeros_like(a0)
        gV = np.stack([-a0**3 * b0 * iD02, a0 * b0 * (2.0 + a0 * c0) * iD02, a0 * a0 * iD0, zero0], 1)
        HV = np.zeros((Y.shape[0], 4, 4))
        HV[:, 0, 0] = 2.0 * a0**4 * b0 * iD03
        HV[:, 0, 1] = HV[:, 1, 0] = -a0 * a0 * b0 * (3.0 + a0 * c0) * iD03
        HV[:, 0, 2] = HV[:, 2, 0] = -a0**3 * iD02
        HV[:, 1, 1] = 2.0 * b0 * iD03
        HV[:, 1, 2] = HV[:, 2, 1] = a0 * (2.0 + a0 * c0) * iD02
        lh0 = lh[:, 0]
        n = Y.shape[0]
        r = np.empty((n, 5))
        J = np.zeros((n, 5, 5))
        r[:, :4] = G / self.Csum - lh * gV
        J[:, :4, :4] = HU / self.Csum - lh0[:, None, None] * HV
        J[:, :4, 4] = -gV
        if self.definition == "hoop":
            sig = 2.0 * C * (lt2 - lr2) + 2.0 * W4 * mt2 * lt2
            sig_t = 4.0 * C * (lt + lr2 * ilt) + 2.0 * mt2 * (W44 * pt * lt2 + 2.0 * W4 * lt)
            sig_z = 4.0 * C * lr2 * ilz + 2.0 * mt2 * lt2 * W44 * pz
            g = self.T * lr / (a * Ri_)
            Lg = np.log1p(g)
            q = g / (1.0 + g)
            wsig_q = w * sig * q
            dP = (np.einsum("nip,np->ni", A, w * sig_t * Lg - wsig_q * ilt)
                  + np.einsum("nip,np->ni", Z, w * sig_z * Lg - wsig_q * ilz))
            dP[:, 1] -= np.sum(wsig_q, 1) / a0
            ph = np.sum(w * sig * Lg, 1) / (2.0 * np.pi)
            r[:, 4] = (ph - P) / P_s
            J[:, 4, :4] = dP / (2.0 * np.pi * P_s[:, None])
        else:
            r[:, 4] = lh0 - P / P_s
            J[:, 4, 4] = 1.0
        gt = a0 * b0 * iD0
        ex = np.empty((n, 2))
        ex[:, 0] = gt * gt * np.sum(w * (2.0 * C + 2.0 * W4 * mz2), 1) / self.Csum
        ex[:, 1] = np.all((lr > 0) & (lt > 0) & (lz > 0), 1)
        return r, J, ex

    def flags(self, Y, Ri, J, ex):
        """(stable, admissible, dP/dv along the volume path) of solved states Y (N, 5) with their Jacobians J
        and extras ``ex`` (:meth:`evaluate`), as softjax.textile.model.stability / admissible."""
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
               & (a * a * b / D <= _V_MAX))
        # dP/dv along the volume path: Jv dy/dv = e_5 (Jv: the volume-control Jacobian)
        Jv = J.copy()
        Jv[:, 4, :4], Jv[:, 4, 4] = gV, 0.0
        rhs = np.zeros((n, 5, 1))
        rhs[:, 4, 0] = 1.0
        dy = np.linalg.solve(Jv, rhs)[..., 0]
        P_s = self.p_scale(Ri)
        if self.definition == "hoop":
            slope = np.einsum("ni,ni->n", J[:, 4, :4], dy[:, :4]) * P_s
        else:
            slope = dy[:, 4] * P_s
        return stable, adm, slope

    # ------------------------------------------------------------------------------------------
    def _evaluate(self, Y, Ri, P, chunk):
        """:meth:`evaluate` in chunks of ``chunk`` states (the temporaries stay in cache)."""
        if len(Y) <= chunk:
            return self.evaluate(Y, Ri, P)
        parts = [self.evaluate(Y[i:i + chunk], Ri[i:i + chunk], P[i:i + chunk])
                 for i in range(0, len(Y), chunk)]
        return tuple(np.concatenate(x) for x in zip(*parts))

    def newton(self, Y, Ri, P, max_iter=30, chunk=512, polish=True):
        """Newton on every state at once (the unconverged ones only after the first trip), softjax's
        stopping rule (||r|| <= 1e-10), then one polishing step from the last Jacobian (every converged state
        above 1e-13, a start already within the tolerance too; at ||r|| <= 1e-10
        it lowers the residual to round-off). Returns (Y, converged, J, extras), J and the extras of
        :meth:`evaluate` at the returned Y before the polishing step."""
        Y = Y.copy()
        r, J, ex = self._evaluate(Y, Ri, P, chunk)
        rn = np.sqrt(np.sum(r * r, 1))
        it = np.zeros(len(Y), int)
        act = np.nonzero(rn > _TOL)[0]
        for _ in range(max_iter):
            if act.size == 0:
                break
            Y[act] -= np.linalg.solve(J[act], r[act][..., None])[..., 0]
            it[act] += 1
            r[act], J[act], ex[act] = self._evaluate(Y[act], Ri[act], P[act], chunk)
            rn[act] = np.sqrt(np.sum(r[act] * r[act], 1))
            act = act[np.isfinite(rn[act]) & (rn[act] > _TOL)]
        conv = np.isfinite(rn) & (rn <= _TOL)
        pol = np.nonzero(conv & (rn > 1e-13))[0] if polish else np.zeros(0, int)
        if pol.size:
            Y[pol] -= np.linalg.solve(J[pol], r[pol][..., None])[..., 0]
        return Y, conv, J, ex

    def tangent(self, J, Ri):
        """dy/dP (N, 5) at solved states: J dy/dP = -dr/dP = e_5/P_s (both definitions)."""
        rhs = np.zeros((len(Ri), 5, 1))
        rhs[:, 4, 0] = 1.0 / self.p_scale(Ri)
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
        l = A[:, j + 1:, j] / d[:, None]
        A[:, j + 1:, j + 1:] -= l[:, :, None] * A[:, None, j, j + 1:]
    return ok


def solve_grid(model: BatchedTextile, widths, pressures_mpa, stride=15):
    """All states of the widths x pressures grid (ascending pressures): the coarse march, the Hermite
    predictor, one batched Newton, the flags. Returns dict of (n_w, n_p) arrays: y (.., 5), psi_per_L,
    converged, stable, admissible, below_limit, ok."""
    widths, P = np.asarray(widths, float), np.asarray(pressures_mpa, float)
    nw, npr = len(widths), len(P)
    Ri_w = widths / math.pi
    # coarse march: levels 0 (the reference), every stride-th pressure, and the last
    lev = sorted(set(range(0, npr, stride)) | {npr - 1})
    Pc = np.concatenate([[0.0], P[lev]])
    Yc = np.empty((len(Pc), nw, 5))
    Tc = np.empty((len(Pc), nw, 5))
    Yc[0] = np.array([0.0, 1.0, 1.0, 1.0, 0.0])
    ok_c = np.ones(nw, bool)
    _, J0, _ = model.evaluate(Yc[0], Ri_w, np.zeros(nw))
    Tc[0] = model.tangent(J0, Ri_w)
    for j in range(1, len(Pc)):
        guess = Yc[j - 1] + (Pc[j] - Pc[j - 1]) * Tc[j - 1]
        Yc[j], conv, J, _ = model.newton(guess, Ri_w, np.full(nw, Pc[j]), polish=False)
        ok_c &= conv
        Tc[j] = model.tangent(J, Ri_w)
    # Hermite predictor for every state from the bracketing coarse levels
    jj = np.clip(np.searchsorted(Pc, P, side="left"), 1, len(Pc) - 1)  # Pc[jj-1] < P <= Pc[jj]
    h = (Pc[jj] - Pc[jj - 1])[None, :, None]
    t = ((P - Pc[jj - 1]) / (Pc[jj] - Pc[jj - 1]))[None, :, None]
    y0, y1 = Yc[jj - 1].transpose(1, 0, 2), Yc[jj].transpose(1, 0, 2)  # (nw, np, 5)
    m0, m1 = Tc[jj - 1].transpose(1, 0, 2) * h, Tc[jj].transpose(1, 0, 2) * h
    t2, t3 = t * t, t * t * t
    guess = ((2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * y1 + (t3 - t2) * m1)
    Ri = np.repeat(Ri_w, npr)
    Pf = np.tile(P, nw)
    Y, conv, J, ex = model.newton(guess.reshape(-1, 5), Ri, Pf)
    stable, adm, slope = model.flags(Y, Ri, J, ex)
    below = slope > 0
    c, a, b = Y[:, 0], Y[:, 1], Y[:, 2]
    psi = b * c / (Ri * (1.0 + a * c))
    shape = (nw, npr)
    out = dict(y=Y.reshape(nw, npr, 5), psi_per_L=psi.reshape(shape), converged=conv.reshape(shape),
               stable=stable.reshape(shape), admissible=adm.reshape(shape), below_limit=below.reshape(shape))
    out["ok"] = out["converged"] & out["stable"] & out["admissible"] & out["below_limit"]
    out["march_ok"] = ok_c
    return out
