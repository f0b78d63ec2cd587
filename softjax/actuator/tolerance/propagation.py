"""Propagation of the tolerances through the forward chain: the perturbed design's measures, the
linearised propagation and the Monte Carlo propagation, their spread statistics and the sensitivity
table. Pure JAX numerics (the compiled programs) and NumPy results in typed containers; no timing
(:mod:`softjax.actuator.tolerance.analysis` times the calls) and no JSON (:mod:`softjax.reports.tolerance`).

docs/physics.md section 5.8; the method is described in the package docstring
(:mod:`softjax.actuator.tolerance`).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.actuator.chain import joint_names, link_matrix, link_names, measures
from softjax.actuator.optimise import compiled
from softjax.actuator.problem import link_residuals, safe_responses
from softjax.actuator.segments import lines, response_table
from softjax.actuator.tolerance.spec import Components
from softjax.core import units
from softjax.core.cache import Program, memo, memoised

LINEARISED = "tolerance_linearised"
"""Name of the linearised propagation's compiled program."""
MONTE_CARLO = "tolerance_monte_carlo"
"""Name of the Monte Carlo propagation's compiled program."""


def boundary_matrix(actuator) -> np.ndarray:
    """(n_links, n_seg - 1) 0/1 matrix: winding k (between segments k and k + 1) lies in the link that
    holds the end of segment k and the start of segment k + 1 (none before the first joint when links
    start there)."""
    A = link_matrix(actuator)
    n = A.shape[1]
    return np.array([[1.0 if A[r, k] > 0 and A[r, k + 1] > 0 else 0.0 for k in range(n - 1)]
                     for r in range(A.shape[0])]).reshape(A.shape[0], n - 1)


class Perturbed(NamedTuple):
    """Measures of a perturbed design: links (N, n_links) mm; bends, twists (N, n_joints) deg;
    ok (N,) every state ok; residuals (m,) of the ``"links"`` objective (penalty where not ok)."""

    links: jnp.ndarray
    bends: jnp.ndarray
    twists: jnp.ndarray
    ok: jnp.ndarray
    residuals: jnp.ndarray


def measures_of(delta, problem, alpha, l0, pressures, table=None) -> Perturbed:
    """Every measure at every configuration of the design perturbed by ``delta``. Pure JAX.

    Parameters
    ----------
    delta : array (d,)
        Perturbation, user units, in :func:`~softjax.actuator.tolerance.spec.components` order (deg, mm,
        mm, fraction, fraction).
    problem : Problem
        The design problem (layout, models, targets, weights).
    alpha : array (n_seg,)
        The design's fibre angles, rad.
    l0 : array (n_seg,)
        Its initial lengths (every segment), mm.
    pressures : array (N,)
        Its configuration pressures, MPa.

    table : ResponseTable row, optional
        The perturbed design's responses solved beforehand (:func:`perturbed_table`; first
        derivatives only), else solved here.

    Returns
    -------
    Perturbed
        Non-ok states are replaced by the unloaded state before use (as in the design), so every
        value is finite; read them only where ``ok``.
    """
    act = problem.actuator
    a, l_act, w, scale = perturbed(delta, act, alpha, l0)
    P = jnp.asarray(pressures, float)
    resp, ok = safe_responses(problem, a, P, scale, table)
    ell, psi, theta = jax.vmap(lambda r: lines(problem.models, act, a, r, l_act))(resp)
    m = jax.vmap(lambda e, p, th: measures(act, e, p, th))(ell, psi, theta)
    links = m.links + (jnp.asarray(boundary_matrix(act)) @ w)[None, :]
    r = link_residuals(problem, links, m.bends, m.twists, ok, P)
    return Perturbed(links, units.rad_to_deg(m.bends), units.rad_to_deg(m.twists), ok, r)


def perturbed(delta, actuator, alpha, l0):
    """The design perturbed by ``delta`` (user units, in
    :func:`~softjax.actuator.tolerance.spec.components` order): fibre angles (n_seg,)
    rad, actuator lengths (n_seg,) mm (winding taken up at the boundaries), windings (n_seg - 1,) mm
    and the relative modulus factors (n_seg,) (elastomer or bending modulus). Pure JAX."""
    n = len(actuator.kinds)
    delta = jnp.asarray(delta, float)
    da, dl, w = delta[:n], delta[n:2 * n], delta[2 * n:3 * n - 1]
    se, sb = delta[3 * n - 1], delta[3 * n]
    a = jnp.asarray(alpha, float) + units.deg_to_rad(da)
    wz = jnp.concatenate([jnp.zeros(1), w, jnp.zeros(1)])
    l_act = jnp.asarray(l0, float) + dl - 0.5 * (wz[:-1] + wz[1:])
    bend = jnp.array([k == "bending" for k in actuator.kinds])
    return a, l_act, w, jnp.where(bend, 1.0 + sb, 1.0 + se)


