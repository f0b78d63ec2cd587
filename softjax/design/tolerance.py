"""Fabrication tolerances: how far a built actuator's motion scatters, and designs that scatter less.

docs/physics.md section 5.8. A wound actuator never matches its recipe: fibre angles are laid by hand,
segment lengths are cut and wound with an error, the fibre windings between segments take up length,
and elastomer moduli vary from batch to batch. :class:`Tolerances` (the design file's ``[tolerances]``
table) describes these as independent random perturbations of a design, in user units:

* ``alpha[SEG]``: the fibre angle of every segment, deg (both families of a segment move together);
* ``length[SEG]``: the initial length of every segment, mm;
* ``winding[A|B]``: the length taken up by the fibre winding between consecutive segments A and B,
  mm. It is a short passive ring: it takes half its width from the active length of each neighbour
  and adds its full width, unstretched, unbent and untwisted, to the link it lies in (mean
  ``winding_mean_mm``: the recipe's boundaries carry no winding, so a mean offset is a bias);
* ``elastomer_mu``: the relative change of the wall modulus of every tube (extending, twisting,
  expanding) segment (one batch per actuator), fraction;
* ``bending_mu``: the relative change of the effective modulus of every bending segment, fraction.

Each is Gaussian (``*_sd_*`` keys: a standard deviation) or uniform (``*_bound_*`` keys: ± a half
width, standard deviation half width / sqrt(3)). The perturbation vector delta (d,) stacks them in
that order (:func:`components`). :func:`measures_of` maps delta to every link length (mm), bend and
twist angle (deg) at every configuration at the design's pressures, with the ``ok`` flags, through the
same forward chain as the design (responses with traced modulus factors,
:func:`softjax.design.segments.responses`), so:

* linearised propagation (:func:`linearised`): J = d(measures)/d(delta) by forward-mode
  differentiation at the mean of delta (exact implicit derivatives of the equilibrium solves),
  covariance J diag(sd^2) J^T per configuration;
* Monte Carlo (:func:`monte_carlo`): one jitted, vmapped call over S (>= 1000) samples; a sample is
  *feasible* when every state at every configuration is ``ok`` (converged, stable, admissible, below
  the limit pressure); infeasible samples are counted and left out of every spread statistic;
* the sensitivity table (:func:`sensitivity`): for every output, the contribution |J_ij| sd_j of each
  tolerance in user units, ranked;
* robust design (:class:`RobustProblem`): the residuals of K common-random-number samples divided by
  sqrt(K), so the unchanged least-squares optimiser minimises the sample-average squared error; or
  (``robust_mode = "stochastic"``) Adam on fresh samples every step (:mod:`softjax.design.stochastic`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.core import units
from softjax.design.chain import link_matrix, measures
from softjax.design.problem import PENALTY, LeastSquaresObjective, link_residuals, safe_responses
from softjax.design.segments import lines, response_table

#: quantities of a :class:`Tolerances`, their design-file key stem and unit
QUANTITIES = (
    ("alpha", "alpha", "deg"),
    ("length", "length", "mm"),
    ("winding", "winding", "mm"),
    ("elastomer_mu", "elastomer_mu", "rel"),
    ("bending_mu", "bending_mu", "rel"),
)
DISTRIBUTIONS = ("normal", "uniform")


@dataclass(frozen=True)
class Tolerances:
    """Fabrication tolerances of a design (user units; the design file's ``[tolerances]``).

    Attributes
    ----------
    alpha_deg : float or tuple of float (n_seg,)
        Spread of every segment's fibre angle, deg (default 1: hand-laid fibres).
    length_mm : float or tuple (n_seg,)
        Spread of every segment's initial length, mm (default 1).
    winding_mm : float or tuple (n_seg - 1,)
        Spread of the length each winding between consecutive segments takes up, mm (default 1).
    winding_mean_mm : float
        Mean of that length, mm (default 0: the recipe's boundaries as drawn).
    elastomer_mu_rel : float
        Relative spread of the tube segments' wall modulus, fraction (default 0.05).
    bending_mu_rel : float
        Relative spread of the bending segments' effective modulus, fraction (default 0.05).
    distributions : tuple of (str, str)
        ``(quantity, "normal" | "uniform")`` for each quantity of :data:`QUANTITIES`; a normal spread
        is a standard deviation, a uniform one a half width (default: all normal).
    samples : int
        Monte Carlo samples of an analysis (default 1000).
    seed : int
        Seed of the analysis samples (default 0).
    robust_samples : int
        Common-random-number samples K of the robust objective (default 8).
    robust_seed : int
        Seed of the robust samples (default 1: different from the analysis samples); of the
        ``"stochastic"`` mode's random key.
    robust_batch : int
        ``"stochastic"``: fresh samples per step (default 32).
    robust_steps : int
        ``"stochastic"``: optimiser steps (default 300).
    robust_learning_rate : float
        ``"stochastic"``: Adam's initial step size in the unconstrained design variables (default
        0.02; the bound transforms of :mod:`softjax.core.transforms`, radians of their sine).
    robust_schedule : str
        ``"stochastic"``: the step-size schedule over the steps, ``"cosine"`` (default),
        ``"exponential"`` or ``"constant"`` (:data:`ROBUST_SCHEDULES`).
    """

    alpha_deg: float | tuple = 1.0
    length_mm: float | tuple = 1.0
    winding_mm: float | tuple = 1.0
    winding_mean_mm: float = 0.0
    elastomer_mu_rel: float = 0.05
    bending_mu_rel: float = 0.05
    distributions: tuple = tuple((q, "normal") for q, _, _ in QUANTITIES)
    samples: int = 1000
    seed: int = 0
    robust_samples: int = 8
    robust_seed: int = 1
    robust_batch: int = 32
    robust_steps: int = 300
    robust_learning_rate: float = 0.02
    robust_schedule: str = "cosine"

    def distribution(self, quantity: str) -> str:
        """``"normal"`` or ``"uniform"`` for a quantity of :data:`QUANTITIES`."""
        return dict(self.distributions).get(quantity, "normal")

    def scaled(self, factor: float) -> Tolerances:
        """These tolerances with every spread (not the winding mean) multiplied by ``factor``."""
        import dataclasses

        def f(v):
            return tuple(factor * float(x) for x in v) if isinstance(v, tuple) else factor * float(v)

        return dataclasses.replace(
            self, alpha_deg=f(self.alpha_deg), length_mm=f(self.length_mm), winding_mm=f(self.winding_mm),
            elastomer_mu_rel=f(self.elastomer_mu_rel), bending_mu_rel=f(self.bending_mu_rel))

    def as_dict(self) -> dict:
        """JSON-ready description (user units)."""
        def v(x):
            return list(x) if isinstance(x, tuple) else float(x)

        return {
            "alpha_deg": v(self.alpha_deg), "length_mm": v(self.length_mm), "winding_mm": v(self.winding_mm),
            "winding_mean_mm": float(self.winding_mean_mm), "elastomer_mu_rel": float(self.elastomer_mu_rel),
            "bending_mu_rel": float(self.bending_mu_rel),
            "distributions": dict(self.distributions),
            "spread_is": "standard deviation (normal) or half width (uniform); sd = half width / sqrt(3)",
            "samples": int(self.samples), "seed": int(self.seed), "robust_samples": int(self.robust_samples),
            "robust_seed": int(self.robust_seed), "robust_batch": int(self.robust_batch),
            "robust_steps": int(self.robust_steps), "robust_learning_rate": float(self.robust_learning_rate),
            "robust_schedule": str(self.robust_schedule),
        }


class Components(NamedTuple):
    """The perturbation vector's components (d of them): ``names`` ("alpha[mcp]", ...), ``labels``
    (user words, "mcp's fibre angle"), ``units`` ("deg", "mm", "rel"), ``mean`` (d,), ``spread`` (d,) (sd
    or half width), ``uniform`` (d,) bool, ``sd`` (d,) standard deviations, user units."""

    names: tuple
    labels: tuple
    units: tuple
    mean: np.ndarray
    spread: np.ndarray
    uniform: np.ndarray
    sd: np.ndarray


def _per(value, n: int, what: str) -> np.ndarray:
    a = np.atleast_1d(np.asarray(value, float))
    if a.size == 1:
        return np.full(n, float(a[0]))
    if a.size != n:
        raise ValueError(f"tolerances.{what}: {a.size} values for {n} entries")
    return a


def components(tol: Tolerances, actuator) -> Components:
    """The components of the perturbation vector of ``actuator`` (module docstring order).

    Parameters
    ----------
    tol : Tolerances
        The spreads.
    actuator : Actuator
        The segment layout (n_seg segments, n_seg - 1 boundaries).

    Returns
    -------
    Components
        d = 3 n_seg + 1 components, user units.
    """
    segs = actuator.segments
    n = len(segs)
    names, labels, un, mean, spread, uni = [], [], [], [], [], []

    def add(q, nm, lab, unit, m, s):
        names.append(nm)
        labels.append(lab)
        un.append(unit)
        mean.append(m)
        spread.append(s)
        uni.append(tol.distribution(q) == "uniform")

    for s, v in zip(segs, _per(tol.alpha_deg, n, "alpha")):
        add("alpha", f"alpha[{s.name}]", f"{s.name}'s fibre angle", "deg", 0.0, v)
    for s, v in zip(segs, _per(tol.length_mm, n, "length")):
        add("length", f"length[{s.name}]", f"{s.name}'s length", "mm", 0.0, v)
    for k, v in enumerate(_per(tol.winding_mm, n - 1, "winding")):
        a, b = segs[k].name, segs[k + 1].name
        add("winding", f"winding[{a}|{b}]", f"the {a}/{b} winding", "mm", float(tol.winding_mean_mm), v)
    add("elastomer_mu", "elastomer_mu", "the elastomer modulus", "rel", 0.0, float(tol.elastomer_mu_rel))
    add("bending_mu", "bending_mu", "the bending modulus", "rel", 0.0, float(tol.bending_mu_rel))
    spread, uni = np.asarray(spread, float), np.asarray(uni, bool)
    sd = np.where(uni, spread / math.sqrt(3.0), spread)
    return Components(tuple(names), tuple(labels), tuple(un), np.asarray(mean, float), spread, uni, sd)


def sample(comps: Components, n: int, seed: int) -> np.ndarray:
    """``n`` perturbation vectors (n, d), user units: mean + sd z (normal) or mean + h u, u uniform in
    [-1, 1] (uniform); NumPy's PCG64 generator with ``seed``, so a seed gives the same samples."""
    rng = np.random.default_rng(seed)
    z = rng.standard_normal((n, len(comps.names)))
    u = rng.uniform(-1.0, 1.0, (n, len(comps.names)))
    return comps.mean + np.where(comps.uniform, comps.spread * u, comps.spread * z)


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
        Perturbation, user units, in :func:`components` order (deg, mm, mm, fraction, fraction).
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
    """The design perturbed by ``delta`` (user units, :func:`components`' order): fibre angles (n_seg,)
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
    (:func:`softjax.design.segments.response_table`, with ``derivatives`` w.r.t. angle, pressure and
    modulus for a linearisation). Pure JAX."""
    act = problem.actuator
    a, _, _, scale = jax.vmap(lambda d: perturbed(d, act, alpha, jnp.zeros_like(alpha)))(deltas)
    P = jnp.broadcast_to(jnp.asarray(pressures, float), (a.shape[0], jnp.shape(pressures)[0]))
    return response_table(problem.models, act, a, P, scale, derivatives)


def output_names(problem) -> list[tuple[str, str, str]]:
    """Per configuration, the (quantity, name, unit) of each output of :func:`flat_outputs`:
    ``("link", "base–MCP", "mm")``, ``("bend", "MCP", "deg")``, ``("twist", "MCP", "deg")``."""
    from softjax.design.recipe import joint_names, link_names

    act = problem.actuator
    out = [("link", nm, "mm") for nm in link_names(act)] + [("bend", nm, "deg") for nm in joint_names(act)]
    out += [("twist", nm, "deg") for nm in joint_names(act)]
    return out


def flat_outputs(p: Perturbed):
    """(N, k) outputs per configuration: links (mm), bends (deg), twists (deg), k = n_links + 2 n_joints."""
    return jnp.concatenate([p.links, p.bends, p.twists], axis=-1)


def _design(problem, ev):
    return (jnp.asarray(ev.alpha, float), jnp.asarray(ev.l0, float), jnp.asarray(ev.pressures, float))


class Linearised(NamedTuple):
    """Linearised propagation: ``nominal`` (N, k) outputs at the mean perturbation, user units;
    ``jacobian`` (N, k, d) d(output)/d(delta); ``cov`` (N, k, k) J diag(sd^2) J^T; ``sd`` (N, k);
    ``ok`` (N,) at the mean; ``wall_s`` seconds of the call (compiled); ``compile_s`` seconds spent
    compiling it here (0 when already compiled)."""

    nominal: np.ndarray
    jacobian: np.ndarray
    cov: np.ndarray
    sd: np.ndarray
    ok: np.ndarray
    wall_s: float
    compile_s: float


def _executable(problem, name, build, args):
    """``build(problem)`` (a function of ``args``) compiled ahead of time for ``args`` (their shapes),
    once per problem, name and shapes (:func:`softjax.design.optimise.compiled`); returns (callable of
    ``args``, seconds spent compiling here).

    The program is a :class:`softjax.core.cache.Program` keyed by the problem's structure with its
    :meth:`~softjax.design.problem.Problem.values` as arguments (``build`` gets the problem carrying
    them traced), so a later process loads it from disk instead of tracing it again, and problems of
    equal structure share it."""
    import time

    from softjax.core.cache import Program, memo, memoised
    from softjax.design.optimise import compiled

    shapes = tuple((tuple(np.shape(a)), str(jnp.asarray(a).dtype)) for a in args)
    cached = memoised((problem, (name, shapes)))
    key = (name, problem.structure())
    prog = memo(("tolerance_program", key), lambda: Program(
        lambda values, *a: build(problem.with_values(values))(*a), key, name))
    values = problem.values()
    t0 = time.perf_counter()
    exe = compiled(problem, (name, shapes), lambda: prog.compiled(values, *args))
    return (lambda *a: exe(values, *a)), 0.0 if cached else time.perf_counter() - t0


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


def linearised(problem, ev, comps: Components) -> Linearised:
    """Linearised propagation of the tolerances through the whole chain (see module docstring).

    Parameters
    ----------
    problem : Problem
        The design problem.
    ev : Evaluation or anything with ``alpha`` (rad), ``l0`` (mm), ``pressures`` (MPa)
        The design.
    comps : Components
        The perturbation's components (:func:`components`).

    Returns
    -------
    Linearised
        NumPy, user units.
    """
    import time

    args = (jnp.asarray(comps.mean), *_design(problem, ev))
    fun, compile_s = _executable(problem, "tolerance_linearised", linearised_map, args)
    t0 = time.perf_counter()
    y, J, ok = jax.block_until_ready(fun(*args))
    wall = time.perf_counter() - t0
    y, J, ok = np.asarray(y), np.asarray(J), np.asarray(ok)
    cov = np.einsum("nkd,d,nld->nkl", J, comps.sd**2, J)
    sd = np.sqrt(np.maximum(np.einsum("nkk->nk", cov), 0.0))
    return Linearised(y, J, cov, sd, ok, wall, compile_s)


class MonteCarlo(NamedTuple):
    """Monte Carlo propagation: ``deltas`` (S, d); ``outputs`` (S, N, k) user units; ``ok`` (S, N);
    ``residuals`` (S, m); ``feasible`` (S,) every state of every configuration ok; ``wall_s`` seconds
    of the one compiled call over all samples; ``compile_s`` seconds spent compiling it (0: reused)."""

    deltas: np.ndarray
    outputs: np.ndarray
    ok: np.ndarray
    residuals: np.ndarray
    feasible: np.ndarray
    wall_s: float
    compile_s: float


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


def monte_carlo(problem, ev, deltas) -> MonteCarlo:
    """Every sample of ``deltas`` (S, d) through the forward chain in one compiled call.

    Parameters
    ----------
    problem : Problem
        The design problem.
    ev : Evaluation or anything with ``alpha``, ``l0``, ``pressures``
        The design (internal units).
    deltas : array (S, d)
        Perturbations (:func:`sample`), user units.

    Returns
    -------
    MonteCarlo
        NumPy.
    """
    import time

    args = (jnp.asarray(deltas, float), *_design(problem, ev))
    fun, compile_s = _executable(problem, "tolerance_monte_carlo", monte_carlo_map, args)
    t0 = time.perf_counter()
    y, ok, r = jax.block_until_ready(fun(*args))
    wall = time.perf_counter() - t0
    ok = np.asarray(ok, bool)
    return MonteCarlo(np.asarray(deltas), np.asarray(y), ok, np.asarray(r), np.all(ok, axis=1), wall,
                      compile_s)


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


def sensitivity(problem, lin: Linearised, comps: Components, top: int = 3) -> list[dict]:
    """The tolerance contributions to every output, ranked: |J_ij| sd_j in the output's unit.

    Parameters
    ----------
    problem : Problem
        The design problem (names, pressures).
    lin : Linearised
        :func:`linearised` of the design.
    comps : Components
        The components (their sd, user units).
    top : int
        Contributions kept per output (largest first).

    Returns
    -------
    list of dict
        One per configuration and output: ``configuration``, ``pressure_kpa``, ``quantity``, ``name``,
        ``unit``, ``sd_linearised``, ``contributions`` [{tolerance, label, sd, sd_unit, effect,
        sentence}] with ``effect`` = |J_ij| sd_j (the output moves by ± that for ± one sd of the
        tolerance, the others held).
    """
    names = output_names(problem)
    rows = []
    for c in range(lin.jacobian.shape[0]):
        for i, (q, nm, unit) in enumerate(names):
            if q == "twist" and _no_twist(problem, lin, c, i):
                continue
            eff = np.abs(lin.jacobian[c, i]) * comps.sd
            order = np.argsort(-eff)[:top]
            rows.append({"configuration": c, "quantity": q, "name": nm, "unit": unit,
                         "sd_linearised": float(lin.sd[c, i]),
                         "contributions": [{"tolerance": comps.names[j], "label": comps.labels[j],
                                            "sd": float(comps.sd[j]), "sd_unit": comps.units[j],
                                            "effect": float(eff[j])} for j in order if eff[j] > 0.0]})
    return rows


def _no_twist(problem, lin: Linearised, c: int, i: int) -> bool:
    """A twist output left out: no twist targets and a twist that is rounding noise (< 1e-9 deg)."""
    return (problem.targets.twists_deg is None and abs(float(lin.nominal[c, i])) < 1e-9
            and float(lin.sd[c, i]) < 1e-9)


def _fmt_sd(v: float, unit: str) -> str:
    if unit == "rel":
        return f"±{100.0 * v:.3g} %"
    if unit == "deg":
        return f"±{v:.3g}°"
    return f"±{v:.3g} {unit}"


def sentence(row: dict, contribution: dict, pressure_kpa: float) -> str:
    """'±1° on mcp's fibre angle moves the PIP bend angle by ±3.1° at 80 kPa' for a sensitivity row."""
    what = {"link": f"the {row['name']} link length", "bend": f"the {row['name']} bend angle",
            "twist": f"the {row['name']} twist angle"}[row["quantity"]]
    return (f"{_fmt_sd(contribution['sd'], contribution['sd_unit'])} on {contribution['label']} moves "
            f"{what} by {_fmt_sd(contribution['effect'], row['unit'])} at {pressure_kpa:.3g} kPa")


def _num(v):
    v = float(v)
    return v if np.isfinite(v) else None


def _mat(a) -> list:
    return [[_num(v) for v in row] for row in np.asarray(a, float)]


@dataclass(frozen=True)
class Analysis:
    """A tolerance analysis (:func:`analyse`): the inputs and both propagations (NumPy, user units)."""

    problem: object
    tolerances: Tolerances
    components: Components
    linear: Linearised
    mc: MonteCarlo
    stats: Spread
    compile_s: float
    pressures_kpa: np.ndarray
    ell_mm: np.ndarray


def analyse(problem, ev, tol: Tolerances, samples: int | None = None, seed: int | None = None,
            verbose=None) -> Analysis:
    """Linearised and Monte Carlo propagation of ``tol`` for the design ``ev``. Eager.

    Parameters
    ----------
    problem : Problem
        The design problem.
    ev : Evaluation
        The design (``alpha`` rad, ``l0`` mm, ``pressures`` MPa).
    tol : Tolerances
        The tolerances.
    samples, seed : int, optional
        Override ``tol.samples`` / ``tol.seed``.
    verbose : callable, optional
        Progress printer.

    Returns
    -------
    Analysis
    """
    comps = components(tol, problem.actuator)
    S = int(tol.samples if samples is None else samples)
    deltas = sample(comps, S, int(tol.seed if seed is None else seed))
    lin = linearised(problem, ev, comps)
    mc = monte_carlo(problem, ev, deltas)
    compile_s = lin.compile_s + mc.compile_s
    if verbose is not None:
        verbose(f"  tolerances: linearised {lin.wall_s:.2f} s, Monte Carlo of {S} samples {mc.wall_s:.2f} s "
                f"(one compiled call; compiling {compile_s:.1f} s)")
    return Analysis(problem, tol, comps, lin, mc, spread(mc), compile_s,
                    np.asarray(units.mpa_to_kpa(np.asarray(ev.pressures, float))), np.asarray(ev.ell, float))


def report(an: Analysis, top: int = 3) -> dict:
    """recipe.json's ``tolerance`` block (and tolerance.json's core): JSON-ready, user units, no NaN.

    Returns
    -------
    dict
        ``tolerances`` (:meth:`Tolerances.as_dict`), ``components`` [{name, label, unit, mean, sd}],
        ``samples``, ``feasible_samples``, ``feasible_fraction`` (every state at every configuration
        ok), ``spread_note``, ``nominal_ok``, ``configurations`` [{pressure_kpa, outputs [{quantity, name,
        unit, nominal, sd_linearised, sd_monte_carlo, mean_monte_carlo, p16, p84, p2_5, p97_5,
        sd_ratio (MC / linearised)}], covariance_linearised (k x k)}], ``expected_sq_error`` (feasible
        samples' mean of sum r^2 of the links objective), ``rms_error``, ``sensitivity`` (rows of
        :func:`sensitivity` with their ``sentence``), ``timing_s`` {linearised, monte_carlo, compile}.
    """
    pb, lin, st, comps = an.problem, an.linear, an.stats, an.components
    P = an.pressures_kpa
    names = output_names(pb)
    cfgs = []
    for c in range(lin.nominal.shape[0]):
        outs = []
        for i, (q, nm, unit) in enumerate(names):
            if q == "twist" and _no_twist(pb, lin, c, i):
                continue
            sl, sm = float(lin.sd[c, i]), float(st.sd[c, i])
            outs.append({"quantity": q, "name": nm, "unit": unit, "nominal": _num(lin.nominal[c, i]),
                         "sd_linearised": _num(sl), "sd_monte_carlo": _num(sm),
                         "mean_monte_carlo": _num(st.mean[c, i]),
                         "p16": _num(st.p16[c, i]), "p84": _num(st.p84[c, i]),
                         "p2_5": _num(st.p2_5[c, i]), "p97_5": _num(st.p97_5[c, i]),
                         "sd_ratio": _num(sm / sl) if sl > 0 and np.isfinite(sm) else None})
        cfgs.append({"pressure_kpa": float(P[c]), "ok": bool(lin.ok[c]), "outputs": outs,
                     "covariance_linearised": _mat(lin.cov[c])})
    sens = sensitivity(pb, lin, comps, top)
    for row in sens:
        for con in row["contributions"]:
            con["sentence"] = sentence(row, con, float(P[row["configuration"]]))
        row["pressure_kpa"] = float(P[row["configuration"]])
    S = int(an.mc.feasible.size)
    return {
        "tolerances": an.tolerances.as_dict(),
        "components": [{"name": comps.names[j], "label": comps.labels[j], "unit": comps.units[j],
                        "mean": float(comps.mean[j]), "sd": float(comps.sd[j]),
                        "distribution": "uniform" if comps.uniform[j] else "normal"}
                       for j in range(len(comps.names))],
        "samples": S,
        "feasible_samples": int(st.n_feasible),
        "feasible_fraction": float(st.n_feasible / S) if S else None,
        "spread_note": "Monte Carlo statistics over the feasible samples only (every state at every "
                       "configuration ok: converged, stable, admissible, below the limit pressure); "
                       f"{S - st.n_feasible} of {S} samples were infeasible and left out",
        "nominal_ok": bool(np.all(lin.ok)),
        "band": "1 sigma: nominal ± sd_linearised; Monte Carlo p16..p84",
        "configurations": cfgs,
        "expected_sq_error": _num(st.expected_sq_error),
        "rms_error": _num(st.rms_error),
        "sensitivity": sens,
        "timing_s": {"linearised": lin.wall_s, "monte_carlo": an.mc.wall_s,
                     "compile_linearised": lin.compile_s, "compile_monte_carlo": an.mc.compile_s},
    }


def sample_chains(an: Analysis, n_points: int = 400, n_lines: int = 30) -> list[dict]:
    """The joints and tips of the feasible Monte Carlo samples, for the configuration figures (eager,
    mm).

    Each sample's measures (links, bends, twists) are drawn the way they are defined
    (:func:`softjax.design.chain.measured_pieces`) with the nominal design's bending-segment line
    lengths as arc lengths: the chain of the sample's measures, on the same scale as the design's line.

    Parameters
    ----------
    an : Analysis
        The analysis.
    n_points : int
        Feasible samples whose joints and tip are returned (the first ones; the samples are random).
    n_lines : int
        Sample polylines returned (the first ones).

    Returns
    -------
    list of dict
        Per configuration: ``points`` (s, n_joints + 1, 3) joints and tip, ``lines`` list of (m, 3).
    """
    from softjax.design.chain import arc_offset, measured_line, measured_pieces, walk

    act = an.problem.actuator
    nl = len(act.joints) + (1 if act.first_link == "base" else 0)
    nj = len(act.joints)
    Y = an.mc.outputs[an.mc.feasible][:n_points]
    out = []
    for c in range(an.mc.outputs.shape[1]):
        pieces = [measured_pieces(act, an.ell_mm[c], y[:nl], y[nl:nl + nj], y[nl + nj:nl + 2 * nj])
                  for y in Y[:, c]]
        if not pieces:
            out.append({"points": np.zeros((0, nj + 1, 3)), "lines": []})
            continue
        kinds, arcs = pieces[0][0], pieces[0][4]
        E, S_, T = (np.stack([p[k] for p in pieces]) for k in (1, 2, 3))

        def ends(e, s, t, kinds=kinds, arcs=arcs):
            pts, fr = walk(kinds, e, s, t)
            js = [pts[i] + fr[i] @ arc_offset(e[i] / 2.0, s[i] / 2.0) for i in arcs]
            return jnp.stack(js + [pts[-1]])

        pts = np.asarray(jax.jit(jax.vmap(ends))(jnp.asarray(E), jnp.asarray(S_), jnp.asarray(T)))
        lns = [measured_line(act, an.ell_mm[c], y[:nl], y[nl:nl + nj], y[nl + nj:nl + 2 * nj])[0]
               for y in Y[:n_lines, c]]
        out.append({"points": pts, "lines": lns})
    return out


# ---- robust design ----------------------------------------------------------------------------------


ROBUST_FTOL = 1e-8
"""Relative-change tolerance of the Levenberg-Marquardt robust design."""
ROBUST_MODES = ("linearised", "samples", "stochastic")
"""Robust objectives: ``"linearised"`` (mean plus variance of the linearisation), ``"samples"``
(sample average over K common random numbers; both minimised by Levenberg-Marquardt) and
``"stochastic"`` (the expected squared error over fresh samples every step, minimised by Adam:
:mod:`softjax.design.stochastic`)."""
ROBUST_SCHEDULES = ("cosine", "exponential", "constant")
"""Step-size schedules of the ``"stochastic"`` mode (``robust_schedule``;
:func:`softjax.design.stochastic.schedule`)."""


@dataclass(frozen=True)
class RobustProblem(LeastSquaresObjective):
    """The robust design problem: the expected squared error of the ``"links"`` objective over the
    tolerance distribution, as a least-squares problem the unchanged optimisers minimise.

    * ``mode = "linearised"`` (default): E sum r^2 ~ sum r(x, delta_mean)^2 + sum_ij (dr_i/ddelta_j
      sd_j)^2 (the squared error at the mean perturbation plus the variance of the linearised
      residuals). Residual vector: r(x, delta_mean) (m,) followed by (dr/ddelta diag(sd)).ravel()
      (m d,). Deterministic: it cannot over-fit a sample. The optimiser's Jacobian of it holds second
      derivatives through the equilibrium solves (forward over forward mode).
    * ``mode = "samples"``: the residuals of K common-random-number samples delta_k concatenated and
      divided by sqrt(K): the sum of squares is the sample mean of the objective. With few samples
      it over-fits them (the design variables, pressures included, absorb those particular
      errors); use K well above the number of design variables.
    * ``mode = "stochastic"``: the same residuals for a batch of ``batch`` samples that the caller
      draws afresh and passes as ``values["deltas"]`` (:mod:`softjax.design.stochastic`, which
      minimises the expectation with Adam instead of a fixed sample average); :meth:`values` holds
      no samples.

    Extending lengths are projected at delta = 0 as in the nominal problem (the recipe's lengths).

    Attributes
    ----------
    problem : Problem
        The nominal problem (``objective = "links"``).
    mode : str
        One of :data:`ROBUST_MODES`.
    mean, sd : tuple (d,)
        Mean and standard deviation of every component, user units (``"linearised"``).
    deltas : tuple of tuple
        The K samples (K, d), user units (``"samples"``; hashable so compiled programs are reused).
    batch : int
        Samples per residual vector of the ``"stochastic"`` mode (0 for the others).
    """

    problem: object
    mode: str = "linearised"
    mean: tuple = ()
    sd: tuple = ()
    deltas: tuple = ()
    batch: int = 0

    @classmethod
    def of(cls, problem, tol: Tolerances, mode: str = "linearised", K: int | None = None,
           seed: int | None = None) -> RobustProblem:
        """The robust problem of ``problem`` under ``tol`` (``"samples"``: K samples, default
        ``tol.robust_samples``, seed ``tol.robust_seed``; ``"stochastic"``: batches of K samples,
        default ``tol.robust_batch``, drawn by the caller)."""
        if problem.objective != "links":
            raise ValueError("robust design needs objective = 'links' (the source's objective has no "
                             "measures to perturb)")
        if mode not in ROBUST_MODES:
            raise ValueError(f"robust mode = {mode!r}; allowed: {', '.join(ROBUST_MODES)}")
        comps = components(tol, problem.actuator)
        D, batch = (), 0
        if mode == "samples":
            D = tuple(map(tuple, sample(comps, int(tol.robust_samples if K is None else K),
                                        int(tol.robust_seed if seed is None else seed)).tolist()))
        elif mode == "stochastic":
            batch = int(tol.robust_batch if K is None else K)
        return cls(problem, mode, tuple(comps.mean.tolist()), tuple(comps.sd.tolist()), D, batch)

    @property
    def variables(self):
        return self.problem.variables

    @property
    def K(self) -> int:
        """Samples per residual vector: K of ``"samples"``, the batch of ``"stochastic"``."""
        return self.batch if self.mode == "stochastic" else len(self.deltas)

    def residuals_of_x(self, x):
        """Residual vector at the bounded design x (n,): (m (1 + d),) linearised, (K m,) samples.
        Pure JAX. (``"stochastic"``: at the mean perturbation only, one sample; its batches are
        drawn by :mod:`softjax.design.stochastic`.)"""
        if self.mode == "stochastic":
            return self.residuals_given({**self.values(), "deltas": np.asarray(self.mean, float)[None]}, x)
        return self.residuals_given(self.values(), x)

    # ---- compiled programs: structure (static) and values (traced), as Problem --------------------
    def structure(self):
        """Hashable key of everything that shapes the compiled robust program: the nominal problem's
        :meth:`~softjax.design.problem.Problem.structure`, the mode, the number of tolerance
        components and of samples. Robust problems of equal structure share one compiled program
        (kept on disk, :class:`softjax.core.cache.Program`) whatever their :meth:`values`."""
        return (self.problem.structure(), self.mode, len(self.mean), self.K)

    def values(self) -> dict:
        """The numbers the compiled program takes as arguments (NumPy pytree): the nominal problem's
        :meth:`~softjax.design.problem.Problem.values`, the components' mean and standard deviation
        (d,) and the samples (K, d), user units (``"stochastic"``: none, (0, d))."""
        d = len(self.mean)
        return {"nominal": self.problem.values(), "mean": np.asarray(self.mean, float),
                "sd": np.asarray(self.sd, float),
                "deltas": np.asarray(self.deltas, float).reshape(len(self.deltas), d)}

    def residuals_given(self, values: dict, x):
        """:meth:`residuals_of_x` with the numbers ``values`` (:meth:`values`, traced inside a compiled
        program; ``"stochastic"``: with the batch of samples ``values["deltas"]`` (B, d) to use). Pure
        JAX. The sample modes' sum of squares is the mean over the samples of the links objective."""
        pb = self.problem.with_values(values["nominal"])
        ev = pb.evaluate(x)

        def r(d):
            return measures_of(d, pb, ev.alpha, ev.l0, ev.pressures).residuals

        if self.mode in ("samples", "stochastic"):
            D = values["deltas"]
            return jax.vmap(r)(D).ravel() / math.sqrt(D.shape[0])
        mean = values["mean"]
        J = jax.jacfwd(r)(mean)  # (m, d)
        return jnp.concatenate([r(mean), (J * values["sd"]).ravel()])

    def infeasible_configurations(self, r) -> np.ndarray:
        """Penalised configurations per residual vector (S, M): of the mean perturbation
        (``"linearised"``) or of every (sample, configuration) pair (``"samples"``, ``"stochastic"``:
        its vectors of K = ``batch`` samples)."""
        n = self.problem.targets.n
        R = np.atleast_2d(np.asarray(r, float))
        if self.mode == "linearised":
            m = R.shape[-1] // (1 + len(self.sd))
            return self.problem.infeasible_configurations(R[:, :m])
        K = R.shape[-1] // self.problem.residual_tolerances().size  # samples per vector (links objective)
        R = R * math.sqrt(K)
        R = R.reshape(-1, K * n, R.shape[-1] // (K * n))
        pen = (R[..., 0] >= PENALTY * (1 - 1e-12)) & np.all(np.isclose(R, R[..., :1], rtol=1e-12), axis=-1)
        return np.sum(pen, axis=-1)


def robust_design(problem, U0, tol: Tolerances, max_iter: int = 60, method: str = "lm", verbose=None,
                  mode: str = "linearised", K: int | None = None, seed: int | None = None):
    """Minimise the robust objective of ``mode`` from the starts ``U0``. Eager.

    ``"linearised"`` and ``"samples"``: the least-squares optimiser ``method`` on the residuals of
    :class:`RobustProblem`; ``"stochastic"``: Adam on fresh samples every step
    (:func:`softjax.design.stochastic.robust_design`, from the first start; ``max_iter`` and ``method``
    do not apply: ``tol.robust_steps`` steps).

    Parameters
    ----------
    problem : Problem
        The nominal problem (``objective = "links"``).
    U0 : array (S, n) or (n,)
        Unconstrained starts (usually the nominal optimum: the robust design is its neighbour).
    tol : Tolerances
        The tolerances (K = ``robust_samples``, seed ``robust_seed`` unless given).
    max_iter : int
        Iteration limit (not ``"stochastic"``).
    method : str
        ``"lm"`` or ``"lbfgsb"`` (:func:`softjax.design.optimise.optimise`).
    verbose : callable, optional
        Progress printer.
    mode : str
        :data:`ROBUST_MODES` (see :class:`RobustProblem`).
    K, seed : int, optional
        ``"samples"``: override the samples and their seed (``"stochastic"``: the batch and the key's
        seed).

    Returns
    -------
    (RobustProblem, OptResult, Evaluation)
        The robust problem, the optimiser's result (objective: the sample mean of sum r^2;
        ``"stochastic"``: its estimate on independent samples) and the nominal-problem evaluation
        (NumPy, delta = 0) of the robust design.
    """
    from softjax.core.transforms import to_bounded
    from softjax.design.optimise import evaluate_designs, optimise

    if mode == "stochastic":
        from softjax.design import stochastic

        out = stochastic.robust_design(problem, U0, tol, verbose, K, seed)
        return out.problem, out.opt, out.evaluation
    rp = RobustProblem.of(problem, tol, mode, K, seed)
    # the robust objective's floor is the irreducible scatter (O(100), not ~0): a relative change of
    # 1e-8 is converged there (the nominal problem's 1e-10 sits below its rounding noise)
    kw = {"ftol": ROBUST_FTOL} if method == "lm" else {}
    res = optimise(rp, U0, method, max_iter=max_iter, verbose=verbose, **kw)
    x = to_bounded(problem.variables, jnp.asarray(res.u[res.best]))
    ev = evaluate_designs(problem, np.asarray(x)[None])  # the nominal problem's compiled design program
    return rp, res, jax.tree_util.tree_map(lambda a: a[0], ev)


def _summary(problem, ev, mc: MonteCarlo) -> dict:
    st = spread(mc)
    r0 = np.asarray(ev.residuals, float)
    names = output_names(problem)
    qs = ("link", "bend") + (("twist",) if problem.targets.twists_deg is not None else ())
    mean_sd = {q: _num(np.nanmean(st.sd[:, [i for i, o in enumerate(names) if o[0] == q]])) for q in qs}
    has = st.sq_error.size > 0
    return {
        "nominal_sq_error": float(r0 @ r0),
        "nominal_max_abs_residual": float(np.max(np.abs(r0))),
        "expected_sq_error": _num(st.expected_sq_error),
        "rms_error": _num(st.rms_error),
        "sq_error_p50": _num(np.percentile(st.sq_error, 50)) if has else None,
        "sq_error_p90": _num(np.percentile(st.sq_error, 90)) if has else None,
        "mean_sd": mean_sd,
        "feasible_fraction": float(np.mean(mc.feasible)),
        "feasible_samples": int(np.sum(mc.feasible)),
    }


def compare(problem, nominal_ev, robust_ev, tol: Tolerances, samples: int | None = None,
            seed: int | None = None, robust: RobustProblem | None = None,
            details: dict | None = None) -> dict:
    """The nominal and the robust design under the same fresh Monte Carlo samples. Eager.

    Parameters
    ----------
    problem : Problem
        The nominal problem.
    nominal_ev, robust_ev : Evaluation
        The two designs (internal units).
    tol : Tolerances
        The tolerances (``samples`` and ``seed``: the analysis samples, not the robust objective's).
    samples, seed : int, optional
        Override them.
    robust : RobustProblem, optional
        The robust problem (its K and seed are reported).
    details : dict, optional
        More about the robust optimisation, merged into ``robust_objective`` (the ``"stochastic"``
        mode's :func:`softjax.design.stochastic.report`: its settings, loss per step and the
        independent-sample estimate).

    Returns
    -------
    dict
        recipe.json's ``robust_comparison``: ``samples``, ``seed``, ``nominal`` / ``robust`` each with
        ``nominal_sq_error`` (sum r^2 at delta = 0, the links objective), ``expected_sq_error`` (mean
        sum r^2 over the feasible samples), ``rms_error``, ``sq_error_p50`` / ``p90``, ``mean_sd``
        (mean 1 sigma of the links mm, bends and twists deg), ``feasible_fraction``;
        ``price_nominal_sq_error`` (robust - nominal at delta = 0), ``expected_sq_error_ratio`` (robust /
        nominal), ``robust_objective`` {mode, samples K (``"stochastic"``: per step), seed, what, and
        the ``details``}.
    """
    comps = components(tol, problem.actuator)
    S = int(tol.samples if samples is None else samples)
    sd = int(tol.seed if seed is None else seed)
    D = sample(comps, S, sd)
    a, b = _summary(problem, nominal_ev, monte_carlo(problem, nominal_ev, D)), \
        _summary(problem, robust_ev, monte_carlo(problem, robust_ev, D))
    ratio = (b["expected_sq_error"] / a["expected_sq_error"]
             if a["expected_sq_error"] and b["expected_sq_error"] is not None else None)
    return {
        "samples": S, "seed": sd,
        "note": "the same fresh samples for both designs (not the robust objective's samples); errors "
                "are the links objective (weighted mm and deg); statistics over feasible samples only",
        "nominal": a, "robust": b,
        "price_nominal_sq_error": b["nominal_sq_error"] - a["nominal_sq_error"],
        "expected_sq_error_ratio": _num(ratio) if ratio is not None else None,
        "robust_objective": None if robust is None else {**_robust_what(robust, tol), **(details or {})},
    }


def _robust_what(rp: RobustProblem, tol: Tolerances) -> dict:
    if rp.mode == "stochastic":
        return {"mode": "stochastic", "samples": rp.K, "seed": int(tol.robust_seed),
                "what": "expected links objective over the tolerance distribution, minimised by Adam "
                        "(optax) on K fresh samples per step (samples: K per step; seed: of the random key)"}
    if rp.mode == "samples":
        return {"mode": "samples", "samples": rp.K, "seed": int(tol.robust_seed),
                "what": "mean over K common-random-number samples of the links objective (residuals / "
                        "sqrt(K))"}
    return {"mode": "linearised", "samples": None, "seed": None,
            "what": "links objective at the mean perturbation + variance of the linearised residuals, "
                    "sum_ij (dr_i/ddelta_j sd_j)^2"}


def summary_line(block: dict) -> str:
    """One line of a :func:`report`: feasible fraction, the largest 1 sigma of links and angles, and the
    largest single contribution in the sensitivity table, as a sentence."""
    sds = {"mm": 0.0, "deg": 0.0}
    for c in block["configurations"]:
        for o in c["outputs"]:
            if o["sd_linearised"] is not None:
                sds[o["unit"]] = max(sds[o["unit"]], o["sd_linearised"])
    cons = [(con["effect"], con["sentence"]) for row in block["sensitivity"] if row["unit"] == "deg"
            for con in row["contributions"]]
    best = max(cons, default=(0.0, "no angle sensitivity"))
    return (f"tolerances: feasible fraction {block['feasible_fraction']:.3f} of {block['samples']} samples; "
            f"largest 1 sigma: link {sds['mm']:.3g} mm, angle {sds['deg']:.3g} deg; largest: {best[1]}")


def design_of_recipe(problem, rec: dict):
    """(alpha (n_seg,) rad, l0 (n_seg,) mm, pressures (N,) MPa) of a recipe.json dictionary for
    ``problem`` (its segments by name, in the layout's order; its configurations' pressures).

    Raises
    ------
    ValueError
        A recipe whose segments or configurations do not match the problem's layout and targets.
    """
    segs = {s["name"]: s for s in rec.get("segments", [])}
    names = [s.name for s in problem.actuator.segments]
    if sorted(segs) != sorted(names):
        raise ValueError(f"recipe segments {sorted(segs)} do not match the design file's {names}")
    cfg = rec.get("configurations", [])
    if len(cfg) != problem.targets.n:
        raise ValueError(f"recipe has {len(cfg)} configurations, the target set {problem.targets.n}")
    a = np.array([abs(float(segs[n]["fibre_angles_deg"][0])) for n in names])
    L = np.array([float(segs[n]["initial_length_mm"]) for n in names])
    P = np.array([float(c["pressure_kpa"]) for c in cfg])
    return units.deg_to_rad(a), L, units.kpa_to_mpa(P)
