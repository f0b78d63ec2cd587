"""The crawler file's gait, evaluated and designed (eager, user units; :mod:`softjax.crawler.gait`
underneath).

* :func:`setup_of`: a pipe-crawler file (:func:`softjax.crawler.file.load`, its ``[gait]``
  table) to the internal :class:`~softjax.crawler.grip.GripSetup`, fibre angles and pressures;
* :func:`evaluate`: every number of the gait in user units (a :class:`GaitEvaluation`), each segment
  checked ``ok`` and below its limit pressure (raising softjax errors otherwise);
* :func:`published_anchor`: the source's anchor (8 mm OD, 1 mm wall, +-70 deg, Elastosil M4601) at
  100 kPa, free, against the source's 14.5 mm (a :class:`PublishedAnchor`);
* :func:`design_gait`: the gait design: Levenberg-Marquardt (:mod:`softjax.actuator.optimise`) over the
  anchors' common fibre angle, the extender's angle and pressure and the rotator's angle, from the
  file's values: largest distance per cycle with the grip margin
  (:func:`~softjax.crawler.gait.grip_margin` >= the file's ``min_grip_margin``), the extender clear of
  the wall and the prong rotation at the rotator's ``twist_deg``.

gait.json (``softjax crawl``) is built from these results by :func:`softjax.reports.crawler.build_gait`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from softjax import tube
from softjax.actuator.optimise import levenberg_marquardt, residual_jacobian
from softjax.core import units
from softjax.core.cache import memo
from softjax.core.errors import DesignFileError
from softjax.core.problem import LeastSquaresObjective
from softjax.core.transforms import Var, to_bounded, to_unconstrained
from softjax.crawler.file import Crawler, Gait
from softjax.crawler.gait import cycle, cycles_for, grip_margin
from softjax.crawler.grip import ROLES, GripSetup, holding_force, mechanics, segment_params

__all__ = ["setup_of", "mechanics_program", "evaluate", "published_anchor", "design_gait", "gait_problem",
           "GaitProblem", "SOURCE_OD_MM", "GaitEvaluation", "PublishedAnchor", "SegmentCheck", "AnchorGrip",
           "ExtenderState", "RotatorState"]

MARGIN_TAU = 1e-3  # width of the smooth one-sided grip-margin penalty (-)
SOURCE_OD_MM = 14.5  # Connolly (2018) ch. 3: free outer diameter of the anchor at 100 kPa


def _jit(name, f, **kw):
    """``jax.jit(f, **kw)`` once per ``name`` (:func:`softjax.core.cache.memo`, the one table of
    compiled programs)."""
    return memo(("crawler_plan", name), lambda: jax.jit(f, **kw))


def mechanics_program():
    """The jitted :func:`softjax.crawler.grip.mechanics` ``(alpha (4,), P (4,), setup) -> Mechanics``,
    compiled once per process (the program the gait evaluation, the CLI and the tests share)."""
    return _jit("mechanics", mechanics)


def setup_of(c: Crawler, friction=None, contact_fraction=None):
    """(GripSetup, alpha (4,) rad, pressure (4,) MPa, Gait) of a crawler file.

    Raises
    ------
    DesignFileError
        The file's segments are not (anchor, extender, anchor, rotator) rear to front.
    """
    roles = tuple(s.role for s in c.segments)
    if roles != ROLES:
        raise DesignFileError(f"{c.path}: key 'segments': roles {list(roles)}; the gait needs four segments "
                              f"with roles {list(ROLES)} (rear to front)")
    g = c.gait or Gait()
    if friction is not None:
        g = dataclasses.replace(g, friction=float(friction))
    if contact_fraction is not None:
        g = dataclasses.replace(g, contact_fraction=float(contact_fraction))
    kw = dict(Ri=c.Ri_mm, wall=c.wall_mm, elastomer=c.elastomer, fibre=c.fibre)
    b2 = tube.make_params(alpha_deg=(45.0, -45.0), **kw)
    b1 = tube.make_params(alpha_deg=(10.0,), **kw)
    s = GripSetup(b2, b1, 0.5 * c.pipe_diameter_mm, jnp.array([x.length_mm for x in c.segments]),
                  float(g.friction), float(g.contact_fraction))
    alpha = units.deg_to_rad(jnp.array([x.alpha_deg for x in c.segments]))
    P = units.kpa_to_mpa(jnp.array([x.pressure_kpa for x in c.segments]))
    return s, alpha, P, g


@dataclass(frozen=True)
class PublishedAnchor:
    """The source's anchor tube, free (no pipe), at one pressure (:func:`published_anchor`).

    Attributes
    ----------
    pressure_kpa : float
        The pressure, kPa.
    outer_diameter_rest_mm : float
        Outer diameter at rest, fibre layer included, mm.
    outer_diameter_mm : float
        Outer diameter of the free tube at ``pressure_kpa``, mm.
    source_outer_diameter_mm : float
        The source's value, :data:`SOURCE_OD_MM`, mm.
    difference_mm : float
        ``outer_diameter_mm - source_outer_diameter_mm``, mm.
    difference_percent : float
        The difference relative to the source's value, %.
    lambda_z : float
        Axial stretch of the free tube (-).
    ok : bool
        The state is converged, stable and admissible.
    limit_pressure_kpa : float or None
        The tube's limit pressure, kPa (None: none found), as :func:`softjax.tube.state` reports it.
    """

    pressure_kpa: float
    outer_diameter_rest_mm: float
    outer_diameter_mm: float
    source_outer_diameter_mm: float
    difference_mm: float
    difference_percent: float
    lambda_z: float
    ok: bool
    limit_pressure_kpa: float | None


def published_anchor(pressure_kpa: float = 100.0) -> PublishedAnchor:
    """The source's anchor tube, free (no pipe), at ``pressure_kpa``: outer diameter vs 14.5 mm.

    8 mm outer diameter, 1 mm wall (Ri 3 mm), +-70 deg Kevlar, Elastosil M4601 (Connolly 2018 ch. 3).

    Parameters
    ----------
    pressure_kpa : float
        Inner pressure, kPa.

    Returns
    -------
    PublishedAnchor

    Raises
    ------
    LimitPointError, ConvergenceError, InadmissibleError, UnstableError
        The softjax error of :func:`softjax.tube.state` if the state is not ok (e.g. above the limit).
    """
    p = tube.make_params(alpha_deg=(70.0, -70.0), Ri=3.0, wall=1.0, elastomer="Elastosil M4601",
                         fibre="Kevlar fibre")
    r = tube.state(p, pressure_kpa)
    od = 2.0 * r.ro_mm
    return PublishedAnchor(pressure_kpa, 2.0 * float(tube.reference_radii(p)[2]), od, SOURCE_OD_MM,
                           od - SOURCE_OD_MM, 100.0 * (od - SOURCE_OD_MM) / SOURCE_OD_MM, r.lambda_z, r.ok,
                           r.limit_kpa)


@dataclass(frozen=True)
class SegmentCheck:
    """One segment of the gait, checked at its pressure (free tube, :func:`softjax.tube.state`).

    Attributes
    ----------
    name, role : str
        As in the file.
    alpha_deg : float
        Fibre angle, deg.
    pressure_kpa : float
        Its pressure in the gait, kPa.
    length_mm : float
        Rest length, mm.
    limit_pressure_kpa : float or None
        Limit pressure, kPa (None: none found).
    ok : bool
        The free state at the pressure is converged, stable and admissible.
    lambda_z_free : float
        Axial stretch of the free state (-).
    ro_free_mm : float
        Outer radius of the free state, mm.
    """

    name: str
    role: str
    alpha_deg: float
    pressure_kpa: float
    length_mm: float
    limit_pressure_kpa: float | None
    ok: bool
    lambda_z_free: float
    ro_free_mm: float


@dataclass(frozen=True)
class AnchorGrip:
    """One anchor on the pipe wall (:func:`softjax.crawler.grip.mechanics`).

    Attributes
    ----------
    name : str
        The segment.
    touches_wall : bool
        It reaches the wall below its pressure.
    touch_pressure_kpa : float
        The pressure at which the free tube reaches the wall, kPa.
    lambda_z_touch : float
        Axial stretch at the touch state (held from then on) (-).
    length_change_mm : float
        (lambda_anchor - 1) l0, mm.
    wall_pressure_kpa : float
        Contact pressure on the wall, kPa.
    holding_force_n : float
        Largest axial force the grip holds, N.
    """

    name: str
    touches_wall: bool
    touch_pressure_kpa: float
    lambda_z_touch: float
    length_change_mm: float
    wall_pressure_kpa: float
    holding_force_n: float


@dataclass(frozen=True)
class ExtenderState:
    """The extender in the gait.

    Attributes
    ----------
    free_stroke_mm : float
        Free stroke at its pressure, mm.
    blocked_force_n : float
        Axial force with its ends held, N.
    ro_mm : float
        Outer radius at its pressure, mm.
    wall_gap_mm : float
        Pipe radius - ``ro_mm``, mm.
    """

    free_stroke_mm: float
    blocked_force_n: float
    ro_mm: float
    wall_gap_mm: float


@dataclass(frozen=True)
class RotatorState:
    """The rotator in the gait.

    Attributes
    ----------
    stroke_mm : float
        Its length change at its pressure, mm.
    prong_twist_deg : float
        The prongs' rotation, deg.
    """

    stroke_mm: float
    prong_twist_deg: float


@dataclass(frozen=True)
class GaitEvaluation:
    """Every number of a crawler's gait (:func:`evaluate`), user units.

    Attributes
    ----------
    segments : tuple of SegmentCheck
        Rear to front.
    anchors : tuple of AnchorGrip
        Rear, front.
    extender : ExtenderState
    rotator : RotatorState
    friction : float
        Anchor-wall Coulomb coefficient (-).
    load_n : float
        Resistance of the front end, N.
    contact_fraction : float
        Share of an anchor's deformed length on the wall (-).
    slip_friction : float or None
        The friction below which the rear anchor cannot stall the blocked push (-); None: the rear
        anchor does not press on the wall.
    grip_margin : float
        min_i F_hold,i / F_blocked - 1 (-) (:func:`softjax.crawler.gait.grip_margin`).
    realised_stroke_mm : float
        The extender's stroke in the cycle, mm.
    distance_per_cycle_mm : float
        Advance of the worm per cycle, mm.
    worm_length_mm : float
        Sum of the rest lengths, mm.
    pipe_length_mm : float
        The pipe to traverse, mm.
    cycles_for_pipe : int or None
        Whole cycles to traverse it (:func:`softjax.crawler.gait.cycles_for`); None: no advance.
    final_prong_twist_deg : float
        The prongs' rotation in the final phases, deg.
    slip_per_phase_mm : tuple of tuple of float, (phases, 4)
        Slip of every segment's ends in every phase of the cycle, mm.
    """

    segments: tuple[SegmentCheck, ...]
    anchors: tuple[AnchorGrip, ...]
    extender: ExtenderState
    rotator: RotatorState
    friction: float
    load_n: float
    contact_fraction: float
    slip_friction: float | None
    grip_margin: float
    realised_stroke_mm: float
    distance_per_cycle_mm: float
    worm_length_mm: float
    pipe_length_mm: float
    cycles_for_pipe: int | None
    final_prong_twist_deg: float
    slip_per_phase_mm: tuple[tuple[float, ...], ...]


def _checked_segments(c: Crawler, setup, alpha, P):
    """tube.state of every segment at its pressure (raises if not ok): a :class:`SegmentCheck` each."""
    out = []
    for seg, prm, a, p in zip(c.segments, segment_params(setup, alpha), np.asarray(alpha), np.asarray(P),
                              strict=True):
        try:
            r = tube.state(prm, float(units.mpa_to_kpa(p)))
        except (ValueError, RuntimeError) as exc:
            exc.args = (f"segment '{seg.name}' ({seg.role}, alpha {np.degrees(a):.3f} deg): {exc}",)
            raise
        out.append(SegmentCheck(seg.name, seg.role, float(np.degrees(a)), float(units.mpa_to_kpa(p)),
                                seg.length_mm, r.limit_kpa, r.ok, r.lambda_z, r.ro_mm))
    return tuple(out)


def evaluate(c: Crawler, alpha=None, pressure=None, setup=None, gait: Gait | None = None) -> GaitEvaluation:
    """The gait of the file's design (or of ``alpha`` rad / ``pressure`` MPa), user units.

    Parameters
    ----------
    c : Crawler
        The crawler file (four segments, :func:`setup_of`).
    alpha : array (4,), optional
        Fibre angles, rad (default: the file's).
    pressure : array (4,), optional
        Pressures, MPa (default: the file's).
    setup : GripSetup, optional
        Default: :func:`setup_of`'s.
    gait : Gait, optional
        Default: the file's ``[gait]`` table.

    Returns
    -------
    GaitEvaluation

    Raises
    ------
    LimitPointError, ConvergenceError, InadmissibleError, UnstableError
        A segment's state at its pressure is not ok (named).
    """
    s0, a0, p0, g0 = setup_of(c)
    setup = s0 if setup is None else setup
    gait = g0 if gait is None else gait
    alpha = a0 if alpha is None else jnp.asarray(alpha, float)
    P = p0 if pressure is None else jnp.asarray(pressure, float)
    segs = _checked_segments(c, setup, alpha, P)
    m = jax.tree_util.tree_map(np.asarray, mechanics_program()(alpha, P, setup))
    if not bool(m.ok):
        raise DesignFileError(f"{c.path}: a touch or blocked state of the design did not converge "
                              "(ok = False)")
    cyc = jax.tree_util.tree_map(np.asarray, _jit("cycle", cycle)(m, setup, gait.load_n))
    L = np.asarray(setup.lengths)
    anchors = []
    for k, seg in enumerate((c.segments[0], c.segments[2])):
        anchors.append(AnchorGrip(seg.name, bool(m.touches[k]), float(units.mpa_to_kpa(m.p_touch[k])),
                                  float(m.lam_touch[k]), float((m.lam_anchor[k] - 1.0) * L[2 * k]),
                                  float(units.mpa_to_kpa(m.p_wall[k])), float(m.f_hold[k])))
    fb = float(m.f_block)
    per_mu = float(holding_force(m.p_wall[0], setup.R, m.lam_touch[0], L[0], 1.0, setup.contact_fraction))
    d = float(cyc.distance) + 0.0
    worm = float(np.sum(L))
    return GaitEvaluation(
        segments=segs, anchors=tuple(anchors),
        extender=ExtenderState(float(m.stroke), fb, float(m.ro_ext), float(setup.R - m.ro_ext)),
        rotator=RotatorState(float(m.stroke_rot), float(np.degrees(m.twist_rot))),
        friction=gait.friction, load_n=gait.load_n, contact_fraction=gait.contact_fraction,
        slip_friction=(fb / per_mu) if per_mu > 0 else None,
        grip_margin=float(grip_margin(m)), realised_stroke_mm=float(cyc.stroke),
        distance_per_cycle_mm=d, worm_length_mm=worm, pipe_length_mm=gait.pipe_length_mm,
        cycles_for_pipe=cycles_for(d, gait.pipe_length_mm, worm),
        final_prong_twist_deg=float(np.degrees(m.twist_rot)),
        slip_per_phase_mm=tuple(tuple(row) for row in np.asarray(cyc.slip, float).tolist()),
    )


class GaitProblem(LeastSquaresObjective):
    """Residuals of the gait design in the LM's duck-typed form (``variables``, ``residuals_of_x``).

    x = (alpha_anchor rad (both anchors), alpha_extender rad, P_extender MPa, alpha_rotator rad).
    Residuals: ``d_scale / d`` (largest distance per cycle), ``softplus((m_min - margin) / 1e-3)`` (a
    smooth one-sided penalty: the LM converges, and the margin ends a few 1e-3 above ``m_min``),
    ``max(0, ro_ext - (R - clearance)) / 0.01 mm``, ``(twist - target) / 1 deg``; a design whose
    states are not ok gets a large penalty.
    """

    def __init__(self, c: Crawler, setup: GripSetup, alpha, P, gait: Gait, p_bounds_kpa=(50.0, 250.0)):
        self.c, self.setup, self.gait = c, setup, gait
        self.alpha0, self.P0 = jnp.asarray(alpha), jnp.asarray(P)
        seg = c.segments
        rad = lambda b: tuple(float(units.deg_to_rad(v)) for v in b)  # noqa: E731
        self.variables = (Var("alpha[anchors]", "alpha", *rad(seg[0].alpha_bounds_deg), "sine"),
                          Var(f"alpha[{seg[1].name}]", "alpha", *rad(seg[1].alpha_bounds_deg), "sine"),
                          Var(f"pressure[{seg[1].name}]", "pressure", *(float(units.kpa_to_mpa(v))
                                                                         for v in p_bounds_kpa), "sine"),
                          Var(f"alpha[{seg[3].name}]", "alpha", *rad(seg[3].alpha_bounds_deg), "sine"))
        self.d_scale = 1.0
        self.target = float(units.deg_to_rad(seg[3].twist_deg))
        self._key = (c, gait, float(setup.mu), float(setup.contact_fraction), tuple(p_bounds_kpa))

    def __eq__(self, other):  # equal problems share one compiled Jacobian (optimise.compiled)
        return isinstance(other, GaitProblem) and self._key == other._key

    def __hash__(self):
        return hash(self._key)

    def design(self, x):
        alpha = jnp.stack([x[0], x[1], x[0], x[3]])
        return alpha, self.P0.at[1].set(x[2])

    def residuals_of_x(self, x):
        alpha, P = self.design(x)
        m = mechanics(alpha, P, self.setup)
        d = cycle(m, self.setup, self.gait.load_n).distance
        r = jnp.stack([self.d_scale / jnp.maximum(d, 1e-3),
                       jax.nn.softplus((self.gait.min_grip_margin - grip_margin(m)) / MARGIN_TAU),
                       jax.nn.relu(m.ro_ext - (self.setup.R - self.c.clearance_mm)) / 0.01,
                       (m.twist_rot - self.target) / float(units.deg_to_rad(1.0))])
        return jnp.where(m.ok, r, 1e3 * (1.0 + 0.0 * r))

    def x0(self):
        a, P = np.asarray(self.alpha0), np.asarray(self.P0)
        return np.array([a[0], a[1], P[1], a[3]])


def gait_problem(c: Crawler, setup=None, gait=None) -> GaitProblem:
    """The :class:`GaitProblem` of a crawler file (its values as the start)."""
    s0, a0, p0, g0 = setup_of(c)
    return GaitProblem(c, s0 if setup is None else setup, a0, p0, g0 if gait is None else gait)


def design_gait(c: Crawler, setup=None, gait=None, max_iter: int = 100, verbose=None):
    """Optimise the gait from the file's values (see the module docstring).

    Returns
    -------
    (alpha (4,) rad, pressure (4,) MPa, OptResult, GaitProblem)
        The design found (rear anchor, extender, front anchor, rotator) and the optimiser's result.
    """
    gp = gait_problem(c, setup, gait)
    u0 = to_unconstrained(gp.variables, gp.x0(), margin=0.02)
    res = levenberg_marquardt(gp, u0[None], max_iter=max_iter, verbose=verbose, fun=residual_jacobian(gp))
    x = to_bounded(gp.variables, jnp.asarray(res.u[res.best]))
    alpha, P = gp.design(x)
    return alpha, P, res, gp