def perturbed_table(problem, deltas, alpha, pressures, derivatives: bool = True):
    """The responses of the designs perturbed by each of ``deltas`` (S, d), one flat batch of solves
    (:func:`softjax.actuator.segments.response_table`, with ``derivatives`` w.r.t. angle, pressure and
    modulus for a linearisation). Pure JAX."""
    act = problem.actuator
    a, _, _, scale = jax.vmap(lambda d: perturbed(d, act, alpha, jnp.zeros_like(alpha)))(deltas)
    P = jnp.broadcast_to(jnp.asarray(pressures, float), (a.shape[0], jnp.shape(pressures)[0]))
    return response_table(problem.models, act, a, P, scale, derivatives)


def output_names(problem) -> list[tuple[str, str, str]]:
    """Per configuration, the (quantity, name, unit) of each output of :func:`flat_outputs`:
    ``("link", "base–MCP", "mm")``, ``("bend", "MCP", "deg")``, ``("twist", "MCP", "deg")``."""
    act = problem.actuator
    out = [("link", nm, "mm") for nm in link_names(act)] + [("bend", nm, "deg") for nm in joint_names(act)]
    out += [("twist", nm, "deg") for nm in joint_names(act)]
    return out


def flat_outputs(p: Perturbed):
    """(N, k) outputs per configuration: links (mm), bends (deg), twists (deg), k = n_links + 2 n_joints."""
    return jnp.concatenate([p.links, p.bends, p.twists], axis=-1)


def design_arrays(ev) -> tuple:
    """(alpha (n_seg,) rad, l0 (n_seg,) mm, pressures (N,) MPa) of a design (an Evaluation or anything
    with ``alpha``, ``l0``, ``pressures``), as JAX arrays: the compiled programs' design arguments."""
    return (jnp.asarray(ev.alpha, float), jnp.asarray(ev.l0, float), jnp.asarray(ev.pressures, float))


class Linearised(NamedTuple):
    """Linearised propagation: ``nominal`` (N, k) outputs at the mean perturbation, user units;
    ``jacobian`` (N, k, d) d(output)/d(delta); ``cov`` (N, k, k) J diag(sd^2) J^T; ``sd`` (N, k);
    ``ok`` (N,) at the mean."""

    nominal: np.ndarray
    jacobian: np.ndarray
    cov: np.ndarray
    sd: np.ndarray
    ok: np.ndarray


def program(problem, name, build, args):
    """``build(problem)`` (a function of ``args``) compiled ahead of time for ``args`` (their shapes),
    once per problem, name and shapes (:func:`softjax.actuator.optimise.compiled`); returns (callable of
    ``args``, True when this call compiled it, False when it was already compiled in this process).

    The program is a :class:`softjax.core.cache.Program` keyed by the problem's structure with its
    :meth:`~softjax.actuator.problem.Problem.values` as arguments (``build`` gets the problem carrying
    them traced), so a later process loads it from disk instead of tracing it again, and problems of
    equal structure share it."""
    shapes = tuple((tuple(np.shape(a)), str(jnp.asarray(a).dtype)) for a in args)
    fresh = not memoised((problem, (name, shapes)))
    key = (name, problem.structure())
    prog = memo(("tolerance_program", key), lambda: Program(
        lambda values, *a: build(problem.with_values(values))(*a), key, name))
    values = problem.values()
    exe = compiled(problem, (name, shapes), lambda: prog.compiled(values, *args))
    return (lambda *a: exe(values, *a)), fresh


