"""The pipe crawler of the source's chapter 3: fibre-reinforced segments pressurised one at a time.

Roles (each segment designed on its own, at its own operating pressure P, by the same exact-gradient
machinery: residuals through :func:`softjax.tube.solve` / :func:`softjax.tube.touch_state` with implicit
derivatives, trust-region LM of :mod:`softjax.actuator.optimise`, variables mapped by
:mod:`softjax.core.transforms`; the tube is used only through the public names of :mod:`softjax.tube`):

* ``anchor``: must press on the pipe wall (inner radius R = D/2) with at least the contact pressure
  p_c while changing its length as little as possible. The *touch state*
  (:func:`softjax.tube.touch_state`) is the free-tube equilibrium whose outer radius is exactly R:
  unknowns (lambda_z, ri, tau, P_touch), equations R1 = R2 = R3 = 0 (docs/physics.md section 2) and
  ro(lambda_z, ri) = R. Above P_touch the wall holds ro = R; with the contact sticking (lambda_z, tau
  held), the deformation stays the touch state's, so radial equilibrium gives the contact pressure
  p_wall = P - P_touch exactly. Requirement P_touch <= P - p_c, objective (lambda_z - 1)^2 at the
  touch state. Residuals ``max(0, P_touch - (P - p_c)) / 1e-5 kPa`` (a one-sided penalty: active at
  the optimum, where reaching the wall costs length) and ``(lambda_z - 1) / 1 %``;
* ``extender``: the largest stroke ``(lambda_z - 1) l0`` at P while staying clear of the wall
  (ro <= R - clearance): residuals ``10 mm / stroke`` and ``max(0, ro - (R - clearance)) / 0.01 mm``;
* ``rotator`` (front segment, one fibre family): extends and twists, turning the two prongs by
  ``twist_deg``: residual ``(tau lambda_z l0 - twist) / 0.1 deg``.

Every segment's P must lie below its limit pressure (:func:`softjax.tube.limit_pressure`); a state
that is not ``ok`` (not converged, unstable or not admissible, :mod:`softjax.core.contract`) is
replaced by a large penalty. :func:`check` turns the results into requirement failures (segment, what
was needed, what was achieved) that the CLI reports. :func:`design` returns one :class:`SegmentResult`
per segment (user units, its optimiser's :class:`SolverRecord`); recipe.json is built from them by
:mod:`softjax.reports.crawler`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax import tube
from softjax.actuator.optimise import levenberg_marquardt, residual_jacobian
from softjax.core import units
from softjax.core.cache import memo
from softjax.core.optim import describe
from softjax.core.problem import LeastSquaresObjective
from softjax.core.transforms import Var, random_starts, to_bounded, to_unconstrained
from softjax.crawler.file import Crawler, CrawlerSegment

PENALTY = 1.0e3
P_SCALE_KPA = 1e-5  # anchor contact penalty scale (kPa): the requirement holds to ~1e-7 kPa


class SegmentProblem(LeastSquaresObjective):
    """Residuals of one crawler segment in unconstrained variables (duck-types Problem for the LM)."""

    def __init__(self, crawler: Crawler, seg: CrawlerSegment):
        self.tube, self.c, self.s = tube, crawler, seg
        fam = (seg.alpha_deg,) if seg.role == "rotator" else (seg.alpha_deg, -seg.alpha_deg)
        self.base = tube.make_params(
            alpha_deg=fam,
            Ri=crawler.Ri_mm,
            wall=crawler.wall_mm,
            elastomer=crawler.elastomer,
            fibre=crawler.fibre,
        )
        lo, hi = seg.alpha_bounds_deg
        a_lo, a_hi = float(units.deg_to_rad(lo)), float(units.deg_to_rad(hi))
        v = [Var(f"alpha[{seg.name}]", "alpha", a_lo, a_hi, "logsine")]
        if seg.wall_bounds_mm is not None:
            v.append(Var(f"wall[{seg.name}]", "length", *map(float, seg.wall_bounds_mm), "logsine"))
        self.variables = tuple(v)

    def params(self, x):
        a = x[0]
        alpha = jnp.reshape(a, (1,)) if self.s.role == "rotator" else jnp.stack([a, -a])
        p = self.base._replace(alpha=alpha)
        return p._replace(wall=x[1]) if len(x) > 1 else p

    def state(self, x):
        """Free equilibrium at the operating pressure (:class:`softjax.tube.State`)."""
        return tube.solve(self.params(x), units.kpa_to_mpa(self.s.pressure_kpa))

    def touch(self, x, st=None):
        """(touch state, v (4,) physical (lambda_z, ri mm, tau rad/mm, P MPa), ok) of an anchor.

        :func:`softjax.tube.touch_state` at the pipe radius, started from the free state at the
        operating pressure; ok = the touch state is ok (converged, stable, admissible) with P > 0
        and lambda_z > 0.2 (a touching design, not a collapsed root)."""
        p = self.params(x)
        st = self.state(x) if st is None else st
        P = units.kpa_to_mpa(self.s.pressure_kpa)
        t = tube.touch_state(p, 0.5 * self.c.pipe_diameter_mm, y0=st, p0=P)
        ok = t.ok & (t.pressure > 0) & (t.lambda_z > 0.2)
        return t, jnp.stack([t.lambda_z, t.ri, t.tau, t.pressure]), ok

    def residuals_of_x(self, x):
        """Residuals at the bounded design x (alpha rad[, wall mm])."""
        st = self.state(x)
        R = 0.5 * self.c.pipe_diameter_mm
        s = self.s
        relu = jax.nn.relu
        ok = st.ok
        if s.role == "anchor":
            _, v, ok_t = self.touch(x, st)
            allow = s.pressure_kpa - s.contact_pressure_kpa
            r_t = jnp.stack([relu(units.mpa_to_kpa(v[3]) - allow) / P_SCALE_KPA, (v[0] - 1.0) / 1e-2])
            # cannot reach the wall on this branch: larger than any touching design, pushes ro out
            r_far = jnp.stack([1e9 * (1.0 + relu(R - st.ro) / R), 0.0 * st.ro])
            r = jnp.where(ok_t, r_t, r_far)
            return jnp.where(ok, r, 1e10 * (1.0 + 0.0 * r))
        if s.role == "extender":
            stroke = (st.lambda_z - 1.0) * s.length_mm
            wall = relu(st.ro - (R - self.c.clearance_mm)) / 0.01
            r = jnp.stack([10.0 / jnp.maximum(stroke, 1e-3), wall])
        else:
            r = jnp.atleast_1d((units.rad_to_deg(st.tau * st.lambda_z * s.length_mm) - s.twist_deg) / 0.1)
        return jnp.where(ok, r, PENALTY * (1.0 + 0.0 * r))

    def value_of_x(self, x):
        """Objective sum r^2 at the bounded design x (differentiable w.r.t. x, also on a bound)."""
        r = self.residuals_of_x(x)
        return jnp.sum(r * r)

    def x0(self):
        x = [float(units.deg_to_rad(self.s.alpha_deg))]
        if self.s.wall_bounds_mm is not None:
            x.append(self.c.wall_mm)
        return np.array(x)


def stroke_of_x(sp: SegmentProblem, x):
    """Extender stroke (lambda_z - 1) l0, mm, at the bounded design x (for KKT checks)."""
    return (sp.state(x).lambda_z - 1.0) * sp.s.length_mm


@dataclass(frozen=True)
class SolverRecord:
    """What the optimiser did for one segment (Levenberg-Marquardt, :mod:`softjax.actuator.optimise`).

    The seconds it took are the caller's to measure (``softjax design`` times every segment and passes
    the times to :func:`softjax.reports.crawler.build`); they are not part of this record.

    Attributes
    ----------
    method : str
        ``"lm"``.
    starts : int
        Starts run.
    best_start : int
        Index of the best start.
    values_per_start : tuple of float
        Objective sum r^2 (-) at the end of every start.
    iterations : int
        Iterations of all starts together.
    max_iter : int
        The iteration limit per start.
    evaluations : int
        Residual (and Jacobian) evaluations.
    grad_norm_u : float
        Gradient norm of the objective in the unconstrained variables u at the best start.
    projected_gradient : tuple of float
        Gradient of the objective in the bounded design x (alpha rad[, wall mm]) with the components
        at a bound that point out of the box zeroed (:func:`_projected`).
    status, criterion, stopped_by : str
        The outcome at the best start (:data:`softjax.core.optim.STATUSES`, :func:`_outcome`).
    iterations_best_start : int
        Iterations of the best start.
    relative_change : float or None
        Its last relative change of the objective (None: not finite).
    message : str
        One sentence: the outcome, its criterion, iterations and objective.
    """

    method: str
    starts: int
    best_start: int
    values_per_start: tuple[float, ...]
    iterations: int
    max_iter: int
    evaluations: int
    grad_norm_u: float
    projected_gradient: tuple[float, ...]
    status: str
    criterion: str
    stopped_by: str
    iterations_best_start: int
    relative_change: float | None
    message: str


class Outcome(NamedTuple):
    """The optimiser's outcome at the best start (:func:`_outcome`; fields as in :class:`SolverRecord`)."""

    status: str
    criterion: str
    stopped_by: str
    iterations_best_start: int
    relative_change: float | None
    message: str


