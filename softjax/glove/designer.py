"""Textile glove designer (docs/physics.md section 6, thesis B.5): the width and every segment length of each
finger's articulated textile actuator.

Bend per unit length omega(W, P) = psi/L (rad/mm) of the textile actuator (docs/physics.md section 4) at
width W (mm) and pressure P (MPa), differentiable in both through :func:`softjax.textile.solve` with a ``y0``
start (implicit). It does not depend on L (section 4: L enters nowhere but as a factor). The designer uses
only the public :mod:`softjax.textile` contract (``Options``, ``solve``, ``limit_pressure``, ``solve_width``,
the ``ok`` flag) and :func:`softjax.core.roots.bracketed_root`.

* Operating pressure P_op(W) = min(P_limit, m P_crit(W)): the pressure limit, or a margin m <= 1 (file key
  ``balloon_margin``, default 0.95) times the ballooning pressure P_crit(W) of the chosen definition
  ("hoop" by default, as the source). The kink W_k is where m P_crit(W_k) = P_limit
  (:func:`softjax.core.roots.bracketed_root` on m P_crit(W) - P_limit).
* Requirement of a finger, ``bending_length_rule = "fixed"`` (default): omega_req = max_j psi_j / L_max,j,
  L_max,j the largest bending segment that fits over joint j (per joint, per finger or glove-wide in the
  file; the max names the governing joint). ``bending_length_rule = "source"`` (thesis B.5): omega_req is
  given (file key ``bend_per_length_deg_per_mm``, the same for every finger) and the maximum bending
  length follows from it, L_max = ceil(largest required angle / omega at the pressure limit) in whole mm
  (:func:`source_max_lengths`: per joint name over all fingers, and glove-wide).
* omega_max(W) = omega(W, P_op(W)) is NOT monotone in general, and not only at the kink: under the "hoop"
  definition with m = 1, omega(W, P_limit) peaks BEFORE the kink (the state approaches the ballooning limit,
  where it grows fat rather than curved) and falls steeply to the kink; past the kink it falls further (at
  a fixed fraction of P_crit the shape is nearly the same for every W, section-4 self-similarity, so
  omega ~ 1/W). So the search assumes no shape (:func:`refine_maximum`, :func:`first_crossing`):

  1. :meth:`TextileDesigner.curve` samples omega_max on ``width_samples`` equally spaced widths plus the
     kink (warm-started :func:`softjax.textile.solve`; P_crit from :func:`softjax.textile.limit_pressure`).
     Only ``ok`` states (converged, stable, admissible, below the limit point) count; a state that is not
     ok is never a feasible width nor a maximum.
  2. The true maximum: around the best ok sample, the root of d omega_max/dW (implicit jax derivative
     through the solve, plus (d omega/dP) m dP_crit/dW past the kink) bracketed by
     :func:`softjax.core.roots.bracketed_root`; where the ascent runs into states that are not ok, the
     boundary of the ok states (bisection to ``_WIDTH_XTOL``) is the candidate; the largest candidate wins.
  3. The narrowest width: W_lo if omega_max(W_lo) >= omega_req, else the FIRST crossing of
     omega_max = omega_req between consecutive ok points (samples and the refined maximum), by
     :func:`softjax.core.roots.bracketed_root` and, where P_op = P_limit, the Newton finish
     :func:`width_for_bend` - :func:`softjax.textile.solve_width`, one :func:`softjax.core.solver.solve` of
     the augmented system (textile state y (5,) and W) - which DEFINES W*(omega_req, P_limit): jax.grad
     of it is implicit, dW*/d omega_req = 1/(d omega/dW), dW*/dP_limit = -(d omega/dP)/(d omega/dW)
     (implicit function theorem). A crossing past the kink (P_op = m P_crit(W)) keeps the bracketed root,
     with dW*/d omega_req = 1/(d omega_max/dW) and dW*/dP_limit = 0.
  4. If the true maximum is still short of omega_req the requirement cannot be met
     (:class:`GloveDesignError` with the maximum, its width and pressure).
* Operating point: P_op(W*) (= P_limit when the root is interior, so omega = omega_req and the longest
  bending segment is exactly L_max); at W = W_lo with slack the pressure stays P_op(W_lo) and the bending
  segments come out shorter than L_max. Lengths then follow (:mod:`softjax.glove.layout`).
* ``shared_width``: every finger on one sheet gets W = max of the per-finger widths (one omega for all).
* The thumb: a plain bending actuator of the file's length at the glove's (or the narrowest) width; with
  thumb twist targets also the twisting thumb (:mod:`softjax.glove.thumb`: per-segment wale angles and
  lengths by least squares, at the same width and operating pressure).
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax import textile as tx
from softjax.core import units
from softjax.core.contract import raise_for
from softjax.core.errors import ConvergenceError, SoftjaxError
from softjax.core.optim import Heartbeat
from softjax.core.roots import bracketed_root
from softjax.glove.layout import Layout, layout

__all__ = ["GloveDesignError", "OperatingPoint", "CurveSample", "TextileDesigner", "FingerDesign",
           "ThumbDesign", "GloveDesign", "GloveTiming", "bend_per_length", "width_for_bend",
           "width_and_gradient", "refine_maximum", "first_crossing", "designer_for", "required_bend",
           "source_max_lengths", "design_glove", "N_RAMP", "WIDTH_SAMPLES"]

RAD_PER_DEG = float(units.deg_to_rad(1.0))


N_RAMP = 8  # pressure steps from 0 to the first operating pressure (warm start)
WIDTH_SAMPLES = 41  # default number of equally spaced widths sampling omega_max(W) (the kink is added)
_WIDTH_XTOL = 1e-8  # mm: bracket width of the width roots (crossing, d omega/dW = 0, ok boundary)
_FINISH_OFFSET = 1e-6  # relative offset of the Newton finish's starting width from the bracketed root
_N_BOUNDARY = 60  # most bisection steps locating the boundary of the ok states


class GloveDesignError(SoftjaxError, ValueError):
    """A finger's requirement cannot be met. finger, joint; needed and achievable bend per unit length
    (deg/mm); width_mm, pressure_kpa where the achievable maximum is reached."""

    def __init__(self, message, finger=None, joint=None, needed=None, achievable=None, width_mm=None,
                 pressure_kpa=None):
        super().__init__(message)
        self.finger, self.joint, self.needed, self.achievable = finger, joint, needed, achievable
        self.width_mm, self.pressure_kpa = width_mm, pressure_kpa


# ------------------------------------------------------------------------------------------------
# Differentiable pieces (internal units: mm, MPa, rad; assume validated input)
# ------------------------------------------------------------------------------------------------


bend_per_length = tx.bend_per_length
"""omega = psi/L (rad/mm) of textile unknowns y (5,) at width W (mm): softjax.textile.bend_per_length."""


def width_for_bend(omega_req, p_limit, base: tx.Params, guess,
                   opts: tx.Options = tx.Options()) -> tx.WidthState:
    """W*(omega_req, P_limit): the width (mm) whose state at pressure ``p_limit`` (MPa) bends ``omega_req``.

    Parameters
    ----------
    omega_req : float
        Required bend per unit length, rad/mm.
    p_limit : float
        Pressure, MPa.
    base : softjax.textile.Params
        The textile (its W is replaced).
    guess : array, shape (6,)
        Start (W mm, c, a, b, k, lam_hat).
    opts : softjax.textile.Options
        Static textile configuration (pressure definition).

    Returns
    -------
    softjax.textile.WidthState
        :func:`softjax.textile.solve_width`: ``W`` differentiable (implicitly) w.r.t. omega_req, p_limit
        and ``base``; ``state`` the textile state there (the caller checks ``state.ok`` and the bracket).
        Jittable.
    """
    guess = jnp.asarray(guess, float)
    return tx.solve_width(base._replace(W=guess[0]), jnp.asarray(p_limit, float),
                          jnp.asarray(omega_req, float), y0=guess[1:], opts=opts)


def _w_star(omega_req, p_limit, base, guess, opts):
    ws = width_for_bend(omega_req, p_limit, base, guess, opts)
    return ws.W, ws


def _omega_of(W, P, base, y0, opts):
    """omega (rad/mm) and the state at (W mm, P MPa) from y0: differentiable in W and P (implicit)."""
    s = tx.solve(base._replace(W=W), P, y0=y0, opts=opts)
    return bend_per_length(W, s.y), s


def _crit_of(W, base, opts):
    return tx.limit_pressure(base._replace(W=W), opts=opts).load


# module-level compiled functions (textile solves compile slowly: one compile each per process and Options)
_width_grad_jit = jax.jit(jax.value_and_grad(_w_star, argnums=(0, 1), has_aux=True), static_argnums=4)
_omega_grad_jit = jax.jit(jax.value_and_grad(_omega_of, argnums=(0, 1), has_aux=True), static_argnums=4)
_crit_grad_jit = jax.jit(jax.value_and_grad(_crit_of), static_argnums=2)


def width_and_gradient(omega_req, p_limit, base: tx.Params, guess, opts: tx.Options = tx.Options()):
    """:func:`width_for_bend` and its jax.grad (implicit, through :func:`softjax.core.solver.solve`).

    Parameters
    ----------
    omega_req, p_limit, base, guess, opts
        As :func:`width_for_bend` (rad/mm, MPa, params, (6,), static options).

    Returns
    -------
    ((W, WidthState), (dW_domega, dW_dplimit))
        W* (mm), the :class:`softjax.textile.WidthState`, dW*/d omega_req (mm per rad/mm) and
        dW*/dP_limit (mm/MPa); compiled once per process and Options.
    """
    return _width_grad_jit(jnp.asarray(omega_req, float), jnp.asarray(p_limit, float), base,
                           jnp.asarray(guess, float), opts)


# ------------------------------------------------------------------------------------------------
# The width search on a sampled curve (pure: any smooth-enough f; units of the caller)
# ------------------------------------------------------------------------------------------------


def _ok_boundary(f, good, bad, xtol=_WIDTH_XTOL):
    """Bisection between an ok width ``good`` and a not-ok width ``bad``: (W, value), the ok end of the
    final bracket (|W - boundary| <= xtol). ``f(W) -> (value, ok)``."""
    vg = f(good)[0]
    for _ in range(_N_BOUNDARY):
        if abs(bad - good) <= xtol:
            break
        mid = 0.5 * (good + bad)
        v, ok = f(mid)
        if ok:
            good, vg = mid, v
        else:
            bad = mid
    return good, vg


def refine_maximum(f, slope, widths, values, ok, xtol=_WIDTH_XTOL):
    """The largest value of a sampled curve over its ok states, refined between the samples.

    Makes no monotonicity assumption: around the best ok sample W_i the curve is followed uphill
    (the sign of ``slope`` at W_i) to the next sample, or to the boundary of the ok states when that
    sample is not ok (bisection), and the stationary point between is the root of ``slope``
    (:func:`softjax.core.roots.bracketed_root`) when the slope changes sign there (a corner, as the
    kink, is found as the jump of the slope). The largest of W_i, that end and that root is returned.

    Parameters
    ----------
    f : callable
        ``W -> (value, ok)``; only ok values count.
    slope : callable
        ``W -> d value/dW`` at an ok W (e.g. an implicit derivative).
    widths, values, ok : array_like, shape (n,)
        The samples, widths ascending (``values`` of not-ok samples are ignored).
    xtol : float
        Bracket width of the roots (units of W).

    Returns
    -------
    (W_max, value_max, points)
        The maximum, where it is, and the ok points (W, value) evaluated on the way.

    Raises
    ------
    ValueError
        No sample is ok.
    """
    w, v = np.asarray(widths, float), np.asarray(values, float)
    ok = np.asarray(ok, bool)
    if not ok.any():
        raise ValueError("refine_maximum: no sample is ok")
    i = int(np.argmax(np.where(ok, v, -np.inf)))
    best = [(float(w[i]), float(v[i]))]
    g_i = float(slope(w[i]))
    j = i + 1 if g_i > 0 else i - 1
    if g_i == 0.0 or not 0 <= j < len(w):
        return best[0][0], best[0][1], best  # stationary, or uphill runs out of the range at a sample
    if ok[j]:
        e, ve = float(w[j]), float(v[j])
    else:
        e, ve = _ok_boundary(f, float(w[i]), float(w[j]), xtol)
    if e != w[i]:
        best.append((e, ve))
        g_e = float(slope(e))
        if (g_e < 0.0) if g_i > 0 else (g_e > 0.0):
            a, b = sorted((float(w[i]), e))
            r = bracketed_root(slope, a, b, xtol=xtol)
            vr, ok_r = f(r)
            if ok_r:
                best.append((float(r), float(vr)))
    W, val = max(best, key=lambda p: p[1])
    return W, val, best


def first_crossing(f, points, target, xtol=_WIDTH_XTOL):
    """The narrowest ok width where the curve reaches ``target``: the first end, or the first crossing.

    Parameters
    ----------
    f : callable
        ``W -> (value, ok)``.
    points : sequence of (W, value, ok)
        Samples of the curve, widths ascending (e.g. the sampled curve with the refined maximum added).
    target : float
        The value to reach.
    xtol : float
        Bracket width of the root (units of W).

    Returns
    -------
    (W, kind) or None
        ``kind`` "end" (the first point is ok and already reaches ``target``), "root" (a bracketed root
        of value - target between consecutive ok points, :func:`softjax.core.roots.bracketed_root`) or
        "boundary" (the first ok width after states that are not ok already reaches ``target``).
        None when no ok point reaches ``target``.
    """
    pts = sorted(points, key=lambda p: p[0])
    if pts[0][2] and pts[0][1] >= target:
        return float(pts[0][0]), "end"
    for (a, va, oka), (b, vb, okb) in zip(pts, pts[1:]):
        if not (okb and vb >= target):
            continue
        if not oka:  # states that are not ok before b: the ok boundary, then the crossing after it
            a, va = _ok_boundary(f, b, a, xtol)
            if va >= target:
                return float(a), "boundary"
        return float(bracketed_root(lambda W: f(W)[0] - target, a, b, xtol=xtol)), "root"
    return None


# ------------------------------------------------------------------------------------------------
# Eager designer (user units at the boundary)
# ------------------------------------------------------------------------------------------------


class OperatingPoint(NamedTuple):
    """A textile actuator at its operating point, user units: width_mm, pressure_kpa, omega_deg_per_mm,
    critical_pressure_kpa (ballooning, the definition used), dW_domega (mm per deg/mm) and dW_dplimit
    (mm/kPa) of the narrowest width (0 when the lower width bound is active), limited_by ("requirement"
    | "width_min" | "ok_boundary": the first ok width after states that are not ok), stable, converged,
    residual_norm, y (5,) the state (warm starts)."""

    width_mm: float
    pressure_kpa: float
    omega_deg_per_mm: float
    critical_pressure_kpa: float
    dW_domega: float
    dW_dplimit: float
    limited_by: str
    stable: bool
    converged: bool
    residual_norm: float
    y: np.ndarray


class CurveSample(NamedTuple):
    """One sample of omega_max(W) = omega(W, P_op(W)), user units: width_mm; omega_deg_per_mm (None when
    the state is not ok: it is no model state then); pressure_kpa = P_op(W); critical_pressure_kpa
    (ballooning); ok (converged, stable, admissible, below the limit point); governed_by
    ("pressure_limit" | "ballooning": which term of P_op = min(P_limit, m P_crit) is active)."""

    width_mm: float
    omega_deg_per_mm: float | None
    pressure_kpa: float
    critical_pressure_kpa: float
    ok: bool
    governed_by: str


class TextileDesigner:
    """The width search for one textile and set of requirements (see module docstring).

    Results (critical pressures, the curve, the maximum) are cached.

    Parameters
    ----------
    base : softjax.textile.Params
        The textile (its W is replaced).
    pressure_limit_kpa : float
        P_limit, kPa.
    width_range_mm : (float, float)
        [W_lo, W_hi], mm.
    balloon_margin : float
        m in (0, 1]: P_op(W) = min(P_limit, m P_crit(W)).
    definition : str
        "hoop" | "energy" (the pressure definition, docs/physics.md section 4).
    width_samples : int
        Equally spaced widths sampling omega_max(W) on [W_lo, W_hi] (>= 3; the kink is added).
    """

    def __init__(self, base: tx.Params, pressure_limit_kpa, width_range_mm, balloon_margin=0.95,
                 definition="hoop", width_samples=WIDTH_SAMPLES):
        self.base = tx.validate_params(base)
        self.definition = definition
        # the untwisted system (5 unknowns, the same states) where the knits lie on the axes, as the
        # fingers' do; a layout that twists keeps the twisting solve
        self.opts = tx.Options(definition=definition, twist=not bool(tx.untwisted_layout(self.base)))
        self.p_limit = float(units.kpa_to_mpa(pressure_limit_kpa))
        self.w_lo, self.w_hi = (float(w) for w in width_range_mm)
        self.margin = float(balloon_margin)
        self.width_samples = int(width_samples)
        if self.width_samples < 3:
            raise ValueError(f"width_samples = {width_samples!r}: at least 3 widths are needed")
        self._crit = {}
        self._y_lo = None
        self._kink = None
        self._samples = None
        self._curve = None
        self._max = None
        self._solved = {}  # width -> ok state y (5,), warm starts
        self.progress = None  # callable(line) for progress lines (design_glove sets it), or None

    def critical_mpa(self, W):
        """P_crit(W) (MPa), first maximum of the definition's pressure on the volume path."""
        W = float(W)
        if W not in self._crit:
            lp = tx.limit_pressure(self.base._replace(W=jnp.asarray(W)), opts=self.opts)
            if not bool(lp.found):
                raise ConvergenceError(f"no ballooning maximum found for W = {W:g} mm on the volume path")
            self._crit[W] = float(lp.load)
        return self._crit[W]

    def operating_mpa(self, W):
        """P_op(W) = min(P_limit, m P_crit(W)) (MPa)."""
        return min(self.p_limit, self.margin * self.critical_mpa(W))

    def kink(self):
        """W_k in [lo, hi] where m P_crit(W_k) = P_limit (lo if ballooning limits everywhere, hi if never)."""
        if self._kink is None:
            g = lambda W: self.margin * self.critical_mpa(W) - self.p_limit
            if g(self.w_lo) <= 0.0:
                self._kink = self.w_lo
            elif g(self.w_hi) >= 0.0:
                self._kink = self.w_hi
            else:
                self._kink = bracketed_root(g, self.w_lo, self.w_hi, xtol=1e-12)
        return self._kink

    def state(self, W, P_mpa, y0=None):
        """(omega rad/mm, softjax.textile.State) at (W mm, P MPa), one Newton solve warm-started from y0 (5,)
        (default: the state at the lower width). Unless the state is ``ok`` it raises through
        :func:`softjax.core.contract.raise_for` (ConvergenceError, InadmissibleError, UnstableError, or
        LimitPointError when it lies past the pressure maximum)."""
        y0 = self._lower_state() if y0 is None else y0
        s = tx.solve(self.base._replace(W=jnp.asarray(float(W))), jnp.asarray(float(P_mpa)),
                       y0=jnp.asarray(y0, float), opts=self.opts)
        if not bool(s.ok):
            raise_for(s, what=f"textile actuator ({self.definition} pressure, W = {float(W):.4g} mm)",
                      pressure_kpa=float(units.mpa_to_kpa(P_mpa)))
        return float(bend_per_length(float(W), s.y)), s

    def _lower_state(self):
        """State at (W_lo, P_op(W_lo)): a pressure ramp of N_RAMP warm-started solves from the reference."""
        if self._y_lo is None:
            P = self.operating_mpa(self.w_lo)
            y = np.asarray(tx.REFERENCE)
            for i in range(1, N_RAMP + 1):
                y = np.asarray(self.state(self.w_lo, P * i / N_RAMP, y)[1].y)
            self._y_lo = y
            self._solved.setdefault(self.w_lo, y)
        return self._y_lo

    def _near(self, W):
        """The ok state solved nearest to W (warm start)."""
        if not self._solved:
            self._lower_state()
        return self._solved[min(self._solved, key=lambda w: abs(w - W))]

    def at(self, W, y0=None):
        """(omega_max rad/mm, state, P_op MPa, ok) at width W (mm): one warm-started solve at P_op(W),
        never raising (the caller reads ``ok``); ok states are kept as warm starts."""
        W = float(W)
        P = self.operating_mpa(W)
        s = tx.solve(self.base._replace(W=jnp.asarray(W)), jnp.asarray(P),
                       y0=jnp.asarray(self._near(W) if y0 is None else y0, float), opts=self.opts)
        om = float(bend_per_length(W, s.y))
        ok = bool(s.ok) and math.isfinite(om)
        if ok:
            self._solved[W] = np.asarray(s.y)
        return om, s, P, ok

    def _f(self, W):
        om, _, _, ok = self.at(W)
        return (om if math.isfinite(om) else -math.inf), ok

    def slope(self, W):
        """d omega_max/dW (rad/mm per mm) at an ok width W (mm): the implicit jax derivative of
        omega(W, P) through the solve, plus (d omega/dP) m dP_crit/dW where ballooning sets P_op."""
        W = float(W)
        P = self.operating_mpa(W)
        (_, s), (d_w, d_p) = _omega_grad_jit(jnp.asarray(W), jnp.asarray(P), self.base,
                                             jnp.asarray(self._near(W), float), self.opts)
        g = float(d_w)
        if P < self.p_limit:
            _, dc = _crit_grad_jit(jnp.asarray(W), self.base, self.opts)
            g += float(d_p) * self.margin * float(dc)
        return g

    def _sample(self, W):
        om, _, P, ok = self.at(W)
        return CurveSample(float(W), om / RAD_PER_DEG if ok else None, float(units.mpa_to_kpa(P)),
                           float(units.mpa_to_kpa(self.critical_mpa(W))), ok,
                           "pressure_limit" if P >= self.p_limit else "ballooning")

    def samples(self):
        """omega_max(W) on the grid: a tuple of :class:`CurveSample` (widths ascending: ``width_samples``
        equally spaced on [W_lo, W_hi] and the kink), each solve warm-started from the ok state nearest.
        With ``progress`` set (a callable), a line every 5 s: widths done, elapsed and remaining time."""
        if self._samples is None:
            grid = set(np.linspace(self.w_lo, self.w_hi, self.width_samples).tolist()) | {self.kink()}
            ws = sorted(grid)
            t0 = last = time.perf_counter()
            out = []
            for k, W in enumerate(ws):
                out.append(self._sample(W))
                now = time.perf_counter()
                if self.progress is not None and (now - last >= 5.0 or k + 1 == len(ws)):
                    el = now - t0
                    left = el / (k + 1) * (len(ws) - k - 1)
                    self.progress(f"  sampling omega(W, P_op(W)): {k + 1}/{len(ws)} widths, {el:.1f} s"
                                  + (f", about {left:.0f} s left" if k + 1 < len(ws) else ""))
                    last = now
            self._samples = tuple(out)
        return self._samples

    def curve(self):
        """:meth:`samples` and the ok points the refinement of the maximum evaluated (the maximum itself and,
        where the ascent ran into states that are not ok, the boundary of the ok states), widths ascending."""
        if self._curve is None:
            known = {s.width_mm for s in self.samples()}
            extra = [self._sample(W) for W in self._maximum()[2] if W not in known]
            self._curve = tuple(sorted(self.samples() + tuple(extra), key=lambda s: s.width_mm))
        return self._curve

    def point(self, W, dW_domega=0.0, dW_dplimit=0.0, limited_by="width_min", y0=None) -> OperatingPoint:
        """The operating point at width W (user units)."""
        P = self.operating_mpa(W)
        om, s = self.state(W, P, self._near(float(W)) if y0 is None else y0)
        return OperatingPoint(float(W), float(units.mpa_to_kpa(P)), om / RAD_PER_DEG,
                              float(units.mpa_to_kpa(self.critical_mpa(W))), dW_domega,
                              dW_dplimit, limited_by, bool(s.stable), bool(s.converged),
                              float(s.residual_norm), np.asarray(s.y))

    def _maximum(self):
        """(W mm, omega rad/mm, widths of the ok points evaluated) of the true maximum over the ok states
        (:func:`refine_maximum` on :meth:`samples`)."""
        if self._max is None:
            c = self.samples()
            W, om, pts = refine_maximum(self._f, self.slope, [s.width_mm for s in c],
                                        [s.omega_deg_per_mm * RAD_PER_DEG if s.ok else -np.inf for s in c],
                                        [s.ok for s in c])
            self._max = (W, om, tuple(p[0] for p in pts))
        return self._max

    def max_bend(self):
        """(omega_max deg/mm, W mm, P kPa): the most bend per unit length over the ok states of the width
        range (the true maximum of the sampled and refined curve, not assumed to be at the kink)."""
        W, om, _ = self._maximum()
        return om / RAD_PER_DEG, W, float(units.mpa_to_kpa(self.operating_mpa(W)))

    def narrowest_width(self, omega_req_deg_per_mm, what="requirement") -> OperatingPoint:
        """Narrowest W in range whose ok state at P_op(W) bends omega_req (deg/mm) or more; GloveDesignError
        (via :meth:`infeasible`) when none. ``what`` names the requirement in messages.

        The first crossing of omega_max(W) = omega_req (:func:`first_crossing` on the sampled curve with the
        true maximum added) is bracketed by :func:`softjax.core.roots.bracketed_root` (each evaluation one
        Newton solve, warm-started from the nearest ok width solved so far), then, where P_op = P_limit,
        finished by Newton on the augmented system (:func:`width_for_bend`), whose jax.grad gives the
        reported sensitivities.
        """
        req = float(omega_req_deg_per_mm) * RAD_PER_DEG
        W_max, om_max, _ = self._maximum()
        if om_max < req:
            raise self.infeasible(omega_req_deg_per_mm, what)
        pts = [(s.width_mm, s.omega_deg_per_mm * RAD_PER_DEG if s.ok else -np.inf, s.ok)
               for s in self.curve()]  # the samples and the refined points, the maximum among them
        found = first_crossing(self._f, pts, req)
        if found is None:  # cannot happen: the maximum is an ok point reaching req
            raise self.infeasible(omega_req_deg_per_mm, what)
        W, kind = found
        if kind == "end":
            return self.point(W, limited_by="width_min")
        if kind == "boundary":
            return self.point(W, limited_by="ok_boundary")
        if self.operating_mpa(W) < self.p_limit:  # past the kink: P_op depends on W, no fixed-P finish
            return self.point(W, RAD_PER_DEG / self.slope(W), 0.0, "requirement")
        P = self.p_limit
        # the finish starts a little off the bracketed root: a start already within the solver tolerance
        # would take no Newton step and leave W* accurate to that tolerance only, not to round-off
        guess = np.concatenate([[W * (1.0 + _FINISH_OFFSET)], self._near(W)])
        (W_star, ws), (g_om, g_p) = width_and_gradient(req, P, self.base, guess, self.opts)
        W_star = float(W_star)
        if not (bool(ws.state.ok) and abs(W_star - W) <= 1e-6):
            raise ConvergenceError(f"width solve for {what} did not converge (bracketed root W = "
                                   f"{W:.10g} mm, Newton finish {W_star:.10g} mm, residual "
                                   f"{float(ws.state.residual_norm):.2e}, ok {bool(ws.state.ok)})")
        dw_dp_kpa = float(g_p) / units.KPA_PER_MPA  # mm/MPa -> mm/kPa
        return self.point(W_star, float(g_om) * RAD_PER_DEG, dw_dp_kpa, "requirement", y0=ws.state.y)

    def infeasible(self, omega_req_deg_per_mm, what) -> GloveDesignError:
        om_max, Wm, Pm = self.max_bend()
        return GloveDesignError(
            f"{what} needs a bend per unit length of {omega_req_deg_per_mm:.4g} deg/mm, but the most any "
            f"width in [{self.w_lo:g}, {self.w_hi:g}] mm gives below ballooning (margin {self.margin:g}) "
            f"within {float(units.mpa_to_kpa(self.p_limit)):g} kPa is {om_max:.4g} deg/mm "
            f"(W = {Wm:.4g} mm, P = {Pm:.4g} kPa; the true maximum of omega(W, P_op(W)) over the stable "
            f"states, kink at W = {self.kink():.4g} mm)",
            needed=float(omega_req_deg_per_mm), achievable=om_max, width_mm=Wm, pressure_kpa=Pm)