def linearised_map(problem):
    """The linearised propagation's map ``(delta (d,), alpha, l0, P) -> (outputs (N, k), d outputs /
    d delta (N, k, d), ok (N,))`` of ``problem`` at the perturbation ``delta`` (the mean): the states
    and their first derivatives in one flat batch of solves (:func:`perturbed_table`), then
    ``jax.jacfwd`` of :func:`measures_of` through them (jit it)."""

    def f(delta, a, l0, P, row):
        p = measures_of(delta, problem, a, l0, P, row)
        return flat_outputs(p), p.ok

    def both(delta, a, l0, P):
        row = jax.tree_util.tree_map(lambda x: x[0], perturbed_table(problem, delta[None], a, P))
        J = jax.jacfwd(lambda d: f(d, a, l0, P, row)[0])(delta)
        y, ok = f(delta, a, l0, P, row)
        return y, J, ok

    return both


def linearised_args(ev, comps: Components) -> tuple:
    """The linearised program's arguments: the mean perturbation (d,) and :func:`design_arrays`."""
    return (jnp.asarray(comps.mean), *design_arrays(ev))


def linearised_program(problem, ev, comps: Components):
    """The compiled linearised propagation of ``problem`` for the design ``ev`` (:func:`program`:
    (callable of :func:`linearised_args`, whether this call compiled it))."""
    return program(problem, LINEARISED, linearised_map, linearised_args(ev, comps))


def linearised(problem, ev, comps: Components) -> Linearised:
    """Linearised propagation of the tolerances through the whole chain (see the package docstring).

    Parameters
    ----------
    problem : Problem
        The design problem.
    ev : Evaluation or anything with ``alpha`` (rad), ``l0`` (mm), ``pressures`` (MPa)
        The design.
    comps : Components
        The perturbation's components (:func:`~softjax.actuator.tolerance.spec.components`).

    Returns
    -------
    Linearised
        NumPy, user units.
    """
    fun, _ = linearised_program(problem, ev, comps)
    y, J, ok = jax.block_until_ready(fun(*linearised_args(ev, comps)))
    y, J, ok = np.asarray(y), np.asarray(J), np.asarray(ok)
    cov = np.einsum("nkd,d,nld->nkl", J, comps.sd**2, J)
    sd = np.sqrt(np.maximum(np.einsum("nkk->nk", cov), 0.0))
    return Linearised(y, J, cov, sd, ok)


class MonteCarlo(NamedTuple):
    """Monte Carlo propagation: ``deltas`` (S, d); ``outputs`` (S, N, k) user units; ``ok`` (S, N);
    ``residuals`` (S, m); ``feasible`` (S,) every state of every configuration ok."""

    deltas: np.ndarray
    outputs: np.ndarray
    ok: np.ndarray
    residuals: np.ndarray
    feasible: np.ndarray


def monte_carlo_map(problem):
    """The batched forward map ``(deltas (S, d), alpha, l0, P) -> (outputs (S, N, k), ok (S, N),
    residuals (S, m))`` of ``problem``: every sample's states in one flat batch of solves
    (:func:`perturbed_table`), then a ``jax.vmap`` of :func:`measures_of` (jit it)."""

    def one(delta, a, l0, P, row):
        p = measures_of(delta, problem, a, l0, P, row)
        return flat_outputs(p), p.ok, p.residuals

    def batch(deltas, a, l0, P):
        # every sample's states in one flat batch of solves, then the chain per sample
        table = perturbed_table(problem, deltas, a, P, derivatives=False)
        return jax.vmap(one, in_axes=(0, None, None, None, 0))(deltas, a, l0, P, table)

    return batch


def monte_carlo_args(ev, deltas) -> tuple:
    """The Monte Carlo program's arguments: the samples (S, d) and :func:`design_arrays`."""
    return (jnp.asarray(deltas, float), *design_arrays(ev))


def monte_carlo_program(problem, ev, deltas):
    """The compiled Monte Carlo propagation of ``problem`` for the design ``ev`` and samples of the
    shape of ``deltas`` (:func:`program`: (callable of :func:`monte_carlo_args`, whether this call
    compiled it))."""
    return program(problem, MONTE_CARLO, monte_carlo_map, monte_carlo_args(ev, deltas))


