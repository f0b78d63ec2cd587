"""NumPy/SciPy port of the free fibre tube (softjax/tube/model.py, docs/physics.md section 2): the baseline
of the tube rows of ``benchmarks/run_all.py`` and of the SciPy side of ``benchmarks/design.py``.

Everything that does not depend on the state is built once per tube (:class:`NumpyTube`): Gauss-Legendre
nodes and weights of both layers, mixture fractions, fibre direction cosines. This per-state loop stays
all-Gauss, 6 + 2 points (softjax's ``tube.Options(quad=(6, 2))``, not its default closed-form wall
``tube.QUAD = (0, 2)``; the two agree to ~1e-14, docs/physics.md section 2.3); the batched baseline
benchmarks/_numpy_batched.py implements the default. The residual (the three
scaled equations of softjax.tube.model, unknowns y = (lambda_z, ri/Ri, tau Ri)) is vectorised over the
quadrature points and fibre families; the neo-Hookean + linear-fibre stresses are written out by hand.
:meth:`NumpyTube.jacobian` is its analytic Jacobian (forward-mode chain rule written out by hand, checked
against central differences by :func:`check_jacobian`). :func:`scipy_ramp` solves one state after the
other with ``scipy.optimize.root`` (MINPACK ``hybr`` with the analytic Jacobian), warm-started along the
pressures with the same secant predictor softjax's continuation uses.

Not a benchmark by itself: ``python benchmarks/_numpy_tube.py`` only checks the Jacobians.
"""

from __future__ import annotations

import copy
import math

import numpy as np
from _common import damped_newton
from scipy.optimize import root

QUAD = (6, 2)  # all Gauss-Legendre (wall, fibre layer): softjax.tube.Options(quad=(6, 2)), not tube.QUAD
_H = 1e-30  # complex-step size
_sum = np.add.reduce  # np.sum without its Python-level dispatch (the arrays here are tiny)


def solve3(A, b):
    """x with A x = b, A (3, 3): Cramer's rule on Python floats (no LAPACK call overhead)."""
    (a, b_, c), (d, e, f), (g, h, i) = A.tolist()
    x, y, z = b.tolist()
    c0, c1, c2 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * c0 + b_ * c1 + c * c2
    return np.array([(x * c0 + b_ * (f * z - y * i) + c * (y * h - e * z)) / det,
                     (a * (y * i - f * z) + x * c1 + c * (d * z - y * g)) / det,
                     (a * (e * z - y * h) + b_ * (y * g - d * z) + x * c2) / det])