# ------------------------------------------------------------------------------------------------
# The glove
# ------------------------------------------------------------------------------------------------


class FingerDesign(NamedTuple):
    """name; required_omega_deg_per_mm and governing_joint; own (narrowest) OperatingPoint; op: the
    OperatingPoint used (= own, or the shared width's); layout (:class:`softjax.glove.layout.Layout`);
    spec (:class:`softjax.glove.file.FingerSpec`); max_bending_lengths_mm (n,): the largest bending
    segment allowed over each joint (mm; the file's for rule "fixed", derived for rule "source")."""

    name: str
    required_omega_deg_per_mm: float
    governing_joint: str
    own: OperatingPoint
    op: OperatingPoint
    layout: Layout
    spec: object
    max_bending_lengths_mm: tuple = ()


class ThumbDesign(NamedTuple):
    """Plain bending actuator: length_mm, bend_deg = omega * length, op (OperatingPoint)."""

    length_mm: float
    bend_deg: float
    op: OperatingPoint


class GloveTiming(NamedTuple):
    """Seconds of a glove design, measured by :func:`design_glove` around the calls (the numerical
    results carry none): ``twist_thumb``, the twisting thumb's least squares (glove.json's
    ``thumb_twist.optimiser.wall_s``; None without a twisting thumb)."""

    twist_thumb: float | None = None


