"""Anchoring mechanics of the worm-like pipe crawler (Connolly 2018, ch. 3; docs/physics.md sections 2, 5.6).

A four-segment worm in a pipe of radius R: segment 1 (rear anchor), 2 (extender), 3 (front anchor),
4 (rotator, one fibre family, turns two prongs). Every segment is a fibre-reinforced tube used only
through the public API of :mod:`softjax.tube`. Internal units mm, MPa, N, rad.

Anchor against the wall (the *sticking* reading of docs/physics.md section 5.6). The free anchor
inflates until its outer radius reaches R at the touch pressure P_touch (:func:`softjax.tube.touch_state`:
unknowns lambda_z, ri, tau, P_touch). Above P_touch the wall holds ro = R and the sticking contact
holds lambda_z and tau, so the deformation stays the touch state's; radial equilibrium, now with
sigma_rr(ro) = -p_w, reads (integral of the touch state) - P + p_w = 0, i.e.

    p_w = P - P_touch     (exact under sticking; p_w -> 0 as P -> P_touch, dp_w/dP = 1).

The closed-end axial balance then asks the wall for an extra axial force pi p_w R^2; the sticking
contact supplies it as a self-equilibrated friction distribution (zero resultant), which moves the
onset of partial slip but not the ultimate (rigid-sliding) holding force

    F_hold = mu p_w 2 pi R L_c,    L_c = contact_fraction lambda_touch L   (deformed contact length).

Below P_touch the anchor does not touch: p_w = 0, F_hold = 0, and its length follows the free state.

Extender: free stroke s = (lambda_z - 1) L at its pressure; blocked force F_b = -(axial force of the
blocked-extension state at lambda_z = 1) (:func:`softjax.tube.solve`, pushing positive). Against a
resisting end the extender's force falls from F_b at zero extension to 0 at the free stroke; softjax
uses the straight line F(e) = F_b (1 - e/s) between these two exact states (an assumption: the
blocked-extension force at intermediate lambda_z is close to linear for these strokes, see
:func:`force_line_error`). An engaged anchor slips when the force it must carry exceeds F_hold.

Rotator (one family): free stroke (lambda_z - 1) L and end twist tau lambda_z L (prong rotation).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp

from softjax import tube

__all__ = ["Mechanics", "GripSetup", "segment_params", "mechanics", "holding_force", "wall_pressure",
           "force_line_error", "N_SEG", "ROLES"]

N_SEG = 4
ROLES = ("anchor", "extender", "anchor", "rotator")
"""Segment roles, rear to front (the source's worm: 1 and 3 anchor, 2 extends, 4 extends and twists)."""


class GripSetup(NamedTuple):
    """Everything but the design variables (internal units; a pytree of floats and TubeParams).

    base2, base1 : TubeParams
        Tube parameters (geometry, materials) with two fibre families (+-alpha: anchors, extender) and
        with one family (the rotator); their ``alpha`` is replaced by the design's.
    R : float
        Pipe (inner) radius, mm.
    lengths : array (4,)
        Reference segment lengths, mm, rear to front.
    mu : float
        Coulomb friction coefficient between anchor and pipe wall (>= 0).
    contact_fraction : float
        Fraction of an anchor's deformed length in contact with the wall (0, 1].
    """

    base2: tube.Params
    base1: tube.Params
    R: float
    lengths: jax.Array
    mu: float
    contact_fraction: float


class Mechanics(NamedTuple):
    """Segment mechanics of one design (internal units). Anchor fields are (2,): (rear, front).

    lam_touch : lambda_z at the touch state; p_touch : touch pressure, MPa; p_wall : contact pressure
    at the operating pressure, MPa (0 when not touching); touches : bool; f_hold : holding force, N;
    lam_anchor : the anchor's stretch at its pressure (touch stretch when touching, else free);
    ro_anchor : free outer radius at the operating pressure, mm (not capped by the wall);
    lam_ext, stroke : extender free stretch and stroke (mm); f_block : extender blocked force at
    lambda_z = 1, N (pushing positive); ro_ext : extender outer radius, mm; lam_rot, stroke_rot (mm),
    twist_rot (rad, end twist tau lambda_z L), ro_rot (mm): the rotator; ok : every state converged,
    stable and admissible (the limit pressures are checked eagerly by the caller).
    """

    lam_touch: jax.Array
    p_touch: jax.Array
    p_wall: jax.Array
    touches: jax.Array
    f_hold: jax.Array
    lam_anchor: jax.Array
    ro_anchor: jax.Array
    lam_ext: jax.Array
    stroke: jax.Array
    f_block: jax.Array
    ro_ext: jax.Array
    lam_rot: jax.Array
    stroke_rot: jax.Array
    twist_rot: jax.Array
    ro_rot: jax.Array
    ok: jax.Array


def segment_params(setup: GripSetup, alpha):
    """TubeParams of the four segments for fibre angles ``alpha`` (4,), rad (magnitudes; the anchors
    and the extender get +-alpha, the rotator one family at +alpha)."""
    a = jnp.asarray(alpha, float)
    two = [setup.base2._replace(alpha=jnp.stack([a[i], -a[i]])) for i in range(3)]
    return (*two, setup.base1._replace(alpha=a[3:4]))


def wall_pressure(pressure, p_touch):
    """Contact pressure p_w = max(P - P_touch, 0), MPa (the sticking reading, module docstring)."""
    return jnp.maximum(pressure - p_touch, 0.0)


def holding_force(p_wall, R, lam_touch, length, mu, contact_fraction=1.0):
    """Ultimate axial holding force of an anchor, N: mu p_w 2 pi R (contact_fraction lambda_touch L).

    Parameters
    ----------
    p_wall : float
        Contact pressure, MPa.
    R : float
        Pipe radius, mm.
    lam_touch : float
        The anchor's axial stretch in contact (held from the touch state on).
    length : float
        Reference length of the anchor, mm.
    mu : float
        Friction coefficient (-).
    contact_fraction : float
        Share of the deformed length in contact (-).
    """
    return mu * p_wall * 2.0 * math.pi * R * contact_fraction * lam_touch * length


def _anchor(params, P, R, L, setup):
    free = tube.solve(params, P)
    t = tube.touch_state(params, R, y0=free, p0=P)
    touches = t.ok & (P > t.pressure) & (free.ro >= R)
    pw = jnp.where(touches, wall_pressure(P, t.pressure), 0.0)
    lam = jnp.where(touches, t.lambda_z, free.lambda_z)
    f = holding_force(pw, R, t.lambda_z, L, setup.mu, setup.contact_fraction)
    ok = free.ok & (t.ok | (free.ro < R))  # reaching the wall needs a converged touch state
    return t.lambda_z, t.pressure, pw, touches, f, lam, free.ro, ok


def mechanics(alpha, pressure, setup: GripSetup) -> Mechanics:
    """Mechanics of every segment (pure, jittable, differentiable w.r.t. ``alpha``, ``pressure``, setup).

    Parameters
    ----------
    alpha : array (4,)
        Fibre angles from the hoop direction, rad, rear to front (magnitudes, see :func:`segment_params`).
    pressure : array (4,)
        Operating pressures, MPa.
    setup : GripSetup

    Returns
    -------
    Mechanics
    """
    P = jnp.asarray(pressure, float)
    p1, p2, p3, p4 = segment_params(setup, alpha)
    L = setup.lengths
    pa = p1._replace(alpha=jnp.stack([p1.alpha, p3.alpha]))  # both anchors in one vmapped solve
    axes = p1._replace(**{f: None for f in p1._fields})._replace(alpha=0)
    stack = jax.vmap(lambda prm, p, ln: _anchor(prm, p, setup.R, ln, setup), in_axes=(axes, 0, 0))(
        pa, P[jnp.array([0, 2])], L[jnp.array([0, 2])])
    ext = tube.solve(p2, P[1])
    blk = tube.solve(p2, P[1], opts=tube.Options(mode="blocked_extension"), constraint=1.0)
    rot = tube.solve(p4, P[3])
    ok = jnp.all(stack[7]) & ext.ok & blk.ok & rot.ok
    return Mechanics(stack[0], stack[1], stack[2], stack[3], stack[4], stack[5], stack[6],
                     ext.lambda_z, (ext.lambda_z - 1.0) * L[1], -blk.force, ext.ro,
                     rot.lambda_z, (rot.lambda_z - 1.0) * L[3], rot.tau * rot.lambda_z * L[3], rot.ro, ok)


def force_line_error(params, pressure, n: int = 5):
    """How far the extender's true force-extension curve lies from the straight line of the model.

    Blocked-extension states at lambda_z = 1 + k (lambda_free - 1)/n, k = 0..n (eager).

    Returns
    -------
    float
        max |F_true(e) - F_b (1 - e/s)| / F_b over the samples (-).
    """
    free = tube.solve(params, pressure)
    opts = tube.Options(mode="blocked_extension")
    fb = -float(tube.solve(params, pressure, opts=opts, constraint=1.0).force)
    lam_f = float(free.lambda_z)
    worst = 0.0
    for k in range(n + 1):
        lam = 1.0 + k * (lam_f - 1.0) / n
        f = -float(tube.solve(params, pressure, opts=opts, constraint=lam, y0=free).force)
        worst = max(worst, abs(f - fb * (1.0 - k / n)) / fb)
    return worst
