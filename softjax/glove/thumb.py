"""The glove's twisting thumb (docs/physics.md section 6.5): each thumb segment's wale angle and length by
gradient-based least squares, against thumb targets that twist.

A thumb textile actuator is a chain B_1, S_1, B_2, ..., B_n, S_n (first link from the first joint; with
n + 1 target links a leading straight S_0 is added, first link from the base) at the glove's width W and
operating pressure P: every bending segment B_j has its own reference length L_j and its TOP knit laid
with its wale at the angle w_j from the axis (the bottom knit keeps its wale along the axis). The top
drives the twist (docs/physics.md section 4.7): at the glove's operating point a 10 deg top wale twists
the segment about 0.55 deg/mm, a 10 deg bottom wale alone -0.01 deg/mm, both together slightly less than
the top alone; the bottom stays the strain-limiting layer along the axis.

Per segment, one textile solve at (W, P, w_j) warm-started from the glove's operating state
(:func:`softjax.textile.solve`, implicit derivatives w.r.t. the wale angle) gives the bend and the twist
per unit reference length, omega(w_j) and t(w_j) (both independent of L, section 4): psi_j = omega L_j,
tau_j = t L_j. The straight gaps follow from the target links as in the finger layout (section 6):
S_j = link_j - L_j/2 - L_(j+1)/2 (>= 0; a negative gap is clipped to 0 and the link then misses). The
pieces are composed into a 3-D chain (:func:`softjax.glove.chain.compose`: a segment bends and twists
at once, a helix).

Measures (docs/physics.md section 5.2, as the elastomer designs): links along the line between the
joints (the middles of the bending segments), the bend psi_j at each joint, the twist before each joint
= the twist accumulated up to it, sum_(i<j) tau_i + tau_j/2 (a twisting bending segment twists up to
its middle; with no twist in the bending segments this is section 5.2's twist). Objective: sum of the
squared weighted errors r = (w_link (links - links*), w_bend (bends - bends*), w_twist (twists -
twists*)) at ONE configuration, the last (closed) one of the targets: the textile thumb works at one
pressure, the glove's operating pressure, so the earlier (partly closed) configurations are not matched.

Variables: the wale angles w_j in the file's range (default [-30, 30] deg) and the lengths L_j in the
file's range (default [10, 30] mm), through a logistic box transform; the least-squares solver is
:func:`softjax.core.optim.least_squares` (trust-region Levenberg-Marquardt, forward-mode Jacobians through
the implicit textile solves), several starts batched. The plain bending thumb compared against has every
wale at 0 and the finger rule's lengths L_j = psi*_j / omega(0) (section 6) clipped to the length range.
"""

from __future__ import annotations

from functools import cache
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax import textile as tx
from softjax.core import units
from softjax.core.optim import least_squares, residual_and_jacobian
from softjax.glove.chain import compose

__all__ = ["ThumbModel", "ThumbShape", "ThumbErrors", "ThumbEval", "TwistThumbDesign", "rates", "shape",
           "residual", "objective", "evaluate", "design_twist_thumb", "STARTS_DEG"]

RAD_PER_DEG = float(units.deg_to_rad(1.0))
STARTS_DEG = (0.0, -15.0, 15.0)
"""The starting wale angles (deg, every segment alike) of the batched least-squares starts."""


class ThumbModel(NamedTuple):
    """The textile the thumb is cut from, at the glove's operating point (a pytree, internal units):
    ``base`` (softjax.textile.Params at the glove's width; its top_wale is replaced per segment),
    ``pressure`` (MPa) and ``y0`` (6,), the operating state (warm start of every segment's solve)."""

    base: tx.Params
    pressure: jax.Array
    y0: jax.Array


class ThumbShape(NamedTuple):
    """A thumb chain (internal units: mm, rad): ``links`` (n or n + 1,), ``bends`` (n,), ``twists`` (n,)
    the measures; ``omega``, ``twist_rate`` (n,) rad per mm of reference length; ``lengths`` (n,) and
    ``gaps`` (n or n + 1,) mm; ``joints`` (n, 3) and ``tip`` (3,) mm; ``ok`` (n,) each segment's textile
    state ok."""

    links: jax.Array
    bends: jax.Array
    twists: jax.Array
    omega: jax.Array
    twist_rate: jax.Array
    lengths: jax.Array
    gaps: jax.Array
    joints: jax.Array
    tip: jax.Array
    ok: jax.Array