class GloveDesign(NamedTuple):
    """spec (GloveSpec); fingers (FingerDesign, ...); thumb (ThumbDesign or None); shared_width_mm (None
    when widths are per finger); max_bend: (omega_max deg/mm, W mm, P kPa), the true maximum over the
    range; curve: the sampled omega_max(W) (:class:`CurveSample`, ...); kink_mm: where m P_crit = P_limit;
    bending_length_rule ("fixed" | "source"); max_bending_length_mm: the glove-wide largest bending segment
    (the file's for "fixed", ceil(largest angle / omega) for "source"); joint_max_lengths_mm: {joint name:
    mm} the source rule's per-joint maxima ({} for "fixed"); twist_thumb: the twisting thumb
    (:class:`softjax.glove.thumb.TwistThumbDesign`) when the file gives thumb twist targets, else None;
    timing: the run's :class:`GloveTiming` (seconds measured by :func:`design_glove`)."""

    spec: object
    fingers: tuple
    thumb: object
    shared_width_mm: float | None
    max_bend: tuple
    curve: tuple = ()
    kink_mm: float | None = None
    bending_length_rule: str = "fixed"
    max_bending_length_mm: float | None = None
    joint_max_lengths_mm: dict = {}
    twist_thumb: object = None
    timing: GloveTiming = GloveTiming()