@dataclass(frozen=True)
class SegmentResult:
    """One designed crawler segment (:func:`design_segment`), user units (mm, kPa, deg).

    The free state is the tube's equilibrium at the operating pressure without the pipe. Fields of
    another role than the segment's are None.

    Attributes
    ----------
    name, role : str
        As in the file (:class:`CrawlerSegment`).
    pressure_kpa : float
        Operating pressure, kPa.
    length_mm : float
        Rest length l0, mm.
    alpha_deg : float
        Designed fibre angle, deg.
    alpha_bounds_deg : tuple of float
        Its bounds (lo, hi), deg.
    fibre_angles_deg : tuple of float
        The fibre families, deg: (alpha,) for a rotator, (alpha, -alpha) otherwise.
    wall_mm : float
        Designed wall thickness (the file's when it is not a variable), mm.
    wall_bounds_mm : tuple of float or None
        Its bounds (lo, hi), mm; None: the wall is fixed.
    outer_radius_rest_mm : float
        Outer radius at rest, fibre layer included, mm.
    lambda_z : float
        Axial stretch of the free state (-).
    ro_mm, ri_mm : float
        Outer and inner radius of the free state, mm.
    extension_mm : float
        (lambda_z - 1) l0, mm.
    twist_deg : float
        End rotation of the free state tau lambda_z l0, deg.
    ok : bool
        The free state is converged, stable and admissible (:mod:`softjax.core.contract`).
    limit_pressure_kpa : float or None
        Limit pressure, kPa; None: no limit found up to ``limit_searched_to_kpa``.
    limit_searched_to_kpa : float
        The pressure the limit search reached, kPa (the limit itself when one was found).
    below_limit : bool
        ``ok`` and the operating pressure below ``limit_searched_to_kpa``.
    objective : float
        Objective sum r^2 (-) at the best start.
    solver : SolverRecord
        What the optimiser did (None only on the provisional record :func:`design_segment` checks
        before the outcome is known).
    failures : tuple of str
        Requirement failures (:func:`check`); empty: every requirement met.
    requirements_met : bool
        ``not failures``.
    status : str
        The optimiser's outcome (``solver.status``).
    converged : bool
        ``status == "converged"``.
    touches_wall : bool or None
        Anchor: a touching state of the loaded branch exists (:meth:`SegmentProblem.touch`).
    touch_pressure_kpa : float or None
        Anchor: the pressure at which the free tube reaches the pipe wall, kPa (None: no touch).
    contact_pressure_kpa : float or None
        Anchor: the wall's contact pressure at the operating pressure, P - P_touch, kPa.
    required_contact_pressure_kpa : float or None
        Anchor: the file's ``contact_pressure_kpa``, kPa.
    lambda_z_at_touch : float or None
        Anchor: axial stretch at the touch state (held from then on) (-).
    ri_at_touch_mm : float or None
        Anchor: inner radius at the touch state, mm.
    extension_at_touch_mm : float or None
        Anchor: (lambda_z_at_touch - 1) l0, mm.
    wall_gap_mm : float or None
        Anchor and extender: pipe radius - ro_mm, mm (negative: the free tube would pass the wall).
    stroke_mm : float or None
        Extender: (lambda_z - 1) l0, mm.
    target_twist_deg : float or None
        Rotator: the file's ``twist_deg``, deg.
    prong_rotation_deg : float or None
        Rotator: the prongs' rotation, ``twist_deg``, deg.
    """

    name: str
    role: str
    pressure_kpa: float
    length_mm: float
    alpha_deg: float
    alpha_bounds_deg: tuple[float, float]
    fibre_angles_deg: tuple[float, ...]
    wall_mm: float
    wall_bounds_mm: tuple[float, float] | None
    outer_radius_rest_mm: float
    lambda_z: float
    ro_mm: float
    ri_mm: float
    extension_mm: float
    twist_deg: float
    ok: bool
    limit_pressure_kpa: float | None
    limit_searched_to_kpa: float
    below_limit: bool
    objective: float
    solver: SolverRecord | None
    failures: tuple[str, ...] = ()
    requirements_met: bool = True
    status: str = ""
    converged: bool = False
    touches_wall: bool | None = None
    touch_pressure_kpa: float | None = None
    contact_pressure_kpa: float | None = None
    required_contact_pressure_kpa: float | None = None
    lambda_z_at_touch: float | None = None
    ri_at_touch_mm: float | None = None
    extension_at_touch_mm: float | None = None
    wall_gap_mm: float | None = None
    stroke_mm: float | None = None
    target_twist_deg: float | None = None
    prong_rotation_deg: float | None = None