NOT_OK_PENALTY = 1.0e3
"""Residual of every entry while a segment's textile state is not ok (larger than any ok residual)."""


def rates(wale, model: ThumbModel, opts: tx.Options = tx.Options()):
    """(omega, twist rate, ok), each (n,): the bend and the twist per unit reference length (rad/mm) of
    segments whose top knit's wale lies at ``wale`` (n,) rad; vmapped textile solves, differentiable
    (implicitly) in ``wale`` and ``model``. The knits lie at angles, so the textile is always solved
    with its twist (``opts.twist`` set True whatever the caller's options say: the fingers' untwisted
    system would flag every such state)."""
    opts = opts._replace(twist=True)

    def one(w):
        p = model.base._replace(top_wale=w)
        s = tx.solve(p, model.pressure, y0=model.y0, opts=opts)
        return tx.bend_per_length(p.W, s.y), s.twist_per_L, s.ok

    return jax.vmap(one)(jnp.asarray(wale, float))


def shape(wale, lengths, target_links, model: ThumbModel, opts: tx.Options = tx.Options()) -> ThumbShape:
    """The thumb chain of wale angles ``wale`` (n,) rad and bending lengths ``lengths`` (n,) mm, the gaps
    set by ``target_links`` (n: from the first joint; n + 1: from the base), mm (module docstring).
    Pure JAX."""
    lengths = jnp.asarray(lengths, float)
    links_t = jnp.asarray(target_links, float)
    n = lengths.shape[0]
    base = links_t.shape[0] == n + 1
    om, tr, ok = rates(wale, model, opts)
    psi, tau = om * lengths, tr * lengths
    half = 0.5 * lengths
    nxt = jnp.concatenate([half[1:], jnp.zeros(1)])  # the next segment's half (none after the last)
    gaps = links_t[1:] - half - nxt if base else links_t - half - nxt
    if base:
        gaps = jnp.concatenate([links_t[:1] - half[:1], gaps])
    gaps = jnp.maximum(gaps, 0.0)
    z = jnp.zeros(n)
    # pieces: [S_0,] B_1, S_1, ..., B_n, S_n
    ell = jnp.stack([lengths, gaps[-n:]], axis=1).reshape(-1)
    ps = jnp.stack([psi, z], axis=1).reshape(-1)
    ta = jnp.stack([tau, z], axis=1).reshape(-1)
    if base:
        ell, ps, ta = (jnp.concatenate([a, b]) for a, b in
                       ((gaps[:1], ell), (jnp.zeros(1), ps), (jnp.zeros(1), ta)))
    pose = compose(ell, ps, ta)
    k0 = 1 if base else 0
    joints = pose.middles[k0 + 2 * jnp.arange(n)]
    links = half + gaps[-n:] + nxt
    if base:
        links = jnp.concatenate([gaps[:1] + half[:1], links])
    twists = jnp.cumsum(tau) - 0.5 * tau
    return ThumbShape(links, psi, twists, om, tr, lengths, gaps, joints, pose.points[-1], ok)


def residual(x, targets, weights, model: ThumbModel, opts: tx.Options = tx.Options()):
    """The weighted errors (module docstring) of the design ``x`` = (wale angles rad (n,), lengths mm
    (n,)).

    Parameters
    ----------
    x : array (2n,)
        Wale angles (rad) then bending lengths (mm).
    targets : (links mm, bends deg, twists deg)
        One configuration: (n or n + 1,), (n,), (n,).
    weights : array (3,)
        Per mm (links), per deg (bends), per deg (twists).
    model : ThumbModel
    opts : softjax.textile.Options
        Static.

    Returns
    -------
    array (2n or 2n + 1 + n,)
        Link errors (weighted, mm x 1/mm), then bend and twist errors (weighted, deg x 1/deg).
    """
    n = x.shape[0] // 2
    links_t, bends_t, twists_t = (jnp.asarray(a, float) for a in targets)
    s = shape(x[:n], x[n:], links_t, model, opts)
    w = jnp.asarray(weights, float)
    r = jnp.concatenate([w[0] * (s.links - links_t), w[1] * (s.bends / RAD_PER_DEG - bends_t),
                         w[2] * (s.twists / RAD_PER_DEG - twists_t)])
    # a segment without an ok textile state is no answer: its residuals are the penalty, never numbers
    return jnp.where(jnp.all(s.ok), r, NOT_OK_PENALTY * (1.0 + 0.0 * r))