def designer_for(spec) -> TextileDesigner:
    """A :class:`TextileDesigner` for a :class:`softjax.glove.file.GloveSpec`."""
    base = tx.make_params(width=spec.width_range_mm[0], length=spec.length_mm, thickness=spec.thickness_mm,
                          top=spec.top, bottom=spec.bottom)
    return TextileDesigner(base, spec.pressure_limit_kpa, spec.width_range_mm, spec.balloon_margin,
                           spec.definition, getattr(spec, "width_samples", WIDTH_SAMPLES))


def required_bend(finger, rule="fixed", omega_deg_per_mm=None):
    """(omega_req deg/mm, governing joint name) of a :class:`softjax.glove.file.FingerSpec`.

    Rule "fixed": max_j psi_j / L_max,j (L_max,j the finger's ``max_bending_lengths_mm``). Rule "source":
    the given ``omega_deg_per_mm`` (deg/mm); the governing joint is the one with the largest angle (it sets
    the source's L_max).
    """
    if rule == "source":
        if omega_deg_per_mm is None:
            raise ValueError("bending_length_rule 'source' needs the bend per unit length (deg/mm)")
        return float(omega_deg_per_mm), finger.joint_names[int(np.argmax(finger.joint_angles_deg))]
    ratios = [a / L for a, L in zip(finger.joint_angles_deg, finger.max_bending_lengths_mm)]
    j = int(np.argmax(ratios))
    return ratios[j], finger.joint_names[j]