class NumpyTube:
    """One tube (all families, geometry, materials), internal units (mm, MPa, rad).

    Parameters: as :class:`softjax.tube.TubeParams` (floats; ``alpha`` a sequence of angles in rad).
    """

    def __init__(self, Ri, wall, fibre_layer, mu, E, r_f, density, alpha, quad=QUAD):
        self.Ri, self.mu, self.E = float(Ri), float(mu), float(E)
        Rm = self.Ri + float(wall)
        Ro = Rm + float(fibre_layer)
        alpha = np.atleast_1d(np.asarray(alpha, float))
        VL, Vk = math.pi * (Ro**2 - Rm**2), float(density) * math.pi * float(r_f) ** 2
        nf = alpha.size
        c1f, c2f = VL / (VL + nf * Vk), Vk / (VL + nf * Vk)
        R, w, c1, c2 = [], [], [], []
        for a, b, n, cc1, cc2 in ((self.Ri, Rm, quad[0], 1.0, 0.0), (Rm, Ro, quad[1], c1f, c2f)):
            x, wx = np.polynomial.legendre.leggauss(n)
            R.append(a + 0.5 * (b - a) * (1.0 + x))
            w.append(0.5 * (b - a) * wx)
            c1.append(np.full(n, cc1))
            c2.append(np.full(n, cc2))
        self.R, self.w = np.concatenate(R), np.concatenate(w)
        self.m = self.mu * np.concatenate(c1)  # 2 dW1 (neo-Hookean part of the mixture), MPa
        self.gE = self.E * np.concatenate(c2)  # c2 E, MPa
        self.dR2 = self.R**2 - self.Ri**2
        self.nf = nf
        self._set_alpha(alpha)
        self.scale = np.array([1.0 / self.mu, 1.0 / (self.mu * self.Ri**2), 1.0 / (self.mu * self.Ri**3)])
        self._ih = 1j * _H * np.eye(3)  # complex-step directions

    def _set_alpha(self, alpha):
        self.ca, self.sa = np.cos(alpha)[:, None], np.sin(alpha)[:, None]  # (nf, 1)
        self._ca3, self._sa3 = self.ca[None], self.sa[None]  # (1, nf, 1)

    def with_alpha(self, alpha):
        """The same tube with other fibre angles (same number of families), no quadrature rebuilt."""
        alpha = np.atleast_1d(np.asarray(alpha, float))
        if alpha.size != self.nf:
            raise ValueError(f"{alpha.size} angles for a tube with {self.nf} families")
        t = copy.copy(self)
        t._set_alpha(alpha)
        return t

    @classmethod
    def of(cls, params, alpha=None, quad=QUAD):
        """From a :class:`softjax.tube.TubeParams` (``alpha`` overrides its angles)."""
        a = np.asarray(params.alpha if alpha is None else alpha, float)
        return cls(float(params.Ri), float(params.wall), float(params.fibre_layer), float(params.mu),
                   float(params.E), float(params.r_f), float(params.density), a, quad)

    # -------------------------------------------------------------------------- residual
    def residual(self, y, P):
        """Scaled (R1/mu, R2/(mu Ri^2), R3/(mu Ri^3)) at y = (lambda_z, ri/Ri, tau Ri), P MPa."""
        lam, ri, tau = y[0], y[1] * self.Ri, y[2] / self.Ri
        R, m = self.R, self.m
        r = np.sqrt(ri * ri + self.dR2 / lam)
        A, B, C = R / (r * lam), r / R, r * tau * lam
        st, sz = B * self.ca + C * self.sa, lam * self.sa  # (nf, nq): F times the fibre direction
        g = self.gE * (1.0 - 1.0 / np.sqrt(st * st + sz * sz))  # 2 dW4 per family, (nf, nq)
        gst = g * st
        srr = m * A * A
        stt = m * (B * B + C * C) + _sum(gst * st, 0)
        szz = m * lam * lam + _sum(g * sz * sz, 0)
        stz = m * C * lam + _sum(gst * sz, 0)
        wdr = self.w * R / (r * lam)
        return self.scale * np.array([np.dot(wdr, (stt - srr) / r) - P,
                                      math.pi * np.dot(wdr, (2.0 * szz - srr - stt) * r),
                                      2.0 * math.pi * np.dot(wdr, stz * r * r)])

    def jacobian(self, y, P=None):
        """Analytic d(residual)/dy (3, 3): forward-mode chain rule through every intermediate.

        Derivatives are carried w.r.t. the physical (lambda_z, ri, tau) as arrays with a leading
        axis of 3, then the columns are scaled to y = (lambda_z, ri/Ri, tau Ri). P enters R1 only
        additively, so the Jacobian does not depend on it.
        """
        lam, ri, tau = y[0], y[1] * self.Ri, y[2] / self.Ri
        R, m, ca, sa = self.R, self.m, self.ca, self.sa
        nq = R.size
        r = np.sqrt(ri * ri + self.dR2 / lam)
        dr = np.empty((3, nq))
        dr[0] = -self.dR2 / (2.0 * r * lam * lam)
        dr[1] = ri / r
        dr[2] = 0.0
        dlam = np.array([1.0, 0.0, 0.0])[:, None]  # (3, 1)
        dtau = np.array([0.0, 0.0, 1.0])[:, None]
        A, B, C = R / (r * lam), r / R, r * tau * lam
        dA = -A * (dr / r + dlam / lam)
        dB = dr / R
        dC = tau * lam * dr + r * lam * dtau + r * tau * dlam
        st, sz = B * ca + C * sa, lam * sa  # (nf, nq)
        dst = dB[None] * ca[:, None] + dC[None] * sa[:, None]  # (nf, 3, nq)
        dsz = dlam[None] * sa[:, None]  # (nf, 3, 1)
        I4 = st * st + sz * sz
        iq = 1.0 / np.sqrt(I4)
        g = self.gE * (1.0 - iq)
        dg = (0.5 * self.gE * iq**3)[:, None] * 2.0 * (st[:, None] * dst + sz[:, None] * dsz)
        gS, sS = g[:, None], st[:, None]
        zS = sz[:, None]
        srr = m * A * A
        dsrr = 2.0 * m * A * dA
        stt = m * (B * B + C * C) + np.sum(g * st * st, 0)
        dstt = 2.0 * m * (B * dB + C * dC) + np.sum(dg * sS**2 + 2.0 * gS * sS * dst, 0)
        szz = m * lam * lam + np.sum(g * sz * sz, 0)
        dszz = 2.0 * m * lam * dlam + np.sum(dg * zS**2 + 2.0 * gS * zS * dsz, 0)
        stz = m * C * lam + np.sum(g * st * sz, 0)
        dstz = m * (dC * lam + C * dlam) + np.sum(dg * sS * zS + gS * (dst * zS + sS * dsz), 0)
        wdr = self.w * R / (r * lam)
        dwdr = -wdr * (dr / r + dlam / lam)
        f1 = (stt - srr) / r
        df1 = (dstt - dsrr) / r - f1 * dr / r
        f2 = (2.0 * szz - srr - stt) * r
        df2 = (2.0 * dszz - dsrr - dstt) * r + (2.0 * szz - srr - stt) * dr
        f3 = stz * r * r
        df3 = dstz * r * r + 2.0 * stz * r * dr
        J = np.stack([dwdr @ f1 + df1 @ wdr,
                      math.pi * (dwdr @ f2 + df2 @ wdr),
                      2.0 * math.pi * (dwdr @ f3 + df3 @ wdr)])  # (3 eq, 3 var): d/d(lam, ri, tau)
        return self.scale[:, None] * J * np.array([1.0, self.Ri, 1.0 / self.Ri])[None, :]

    def value_and_jacobian(self, y, P):
        """(residual, Jacobian) in one vectorised pass by complex step: the residual evaluated at the
        three points y + i h e_j at once (h = 1e-30), J = Im / h, exact to rounding (agrees with
        :meth:`jacobian` to ~1e-16 relative) and ~1.4x one residual's cost (vs ~4x for the hand chain
        rule of :meth:`jacobian`, NumPy's cost being per call, not per element)."""
        Y = np.asarray(y, float)[None, :] + self._ih
        lam, ri, tau = Y[:, 0:1], Y[:, 1:2] * self.Ri, Y[:, 2:3] / self.Ri  # (3, 1)
        R, m = self.R, self.m
        r = np.sqrt(ri * ri + self.dR2 / lam)  # (3, nq)
        A, B, C = R / (r * lam), r / R, r * tau * lam
        st, sz = B[:, None] * self._ca3 + C[:, None] * self._sa3, lam[:, None] * self._sa3  # (3, nf, nq)
        g = self.gE * (1.0 - 1.0 / np.sqrt(st * st + sz * sz))
        gst = g * st
        srr = m * A * A
        stt = m * (B * B + C * C) + _sum(gst * st, 1)
        szz = m * lam * lam + _sum(g * sz * sz, 1)
        stz = m * C * lam + _sum(gst * sz, 1)
        wdr = self.w * R / (r * lam)
        Z = np.array([_sum(wdr * (stt - srr) / r, 1) - P,
                      math.pi * _sum(wdr * (2.0 * szz - srr - stt) * r, 1),
                      2.0 * math.pi * _sum(wdr * stz * r * r, 1)]) * self.scale[:, None]  # (eq, dir)
        return Z[:, 0].real, Z.imag * (1.0 / _H)

    # -------------------------------------------------------------------------- solves
    def solve_root(self, P, y0=(1.0, 1.0, 0.0), tol=1e-12):
        """``scipy.optimize.root`` (MINPACK hybr, analytic Jacobian :meth:`jacobian`) from ``y0``:
        (y, ok)."""
        sol = root(self.residual, np.asarray(y0, float), args=(P,), jac=self.jacobian, method="hybr",
                   options={"xtol": tol})
        ok = bool(sol.success) and float(np.linalg.norm(sol.fun)) < 1e-9
        return sol.x, ok

    def solve_newton(self, P, y0=(1.0, 1.0, 0.0), tol=1e-10, max_iter=60):
        """Damped Newton with the exact Jacobian (:meth:`value_and_jacobian`), the stopping rule of
        softjax.core.solver: ``||r|| <= tol`` then one polishing step kept if it lowers ``||r||``.
        Falls back to :meth:`solve_root` if it does not converge. (y, ok)."""
        y, ok = damped_newton(lambda x: self.value_and_jacobian(x, P), lambda x: self.residual(x, P),
                              np.asarray(y0, float), solve3, tol, max_iter)
        if ok:
            return y, True
        return self.solve_root(P, y0)

    solve = solve_newton