def objective(x, targets, weights, model: ThumbModel, opts: tx.Options = tx.Options()):
    """f(x) = sum of the squared :func:`residual` (dimensionless); differentiable (implicit) in x."""
    r = residual(x, targets, weights, model, opts)
    return jnp.sum(r * r)


def _box(u, lo, hi):
    return lo + (hi - lo) * jax.nn.sigmoid(u)


def _unbox(x, lo, hi):
    f = np.clip((np.asarray(x, float) - lo) / (hi - lo), 1e-6, 1.0 - 1e-6)
    return np.log(f / (1.0 - f))


def _residual_u(u, lo, hi, targets, weights, model, opts):
    return residual(_box(u, lo, hi), targets, weights, model, opts)


@cache
def _jacobian(opts):
    """The compiled batched (J, r) of the boxed residual, one per Options (cached per process)."""
    return residual_and_jacobian(lambda u, lo, hi, t, w, m: _residual_u(u, lo, hi, t, w, m, opts))


_shape_jit = jax.jit(shape, static_argnames="opts")


class ThumbErrors(NamedTuple):
    """Max absolute errors against the targets: link_mm, bend_deg, twist_deg."""

    link_mm: float
    bend_deg: float
    twist_deg: float


class ThumbEval(NamedTuple):
    """One thumb, user units: wale_deg (n,), lengths_mm (n,), gaps_mm (n or n + 1,), links_mm, bends_deg,
    twists_deg (the measures), omega_deg_per_mm and twist_per_length_deg_per_mm (n,), joints_mm (n, 3),
    tip_mm (3,), errors (:class:`ThumbErrors`), ok (every segment's textile state ok)."""

    wale_deg: np.ndarray
    lengths_mm: np.ndarray
    gaps_mm: np.ndarray
    links_mm: np.ndarray
    bends_deg: np.ndarray
    twists_deg: np.ndarray
    omega_deg_per_mm: np.ndarray
    twist_per_length_deg_per_mm: np.ndarray
    joints_mm: np.ndarray
    tip_mm: np.ndarray
    errors: ThumbErrors
    ok: bool


class TwistThumbDesign(NamedTuple):
    """The twisting thumb: targets (:class:`softjax.glove.file.ThumbTargets`); op (the glove's
    OperatingPoint it works at); twisting and plain (:class:`ThumbEval`: the optimised thumb, and the
    plain bending thumb, wale 0 and the finger rule's lengths); status, converged, objective (sum r^2),
    iterations of the least squares. No timing: the caller measures the seconds
    (:func:`softjax.glove.design.design_glove`, ``GloveDesign.timing``)."""

    targets: object
    op: object
    twisting: ThumbEval
    plain: ThumbEval
    status: str
    converged: bool
    objective: float
    iterations: int


def model_for(base: tx.Params, op) -> ThumbModel:
    """The :class:`ThumbModel` of a glove textile ``base`` at an OperatingPoint ``op`` (its width,
    pressure and state)."""
    return ThumbModel(base._replace(W=jnp.asarray(float(op.width_mm))),
                      jnp.asarray(float(units.kpa_to_mpa(op.pressure_kpa))), jnp.asarray(op.y, float))