def monte_carlo(problem, ev, deltas) -> MonteCarlo:
    """Every sample of ``deltas`` (S, d) through the forward chain in one compiled call.

    Parameters
    ----------
    problem : Problem
        The design problem.
    ev : Evaluation or anything with ``alpha``, ``l0``, ``pressures``
        The design (internal units).
    deltas : array (S, d)
        Perturbations (:func:`~softjax.actuator.tolerance.spec.sample`), user units.

    Returns
    -------
    MonteCarlo
        NumPy.
    """
    fun, _ = monte_carlo_program(problem, ev, deltas)
    y, ok, r = jax.block_until_ready(fun(*monte_carlo_args(ev, deltas)))
    ok = np.asarray(ok, bool)
    return MonteCarlo(np.asarray(deltas), np.asarray(y), ok, np.asarray(r), np.all(ok, axis=1))


class Spread(NamedTuple):
    """Statistics of the feasible Monte Carlo samples: ``n_feasible``; ``mean``, ``sd``, ``p16``,
    ``p84``, ``p2_5``, ``p97_5`` (N, k) (NaN when fewer than 2 feasible samples); ``sq_error`` (S_f,)
    sum of squared residuals of each feasible sample; ``expected_sq_error``, ``rms_error``."""

    n_feasible: int
    mean: np.ndarray
    sd: np.ndarray
    p16: np.ndarray
    p84: np.ndarray
    p2_5: np.ndarray
    p97_5: np.ndarray
    sq_error: np.ndarray
    expected_sq_error: float
    rms_error: float


def spread(mc: MonteCarlo) -> Spread:
    """Spread statistics over the feasible samples only (an infeasible sample has no answer)."""
    Y, R = mc.outputs[mc.feasible], mc.residuals[mc.feasible]
    nf = int(Y.shape[0])
    nan = np.full(mc.outputs.shape[1:], np.nan)
    if nf < 2:
        return Spread(nf, nan, nan, nan, nan, nan, nan, np.zeros(0), float("nan"), float("nan"))
    q = np.percentile(Y, [16.0, 84.0, 2.5, 97.5], axis=0)
    e = np.sum(R * R, axis=1)
    return Spread(nf, Y.mean(0), Y.std(0, ddof=1), q[0], q[1], q[2], q[3], e, float(e.mean()),
                  float(np.sqrt(e.mean() / R.shape[1])))


class Contribution(NamedTuple):
    """One tolerance's contribution to an output: ``tolerance`` (its component name), ``label`` (user
    words), ``sd`` and ``sd_unit`` (its standard deviation, user units), ``effect`` = |J_ij| sd_j (the
    output moves by ± that for ± one sd of the tolerance, the others held; the output's unit)."""

    tolerance: str
    label: str
    sd: float
    sd_unit: str
    effect: float


class SensitivityRow(NamedTuple):
    """The ranked contributions to one output at one configuration: ``configuration`` (index),
    ``quantity``, ``name``, ``unit`` (:func:`output_names`), ``sd_linearised`` and ``contributions``
    (:class:`Contribution`, largest first)."""

    configuration: int
    quantity: str
    name: str
    unit: str
    sd_linearised: float
    contributions: tuple


def sensitivity(problem, lin: Linearised, comps: Components, top: int = 3) -> list[SensitivityRow]:
    """The tolerance contributions to every output, ranked: |J_ij| sd_j in the output's unit.

    Parameters
    ----------
    problem : Problem
        The design problem (names).
    lin : Linearised
        :func:`linearised` of the design.
    comps : Components
        The components (their sd, user units).
    top : int
        Contributions kept per output (largest first; only those with an effect above 0).

    Returns
    -------
    list of SensitivityRow
        One per configuration and output (twists left out by :func:`twist_left_out`).
    """
    names = output_names(problem)
    rows = []
    for c in range(lin.jacobian.shape[0]):
        for i, (q, nm, unit) in enumerate(names):
            if q == "twist" and twist_left_out(problem, lin, c, i):
                continue
            eff = np.abs(lin.jacobian[c, i]) * comps.sd
            order = np.argsort(-eff)[:top]
            rows.append(SensitivityRow(
                c, q, nm, unit, float(lin.sd[c, i]),
                tuple(Contribution(comps.names[j], comps.labels[j], float(comps.sd[j]), comps.units[j],
                                   float(eff[j])) for j in order if eff[j] > 0.0)))
    return rows


def twist_left_out(problem, lin: Linearised, c: int, i: int) -> bool:
    """A twist output left out: no twist targets and a twist that is rounding noise (< 1e-9 deg)."""
    return (problem.targets.twists_deg is None and abs(float(lin.nominal[c, i])) < 1e-9
            and float(lin.sd[c, i]) < 1e-9)
