"""Finite-element model of the symmetric +-alpha fibre-reinforced tube with FElupe (optional extra).

An independent check of the analytical tube (docs/physics.md section 2, thesis A.4.2): FElupe solves
the radial displacement field of the wall; nothing of softjax's quadrature or residuals is reused.

Model
-----
* **Axisymmetric, generalised plane strain.** A symmetric +-alpha tube does not twist, so the problem
  is axisymmetric (r, z) exactly. Far from the ends of a long closed-ended tube the deformation is
  uniform along z: the model is an axisymmetric slab of the wall, R in [Ri, Rm + t], of height h
  (one element), bottom face u_z = 0, top face u_z = (lambda_z - 1) h, inner face u_r = ri - Ri.
  lambda_z and ri are prescribed to FElupe (each FE solve is displacement-controlled) and adjusted
  by a Newton-Broyden iteration until (a) the wall's axial force N (the top face's reaction) equals
  the end-cap load P pi ri^2 (closed ends; a follower load through the current ri) and (b) the inner
  face carries no reaction beyond the pressure. The outer iteration is pressure-controlled: like the
  real tube it finds no state past a limit point.
* **Pressure.** A follower pressure on the inner face (``felupe.SolidBodyPressure``).
* **Materials.** The same strain energies as softjax (docs/physics.md section 1.1), given to FElupe's
  JAX automatic-differentiation interface as functions of C: elastomer wall
  W = mu/2 (J^(-2/3) I1 - 3); fibre layer W = w_m mu/2 (J^(-2/3) I1 - 3)
  + n_fam w_f/2 (sqrt(I4) - 1)^2, I4 = C_zz sin^2(alpha) + C_thth cos^2(alpha) (both families give
  the same I4). The fibre term uses the full (not isochoric) I4.
* **Near incompressibility.** ``felupe.SolidBodyNearlyIncompressible``: a (u, p, J) three-field
  formulation, p and J constant per element and condensed, volumetric energy K/2 (J - 1)^2 with
  K = ``bulk_ratio`` mu (Q1/P0 elements do not lock).
* **Fibre layer of finite thickness.** The effective layer of the source (8.89e-4 mm) is replaced by a
  layer of thickness t (``FEOptions.layer``) whose matrix and fibre energies are scaled so that
  (modulus x layer volume) is kept for each: w_m V_L(t) = c1 V_L and w_f V_L(t) = c2 E V_L, with
  V_L = pi((Rm + t)^2 - Rm^2). :func:`thick_layer_params` gives the analytical tube with the same
  thick layer, which measures the effect of that choice on the analytical model itself.

All quantities in internal units (mm, MPa).
"""

from __future__ import annotations

import copy
import math
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from softjax import tube
from softjax.fe.backend import felupe

__all__ = ["FEOptions", "FETubeResult", "layer_weights", "thick_layer_params", "is_symmetric", "solve_ramp"]


class FEOptions(NamedTuple):
    """Discretisation of the FE tube.

    Attributes
    ----------
    n_wall : int
        Elements through the elastomer wall (>= 1).
    n_layer : int
        Elements through the fibre layer (>= 1).
    layer : float
        Thickness t of the FE fibre layer, mm (> 0), see the module docstring.
    bulk_ratio : float
        Bulk modulus of both layers over mu (near incompressibility).
    substeps : int
        Load increments between two requested pressures (halved on a failed increment).
    tol : float
        Relative tolerance of FElupe's Newton solve (residual over reactions); the two scaled
        equilibrium imbalances must fall below 10 tol and the last update below tol/10.
    max_outer : int
        Newton-Broyden iterations on (lambda_z, ri) per increment.
    """

    n_wall: int = 8
    n_layer: int = 1
    layer: float = 0.005
    bulk_ratio: float = 1e5
    substeps: int = 2
    tol: float = 1e-8
    max_outer: int = 20


class FETubeResult(NamedTuple):
    """FE states along a pressure ramp, each field of shape (m,).

    pressure MPa; lambda_z; ri, ro mm (current inner and outer radius); converged (bool: FElupe's
    Newton solves and the axial balance converged, and lambda_z > 0, ri > 0); iterations (Newton-Broyden
    iterations of the last increment). Entries after the first failure are NaN / False.
    """

    pressure: np.ndarray
    lambda_z: np.ndarray
    ri: np.ndarray
    ro: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray


def is_symmetric(params) -> bool:
    """True when the fibre families are a symmetric +-alpha set (no twist, axisymmetric problem)."""
    a = np.sort(np.asarray(params.alpha, float))
    return bool(a.size >= 1 and np.allclose(a, -a[::-1], atol=1e-12, rtol=0.0) and
                np.allclose(np.abs(a), abs(a[0]), atol=1e-12, rtol=0.0))


