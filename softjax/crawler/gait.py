"""Gait of the worm-like pipe crawler: a pressure schedule turned into end positions (Connolly 2018, ch. 3).

Segments rear to front: 1 rear anchor, 2 extender, 3 front anchor, 4 rotator (:mod:`softjax.crawler.grip`).
One cycle is the source's sequence, one segment's pressure changed per phase:

    0 anchor rear (inflate 1)   1 extend (inflate 2)   2 anchor front (inflate 3)
    3 release rear (vent 1)     4 contract extender (vent 2)   5 release front (vent 3)

and after the last cycle: anchor front, then inflate 4 (push the prongs forward and twist them).

Force model (quasi-static, rigid-plastic Coulomb resistances, massless-inertia). In a phase one
segment j changes length by dL. It pushes (or pulls) the body part behind it and the part ahead of it
with equal and opposite forces; each part resists with its capacity, the rear C_r = sum of F_hold of
the anchors engaged behind j, the front C_f = sum of those ahead of j plus ``load_n``, a Coulomb
resistance of the front end (a payload, an obstacle; large = front blocked). The weaker part moves,
the stronger stays; with C_r = C_f (in particular with no friction and no load at all) neither side
is preferred and the worm's centre of mass stays where it is (no external axial force), the masses
taken proportional to the reference lengths. Anchors inflate and vent off the wall (their length
changes while free), the extender's recovery and the rotator are assumed to finish; the power stroke
of the extender is force-limited: it extends until its force F(e) = F_b (1 - e/s) has fallen to
min(C_r, C_f), so e = s max(0, 1 - min(C_r, C_f)/F_b). An engaged anchor in the moving part slips.

Distance per cycle (both ends agree; the worm returns to its rest shape). With d_i = (1 -
lambda_i) L_i the length lost by anchor i on inflation and e the realised stroke:

* load_n > 0 smaller than both holding forces (the issue's "ample friction"): d = e - d_3, with
  e = s (1 - load_n / F_b): the free stroke minus the front anchor's length change (the rear
  anchor's contraction is undone on release while the front one holds);
* load_n = 0 and both anchors touching: d = s - (L_1 d_1 / 2 + (L_3 / 2 + L_4) d_3) / sum L (the free
  phases 0 and 5 keep the centre of mass);
* mu = 0 (no grip): d = 0 for every load (tested);
* front blocked (load_n > F_b): the rear anchor slips in the power stroke by s (1 - F_hold,1 / F_b)
  exactly when F_hold,1 < F_b.

All expressions are piecewise exact (``jnp.where``/``maximum``), so the distance is differentiable
away from the switching thresholds (gradients tested against central differences).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.crawler.grip import GripSetup, Mechanics, mechanics

__all__ = ["PHASES", "FINAL", "Cycle", "cycle", "distance_per_cycle", "grip_margin", "cycles_for",
           "timeline", "LOAD_MAX_N"]

PHASES = ("anchor rear", "extend", "anchor front", "release rear", "contract extender", "release front")
"""Phases of one cycle (the source's sequence)."""
FINAL = ("anchor front", "extend prongs")
"""Phases after the last cycle: hold the front, push and twist the prongs."""
LOAD_MAX_N = 1.0e6  # a larger load is clipped to it (a blocked front; keeps every term finite)
# phase -> (segment, engaged anchors during the phase as (rear, front), segment pressurised after it)
_TABLE = {"anchor rear": (0, (0, 0), 1), "extend": (1, (1, 0), 1), "anchor front": (2, (1, 0), 1),
          "release rear": (0, (0, 1), 0), "contract extender": (1, (0, 1), 0),
          "release front": (2, (0, 0), 0)}
_FINAL_TABLE = {"anchor front": (2, (0, 0), 1), "extend prongs": (3, (0, 1), 1)}


class Cycle(NamedTuple):
    """One cycle (internal units, mm and N), phase ends in the order of :data:`PHASES` (+ :data:`FINAL`
    where asked).

    x_rear : (n,) rear-end position, mm (start 0); lengths : (n, 4) segment lengths, mm;
    slip : (n, 2) slip of the (rear, front) anchor in each phase, mm (signed, + forward);
    on : (n, 4) segment pressurised after each phase (0/1); stroke : realised extender stroke e, mm;
    distance : distance per cycle d, mm (front = rear advance); capacities : (n, 2) (C_r, C_f), N.
    """

    x_rear: jax.Array
    lengths: jax.Array
    slip: jax.Array
    on: jax.Array
    stroke: jax.Array
    distance: jax.Array
    capacities: jax.Array


def _step(x, l, j, new, engaged, cap, load, L):
    """Apply one phase: segment j to length ``new``; returns (x_rear, lengths, slip (2,), (C_r, C_f))."""
    dl = new - l[j]
    anchor_at = (0, 2)
    c = [engaged[k] * cap[k] for k in range(2)]
    c_r = sum(c[k] for k in range(2) if anchor_at[k] < j) + 0.0
    c_f = sum(c[k] for k in range(2) if anchor_at[k] > j) + load
    M = jnp.sum(L)
    w_centre = (jnp.sum(L[j + 1:]) + 0.5 * L[j]) / M  # share of -dL taken by the rear end (centroid kept)
    share = jnp.where(c_r > c_f, 0.0, jnp.where(c_r < c_f, 1.0, w_centre))
    dx = -dl * share
    slip = jnp.stack([
        engaged[k] * (dx if anchor_at[k] < j else dx + dl) for k in range(2)])
    return x + dx, l.at[j].set(new), slip, jnp.stack([c_r, c_f])


def cycle(mech: Mechanics, setup: GripSetup, load_n=0.0, final: bool = False) -> Cycle:
    """One gait cycle from rest with the rear end at 0 (pure, jittable, differentiable).

    Parameters
    ----------
    mech : Mechanics
        From :func:`softjax.crawler.grip.mechanics`.
    setup : GripSetup
        Lengths (mm) of the segments.
    load_n : float
        Coulomb resistance of the front end, N (>= 0; values above :data:`LOAD_MAX_N` are clipped).
    final : bool
        Append the :data:`FINAL` phases (static).

    Returns
    -------
    Cycle
    """
    L = jnp.asarray(setup.lengths, float)
    load = jnp.minimum(jnp.asarray(load_n, float), LOAD_MAX_N)
    cap = mech.f_hold
    eng = mech.touches.astype(float)
    fb = mech.f_block
    x, l = jnp.asarray(0.0), L
    xs, ls, slips, ons, caps = [], [], [], [], []
    on = jnp.zeros(4)
    e = jnp.asarray(0.0)
    names = list(PHASES) + (list(FINAL) if final else [])
    for i, name in enumerate(names):
        j, (g1, g3), after = (_FINAL_TABLE[name] if i >= len(PHASES) else _TABLE[name])
        engaged = (g1 * eng[0], g3 * eng[1])
        if name == "extend":
            c_r, c_f = engaged[0] * cap[0], load  # the only engaged anchor is behind the extender
            resist = jnp.minimum(c_r, c_f)
            e = mech.stroke * jnp.clip(1.0 - resist / jnp.where(fb > 0, fb, 1.0), 0.0, 1.0)
            e = jnp.where(fb > 0, e, mech.stroke)
            new = L[1] + e
        elif name == "contract extender":
            new = L[1]
        elif name == "extend prongs":
            new = mech.lam_rot * L[3]
        elif j in (0, 2):
            k = j // 2
            new = jnp.where(after == 1, mech.lam_anchor[k] * L[j], L[j])
        x, l, s, cc = _step(x, l, j, new, engaged, cap, load, L)
        on = on.at[j].set(float(after))
        xs.append(x), ls.append(l), slips.append(s), ons.append(on), caps.append(cc)
    d = xs[len(PHASES) - 1]
    return Cycle(jnp.stack(xs), jnp.stack(ls), jnp.stack(slips), jnp.stack(ons), e, d, jnp.stack(caps))


def distance_per_cycle(alpha, pressure, setup: GripSetup, load_n=0.0):
    """Distance per cycle, mm, of the design (fibre angles ``alpha`` (4,) rad, pressures (4,) MPa)."""
    return cycle(mechanics(alpha, pressure, setup), setup, load_n).distance


def grip_margin(mech: Mechanics):
    """Smallest anchor margin min_i F_hold,i / F_b - 1 (-): >= 0 means each anchor alone can stall the
    extender's blocked push (the worst case, a blocked front), so no anchor ever slips in the power
    stroke."""
    return jnp.min(mech.f_hold) / jnp.maximum(mech.f_block, 1e-12) - 1.0


def cycles_for(distance_mm: float, pipe_length_mm: float, worm_length_mm: float):
    """Whole cycles that bring the front end from ``worm_length_mm`` (rear end at the entrance) to
    ``pipe_length_mm``; None when the worm does not advance (distance <= 0)."""
    need = max(pipe_length_mm - worm_length_mm, 0.0)
    if distance_mm <= 1e-12:
        return None if need > 0 else 0
    return int(math.ceil(need / distance_mm - 1e-9))


class Timeline(NamedTuple):
    """Eager time series of the gait for figures (:func:`timeline`); NumPy, user units.

    Attributes
    ----------
    t : ndarray (n,)
        Time, s (``phase_s`` per phase).
    pressure_kpa : ndarray (n, 4)
        Segment pressures, kPa, rear to front.
    x_rear, x_front : ndarray (n,)
        Positions of the rear and front ends along the pipe, mm.
    lengths : ndarray (n, 4)
        Segment lengths, mm.
    phase : list of str (n,)
        The phase each sample belongs to (``"rest"`` first).
    slipping : ndarray (n,) bool
        An engaged anchor moves in the sample's phase.
    prong_fraction : ndarray (n,)
        Share of the rotator's twist reached (0..1).
    ends_t : ndarray (phases,)
        Times of the exact phase ends, s.
    ends_rear, ends_front : ndarray (phases,)
        End positions at the phase ends, mm.
    ends_phase : list of str (phases,)
        The phases' names.
    ends_slipping : list of bool (phases,)
        An engaged anchor slips in that phase.
    """

    t: np.ndarray
    pressure_kpa: np.ndarray
    x_rear: np.ndarray
    x_front: np.ndarray
    lengths: np.ndarray
    phase: list
    slipping: np.ndarray
    prong_fraction: np.ndarray
    ends_t: np.ndarray
    ends_rear: np.ndarray
    ends_front: np.ndarray
    ends_phase: list
    ends_slipping: list


def timeline(mech: Mechanics, setup: GripSetup, pressure_kpa, load_n=0.0, cycles: int = 3,
             phase_s: float = 1.0, sub: int = 1) -> Timeline:
    """Eager time series of the gait for figures: ``cycles`` cycles then the :data:`FINAL` phases.

    Within a phase the one changing segment's pressure ramps linearly; positions and lengths are
    interpolated linearly between the exact phase ends (``sub`` samples per phase).

    Returns
    -------
    Timeline
    """
    cyc = jax.tree_util.tree_map(np.asarray, cycle(mech, setup, load_n, final=True))
    L = np.asarray(setup.lengths, float)
    Pk = np.asarray(pressure_kpa, float)
    d = float(cyc.distance)
    n6 = len(PHASES)
    ends = []  # (name, x_rear, lengths, on, slipping)
    for c in range(cycles):
        for i in range(n6):
            ends.append((PHASES[i], c * d + cyc.x_rear[i], cyc.lengths[i], cyc.on[i],
                         bool(np.any(np.abs(cyc.slip[i]) > 1e-9))))
    for i in range(n6, n6 + len(FINAL)):  # cyc.x_rear[i] already holds one cycle's advance
        ends.append((FINAL[i - n6], (cycles - 1) * d + cyc.x_rear[i], cyc.lengths[i], cyc.on[i],
                     bool(np.any(np.abs(cyc.slip[i]) > 1e-9))))
    t, P, xr, ln, ph, sl, pf = [0.0], [np.zeros(4)], [0.0], [L.copy()], ["rest"], [False], [0.0]
    prev = (0.0, L.copy(), np.zeros(4))
    for k, (name, x, lengths, on, slipping) in enumerate(ends):
        for s in range(1, sub + 1):
            f = s / sub
            t.append((k + f) * phase_s)
            P.append(Pk * (prev[2] + f * (on - prev[2])))
            xr.append(prev[0] + f * (x - prev[0]))
            ln.append(prev[1] + f * (lengths - prev[1]))
            ph.append(name)
            sl.append(slipping)
            pf.append(f if name == "extend prongs" else (1.0 if pf[-1] >= 1.0 else 0.0))
        prev = (x, lengths, on)
    ln = np.array(ln)
    xr = np.array(xr)
    et = phase_s * np.arange(1, len(ends) + 1)
    er = np.array([e[1] for e in ends])
    ef = er + np.array([np.sum(e[2]) for e in ends])
    return Timeline(t=np.array(t), pressure_kpa=np.array(P), x_rear=xr, x_front=xr + ln.sum(axis=1),
                    lengths=ln, phase=ph, slipping=np.array(sl), prong_fraction=np.array(pf),
                    ends_t=et, ends_rear=er, ends_front=ef, ends_phase=[e[0] for e in ends],
                    ends_slipping=[e[4] for e in ends])
