"""The textile designer (docs/physics.md section 6, thesis B.5): :class:`TextileDesigner`, the narrowest width
of one textile actuator that bends a required omega_req within the pressure limit, and its operating point.

Bend per unit length omega(W, P) = psi/L (rad/mm) of the textile actuator (docs/physics.md section 4) at
width W (mm) and pressure P (MPa), differentiable in both through :func:`softjax.textile.solve` with a ``y0``
start (implicit; :mod:`softjax.glove.width`). It does not depend on L (section 4: L enters nowhere but as a
factor). The designer uses only the public :mod:`softjax.textile` contract (``Options``, ``solve``,
``limit_pressure``, ``solve_width``, the ``ok`` flag) and :func:`softjax.core.roots.bracketed_root`; the
1-D search tools are :mod:`softjax.glove.search`, the glove built on it :mod:`softjax.glove.design`.

* Operating pressure P_op(W) = min(P_limit, m P_crit(W)): the pressure limit, or a margin m <= 1 (file key
  ``balloon_margin``, default 0.95) times the ballooning pressure P_crit(W) of the chosen definition
  ("hoop" by default, as the source). The kink W_k is where m P_crit(W_k) = P_limit
  (:func:`softjax.core.roots.bracketed_root` on m P_crit(W) - P_limit).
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
     boundary of the ok states (bisection to 1e-8 mm) is the candidate; the largest candidate wins.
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
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from softjax import textile as tx
from softjax.core import units
from softjax.core.contract import raise_for
from softjax.core.errors import ConvergenceError, SoftjaxError
from softjax.core.roots import bracketed_root
from softjax.glove.search import first_crossing, refine_maximum
from softjax.glove.width import (
    bend_per_length,
    critical_and_gradient,
    omega_and_gradient,
    width_and_gradient,
    width_for_bend,
)

__all__ = ["GloveDesignError", "OperatingPoint", "CurveSample", "TextileDesigner", "bend_per_length",
           "width_for_bend", "width_and_gradient", "refine_maximum", "first_crossing", "N_RAMP",
           "WIDTH_SAMPLES"]

RAD_PER_DEG = float(units.deg_to_rad(1.0))


N_RAMP = 8  # pressure steps from 0 to the first operating pressure (warm start)
WIDTH_SAMPLES = 41  # default number of equally spaced widths sampling omega_max(W) (the kink is added)
_FINISH_OFFSET = 1e-6  # relative offset of the Newton finish's starting width from the bracketed root


class GloveDesignError(SoftjaxError, ValueError):
    """A finger's requirement cannot be met. finger, joint; needed and achievable bend per unit length
    (deg/mm); width_mm, pressure_kpa where the achievable maximum is reached."""

    def __init__(self, message, finger=None, joint=None, needed=None, achievable=None, width_mm=None,
                 pressure_kpa=None):
        super().__init__(message)
        self.finger, self.joint, self.needed, self.achievable = finger, joint, needed, achievable
        self.width_mm, self.pressure_kpa = width_mm, pressure_kpa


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
        (_, s), (d_w, d_p) = omega_and_gradient(jnp.asarray(W), jnp.asarray(P), self.base,
                                                jnp.asarray(self._near(W), float), self.opts)
        g = float(d_w)
        if P < self.p_limit:
            _, dc = critical_and_gradient(jnp.asarray(W), self.base, self.opts)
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
