"""Finite-element model of the textile bending actuator that bends and twists, with FElupe (optional extra).

An independent check of the analytical textile actuator (docs/physics.md sections 4 and 4.7, thesis
B.4): the source's own FE case, "a cylinder of two HGO materials" with each knit's wale along the axis
or at an angle to it. FElupe solves the 3-D displacement field of the wall; nothing of softjax's
kinematic family, quadrature or residuals is reused (only the parameters of a
:class:`softjax.textile.TextileParams`).

Model
-----
* **Geometry.** A circular cylinder of inner radius Ri = W/pi, wall thickness T (``params.W``,
  ``params.T``) and length L_FE = ``length_ratio`` Ri; ``params.L`` is not used: the analytical bend
  and twist per unit length do not depend on L (docs/physics.md section 4.5), and the FE needs a tube
  long enough that its middle is free of the end effects. The bottom textile covers the reference angles
  Theta in [-pi/2, pi/2) (x > 0), the top textile the rest; the cross-section is meshed with
  ``n_around`` hexahedra round the circumference (a multiple of 4, so that Theta = +-pi/2 lie on element
  faces), ``n_thick`` through the wall and ``n_along`` along the length (trilinear hexahedra, 2 x 2 x 2
  Gauss points).
* **Materials.** softjax's HGO law (docs/physics.md section 1.1, :func:`softjax.materials.hgo`) written
  here in terms of C for FElupe's JAX automatic-differentiation interface:
  W = C10 (J^(-2/3) I1 - 3) + k1/(2 k2) (exp(k2 (I4 - 1)^2) - 1), I4 = M . C M with the full (not
  isochoric) I4, one stiff direction per textile and no tension switch (the fibres resist compression,
  as softjax's law). Near incompressibility: ``felupe.SolidBodyNearlyIncompressible`` (a (u, p, J)
  three-field formulation, p and J constant per element and condensed, K/2 (J - 1)^2 with
  K = ``bulk_ratio`` 2 C10 of the bottom textile).
* **Stiff directions** (the conventions of :mod:`softjax.textile`, docs/physics.md section 4.7). A
  knit whose stiff direction lies at ``alpha`` from the hoop direction when its wale runs along the axis
  (``top_alpha`` = 0: the top's course; ``bottom_alpha`` = pi/2: the bottom's wale), laid with its wale
  at ``wale`` from the axis (positive towards +Theta), has its stiff direction at beta = alpha - wale
  from the hoop direction: M = cos(beta) E_Theta + sin(beta) E_Z, evaluated at every Gauss point from
  its reference position (E_Theta = (-sin Theta, cos Theta, 0), E_Z = (0, 0, 1)). These per-point data
  (C10, k1, k2, M) are handed to FElupe as constant state variables.
* **Pressure and closed ends.** A follower pressure (``felupe.SolidBodyPressure``) on the inner wall
  and on the inner face of an end cap at Z = L_FE: a stiff neo-Hookean disc (shear modulus
  ``cap_ratio`` 2 C10 of the bottom, thickness ``cap_thickness`` T) glued to the wall's end, meshed by
  an O-grid whose rim shares the wall's nodes. The end Z = 0 is clamped (every displacement 0; the clamp
  carries the pressure on that end). The other end is free to move, bend and turn: the ends carry no
  torque, as in the analytical model (docs/physics.md section 4.7, the twist equation).
* **What the analytical model assumes, and where the FE is read.** The analytical family is a
  twisted torus segment: the same strain everywhere along the length (uniform bend and twist). A free
  closed tube is uniform away from its ends (every section carries the same resultant: P times the
  fluid cross-section, along the section normal, no moment and no torque); the clamp and the cap
  disturb a few radii next to them. The FE is therefore read in the middle of a long tube, the node
  sections with Z in ``measure`` x L_FE (default the middle third: 4 Ri of a 12 Ri tube). There the
  FE is uniform: the window's two halves give the same bend and twist to 1e-4 (relative) up to 200 kPa,
  and a 16 Ri tube or a wider window changes them by 0.1 % (validation/fe_textile_study.py).
* **Bend and twist.** Each node section Z_j (every node of the wall at that Z, all radii) gives its
  centroid and the best-fit rotation R_j of its reference coordinates onto its current ones (Kabsch:
  the polar decomposition of their cross-covariance). On a uniform bent-and-twisted tube the section
  frame turns at a constant rate about a fixed axis (the helix's Darboux vector), so the rotation vector
  of R_j R_mid^T is linear in Z: its least-squares slope omega (rad per mm of reference length) splits
  along the section normal T = R_mid e_Z into the twist per reference length omega . T (right-handed
  about T positive, softjax's tau sign) and the bend per reference length
  |omega - (omega . T) T|, signed positive when the tube bends towards the bottom textile (the centre of
  curvature on the side of R_mid e_X, the bottom's mid-line). They compare with the analytical
  ``psi_per_L`` and ``twist_per_L``. The twist per unit deformed centre-line length (the analytical
  ``tau``) is the twist per reference length over the centre-line stretch of the window.
* **Pressure ramp and solver.** Load steps between the requested pressures (``substeps`` each, a step
  halved on a failure up to ``max_halvings`` times), each solved by Newton-Raphson on FElupe's assembled
  residual and tangent (SuperLU). The first iteration of a step is the tangent (Euler) predictor: the
  tangent of the converged state at its own pressure against the load increment. (FElupe's own first
  iteration, the old state's tangent at the new pressure, can be singular here: the follower pressure
  softens the slender tube's bending modes.) Under pressure control no state exists past the limit
  (ballooning) point: the ramp stops at the first pressure it cannot reach and reports the last one
  reached. A converged step whose compliance (volume over pressure increase) jumps ``snap_ratio``-fold
  is a jump past the limit onto the ballooned branch, and is refused like a failure.
* **Defaults.** 24 x 36 x 1 elements, a 12 Ri tube, K = 5e3 (2 C10): against the Richardson
  extrapolation of the mesh study the bend and twist per length are 0.5-1 % low at 100 kPa and 2 % low
  at 200 kPa (second-order convergence); more elements through the wall, a longer tube, a larger K, a
  softer cap or a wider window each change them by at most 0.2 % (validation/fe_textile_study.py).

All quantities in internal units (mm, MPa, rad).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from softjax import textile
from softjax.fe.backend import felupe

__all__ = ["TextileFEOptions", "TextileFEResult", "TextileFEMesh", "build_mesh", "stiff_angles",
           "solve_textile_ramp"]


class TextileFEOptions(NamedTuple):
    """Discretisation and set-up of the FE textile actuator.

    Attributes
    ----------
    n_around : int
        Elements round the circumference (a multiple of 4, >= 8).
    n_along : int
        Elements along the tube (>= 3).
    n_thick : int
        Elements through the wall (>= 1).
    length_ratio : float
        Tube length over Ri (> 0).
    measure : tuple (float, float)
        Window of the length, as fractions of L_FE, whose node sections give the bend and twist
        (0 <= start < stop <= 1, at least three sections inside).
    cap_ratio : float
        Shear modulus of the end cap over 2 C10 of the bottom textile (> 0).
    cap_thickness : float
        Thickness of the end cap over T (> 0).
    bulk_ratio : float
        Bulk modulus over 2 C10 of the bottom textile (near incompressibility, > 0).
    substeps : int
        Load steps between two requested pressures (>= 1).
    max_halvings : int
        Halvings of a failed load step before the ramp stops (>= 0).
    snap_ratio : float
        A converged load step whose compliance (volume increase over pressure increase) exceeds
        ``snap_ratio`` times the previous step's is taken for a jump past the limit point onto the
        ballooned branch and refused like a failed one (> 1).
    tol : float
        Newton-Raphson tolerance: the sum of the nodal force norms of the free residual over
        (1e-3 N + that of the clamp's reactions), FElupe's measure (its round-off floor here is about
        5e-10).
    maxiter : int
        Newton iterations per load step.
    """

    n_around: int = 24
    n_along: int = 36
    n_thick: int = 1
    length_ratio: float = 12.0
    measure: tuple = (1.0 / 3.0, 2.0 / 3.0)
    cap_ratio: float = 20.0
    cap_thickness: float = 2.0
    bulk_ratio: float = 5e3
    substeps: int = 2
    max_halvings: int = 4
    snap_ratio: float = 2.0
    tol: float = 1e-8
    maxiter: int = 16


class TextileFEResult(NamedTuple):
    """FE states along a pressure ramp, read in the middle window; each array field of shape (m,).

    Attributes
    ----------
    pressure : ndarray
        The requested pressures, MPa.
    bend_per_L : ndarray
        Bend per unit reference length, rad/mm (positive towards the bottom textile); the analytical
        ``psi_per_L``.
    twist_per_L : ndarray
        Twist per unit reference length, rad/mm (right-handed about the centre line positive); the
        analytical ``twist_per_L``.
    tau : ndarray
        Twist per unit deformed centre-line length, rad/mm; the analytical ``tau``.
    stretch : ndarray
        Centre-line stretch of the window (its deformed centre-line length over its reference length).
    ri_over_Ri : ndarray
        Inner perimeter of the mid-length section over 2 pi Ri (the analytical ``ri_over_Ri``, a).
    bend_spread, twist_spread : ndarray
        Uniformity of the window: the bend (twist) per length fitted on its first and second halves,
        their difference, rad/mm (0 on an exactly uniform tube).
    v_ratio : ndarray
        Enclosed volume of the whole FE tube over its reference volume (the ends' regions included).
    converged : ndarray of bool
        The pressure was reached. After the first failure every entry is False and the others NaN.
    iterations : ndarray of int
        Newton iterations of the last load step to that pressure.
    p_last : float
        The largest pressure reached, MPa.
    p_fail : float
        When the ramp stopped: the smallest pressure above ``p_last`` that was tried and not reached
        (no state, or a refused jump), MPa; the limit point lies at or just above ``p_last``, within
        about the last halved step. NaN otherwise.
    stopped : bool
        The ramp stopped before its last pressure (no converged state above ``p_last``: a limit point
        or a load step that failed ``max_halvings`` times).
    n_dof : int
        Displacement degrees of freedom of the mesh.
    """

    pressure: np.ndarray
    bend_per_L: np.ndarray
    twist_per_L: np.ndarray
    tau: np.ndarray
    stretch: np.ndarray
    ri_over_Ri: np.ndarray
    bend_spread: np.ndarray
    twist_spread: np.ndarray
    v_ratio: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    p_last: float
    p_fail: float
    stopped: bool
    n_dof: int


class TextileFEMesh(NamedTuple):
    """The hexahedral mesh of the closed cylinder (:func:`build_mesh`), internal units.

    Attributes
    ----------
    points : ndarray, shape (n, 3)
        Reference node coordinates, mm (the tube axis along z, the bottom's mid-line at +x).
    cells : ndarray of int, shape (c, 8)
        Hexahedra (VTK node order, positive volume).
    layer : ndarray of int, shape (c,)
        0 bottom textile, 1 top textile, 2 end cap.
    sections : ndarray of int, shape (n_along + 1, n_around (n_thick + 1))
        The wall's node ids at each node section Z_j = j L/n_along.
    z : ndarray, shape (n_along + 1,)
        The sections' reference Z, mm.
    inner : ndarray of int, shape (n_along + 1, n_around)
        The inner-surface node ids of each section, in the order of Theta.
    length : float
        L_FE, mm.
    """

    points: np.ndarray
    cells: np.ndarray
    layer: np.ndarray
    sections: np.ndarray
    z: np.ndarray
    inner: np.ndarray
    length: float


def stiff_angles(params) -> tuple[float, float]:
    """(beta_bottom, beta_top): each textile's stiff direction, rad from the hoop direction.

    beta = alpha - wale (docs/physics.md section 4.7): the knit's stiff direction with its wale along
    the axis, turned with the knit by its wale angle (``params.*_alpha``, ``params.*_wale``).
    """
    return (float(params.bottom_alpha) - float(params.bottom_wale),
            float(params.top_alpha) - float(params.top_wale))


# ------------------------------------------------------------------------------------------------
# Mesh
# ------------------------------------------------------------------------------------------------


def _hexes(ids):
    """Hexahedra of a structured block of node ids (na + 1, nb + 1, nc + 1) in a right-handed
    parameter order (a, b, c): VTK order, bottom face (c) counter-clockwise in (a, b)."""
    a, b, c = (np.arange(n - 1) for n in ids.shape)
    A, B, C = np.meshgrid(a, b, c, indexing="ij")
    A, B, C = A.ravel(), B.ravel(), C.ravel()
    corner = lambda da, db, dc: ids[A + da, B + db, C + dc]  # noqa: E731
    return np.stack([corner(0, 0, 0), corner(1, 0, 0), corner(1, 1, 0), corner(0, 1, 0),
                     corner(0, 0, 1), corner(1, 0, 1), corner(1, 1, 1), corner(0, 1, 1)], axis=1)


def _signed_volumes(points, cells):
    """Signed volume of each hexahedron (by its 2 x 2 x 2 Gauss points), mm^3."""
    g = np.array([-1.0, 1.0]) / math.sqrt(3.0)
    xi = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
                   [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], float)
    x = points[cells]  # (c, 8, 3)
    vol = np.zeros(len(cells))
    for r in g:
        for s in g:
            for t in g:
                p = np.array([r, s, t])
                dN = np.stack([xi[:, d] * np.prod(1.0 + np.delete(xi, d, axis=1) * np.delete(p, d), axis=1)
                               for d in range(3)], axis=1) / 8.0  # (8, 3)
                vol += np.linalg.det(np.einsum("cai,ad->cid", x, dN))
    return vol


def build_mesh(params, opts: TextileFEOptions = TextileFEOptions()) -> TextileFEMesh:
    """The closed cylinder of :mod:`softjax.fe.textile_fe`: the wall (bottom, top) and the end cap.

    Parameters
    ----------
    params : softjax.textile.TextileParams
        Internal units (``W``, ``T`` used).
    opts : TextileFEOptions
        ``n_around``, ``n_along``, ``n_thick``, ``length_ratio``, ``cap_thickness``.

    Returns
    -------
    TextileFEMesh
        Nodes shared between the wall and the cap (merged), every hexahedron of positive volume.
    """
    Ri = float(params.W) / math.pi
    T = float(params.T)
    L = opts.length_ratio * Ri
    na, nz, nt = opts.n_around, opts.n_along, opts.n_thick
    theta = -math.pi / 2 + 2 * math.pi * np.arange(na + 1) / na  # the last one closes the circle
    R = Ri + T * np.arange(nt + 1) / nt
    Z = L * np.arange(nz + 1) / nz

    # the wall: parameters (R, Theta, Z), right-handed
    wall = np.stack(np.broadcast_arrays(R[:, None, None] * np.cos(theta)[None, :, None],
                                        R[:, None, None] * np.sin(theta)[None, :, None],
                                        Z[None, None, :]), axis=-1)
    n_wall = wall[:, :-1, :, :].size // 3
    ids_w = np.arange((nt + 1) * na * (nz + 1)).reshape(nt + 1, na, nz + 1)
    ids_w = np.concatenate([ids_w, ids_w[:, :1, :]], axis=1)  # periodic in Theta
    pts = [wall[:, :-1, :, :].reshape(-1, 3)]
    cells = [_hexes(ids_w)]
    th_mid = theta[:-1] + math.pi / na
    layer = [np.broadcast_to(np.where(np.cos(th_mid) > 0, 0, 1)[None, :, None], (nt, na, nz)).ravel()]

    # the end cap: a disc of radius Ro at Z in [L, L + h], O-grid (a diamond core, rings to Ri, the
    # wall's annulus); its points are merged with the wall's below
    h = opts.cap_thickness * T
    nc = max(1, nt)
    zc = L + h * np.arange(nc + 1) / nc
    N = na // 4
    d = 0.55 * Ri
    corners = np.array([[0.0, -d], [d, 0.0], [0.0, d], [-d, 0.0], [0.0, -d]])
    i = np.arange(na + 1)
    s, t = np.minimum(i // N, 3), (i - np.minimum(i // N, 3) * N) / N
    diamond = (1 - t)[:, None] * corners[s] + t[:, None] * corners[s + 1]  # (na + 1, 2), ccw from -pi/2
    circle = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    m = max(1, N // 2)
    sl = np.arange(m + 1) / m
    ring = (1 - sl)[:, None, None] * diamond[None] + sl[:, None, None] * (Ri * circle)[None]  # (m+1, na+1, 2)
    annulus = R[:, None, None] * circle[None]  # (nt + 1, na + 1, 2)
    u = np.arange(N + 1) / N
    core = (corners[0][None, None] + u[:, None, None] * (corners[1] - corners[0])[None, None]
            + u[None, :, None] * (corners[3] - corners[0])[None, None])  # (N+1, N+1, 2)
    offset = n_wall
    for plane in (ring, annulus, core):
        shape2 = plane.shape[:2]
        xyz = np.concatenate([np.broadcast_to(plane[:, :, None, :], (*shape2, nc + 1, 2)),
                              np.broadcast_to(zc[None, None, :, None], (*shape2, nc + 1, 1))], axis=-1)
        ids = offset + np.arange(xyz[..., 0].size).reshape(xyz.shape[:3])
        pts.append(xyz.reshape(-1, 3))
        cells.append(_hexes(ids))
        layer.append(np.full(len(cells[-1]), 2))
        offset += xyz[..., 0].size
    points = np.concatenate(pts)
    cells = np.concatenate(cells)
    layer = np.concatenate(layer)

    # merge coincident nodes (the rim of the cap with the wall's end, the closing seams)
    from scipy.spatial import cKDTree

    tol = 1e-7 * Ri
    pairs = cKDTree(points).query_pairs(tol, output_type="ndarray")
    keep = np.arange(len(points))
    for a, b in pairs[np.argsort(pairs[:, 1])]:  # union towards the smallest id
        ra, rb = keep[a], keep[b]
        while keep[ra] != ra:
            ra = keep[ra]
        while keep[rb] != rb:
            rb = keep[rb]
        keep[max(ra, rb)] = min(ra, rb)
    for k in range(len(keep)):
        r = keep[k]
        while keep[r] != r:
            r = keep[r]
        keep[k] = r
    used, new = np.unique(keep, return_inverse=True)
    points, cells = points[used], new[cells]
    if not np.all(_signed_volumes(points, cells) > 0):  # pragma: no cover - construction guarantees it
        raise RuntimeError("the textile FE mesh has a hexahedron of non-positive volume")
    sections = new[ids_w[:, :-1, :]].transpose(2, 0, 1).reshape(nz + 1, -1)
    inner = new[ids_w[0, :-1, :]].T
    return TextileFEMesh(points, cells, layer, sections, Z, inner, L)


# ------------------------------------------------------------------------------------------------
# Material and section measures
# ------------------------------------------------------------------------------------------------

_UMAT = {}


def _umat(fjax):
    """FElupe JAX material (built and jit-compiled once per process); its per-point parameters
    (C10, k1, k2, M) are constant state variables, shape (6, q, c)."""
    if not _UMAT:

        def hgo_c(C, statevars):
            c10, k1, k2 = statevars[0], statevars[1], statevars[2]
            M = statevars[3:6]
            J = jnp.sqrt(jnp.linalg.det(C))
            i4 = M @ C @ M
            W = c10 * (J ** (-2.0 / 3.0) * jnp.trace(C) - 3.0) + k1 / (2.0 * k2) * jnp.expm1(
                k2 * (i4 - 1.0) ** 2)
            return W, statevars

        _UMAT["hgo"] = fjax.Hyperelastic(hgo_c, nstatevars=6)
    return _UMAT["hgo"]


def _kabsch(X, x):
    """Rotation R (3, 3) that best maps the centred reference points X (n, 3) onto the current x."""
    H = (X - X.mean(0)).T @ (x - x.mean(0))
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    return Vt.T @ D @ U.T


def _rotvec(Rm):
    """Rotation vector (axis times angle, rad) of a rotation matrix (angle < pi)."""
    c = np.clip((np.trace(Rm) - 1.0) / 2.0, -1.0, 1.0)
    w = np.array([Rm[2, 1] - Rm[1, 2], Rm[0, 2] - Rm[2, 0], Rm[1, 0] - Rm[0, 1]])
    ang = math.acos(c)
    s = math.sin(ang)
    return w / 2.0 if s < 1e-12 else w * ang / (2.0 * s)


def _rates(mesh: TextileFEMesh, x, idx):
    """(bend, twist) per reference length (rad/mm) and the centre-line length of the sections idx."""
    X = mesh.points
    rots = [_kabsch(X[mesh.sections[j]], x[mesh.sections[j]]) for j in idx]
    mid = len(idx) // 2
    Rm = rots[mid]
    phi = np.array([_rotvec(Rj @ Rm.T) for Rj in rots])
    z = mesh.z[idx]
    A = np.stack([z - z[mid], np.ones_like(z)], axis=1)
    omega = np.linalg.lstsq(A, phi, rcond=None)[0][0]  # (3,) rad per mm of reference length
    T = Rm[:, 2]
    twist = float(omega @ T)
    bend = float((omega - twist * T) @ np.cross(T, Rm[:, 0]))
    cent = np.array([x[mesh.sections[j]].mean(0) for j in idx])
    return bend, twist, float(np.sum(np.linalg.norm(np.diff(cent, axis=0), axis=1)))


def _measure(mesh: TextileFEMesh, u, opts: TextileFEOptions):
    """(bend_per_L, twist_per_L, tau, stretch, ri_over_Ri, bend_spread, twist_spread) of the
    displacement u (n, 3)."""
    x = mesh.points + u
    lo, hi = opts.measure
    idx = np.flatnonzero((mesh.z >= lo * mesh.length - 1e-9) & (mesh.z <= hi * mesh.length + 1e-9))
    bend, twist, arc = _rates(mesh, x, idx)
    half = len(idx) // 2
    b1, t1, _ = _rates(mesh, x, idx[:half + 1])
    b2, t2, _ = _rates(mesh, x, idx[half:])
    stretch = arc / (mesh.z[idx[-1]] - mesh.z[idx[0]])
    j_mid = int(np.argmin(np.abs(mesh.z - 0.5 * mesh.length)))
    ring = x[mesh.inner[j_mid]]
    perim = float(np.sum(np.linalg.norm(ring - np.roll(ring, 1, axis=0), axis=1)))
    Ri = float(np.linalg.norm(mesh.points[mesh.inner[0, 0], :2]))
    # the polygon of n_around nodes: its reference perimeter is 2 n Ri sin(pi/n), not 2 pi Ri
    n = mesh.inner.shape[1]
    a = perim / (2 * n * Ri * math.sin(math.pi / n))
    return bend, twist, twist / stretch, stretch, a, b2 - b1, t2 - t1


# ------------------------------------------------------------------------------------------------
# Solve
# ------------------------------------------------------------------------------------------------


def _check(params, pressures, opts: TextileFEOptions):
    textile.validate_params(params)
    p = np.atleast_1d(np.asarray(pressures, float))
    if p.ndim != 1 or np.any(~np.isfinite(p)) or np.any(p < 0) or np.any(np.diff(p) <= 0):
        raise ValueError(f"pressures = {p.tolist()} MPa must be finite, >= 0 and strictly ascending")
    is_int = lambda v: isinstance(v, (int, np.integer)) and not isinstance(v, bool)  # noqa: E731
    if not (is_int(opts.n_around) and opts.n_around >= 8 and opts.n_around % 4 == 0):
        raise ValueError(f"opts.n_around = {opts.n_around!r} must be a multiple of 4, >= 8")
    for name, least in (("n_along", 3), ("n_thick", 1), ("substeps", 1), ("max_halvings", 0),
                        ("maxiter", 1)):
        v = getattr(opts, name)
        if not (is_int(v) and v >= least):
            raise ValueError(f"opts.{name} = {v!r} must be an integer >= {least}")
    for name in ("length_ratio", "cap_ratio", "cap_thickness", "bulk_ratio", "tol"):
        if not getattr(opts, name) > 0:
            raise ValueError(f"opts.{name} = {getattr(opts, name)!r} must be > 0")
    if not opts.snap_ratio > 1:
        raise ValueError(f"opts.snap_ratio = {opts.snap_ratio!r} must be > 1")
    lo, hi = opts.measure
    if not 0.0 <= lo < hi <= 1.0:
        raise ValueError(f"opts.measure = {opts.measure!r} must be (start, stop) with 0 <= start < stop <= 1")
    z = np.arange(opts.n_along + 1) / opts.n_along
    if np.count_nonzero((z >= lo - 1e-9) & (z <= hi + 1e-9)) < 3:
        raise ValueError(f"opts.measure = {opts.measure!r} holds fewer than 3 node sections of "
                         f"n_along = {opts.n_along}")
    return p


def _linear_solve(A, b):
    """Sparse LU (SuperLU, COLAMD ordering) of one Newton step; refuses a non-finite system (a diverged
    iteration) instead of handing NaN to BLAS."""
    from scipy.sparse.linalg import splu  # on use: scipy only for the FE solve

    b = np.asarray(b, float).ravel()
    if not (np.all(np.isfinite(A.data)) and np.all(np.isfinite(b))):
        raise FloatingPointError("non-finite Newton system")
    return splu(A.tocsc(), permc_spec="COLAMD").solve(b)


class _Model:
    """The FElupe objects of one actuator and mesh."""

    def __init__(self, params, opts: TextileFEOptions):
        fem, fjax = felupe()
        self.fem, self.opts = fem, opts
        self.mesh = build_mesh(params, opts)
        mesh = fem.Mesh(self.mesh.points, self.mesh.cells, "hexahedron")
        region = fem.RegionHexahedron(mesh)
        self.x = fem.FieldContainer([fem.Field(region, dim=3)])
        # per-Gauss-point material data: (C10, k1, k2, M) of the bottom, the top, the cap
        c_b = float(params.bottom.C)
        beta_b, beta_t = stiff_angles(params)
        Xq = np.einsum("aq,cad->dqc", region.h[..., 0], self.mesh.points[self.mesh.cells])  # (3, q, c)
        th = np.arctan2(Xq[1], Xq[0])
        lay = np.broadcast_to(self.mesh.layer[None, :], th.shape)
        beta = np.where(lay == 0, beta_b, beta_t)
        M = np.stack([-np.sin(th) * np.cos(beta), np.cos(th) * np.cos(beta), np.sin(beta)])
        sv = np.zeros((6, *th.shape))
        cap = (self.opts.cap_ratio * c_b, 0.0, 1.0)  # the cap: neo-Hookean (k1 = 0)
        for k, (v_bot, v_top, v_cap) in enumerate(zip(params.bottom, params.top, cap)):
            sv[k] = np.where(lay == 0, float(v_bot), np.where(lay == 1, float(v_top), v_cap))
        sv[3:6] = M
        self.solid = fem.SolidBodyNearlyIncompressible(_umat(fjax), self.x, bulk=opts.bulk_ratio * 2 * c_b,
                                                       statevars=sv)
        pts = self.mesh.points
        r = np.hypot(pts[:, 0], pts[:, 1])
        Ri, L = r[self.mesh.inner[0, 0]], self.mesh.length
        scale = Ri * 1e-6
        mask = ((np.abs(r - Ri) < scale) & (pts[:, 2] < L + scale)) | (
            (np.abs(pts[:, 2] - L) < scale) & (r < Ri + scale))
        face = fem.RegionHexahedronBoundary(mesh, only_surface=True, mask=mask)
        self.pressure = fem.SolidBodyPressure(fem.FieldContainer([fem.Field(face, dim=3)]))
        self.items = [self.solid, self.pressure]
        self.faces = face.mesh_faces().cells  # (f, 4): the pressurised quads
        self.V0 = self.volume(np.zeros_like(self.mesh.points))
        self.bounds = {"clamped": fem.Boundary(self.x[0], fz=0.0)}
        self.dof0, self.dof1 = fem.dof.partition(self.x, self.bounds)
        self.n_dof = int(self.x[0].values.size)

    def _assemble(self, matrix=True):
        """Residual (n,) and, with ``matrix``, the tangent (sparse (n, n)) at the current state and
        pressure (the solid's condensed (p, J) fields are updated from the displacement on the way)."""
        n = self.n_dof
        r = np.zeros(n)
        K = None
        for item in self.items:
            item.field.link(self.x)
            v = item.assemble.vector(field=item.field)
            if item.assemble.multiplier is not None:
                v = v * item.assemble.multiplier
            v = v.toarray().ravel()
            r[:v.size] += v
        if matrix:
            from scipy.sparse import csr_matrix  # on use: scipy only for the FE solve

            K = csr_matrix((n, n))
            for item in self.items:
                k = item.assemble.matrix()
                if item.assemble.multiplier is not None:
                    k = k * item.assemble.multiplier
                k = k.tocsr()
                k.resize(n, n)
                K = K + k
        return r, K

    def _norms(self, r):
        """(free residual, reactions): sums of the nodal force norms, N (FElupe's convergence measure)."""
        f = r.reshape(-1, 3)
        free = np.zeros(self.n_dof, bool)
        free[self.dof1] = True
        free = free.reshape(-1, 3)
        return (float(np.sum(np.linalg.norm(np.where(free, f, 0.0), axis=1))),
                float(np.sum(np.linalg.norm(np.where(free, 0.0, f), axis=1))))

    def solve(self, P, P_old):
        """Newton-Raphson at pressure P from the converged state at P_old; the iteration count, or None
        when it failed (the state is then undefined: restore it).

        The first step is the tangent (Euler) predictor: the tangent of the converged state at its own
        pressure P_old against the pressure's load increment. (A Newton step with the tangent of the old
        state at the new pressure, FElupe's first iteration, can be singular: the follower pressure
        softens the slender tube's bending modes and at P > P_old that matrix need not be a tangent of
        any equilibrium.) Then full Newton iterations; a step whose residual is not finite is halved
        (up to four times)."""
        u = self.x[0].values
        dof1 = self.dof1
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise"):
                self.pressure.update(P_old)
                _, K = self._assemble()
                self.pressure.update(P)
                r, _ = self._assemble(matrix=False)
                for it in range(1, self.opts.maxiter + 1):
                    du = _linear_solve(K[dof1][:, dof1], -r[dof1])
                    step, u_old = 1.0, u.ravel().copy()
                    for _ in range(5):
                        trial = u_old.copy()
                        trial[dof1] += step * du
                        u[...] = trial.reshape(u.shape)
                        try:
                            r, K = self._assemble()
                            if np.all(np.isfinite(r)):
                                break
                        except FloatingPointError:
                            pass
                        step /= 2.0
                    else:
                        return None
                    free, react = self._norms(r)
                    if free < self.opts.tol * (1e-3 + react) and it > 1:
                        return it
        except (np.linalg.LinAlgError, ValueError, FloatingPointError, RuntimeError, OverflowError):
            return None
        return None

    def volume(self, u):
        """Enclosed volume, mm^3, of the displacement u (n, 3): the pressurised quads and the clamped
        end's plane Z = 0 (which adds nothing) bound it; 1/3 of the flux of x through the quads."""
        x = self.mesh.points + u
        q = x[self.faces]
        area = 0.5 * np.cross(q[:, 2] - q[:, 0], q[:, 3] - q[:, 1])
        return abs(float(np.sum(q.mean(axis=1) * area))) / 3.0

    def snapshot(self):
        return self.solid.checkpoint()

    def restore(self, snap):
        self.solid.restore(snap)


def solve_textile_ramp(params, pressures, opts: TextileFEOptions = TextileFEOptions()) -> TextileFEResult:
    """FE bend and twist per length of the textile actuator along ascending pressures (eager).

    Parameters
    ----------
    params : softjax.textile.TextileParams
        Internal units (from ``softjax.textile.make_params``; ``params.L`` is not used, see the module
        docstring).
    pressures : array_like, shape (m,)
        Strictly ascending inner pressures, MPa (>= 0).
    opts : TextileFEOptions
        Discretisation and set-up.

    Returns
    -------
    TextileFEResult
        Bend, twist per length (rad/mm) and expansion in the middle window at each pressure reached;
        the ramp stops at the first pressure it cannot reach (``stopped``, ``p_last``).

    Raises
    ------
    ValueError
        Bad parameters, pressures or options, naming the value.
    ModuleNotFoundError
        FElupe is not installed (``pip install -e ".[fe]"``).
    """
    p = _check(params, pressures, opts)
    model = _Model(params, opts)
    m = p.size
    keys = ("bend_per_L", "twist_per_L", "tau", "stretch", "ri_over_Ri", "bend_spread", "twist_spread")
    out = {k: np.full(m, np.nan) for k in keys}
    conv, iters = np.zeros(m, bool), np.zeros(m, int)
    P_now, V_now, ok, it, comp, p_fail = 0.0, model.V0, True, 0, None, math.nan
    v_ratio = np.full(m, np.nan)
    for j, target in enumerate(p):
        dp = (target - P_now) / opts.substeps
        dp_min = dp / 2 ** opts.max_halvings
        while ok and P_now < target * (1 - 1e-12):
            P = min(target, P_now + dp)
            snap = model.snapshot()
            it_new = model.solve(P, P_now)
            V = model.volume(model.x[0].values) if it_new is not None else math.nan
            c = (V - V_now) / (P - P_now)
            if it_new is None or (comp is not None and not c <= opts.snap_ratio * comp):
                # no solution, or a jump past the limit point onto the far (ballooned) branch
                model.restore(snap)
                p_fail = P if math.isnan(p_fail) else min(p_fail, P)
                dp /= 2.0
                ok = dp >= dp_min * (1 - 1e-9)
                continue
            it, P_now, V_now, comp, p_fail = it_new, P, V, c, math.nan
        if not ok:
            break
        if target > 0:
            for k, v in zip(keys, _measure(model.mesh, model.x[0].values, opts)):
                out[k][j] = v
        else:
            for k in keys:
                out[k][j] = 1.0 if k in ("stretch", "ri_over_Ri") else 0.0
        v_ratio[j] = V_now / model.V0
        conv[j], iters[j] = True, it
    return TextileFEResult(p, *(out[k] for k in keys), v_ratio, conv, iters, float(P_now), float(p_fail),
                           not bool(conv.all()), model.n_dof)