def scipy_ramp(tube: NumpyTube, pressures, y0=(1.0, 1.0, 0.0), method="newton"):
    """States along ascending ``pressures`` (MPa), one solve per state, warm-started from a secant
    predictor through the last two converged states (as softjax's continuation).

    ``method``: "newton" (:meth:`NumpyTube.solve_newton`) or "root" (:meth:`NumpyTube.solve_root`).
    Returns (y (m, 3), ok (m,)).
    """
    solve = tube.solve_newton if method == "newton" else tube.solve_root
    y1 = y2 = np.asarray(y0, float)
    s1 = s2 = float(pressures[0])
    n_ok = 0
    out, oks = np.empty((len(pressures), 3)), np.zeros(len(pressures), bool)
    for i, P in enumerate(pressures):
        P = float(P)
        guess = y1
        if n_ok >= 2 and s1 != s2:
            guess = y1 + (y1 - y2) * ((P - s1) / (s1 - s2))
        y, ok = solve(P, guess)
        if not ok and n_ok >= 2:  # the predictor overshot: retry from the last converged state
            y, ok = solve(P, y1)
        if ok:
            y1, s1, y2, s2, n_ok = y, P, y1, s1, n_ok + 1
        out[i], oks[i] = y, ok
    return out, oks


def check_jacobian(tube: NumpyTube, y, P=0.01, h=1e-6):
    """(max |analytic - central-difference J|, max |analytic - complex-step J|, max |r - residual|),
    the Jacobian errors relative to max |J|."""
    y = np.asarray(y, float)
    J = tube.jacobian(y)
    Jfd = np.empty((3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        Jfd[:, j] = (tube.residual(y + e, P) - tube.residual(y - e, P)) / (2 * h)
    r, Jcs = tube.value_and_jacobian(y, P)
    s = np.max(np.abs(J))
    return (float(np.max(np.abs(J - Jfd)) / s), float(np.max(np.abs(J - Jcs)) / s),
            float(np.max(np.abs(r - tube.residual(y, P)))))


if __name__ == "__main__":
    t = NumpyTube(6.35, 2.0, 8.89e-4, 0.24, 31067.0, 0.0889, 13.0, np.deg2rad([40.0, -40.0]))
    t1 = NumpyTube(6.35, 2.0, 8.89e-4, 0.085, 31067.0, 0.0889, 13.0, np.deg2rad([30.0]))
    for tb in (t, t1):
        for y in ([1.0, 1.0, 0.0], [1.3, 1.2, 0.05], [0.9, 1.5, -0.2]):
            e = check_jacobian(tb, np.array(y))
            print(f"y = {y}: |J - J_fd| {e[0]:.1e}, |J - J_complex step| {e[1]:.1e}, |r - r_cs| {e[2]:.1e}")