def source_max_lengths(fingers, omega_deg_per_mm):
    """The source's rule (thesis B.5) for the maximum bending length: the largest required angle over the
    bend per unit length at the pressure limit, rounded up to whole mm.

    Parameters
    ----------
    fingers : sequence of :class:`softjax.glove.file.FingerSpec`
    omega_deg_per_mm : float
        Bend per unit length at the operating (pressure-limit) point, deg/mm.

    Returns
    -------
    (L_max, per_joint)
        L_max = ceil(max over every joint of every finger of psi / omega) (mm) and {joint name:
        ceil(max over the fingers of that joint's angle / omega)} (mm).
    """
    per = {}
    for f in fingers:
        for n, a in zip(f.joint_names, f.joint_angles_deg):
            per[n] = max(per.get(n, 0.0), a)
    # round(.., 9) first: a ratio that is a whole number up to round-off is not rounded up to the next mm
    ceil = lambda a: float(math.ceil(round(a / float(omega_deg_per_mm), 9)))  # noqa: E731
    per = {n: ceil(a) for n, a in per.items()}
    return max(per.values()), per


def design_glove(spec, shared_width: bool | None = None,
                 designer: TextileDesigner | None = None, progress=None) -> GloveDesign:
    """Design every finger (and the thumb) of ``spec``; ``shared_width`` overrides the file's option.

    ``progress``: a callable taking one line (e.g. ``print``) for progress on every wait (compiling the
    textile solves, sampling the width curve, refining its maximum, each finger's width), with the
    elapsed time; None: silent. It changes nothing computed (the same solves in the same order)."""

    d = designer or designer_for(spec)
    t_start = time.perf_counter()
    d.progress = progress
    try:
        if progress is not None:  # the first solves, in the order the search would make them anyway
            with Heartbeat(progress, "compiling the textile solves (first run; cached afterwards): "
                           "ballooning pressure, kink, pressure ramp at the narrowest width",
                           "compiled and solved in {s:.1f} s", short="compiling"):
                d.kink()
                d._lower_state()
            d.samples()
            with Heartbeat(progress, "refining the maximum of omega(W, P_op(W)) (implicit derivatives; "
                           "compiles on the first run)", "maximum refined in {s:.1f} s", short="refining"):
                d.curve()
        return _design_glove(spec, shared_width, d, progress, t_start)
    finally:
        d.progress = None