def _fractions(params):
    """(c1, c2 per family, V_L) of the source's thin layer (docs/physics.md section 2.1)."""
    rm = params.Ri + params.wall
    n_fam = np.size(params.alpha)
    vk = params.density * math.pi * params.r_f ** 2
    vl = math.pi * ((rm + params.fibre_layer) ** 2 - rm ** 2)
    total = vl + n_fam * vk
    return vl / total, vk / total, vl


def layer_weights(params, t):
    """Matrix and fibre weights of a fibre layer of thickness ``t`` equivalent to the source's layer.

    Parameters
    ----------
    params : softjax.tube.Params
        Internal units.
    t : float
        Layer thickness, mm.

    Returns
    -------
    (w_m, w_f) : tuple of float
        Matrix weight (dimensionless, multiplies mu) and fibre modulus per family, MPa, such that
        w_m V_L(t) = c1 V_L and w_f V_L(t) = c2 E V_L.
    """
    c1, c2, vl = _fractions(params)
    rm = params.Ri + params.wall
    vlt = math.pi * ((rm + t) ** 2 - rm ** 2)
    return c1 * vl / vlt, c2 * params.E * vl / vlt


def thick_layer_params(params, t):
    """Analytical tube parameters with the fibre layer ``t`` thick and the same (modulus x volume).

    The layer's fractions follow from the fibre volume per family V_k = density pi r_f^2; choosing
    V_k' = (V_L(t)^2 / (c1 V_L) - V_L(t)) / n_fam and E' = w_f / c2' gives
    c1' V_L(t) = c1 V_L and c2' E' V_L(t) = c2 E V_L: the energy the FE model uses.

    Parameters
    ----------
    params : softjax.tube.Params
    t : float
        Layer thickness, mm (> 0).

    Returns
    -------
    softjax.tube.Params
        ``params`` with fibre_layer = t, density and E replaced.
    """
    c1, c2, vl = _fractions(params)
    rm = params.Ri + params.wall
    n_fam = np.size(params.alpha)
    vlt = math.pi * ((rm + t) ** 2 - rm ** 2)
    vk = (vlt ** 2 / (c1 * vl) - vlt) / n_fam
    c2t = vk / (vlt + n_fam * vk)
    e_t = c2 * params.E * vl / (c2t * vlt)
    return params._replace(fibre_layer=float(t), density=float(vk / (math.pi * params.r_f ** 2)),
                           E=float(e_t))


_UMATS = {}


def _umats(fjax):
    """FElupe JAX materials of the wall and the layer, built (and jit-compiled) once per process.

    Parameter values are passed as keyword arguments at each call (``Material.kwargs``), so shallow
    copies with other values reuse the compiled gradient and hessian.
    """
    if not _UMATS:
        wall, layer = _energies()
        _UMATS["wall"] = fjax.Hyperelastic(wall, mu=1.0)
        _UMATS["layer"] = fjax.Hyperelastic(layer, mu=1.0, wm=1.0, wf=1.0, s2=0.5, c2=0.5)
    return _UMATS


def _with(umat, **kwargs):
    new = copy.copy(umat)
    new.kwargs = dict(kwargs)
    return new


def _energies():
    def wall(C, mu):
        J = jnp.sqrt(jnp.linalg.det(C))
        return mu / 2 * (J ** (-2.0 / 3.0) * jnp.trace(C) - 3.0)

    def layer(C, mu, wm, wf, s2, c2):
        # felupe's axisymmetric components: 0 = axial z, 1 = radial r, 2 = hoop theta
        J = jnp.sqrt(jnp.linalg.det(C))
        i4 = C[0, 0] * s2 + C[2, 2] * c2
        return wm * mu / 2 * (J ** (-2.0 / 3.0) * jnp.trace(C) - 3.0) + wf / 2 * (jnp.sqrt(i4) - 1.0) ** 2

    return wall, layer