def design_segment(crawler: Crawler, seg: CrawlerSegment, max_iter=None, starts=None,
                   verbose=None) -> SegmentResult:
    """Design one segment for its role (see the module docstring).

    Parameters
    ----------
    crawler : Crawler
        The parsed file (pipe, materials, optimiser settings).
    seg : CrawlerSegment
        One of ``crawler.segments``.
    max_iter, starts : int, optional
        Override the file's iteration limit and number of starts.
    verbose : callable, optional
        Progress printer: a header line naming the segment, then the optimiser's lines.

    Returns
    -------
    SegmentResult
        User units; its ``failures`` are :func:`check`'s.
    """
    if verbose is not None:
        verbose(f"segment {seg.name} ({seg.role}) at {seg.pressure_kpa:g} kPa:")
    sp = SegmentProblem(crawler, seg)
    n = crawler.starts if starts is None else starts
    u0 = to_unconstrained(sp.variables, sp.x0(), margin=0.02)
    U0 = np.vstack([u0, random_starts(sp.variables, n - 1, seed=crawler.seed)]) if n > 1 else u0[None]
    mi = crawler.max_iter if max_iter is None else max_iter
    key = (
        dataclasses.replace(crawler, path="", name="", description="", segments=()),
        dataclasses.replace(seg, name=""),
    )
    # identical segments (the two anchors) share one compiled Jacobian (softjax.core.cache.memo)
    fun, state_j, touch_j, grad_j = memo(("pipe_crawler", key), lambda: (
        residual_jacobian(sp),
        jax.jit(sp.state),
        jax.jit(sp.touch),
        jax.jit(jax.grad(sp.value_of_x)),
    ))
    res = levenberg_marquardt(sp, U0, max_iter=mi, verbose=verbose, fun=fun)
    xb = to_bounded(sp.variables, jnp.asarray(res.u[res.best]))
    x = np.asarray(xb)
    st = state_j(xb)
    lp = tube.limit_pressure(sp.params(xb))  # the contract's jitted program (one per shape)
    limit = float(units.mpa_to_kpa(lp.load)) if bool(lp.found) else None
    P = seg.pressure_kpa
    lam, tau = float(st.lambda_z), float(st.tau)
    a = float(units.rad_to_deg(x[0]))
    R = 0.5 * crawler.pipe_diameter_mm
    role: dict = {}
    if seg.role == "anchor":
        _, v, ok_t = touch_j(xb)
        Pt = float(units.mpa_to_kpa(v[3]))
        t = bool(ok_t)
        role = dict(
            touches_wall=t,
            touch_pressure_kpa=Pt if t else None,
            contact_pressure_kpa=P - Pt if t else None,
            required_contact_pressure_kpa=seg.contact_pressure_kpa,
            lambda_z_at_touch=float(v[0]) if t else None,
            ri_at_touch_mm=float(v[1]) if t else None,
            extension_at_touch_mm=(float(v[0]) - 1.0) * seg.length_mm if t else None,
            wall_gap_mm=R - float(st.ro),
        )
    elif seg.role == "extender":
        role = dict(stroke_mm=(lam - 1.0) * seg.length_mm, wall_gap_mm=R - float(st.ro))
    twist = float(units.rad_to_deg(tau * lam * seg.length_mm))
    if seg.role == "rotator":
        role = dict(target_twist_deg=seg.twist_deg, prong_rotation_deg=twist)
    r = SegmentResult(
        name=seg.name,
        role=seg.role,
        pressure_kpa=P,
        length_mm=seg.length_mm,
        alpha_deg=a,
        alpha_bounds_deg=tuple(seg.alpha_bounds_deg),
        fibre_angles_deg=(a,) if seg.role == "rotator" else (a, -a),
        wall_mm=float(x[1]) if len(x) > 1 else crawler.wall_mm,
        wall_bounds_mm=tuple(seg.wall_bounds_mm) if seg.wall_bounds_mm else None,
        outer_radius_rest_mm=float(tube.reference_radii(sp.params(xb))[2]),
        lambda_z=lam,
        ro_mm=float(st.ro),
        ri_mm=float(st.ri),
        extension_mm=(lam - 1.0) * seg.length_mm,
        twist_deg=twist,
        ok=bool(st.ok),
        limit_pressure_kpa=limit,
        limit_searched_to_kpa=float(units.mpa_to_kpa(lp.load)),
        below_limit=bool(st.ok) and P < float(units.mpa_to_kpa(lp.load)),
        objective=float(res.value[res.best]),
        solver=None,
        **role,
    )
    pg = tuple(_projected(sp.variables, x, np.asarray(grad_j(xb))).tolist())
    failures = tuple(check(crawler, seg, r))
    oc = _outcome(res, np.linalg.norm(pg), r)
    solver = SolverRecord(
        method="lm",
        starts=int(len(res.value)),
        best_start=int(res.best),
        values_per_start=tuple(float(v) for v in res.value),
        iterations=int(res.iterations),
        max_iter=int(mi),
        evaluations=int(res.evaluations),
        grad_norm_u=float(res.grad_norm[res.best]),
        projected_gradient=pg,
        **oc._asdict(),
    )
    return dataclasses.replace(r, solver=solver, failures=failures, requirements_met=not failures,
                               status=oc.status, converged=oc.status == "converged")