def _design_glove(spec, shared_width, d, progress, t_start) -> GloveDesign:
    shared = spec.shared_width if shared_width is None else bool(shared_width)
    rule = getattr(spec, "bending_length_rule", "fixed")
    omega_given = getattr(spec, "bend_per_length_deg_per_mm", None)
    own = []
    for f in spec.fingers:
        req, joint = required_bend(f, rule, omega_given)
        j = f.joint_names.index(joint)
        if rule == "source":
            what = f"finger '{f.name}' ({req:g} deg/mm, the file's bend per unit length)"
        else:
            what = (f"finger '{f.name}', joint {joint} ({f.joint_angles_deg[j]:g} deg over at most "
                    f"{f.max_bending_lengths_mm[j]:g} mm)")
        try:
            with Heartbeat(progress, f"finger {f.name}: narrowest width for {req:.4g} deg/mm ({joint})",
                           None, short="solving"):
                own.append((req, joint, d.narrowest_width(req, what)))
            if progress is not None:
                progress(f"  finger {f.name}: width W = {own[-1][2].width_mm:.4f} mm "
                         f"({time.perf_counter() - t_start:.1f} s elapsed)")
        except GloveDesignError as exc:
            exc.finger, exc.joint = f.name, joint
            raise
    W_shared = max(o[2].width_mm for o in own) if shared else None
    if shared:
        governing = max(own, key=lambda o: o[2].width_mm)[2]
        op_shared = d.point(W_shared, governing.dW_domega, governing.dW_dplimit, governing.limited_by,
                            y0=governing.y)
    if rule == "source":  # one bend per unit length at the limit for the whole glove: the widest finger's
        widest = op_shared if shared else max((o[2] for o in own), key=lambda o: o.width_mm)
        omega_src = widest.omega_deg_per_mm
        L_glove, per_joint = source_max_lengths(spec.fingers, omega_src)
    else:
        L_glove, per_joint = spec.max_bending_length_mm, {}
    fingers = []
    for f, (req, joint, op_own) in zip(spec.fingers, own):
        op = op_shared if shared else op_own
        lay = layout(f.link_lengths_mm, f.joint_angles_deg, f.joint_names, op.omega_deg_per_mm,
                     spec.min_straight_length_mm)
        lmax = tuple(per_joint[n] for n in f.joint_names) if rule == "source" else f.max_bending_lengths_mm
        fingers.append(FingerDesign(f.name, req, joint, op_own, op, lay, f, lmax))
    thumb = None
    if spec.thumb_length_mm is not None:
        op = op_shared if shared else d.point(d.w_lo)
        thumb = ThumbDesign(spec.thumb_length_mm, op.omega_deg_per_mm * spec.thumb_length_mm, op)
    twist, twist_s = None, None
    targets = getattr(spec, "thumb_targets", None)
    if targets is not None:
        # on use: only a glove with a twisting thumb needs it
        from softjax.glove.thumb import design_twist_thumb

        op = op_shared if shared else d.point(d.w_lo)
        with Heartbeat(progress, "thumb: wale angles and lengths by least squares (implicit derivatives "
                       "through the textile solves; compiles on the first run)",
                       "thumb designed in {s:.1f} s", short="thumb"):
            t0 = time.perf_counter()
            twist = design_twist_thumb(targets, d.base, op, d.opts)
            twist_s = time.perf_counter() - t0
    return GloveDesign(spec, tuple(fingers), thumb, W_shared, d.max_bend(), d.curve(), d.kink(), rule,
                       L_glove, per_joint, twist, GloveTiming(twist_s))