def evaluate(wale_deg, lengths_mm, targets, model: ThumbModel, opts: tx.Options = tx.Options()) -> ThumbEval:
    """A thumb of wale angles (deg) and lengths (mm) measured against ``targets`` (a ThumbTargets)."""
    wale = np.asarray(wale_deg, float)
    s = _shape_jit(jnp.asarray(wale * RAD_PER_DEG), jnp.asarray(lengths_mm, float),
                   jnp.asarray(targets.links_mm, float), model, opts=opts)
    a = lambda v: np.asarray(v, float)  # noqa: E731
    links, bends, twists = a(s.links), a(s.bends) / RAD_PER_DEG, a(s.twists) / RAD_PER_DEG
    err = ThumbErrors(float(np.max(np.abs(links - np.asarray(targets.links_mm)))),
                      float(np.max(np.abs(bends - np.asarray(targets.bends_deg)))),
                      float(np.max(np.abs(twists - np.asarray(targets.twists_deg)))))
    return ThumbEval(wale, a(s.lengths), a(s.gaps), links, bends, twists, a(s.omega) / RAD_PER_DEG,
                     a(s.twist_rate) / RAD_PER_DEG, a(s.joints), a(s.tip), err, bool(np.all(s.ok)))


def plain_lengths(targets, omega_deg_per_mm):
    """The finger rule's bending lengths psi*_j / omega (mm), clipped to the length range."""
    lo, hi = targets.length_range_mm
    return np.clip(np.asarray(targets.bends_deg, float) / float(omega_deg_per_mm), lo, hi)


def design_twist_thumb(targets, base: tx.Params, op, opts: tx.Options = tx.Options(),
                       max_iter: int = 60, progress=None) -> TwistThumbDesign:
    """Optimise the twisting thumb (module docstring) at the glove's operating point.

    Parameters
    ----------
    targets : softjax.glove.file.ThumbTargets
        Targets (one configuration), bounds and weights (user units).
    base : softjax.textile.Params
        The glove's textile (its W and top_wale are replaced).
    op : softjax.glove.designer.OperatingPoint
        The glove's operating point (width mm, pressure kPa, state y): the thumb works there.
    opts : softjax.textile.Options
        Static textile configuration (the glove's pressure definition; solved with ``twist=True``
        whatever it says, the fingers' untwisted system does not apply to knits at an angle).
    max_iter : int
        Iteration limit of the least squares.
    progress : callable, optional
        Progress lines of the least squares (:func:`softjax.core.optim.least_squares` ``verbose``).

    Returns
    -------
    TwistThumbDesign
    """
    model = model_for(base, op)
    n = len(targets.bends_deg)
    (wlo, whi), (llo, lhi) = targets.wale_range_deg, targets.length_range_mm
    lo = np.concatenate([np.full(n, wlo * RAD_PER_DEG), np.full(n, llo)])
    hi = np.concatenate([np.full(n, whi * RAD_PER_DEG), np.full(n, lhi)])
    L0 = plain_lengths(targets, op.omega_deg_per_mm)
    starts = [np.concatenate([np.full(n, np.clip(w, wlo, whi) * RAD_PER_DEG), L0]) for w in STARTS_DEG]
    U0 = np.stack([_unbox(x, lo, hi) for x in starts])
    tgt = tuple(jnp.asarray(v, float) for v in (targets.links_mm, targets.bends_deg, targets.twists_deg))
    args = (jnp.asarray(lo), jnp.asarray(hi), tgt, jnp.asarray(targets.weights, float), model)
    res = least_squares(None, U0, args=args, jacobian=_jacobian(opts), max_iter=max_iter, verbose=progress)
    b = int(res.best)
    x = np.asarray(_box(jnp.asarray(res.u[b]), jnp.asarray(lo), jnp.asarray(hi)))
    twisting = evaluate(x[:n] / RAD_PER_DEG, x[n:], targets, model, opts)
    plain = evaluate(np.zeros(n), L0, targets, model, opts)
    for name, e in (("twisting", twisting), ("plain", plain)):
        walls = ", ".join(f"{w:+.1f}" for w in e.wale_deg)
        if not e.ok:
            raise ValueError(f"thumb: the {name} thumb's textile states are not all ok at the glove's "
                             f"operating point (width {op.width_mm:.3f} mm, {op.pressure_kpa:.0f} kPa; "
                             f"wale angles {walls} deg): no thumb design there")
    return TwistThumbDesign(targets, op, twisting, plain, str(res.status[b]), bool(res.converged[b]),
                            float(res.value[b]), int(res.iterations))