def _outcome(res, pg: float, r: SegmentResult) -> Outcome:
    """The optimiser's outcome at the best start (:data:`softjax.core.optim.STATUSES`): the LM's own
    status, except that a start the LM stopped by its iteration limit or its stall window at a KKT point
    of the box (projected gradient in x <= 1e-6 (1 + f): the transforms flatten at a bound, so an
    optimum on a bound is approached slowly in u) is ``"converged"`` (criterion
    ``"projected_gradient"``), and a design whose state at the operating pressure is not ok (or an
    anchor that reaches no wall: penalty residuals) is ``"infeasible"``.

    Parameters
    ----------
    res : OptResult
        The LM's result.
    pg : float
        Norm of the projected gradient in x at the best start.
    r : SegmentResult
        The designed segment (its ``ok``, ``role`` and ``touches_wall`` are read).
    """
    b = int(res.best)
    status, crit, msg = str(res.status[b]), str(res.criterion[b]), str(res.message[b])
    its, f, rel = int(res.start_iterations[b]), float(res.value[b]), float(res.relative_change[b])
    kkt = 1e-6 * (1.0 + f)
    if status in ("iteration_limit", "stalled") and pg <= kkt:
        status, crit = "converged", "projected_gradient"
        msg = describe(status, crit, its, f, pg, rel, kkt)
    if status != "nonfinite" and (not r.ok or (r.role == "anchor" and not r.touches_wall)):
        status = "infeasible"
        msg = describe(status, crit, its, f, float(res.grad_norm[b]), rel, None, 1)
    return Outcome(status, crit, str(res.stopped_by[b]), its, rel if np.isfinite(rel) else None, msg)