class _Model:
    """The FElupe objects of one tube and mesh; :meth:`balance` solves one (P, lambda_z)."""

    def __init__(self, params, opts: FEOptions):
        fem, fjax = felupe()
        self.fem = fem
        ri, rm, t = params.Ri, params.Ri + params.wall, opts.layer
        self.Ri, self.h = ri, params.wall / opts.n_wall
        m1 = fem.Rectangle(a=(0.0, ri), b=(self.h, rm), n=(2, opts.n_wall + 1))
        m2 = fem.Rectangle(a=(0.0, rm), b=(self.h, rm + t), n=(2, opts.n_layer + 1))
        f1 = fem.FieldContainer([fem.FieldAxisymmetric(fem.RegionQuad(m1), dim=2)])
        f2 = fem.FieldContainer([fem.FieldAxisymmetric(fem.RegionQuad(m2), dim=2)])
        self.x = fem.field.merge([f1, f2])
        umats = _umats(fjax)
        a = abs(float(np.asarray(params.alpha)[0]))
        wm, wf = layer_weights(params, t)
        n_fam = np.size(params.alpha)
        bulk = opts.bulk_ratio * params.mu
        u1 = _with(umats["wall"], mu=params.mu)
        u2 = _with(umats["layer"], mu=params.mu, wm=wm, wf=n_fam * wf, s2=math.sin(a) ** 2,
                   c2=math.cos(a) ** 2)
        pts = self.x.region.mesh.points
        self.inner = np.isclose(pts[:, 1], ri)
        self.outer = np.isclose(pts[:, 1], rm + t)
        self.top = np.isclose(pts[:, 0], self.h)
        face = fem.RegionQuadBoundary(f1.region.mesh, only_surface=True, mask=self.inner, ensure_3d=True)
        self.pressure = fem.SolidBodyPressure(fem.FieldContainer([fem.FieldAxisymmetric(face, dim=2)]))
        self.items = [fem.SolidBodyNearlyIncompressible(u1, f1, bulk=bulk),
                      fem.SolidBodyNearlyIncompressible(u2, f2, bulk=bulk), self.pressure]
        self.tol, self.mu = opts.tol, params.mu

    def balance(self, P, lam, ri):
        """FE solve with lambda_z = lam and the inner radius ri prescribed, pressure P on the inner face.

        Returns
        -------
        (g, ro) : (ndarray shape (2,), float)
            Scaled imbalances: g[0] = (N - P pi ri^2) / (mu pi Ri^2), the closed-end axial balance
            (N: axial reaction of the top face); g[1] = radial reaction of the inner face (what
            holds ri in place beyond the pressure) / (2 pi Ri h mu). Both vanish at equilibrium.
            ro: current outer radius, mm.
        """
        fem = self.fem
        self.pressure.update(P)
        b = {"bottom": fem.Boundary(self.x[0], fx=0.0, skip=(0, 1)),
             "top": fem.Boundary(self.x[0], fx=self.h, skip=(0, 1), value=(lam - 1.0) * self.h),
             "inner": fem.Boundary(self.x[0], fy=self.Ri, skip=(1, 0), value=ri - self.Ri)}
        dof0, dof1 = fem.dof.partition(self.x, b)
        ext0 = fem.dof.apply(self.x, b, dof0)
        res = fem.newtonraphson(self.x, items=self.items, dof1=dof1, dof0=dof0, ext0=ext0, tol=self.tol,
                                maxiter=25, verbose=0)
        if res.x is not self.x:
            self.x.link(res.x)
        f = np.asarray(res.fun).reshape(-1, 2)
        u = self.x[0].values
        ro = float(np.mean(self.x.region.mesh.points[self.outer, 1] + u[self.outer, 1]))
        g = np.array([(np.sum(f[self.top, 0]) - P * math.pi * ri ** 2) / (self.mu * math.pi * self.Ri ** 2),
                      np.sum(f[self.inner, 1]) / (2 * math.pi * self.Ri * self.h * self.mu)])
        return g, ro

    def snapshot(self):
        """Copy of the displacement and of the solids' condensed (p, J) fields."""
        return self.x[0].values.copy(), [item.checkpoint() for item in self.items[:2]]

    def restore(self, snap):
        """Back to a :meth:`snapshot` (the (u, p, J) state is updated incrementally by FElupe)."""
        values, checkpoints = snap
        self.x[0].values[:] = values
        for item, cp in zip(self.items[:2], checkpoints):
            item.restore(cp)


def _fd_jacobian(model, P, y, g, eps=1e-6):
    cols = []
    snap = model.snapshot()
    for k in range(2):
        dy = np.zeros(2)
        dy[k] = eps * max(1.0, abs(y[k]))
        gk, _ = model.balance(P, *(y + dy))
        cols.append((gk - g) / dy[k])
        model.restore(snap)
    return np.stack(cols, axis=1)


