"""The bending tube's equilibria in internal units (mm, MPa, rad): :func:`solve`, :func:`ramp`,
:func:`limit_pressure` and :func:`solve_batch`, pure, jittable (``opts`` static), vmappable and
differentiable (implicit differentiation in :func:`softjax.core.solver.solve`).

They assume validated input and flag (the status fields of :class:`BendState`, NaN) instead of raising;
the eager user-unit API that raises is :mod:`softjax.bending.api`.

Admissibility and the limit (section 3.3). No state reaches ``kappa_0`` (:func:`max_curvature`), where
the strain-limited side is compressed through zero stretch; the quadrature does not see that point, so
a root solve could "converge" beyond it. :func:`limit_pressure` samples ``P(kappa)`` on
``kappa in [0, (1 - kappa_margin) kappa_0]`` (the covered range) and refines a first maximum with
:func:`softjax.core.continuation.first_maximum`; normally there is none (``found = False``) and ``load``
is ``P`` at the end of the covered range. A state is ``admissible`` when its smallest stretch is
positive, ``kappa`` lies in the covered range and (with no maximum found) ``P <= load``; ``stable``
when ``dP/dkappa > 0``; below the limit when no maximum was found or the state is stable and before it.

Root solve. The residual is ``(P(kappa) - P) / mu_bar`` and the unknown
``u = -log(1 - kappa / kappa_0)`` (:func:`softjax.bending.model.curvature_of_unknown`), so no Newton
iterate can pass ``kappa_0``: in ``y = kappa Ri`` (the code before issue 11) a Newton step could jump
past it and "converge" on a quadrature artefact (800 kPa at the thesis geometry, or moderate
pressures at small ``phi_bar`` where ``P(kappa)`` is concave). The start is the linearised
``P / P'(0)``, clamped to the covered range. The states of the old solve are unchanged to ~1e-14.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.bending.model import (
    OPTIONS,
    BendingParams,
    Options,
    Section,
    check_options,
    kappa_of_u,
    min_stretch,
    pressure_and_slope,
    section,
    section_pressure,
    section_residual,
    unknown_of_curvature,
    unknown_of_section_curvature,
)
from softjax.bending.starts import cold_guess, guess_from_samples, start_curvatures
from softjax.core.continuation import LimitPoint, first_maximum
from softjax.core.contract import jit_with_options, ok_flag
from softjax.core.solver import attach as _attach
from softjax.core.solver import solve as _root_solve

__all__ = ["BendState", "RTOL", "solve", "ramp", "limit_pressure", "solve_batch"]


class BendState(NamedTuple):
    """Equilibrium of the bending tube (internal units); fields gain a leading axis when batched.

    Attributes
    ----------
    kappa : jax.Array
        Curvature, rad/mm.
    min_stretch : jax.Array
        Smallest axial stretch in the section (:func:`min_stretch`), dimensionless.
    converged, residual_norm, iterations, stable, admissible, ok : jax.Array
        The contract's status fields (:data:`softjax.core.contract.STATUS_FIELDS`); the residual is
        ``(P(kappa) - P) / mu_bar``.
    """

    kappa: jax.Array
    min_stretch: jax.Array
    converged: jax.Array
    residual_norm: jax.Array
    iterations: jax.Array
    stable: jax.Array
    admissible: jax.Array
    ok: jax.Array


class _Bounds(NamedTuple):
    """What a state is checked against: found (a pressure maximum exists), kappa_lim (curvature at it,
    inf if none), kappa_cov (end of the covered range) and p_cov (largest pressure there when no
    maximum was found, else inf)."""

    found: jax.Array
    kappa_lim: jax.Array
    kappa_cov: jax.Array
    p_cov: jax.Array


def _bounds(sec: Section, opts: Options, limit: LimitPoint | None) -> _Bounds:
    k_cov = sec.kappa_0 * (1.0 - opts.kappa_margin)  # admissible_curvature
    if limit is None:
        return _Bounds(jnp.asarray(False), jnp.asarray(jnp.inf), k_cov, section_pressure(sec, k_cov))
    found = jnp.asarray(limit.found, bool)
    return _Bounds(found, jnp.where(found, limit.control, jnp.inf),
                   jnp.where(found, k_cov, jnp.minimum(k_cov, limit.control)),
                   jnp.where(found, jnp.inf, limit.load))


def _sample(sec: Section, opts: Options):
    """``P(kappa)`` and ``dP/dkappa`` at ``kappa_0 (1 - margin^t)``, ``t`` equally spaced in [0, 1]:
    equally spaced in ``-log(1 - kappa/kappa_0)``, dense where P rises steeply; the last sample is the
    covered end. Returns (kappas, loads, slopes), each (n_limit,); one pass of the compact
    value-and-slope kernel (:func:`softjax.bending.model.pressure_and_slope`) per sample. The sample
    curvatures do not depend on the fibre angles (nor does the elastomer part of the section), so under
    ``vmap`` over angles only the fibre terms are evaluated per angle."""
    frac = 1.0 - float(opts.kappa_margin) ** np.linspace(0.0, 1.0, int(opts.n_limit))
    kappas = sec.kappa_0 * frac
    loads, slopes = jax.vmap(lambda k: pressure_and_slope(sec, k))(kappas)
    return kappas, loads, slopes


def _no_limit() -> LimitPoint:
    nan = jnp.asarray(jnp.nan)
    return LimitPoint(jnp.asarray(False), nan, nan, jnp.full((1,), jnp.nan))


def _slope(sec: Section, kappa):
    """``dP/dkappa`` (MPa mm) at ``kappa`` (one forward-mode pass through the compact integrand)."""
    return jax.jvp(lambda k: section_pressure(sec, k), (kappa,), (jnp.ones_like(kappa),))[1]


RTOL = 1e-9
"""Rounding allowance (relative) of the covered-range comparisons, here and in the eager refusals."""


def _in_range(params, kappa, b: _Bounds):
    return jnp.isfinite(kappa) & (min_stretch(params, kappa) > 0) & (kappa <= b.kappa_cov * (1.0 + RTOL))


def _solve_from(params: BendingParams, sec: Section, pressure, kappa_guess, opts: Options,
                b: _Bounds) -> BendState:
    """Newton from the curvature ``kappa_guess`` in ``u = -log(1 - kappa / kappa_0)``, then the status
    (``sec``: the :class:`Section` tables of ``params``)."""
    u0 = jax.lax.stop_gradient(unknown_of_curvature(params, kappa_guess))
    u0 = jnp.atleast_1d(jnp.where(jnp.isfinite(u0), u0, 0.0))  # a guess past a bound: straight start
    sol = _root_solve(section_residual, u0, (sec, pressure), opts.solver)
    kappa = kappa_of_u(sec.kappa_0, sec.kappa_rev, sol.y[0])
    stable = _slope(sec, jax.lax.stop_gradient(kappa)) > 0
    admissible = _in_range(params, kappa, b) & (pressure <= b.p_cov * (1.0 + RTOL))
    below = ~b.found | (stable & (kappa <= b.kappa_lim))
    return BendState(kappa, min_stretch(params, kappa), sol.converged, sol.residual_norm, sol.iterations,
                     stable, admissible, ok_flag(sol.converged, stable, admissible, below))


def solve(params: BendingParams, pressure, *, y0=None, limit: LimitPoint | None = None,
          opts: Options = OPTIONS) -> BendState:
    """Curvature ``kappa(P)`` at the internal pressure ``pressure`` (docs/physics.md section 3.2).

    Scalar root of ``(P(kappa) - P) / mu_bar`` in ``u = -log(1 - kappa / kappa_0)`` (every iterate
    below ``kappa_0``) through :func:`softjax.core.solver.solve`. Jittable (``opts`` static),
    vmappable; implicit derivatives of ``kappa`` w.r.t. ``params`` and ``pressure``. Assumes validated
    input (``P >= 0``).

    Parameters
    ----------
    params : BendingParams
    pressure : float
        Pressure, MPa (scalar).
    y0 : float, optional
        Starting curvature, rad/mm (a warm start); default the linearised ``P / P'(0)`` clamped to
        the covered range.
    limit : softjax.core.continuation.LimitPoint, optional
        :func:`limit_pressure` of ``params``: ``ok`` then also requires the state to lie before a found
        pressure maximum (stable and ``kappa <= limit.control``), and with none found ``P`` at most
        ``limit.load`` for ``admissible`` (the contract's rule, :mod:`softjax.core.contract`; as in
        :func:`ramp` and :func:`state`). Without it no maximum is searched (``below_limit`` is True:
        ``P(kappa)`` has none on the covered range for ordinary parameters, and the search costs
        several solves); admissibility (positive stretch, ``kappa`` and ``P`` inside the covered range)
        and stability are always checked.
    opts : Options
        Static configuration.

    Returns
    -------
    BendState
        Scalar fields; ``ok`` only for a converged, stable, admissible state (below the limit).
    """
    opts = check_options(opts)
    pressure = jnp.asarray(pressure, dtype=float)
    sec = section(params, opts=opts)
    b = _bounds(sec, opts, limit)
    if y0 is None:
        guess = cold_guess(pressure, _slope(sec, jnp.zeros(())), b.kappa_cov)
    else:
        guess = jnp.minimum(jnp.reshape(jnp.asarray(y0, dtype=float), ()), b.kappa_cov)
    return _solve_from(params, sec, pressure, guess, opts, b)


def limit_pressure(params: BendingParams, *, opts: Options = OPTIONS) -> LimitPoint:
    """First maximum of ``P(kappa)`` on the covered range ``kappa in [0, (1 - kappa_margin) kappa_0]``.

    ``opts.n_limit`` samples (dense near ``kappa_0``), the first decrease refined as the root of
    ``dP/dkappa`` (:func:`softjax.core.continuation.first_maximum`). Jittable, vmappable.

    Parameters
    ----------
    params : BendingParams
    opts : Options

    Returns
    -------
    softjax.core.continuation.LimitPoint
        ``found``; ``control``: curvature at the maximum (rad/mm), or the end of the covered range when
        none was found; ``load``: the maximum pressure (MPa), or ``P`` at the end of the covered range
        (larger pressures give no admissible state); ``y``: ``(kappa,)`` there.
    """
    opts = check_options(opts)
    return _limit_search(section(params, opts=opts), opts)[0]


def _limit_search(sec: Section, opts: Options):
    """(LimitPoint, kappa samples, P samples, dP/dkappa samples, each (n_limit,)): :func:`limit_pressure`
    with the samples of ``P(kappa)`` it searched (which :func:`ramp` starts its states from); ``sec``
    the :class:`Section` tables of the parameters.

    Without a decrease among the samples (the ordinary case) no maximum can be found and the result
    is written down from the samples (``found = False``, ``load`` the largest sample, ``control`` the
    last one); only with a decrease :func:`softjax.core.continuation.first_maximum` refines it (in a
    gated loop that runs no trip otherwise, also under ``vmap``: its refinement loop would otherwise
    bisect a bracket that cannot contain a maximum, ~40 evaluations per angle). The refinement runs
    without derivatives; the load at the refined maximum is evaluated again outside it, so the limit's
    derivatives are those of :func:`first_maximum` with ``attach``."""
    kappas, loads, slopes = _sample(sec, opts)
    n = loads.shape[0]
    valid = jnp.cumprod(jnp.isfinite(loads).astype(jnp.int32)).astype(bool)
    has_dec = jnp.any((loads[1:] < loads[:-1]) & valid[1:])
    last = kappas[jnp.max(jnp.where(valid, jnp.arange(n), 0))]
    fixed = jax.lax.stop_gradient((sec, kappas, loads))

    def refine(c):
        # every input through the loop flag: XLA would otherwise hoist the loop-invariant refinement out
        # of the gated loop (and run it always)
        sec_, ks, ls = jax.tree_util.tree_map(lambda x: jnp.where(c[0], x, jnp.nan), fixed)

        def load_of_control(k):
            return section_pressure(sec_, k), jnp.atleast_1d(k), jnp.asarray(True)

        def attach(k, y):
            return section_pressure(sec_, k), jnp.atleast_1d(k)

        lp = first_maximum(load_of_control, ks, ls, jnp.isfinite(ls), n_bisect=int(opts.n_bisect),
                           attach=attach, y_like=jnp.zeros(1))
        return jnp.asarray(False), lp.found, lp.control

    _, found, ctl = jax.lax.while_loop(lambda c: c[0], refine,
                                       (has_dec, jnp.asarray(False), jax.lax.stop_gradient(last)))
    found = found & has_dec
    control = jnp.where(found, ctl, last)
    load = jnp.where(found, section_pressure(sec, jnp.where(found, ctl, last)),
                     jnp.max(jnp.where(valid, loads, -jnp.inf)))
    return LimitPoint(found, control, load, jnp.atleast_1d(control)), kappas, loads, slopes


class _Cell(NamedTuple):
    """What the map solve of one state carries (no derivatives): the unknown ``u`` and the status."""

    u: jax.Array
    converged: jax.Array
    residual_norm: jax.Array
    iterations: jax.Array
    stable: jax.Array


def _check_start(sec: Section, pressure, kappa, opts: Options) -> _Cell:
    """One evaluation of the model at the start ``kappa``: ``converged`` is the solver's test
    (``|(P(kappa) - P) / mu_bar| <= tol``, finite), ``stable`` the sign of ``dP/dkappa`` there, and the
    state is the start plus one Newton step in ``u`` (the polishing step of
    :func:`softjax.core.solver.solve`: a converged start is within ``tol`` of the root, the step
    brings it to rounding)."""
    p, dp = pressure_and_slope(sec, kappa)
    r = (p - pressure) / sec.mu_bar
    u = unknown_of_section_curvature(sec, kappa)
    dk_du = jnp.where(kappa >= 0, sec.kappa_0 - kappa, kappa + sec.kappa_rev)
    du = r * sec.mu_bar / (dp * dk_du)
    rn = jnp.abs(r)
    conv = (rn <= opts.solver.tol) & jnp.isfinite(rn) & jnp.isfinite(du)
    return _Cell(jnp.where(conv, u - du, u), conv, rn, jnp.ones((), jnp.int32), dp > 0)


def _ramp_states(params: BendingParams, sec: Section, pressures, opts: Options, b: _Bounds,
                 samples) -> BendState:
    """States of :func:`ramp` (with the limit search's ``samples``): every start from
    :func:`start_curvatures`, checked by one model evaluation (:func:`_check_start`); a state whose
    start does not pass the solver's test is solved by :func:`softjax.core.solver.solve` from the
    Hermite start of the samples (:func:`guess_from_samples`), exactly as before, in a loop gated on
    such a state (no trip, also under ``vmap``, when every start passes). Derivatives: the implicit ones
    of :func:`softjax.core.solver.solve` (:func:`softjax.core.solver.attach` at the found root)."""
    kappas, loads, slopes = samples
    sec0 = jax.lax.stop_gradient(sec)
    P0 = jax.lax.stop_gradient(pressures)
    starts = start_curvatures(sec0, *jax.lax.stop_gradient((kappas, loads, slopes)), P0,
                               jax.lax.stop_gradient(b.kappa_cov))
    cells = jax.vmap(lambda P, k: _check_start(sec0, P, k, opts))(P0, starts)

    def fallback(c):
        todo, cur = c
        # every input through the loop flag: XLA would otherwise hoist the loop-invariant solves out of
        # the gated loop (and run them always)
        ks, ls, ss, k_cov, sec_, ps = jax.tree_util.tree_map(
            lambda x: jnp.where(todo, x, jnp.nan),
            jax.lax.stop_gradient((kappas, loads, slopes, b.kappa_cov, sec0, P0)))

        def one(P):
            g = guess_from_samples(ks, ls, ss, P, k_cov)
            u0 = unknown_of_section_curvature(sec_, g)
            u0 = jnp.atleast_1d(jnp.where(jnp.isfinite(u0), u0, 0.0))
            sol = _root_solve(section_residual, u0, (sec_, P), opts.solver)
            kappa = kappa_of_u(sec_.kappa_0, sec_.kappa_rev, sol.y[0])
            return _Cell(sol.y[0], sol.converged, sol.residual_norm, sol.iterations, _slope(sec_, kappa) > 0)

        old = jax.vmap(one)(ps)
        keep = cur.converged
        return jnp.asarray(False), jax.tree_util.tree_map(lambda a, o: jnp.where(keep, a, o), cur, old)

    _, cells = jax.lax.while_loop(lambda c: c[0], fallback, (~jnp.all(cells.converged), cells))

    def finish(P, cell):
        u = _attach(section_residual, jnp.atleast_1d(cell.u), (sec, P))
        kappa = kappa_of_u(sec.kappa_0, sec.kappa_rev, u[0])
        admissible = _in_range(params, kappa, b) & (P <= b.p_cov * (1.0 + RTOL))
        below = ~b.found | (cell.stable & (kappa <= b.kappa_lim))
        return BendState(kappa, min_stretch(params, kappa), cell.converged, cell.residual_norm,
                         cell.iterations, cell.stable, admissible,
                         ok_flag(cell.converged, cell.stable, admissible, below))

    return jax.vmap(finish)(pressures, cells)


def ramp(params: BendingParams, pressures, *, opts: Options = OPTIONS):
    """States along ascending pressures on the loaded branch, with the limit point.

    With ``opts.check_limit`` (default) every state starts from the limit search's samples of
    ``P(kappa)`` interpolated at its pressure, all pressures at once. Without it, a warm-started
    ``lax.scan``: the first state starts as :func:`solve` does, later ones from the secant through
    the last two good (converged, admissible) states (after one good state: the larger of its
    curvature and the linearised start). Starts are clamped to the covered range. Jittable,
    vmappable; each state equals :func:`solve` with ``limit=`` the returned limit point, to the
    solver tolerance.

    Parameters
    ----------
    params : BendingParams
    pressures : array_like, shape (m,)
        Ascending pressures, MPa.
    opts : Options
        With ``opts.check_limit = False`` no maximum is searched and the returned LimitPoint is
        ``(False, nan, nan, nan)``.

    Returns
    -------
    states : BendState
        Fields of shape (m,); states past the limit or outside the covered range are flagged.
    limit : softjax.core.continuation.LimitPoint
        As :func:`limit_pressure`.
    """
    opts = check_options(opts)
    pressures = jnp.asarray(pressures, dtype=float)
    sec = section(params, opts=opts)
    if opts.check_limit:
        # the limit search samples P(kappa) along the branch: every state starts from those samples
        # interpolated at its pressure, all pressures at once
        lp, kappas, loads, slopes = _limit_search(sec, opts)
        b = _bounds(sec, opts, lp)
        return _ramp_states(params, sec, pressures, opts, b, (kappas, loads, slopes)), lp
    lp = _no_limit()
    b = _bounds(sec, opts, None)
    slope0 = _slope(sec, jnp.zeros(()))

    def step(carry, P):
        k1, p1, k2, p2, n_ok = carry
        cold = cold_guess(P, slope0, b.kappa_cov)
        dp = p1 - p2
        use = (n_ok >= 2) & (dp != 0)
        secant = k1 + (k1 - k2) * ((P - p1) / jnp.where(use, dp, 1.0))
        guess = jnp.where(use & jnp.isfinite(secant), secant, jnp.maximum(k1, cold))
        guess = jnp.minimum(jnp.where(n_ok == 0, cold, guess), b.kappa_cov)
        st = _solve_from(params, sec, P, guess, opts, b)
        good = st.converged & st.admissible
        new = (jnp.where(good, st.kappa, k1), jnp.where(good, P, p1), jnp.where(good, k1, k2),
               jnp.where(good, p1, p2), n_ok + good.astype(jnp.int32))
        return new, st

    zero = jnp.zeros(())
    _, states = jax.lax.scan(step, (zero, zero, zero, zero, jnp.asarray(0, jnp.int32)), pressures)
    return states, lp


def _batch_leaf(x, base_ndim, n):
    x = jnp.asarray(x, dtype=float)
    return x if x.ndim > base_ndim else jnp.broadcast_to(x, (n,) + x.shape)


@functools.partial(jax.jit, static_argnames=("batch_size", "opts"))
def solve_batch(params: BendingParams, pressure, *, batch_size: int = 16, opts: Options = OPTIONS,
                limit: LimitPoint | None = None) -> BendState:
    """Many independent :func:`solve` calls (jitted).

    Parameters
    ----------
    params : BendingParams
        A leaf is per state if it has a leading (N,) axis (``alpha`` (N, n_fam)), else shared.
    pressure : array_like, shape (N,)
        Pressures, MPa.
    batch_size : int
        ``lax.map`` over chunks of this many vmapped solves (on CPU chunks of ~16 are several times
        faster than one vmap over everything: the while loops stop per chunk).
    opts : Options
    limit : softjax.core.continuation.LimitPoint, optional
        One limit point shared by every state (as in :func:`solve`; only for shared params).

    Returns
    -------
    BendState
        Fields of shape (N,).
    """
    pressure = jnp.asarray(pressure, dtype=float)
    n = pressure.shape[0]
    pb = BendingParams(*(_batch_leaf(x, 1 if name == "alpha" else 0, n)
                         for name, x in zip(BendingParams._fields, params)))
    return jax.lax.map(lambda a: solve(a[0], a[1], opts=opts, limit=limit), (pb, pressure),
                       batch_size=batch_size)


# Each function of the contract is jitted as a whole (``opts`` static): called eagerly (a notebook,
# a script) it is one compiled program per (opts, shapes), reused for every new parameter value,
# never op-by-op dispatch; inside other jitted code it simply inlines.
solve = jit_with_options(solve, Options)
ramp = jit_with_options(ramp, Options)
limit_pressure = jit_with_options(limit_pressure, Options)