def _projected(V, x, g, rel=1e-6):
    """Projected gradient: components at a bound whose gradient points out of the box are zeroed."""
    pg = np.array(g, float)
    for i, v in enumerate(V):
        tol = rel * (v.hi - v.lo)
        if (x[i] - v.lo <= tol and g[i] > 0) or (v.hi - x[i] <= tol and g[i] < 0):
            pg[i] = 0.0
    return pg


def check(crawler: Crawler, seg: CrawlerSegment, r: SegmentResult) -> list[str]:
    """Requirement failures of one designed segment.

    Parameters
    ----------
    crawler : Crawler
        The parsed file (pipe diameter, clearance).
    seg : CrawlerSegment
        The segment's requirement.
    r : SegmentResult
        Its design; read: ``alpha_deg``, ``wall_mm``, ``below_limit``, ``limit_pressure_kpa``,
        ``ro_mm`` and the role's fields (anchor ``touches_wall``, ``touch_pressure_kpa``,
        ``contact_pressure_kpa``; extender ``stroke_mm``; rotator ``twist_deg``).

    Returns
    -------
    list of str
        One message per failure, naming the segment, what was needed and what was achieved (empty:
        every requirement met).
    """
    f, P, R = [], seg.pressure_kpa, 0.5 * crawler.pipe_diameter_mm
    who = f"segment '{seg.name}' ({seg.role})"
    design_txt = f"alpha {r.alpha_deg:.3f} deg in {list(seg.alpha_bounds_deg)}, wall {r.wall_mm:.3f} mm"
    if not r.below_limit:
        lim = r.limit_pressure_kpa
        f.append(
            f"{who}: needs its operating pressure {P:g} kPa below the limit pressure; achieved: "
            + (f"limit {lim:.4g} kPa" if lim is not None else "no loaded-branch equilibrium")
            + f" ({design_txt})"
        )
    if seg.role == "anchor":
        need = P - seg.contact_pressure_kpa
        if not r.touches_wall:
            f.append(
                f"{who}: needs to touch the pipe wall (outer radius {R:g} mm) at <= {need:g} kPa "
                f"({P:g} kPa operating - {seg.contact_pressure_kpa:g} kPa contact); achieved: no touching "
                f"state on the loaded branch, outer radius {r.ro_mm:.3f} mm at {P:g} kPa ({design_txt})"
            )
        elif r.contact_pressure_kpa < seg.contact_pressure_kpa - 1e-4:
            f.append(
                f"{who}: needs to touch the pipe wall (outer radius {R:g} mm) at <= {need:g} kPa "
                f"(contact pressure >= {seg.contact_pressure_kpa:g} kPa at {P:g} kPa); achieved: touches at "
                f"{r.touch_pressure_kpa:.4g} kPa, contact pressure {r.contact_pressure_kpa:.4g} kPa, "
                f"outer radius {r.ro_mm:.3f} mm at {P:g} kPa without the pipe ({design_txt})"
            )
    elif seg.role == "extender":
        if r.ro_mm > R - crawler.clearance_mm + 1e-6:
            f.append(
                f"{who}: needs outer radius <= {R - crawler.clearance_mm:g} mm (clearance "
                f"{crawler.clearance_mm:g} mm); achieved {r.ro_mm:.3f} mm ({design_txt})"
            )
        if r.stroke_mm <= 0:
            f.append(f"{who}: needs a positive stroke; achieved {r.stroke_mm:.3f} mm ({design_txt})")
    elif abs(r.twist_deg - seg.twist_deg) > 1e-6:
        f.append(
            f"{who}: needs a prong rotation of {seg.twist_deg:g} deg; achieved "
            f"{r.twist_deg:.6f} deg ({design_txt})"
        )
    return f


def design(crawler: Crawler, max_iter=None, starts=None, verbose=None) -> tuple[SegmentResult, ...]:
    """Design every segment on its own (:func:`design_segment`), in the file's order.

    Parameters
    ----------
    crawler : Crawler
        The parsed file.
    max_iter, starts : int, optional
        Override the file's iteration limit and number of starts.
    verbose : callable, optional
        Progress printer.

    Returns
    -------
    tuple of SegmentResult
        One per segment, user units.
    """
    return tuple(design_segment(crawler, seg, max_iter, starts, verbose) for seg in crawler.segments)