def _increment(model, P, y_guess, jac, opts):
    """Newton (Broyden-updated) on (lambda_z, ri) at pressure P; (y, ro, iterations, jac) or None."""
    fem = model.fem
    y = np.asarray(y_guess, float).copy()
    try:
        g, ro = model.balance(P, *y)
        if jac is None:
            jac = _fd_jacobian(model, P, y, g)
        for it in range(1, opts.max_outer + 1):
            dy = -np.linalg.solve(jac, g)
            step = max(1.0, np.max(np.abs(dy) / np.array([0.05, 0.05 * model.Ri])))
            dy /= step  # cap a step at 5 % in lambda_z and ri
            y_new = y + dy
            if not (y_new[0] > 0 and y_new[1] > 0):
                return None
            g_new, ro = model.balance(P, *y_new)
            jac = jac + np.outer(g_new - g - jac @ dy, dy) / (dy @ dy)  # Broyden rank-one update
            y, g = y_new, g_new
            small = np.max(np.abs(dy) / np.array([1.0, model.Ri])) < opts.tol / 10
            if np.max(np.abs(g)) < opts.tol * 10 and small:
                return y, ro, it, jac
            if it % 8 == 0:
                jac = _fd_jacobian(model, P, y, g)
    except (fem.NewtonConvergenceError, np.linalg.LinAlgError, ValueError, FloatingPointError):
        return None  # FElupe's Newton failed (NewtonConvergenceError is a ValueError)
    return None


def solve_ramp(params, pressures, opts: FEOptions = FEOptions()) -> FETubeResult:
    """FE states of the closed-ended symmetric +-alpha tube along ascending pressures (eager).

    Parameters
    ----------
    params : softjax.tube.Params
        Internal units (from ``softjax.tube.make_params``); the fibre families must be a symmetric
        +-alpha set.
    pressures : array_like, shape (m,)
        Ascending inner pressures, MPa (>= 0).
    opts : FEOptions
        Discretisation.

    Returns
    -------
    FETubeResult
        lambda_z, ri, ro at mid-length (the slab is uniform along z) and a convergence flag.

    Raises
    ------
    ValueError
        Non-symmetric fibre families, or pressures not ascending / negative, naming the value.
    ModuleNotFoundError
        FElupe is not installed (``pip install -e ".[fe]"``).
    """
    tube.validate_params(params)
    if not is_symmetric(params):
        raise ValueError(f"params.alpha = {np.asarray(params.alpha).tolist()} rad: the FE tube needs a "
                         "symmetric +-alpha set of fibre families (no twist)")
    p = np.atleast_1d(np.asarray(pressures, float))
    if p.ndim != 1 or np.any(~np.isfinite(p)) or np.any(p < 0) or np.any(np.diff(p) < 0):
        raise ValueError(f"pressures = {p.tolist()} MPa must be finite, >= 0 and ascending")
    for name in ("n_wall", "n_layer", "substeps", "max_outer"):
        if int(getattr(opts, name)) < 1:
            raise ValueError(f"opts.{name} = {getattr(opts, name)} must be >= 1")
    if not (opts.layer > 0 and opts.bulk_ratio > 0):
        raise ValueError(f"opts.layer = {opts.layer} mm and opts.bulk_ratio = {opts.bulk_ratio} must be > 0")
    model = _Model(params, opts)
    m = p.size
    out = {k: np.full(m, np.nan) for k in ("lambda_z", "ri", "ro")}
    conv, iters = np.zeros(m, bool), np.zeros(m, int)
    hist = [(0.0, np.array([1.0, params.Ri]))]  # accepted (P, (lambda_z, ri)), for extrapolated guesses
    P_now, y, jac, it = 0.0, np.array([1.0, params.Ri]), None, 0
    ro = params.Ri + params.wall + opts.layer
    for j, target in enumerate(p):
        ok, dp = True, (target - P_now) / opts.substeps
        dp0 = dp
        while P_now < target and ok:
            P = min(target, P_now + dp)
            (pa, ya), (pb, yb) = hist[-2] if len(hist) > 1 else hist[-1], hist[-1]
            guess = yb + (yb - ya) / (pb - pa) * (P - pb) if pb > pa else yb
            snap = model.snapshot()
            r = _increment(model, P, guess, jac, opts)
            if r is None:
                model.restore(snap)
                jac = None
                dp /= 2.0
                ok = dp > dp0 / 16.0  # at most four halvings
                continue
            y, ro, it, jac = r
            P_now = P
            hist.append((P, y))
        if not ok:
            break
        out["lambda_z"][j], out["ri"][j], out["ro"][j] = y[0], y[1], ro
        conv[j], iters[j] = True, it
    return FETubeResult(p, out["lambda_z"], out["ri"], out["ro"], conv, iters)
