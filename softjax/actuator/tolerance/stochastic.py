"""Stochastic robust design: Adam (optax) on the expected squared error over fresh fabrication samples.

docs/physics.md section 5.8; ``[tolerances] robust_mode = "stochastic"`` with ``softjax design --robust``.
The other robust modes minimise a deterministic surrogate of the expected squared error
E_delta sum r(x, delta)^2 of the ``"links"`` objective with Levenberg-Marquardt: the linearisation
(``"linearised"``) or the average over K fixed common-random-number samples (``"samples"``, which
over-fits those K samples when K is not well above the number of design variables). This mode
minimises the expectation itself by stochastic gradients: every step draws B *fresh* samples delta_b
of the tolerance distribution (:func:`draw`, ``jax.random``), and the step is

    g_t = d/du [ (1/B) sum_b sum_i r_i(x(u_t), delta_b)^2 ] / f_ref,
    u_{t+1} = u_t + Adam(clip(zero_nans(g_t)))  with the step size of the schedule at t,

in the unconstrained design variables u of the Levenberg-Marquardt path (x = ``to_bounded(u)``,
:mod:`softjax.core.transforms`: the bounds hold at every step). The gradient is exact for the batch
(reverse mode through the implicit equilibrium derivatives of :mod:`softjax.core.solver`) and unbiased
for the expectation. ``f_ref`` is the loss of the start on a reference batch of its own, so the
gradient clipped to :data:`CLIP_NORM` is relative (Adam itself is scale invariant); a gradient with a
NaN (a sample whose solve failed) is zeroed (``optax.zero_nans``): that step only updates the moments.

The design returned is the Polyak-Ruppert tail average of the iterates over the last
:data:`AVERAGE_TAIL` of the steps (it averages out the step-to-step noise of the last iterates). The
whole loop is ONE compiled ``lax.scan`` of the steps (:class:`softjax.core.cache.Program`: traced once
per problem structure, batch, steps and schedule, kept on disk; the numbers, the start, the key, the
learning rate are arguments), its random key split once per step from ``robust_seed``, so a seed gives
the same design to the last bit. It records the batch loss (an unbiased estimate of the expected error
at that step's iterate), the gradient and the step size of every step.

The final design's expected squared error is then estimated on ``tol.samples`` *independent* samples
(another key) by the Monte Carlo program of :func:`softjax.actuator.tolerance.propagation.monte_carlo`
(mean over the feasible samples, with its standard error), and its outcome is judged on the loss record
(:func:`plateau`): ``"converged"`` when the batch loss over the last :data:`PLATEAU_TAIL` of the steps
shows no significant downward trend, ``"iteration_limit"`` when it still falls.

:func:`timed_design` is the driver ``softjax design --robust`` runs: it returns the numerical result
(:class:`StochasticResult`, no timing) and, alongside, the :class:`Timing` it measured around the
compile, the steps and the estimate; :func:`robust_design` is the same run without the timing.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from softjax.actuator.optimise import compiled, evaluate_designs
from softjax.actuator.tolerance.propagation import monte_carlo
from softjax.actuator.tolerance.robust import RobustProblem
from softjax.actuator.tolerance.spec import ROBUST_SCHEDULES, Tolerances, components
from softjax.core.cache import Program, memo, memoised
from softjax.core.optim import Heartbeat, OptResult
from softjax.core.transforms import to_bounded

SCHEDULES = ROBUST_SCHEDULES
"""Step-size schedules over the steps: ``"cosine"`` (optax.cosine_decay_schedule) and
``"exponential"`` (optax.exponential_decay) from the learning rate down to :data:`FINAL_RATE` of it at
the last step, or ``"constant"``."""
FINAL_RATE = 0.05
"""The decaying schedules' step size at the last step, a fraction of the initial one."""
CLIP_NORM = 1.0
"""Global-norm clip of the gradient of the loss relative to the start's (``loss / f_ref``)."""
AVERAGE_TAIL = 0.25
"""The design is the average of the iterates over this last fraction of the steps (at least one)."""
PLATEAU_TAIL = 0.25
"""The convergence test looks at the batch losses of this last fraction of the steps."""
PLATEAU_SE = 2.0
"""Converged when the fitted trend of those losses is above -PLATEAU_SE standard errors."""
OPTIMISER = "adam"
"""``OptResult.method`` of this mode."""


class LoopValues(NamedTuple):
    """The numbers the compiled loop takes (:func:`values_of`; NumPy pytree, the argument of
    :func:`loop`'s function).

    Attributes
    ----------
    robust : dict
        The robust problem's :meth:`~softjax.actuator.tolerance.robust.RobustProblem.values`.
    mean, spread : ndarray (d,)
        The tolerance components' mean and spread, user units (:func:`~.spec.components`).
    uniform : ndarray (d,)
        1.0 where a component is uniform in mean +- spread, 0.0 where it is normal (float flags).
    u0 : ndarray (n,)
        The start, unconstrained.
    key_reference, key_steps : ndarray (2,) uint32
        The random keys of the reference batch and of the steps (:func:`keys`).
    learning_rate : ndarray ()
        The initial step size (unconstrained units).
    """

    robust: dict
    mean: np.ndarray
    spread: np.ndarray
    uniform: np.ndarray
    u0: np.ndarray
    key_reference: np.ndarray
    key_steps: np.ndarray
    learning_rate: np.ndarray


class LoopOutput(NamedTuple):
    """What the compiled loop returns (:func:`loop`).

    Attributes
    ----------
    u : array (n,)
        The design: the average of the iterates over the last :data:`AVERAGE_TAIL` of the steps
        (unconstrained).
    u_last : array (n,)
        The last iterate (unconstrained).
    loss : array (steps,)
        Batch loss of every step (mean over its samples of sum r^2: weighted mm^2 and deg^2), at the
        iterate before the step.
    grad : array (steps, n)
        The batch gradient of every step (d loss / du, unclipped).
    learning_rate : array (steps,)
        The step size of every step.
    reference_loss : array ()
        f_ref: the start's loss on its reference batch.
    """

    u: jax.Array
    u_last: jax.Array
    loss: jax.Array
    grad: jax.Array
    learning_rate: jax.Array
    reference_loss: jax.Array


class StochasticSettings(NamedTuple):
    """The settings a stochastic design ran with (:attr:`StochasticResult.settings`).

    Attributes
    ----------
    batch : int
        Fresh samples per step.
    steps : int
        Adam steps.
    learning_rate : float
        The initial step size (unconstrained units).
    schedule : str
        One of :data:`SCHEDULES`.
    final_rate : float
        The step size at the last step, a fraction of the initial one (1.0: ``"constant"``).
    clip_norm : float
        :data:`CLIP_NORM`.
    average_from_step : int
        The design is the mean of the iterates from this step on.
    seed : int
        The seed of the random keys (:func:`keys`).
    """

    batch: int
    steps: int
    learning_rate: float
    schedule: str
    final_rate: float
    clip_norm: float
    average_from_step: int
    seed: int


class StochasticResult(NamedTuple):
    """The stochastic robust design (:func:`robust_design`); NumPy, user units.

    Attributes
    ----------
    problem : RobustProblem
        ``mode = "stochastic"``, K = the batch.
    opt : OptResult
        The outcome, as every design optimiser reports it (one start): ``u`` (1, n) the averaged
        design (unconstrained), ``value`` the independent-sample estimate of the expected squared
        error, ``grad_norm`` the norm of the mean batch gradient over the last :data:`PLATEAU_TAIL`
        of the steps, ``method = "adam"``, ``status`` / ``criterion`` / ``message`` (:func:`plateau`),
        ``history`` [(step, batch loss, batch gradient norm)]; ``stopped_by = "max_iter"`` (the loop
        always runs its steps; convergence is judged on its record afterwards).
    evaluation : Evaluation
        The nominal problem's evaluation of the design (delta = 0, internal units).
    u_last : ndarray (n,)
        The last iterate (unconstrained).
    loss : ndarray (steps,)
        Batch loss of every step: the mean over its B fresh samples of sum r^2 (the links objective:
        weighted mm^2 and deg^2), at the iterate before the step.
    grad : ndarray (steps, n)
        The batch gradient of every step (d loss / du, unclipped).
    learning_rate : ndarray (steps,)
        The step size of every step (unconstrained units).
    reference_loss : float
        f_ref: the start's loss on its reference batch.
    expected_sq_error, standard_error : float
        The final design's expected squared error on ``eval_samples`` independent samples (mean over
        the feasible ones) and its standard error (sd / sqrt(feasible samples)).
    eval_samples, eval_feasible : int
        Independent samples drawn, and feasible among them.
    settings : StochasticSettings
        What it ran with.

    No timing: :func:`timed_design` returns the seconds (:class:`Timing`) alongside.
    """

    problem: RobustProblem
    opt: OptResult
    evaluation: object
    u_last: np.ndarray
    loss: np.ndarray
    grad: np.ndarray
    learning_rate: np.ndarray
    reference_loss: float
    expected_sq_error: float
    standard_error: float
    eval_samples: int
    eval_feasible: int
    settings: StochasticSettings


class Timing(NamedTuple):
    """Seconds of a stochastic design, measured by its driver (:func:`timed_design`) around the calls,
    not by the numerics: ``compile`` (compiling the loop here; 0 when it was already compiled in this
    process), ``steps`` (running the loop), ``estimate`` (the final design on independent samples),
    ``total`` (all of it, from the compile to the result: recipe.json's
    ``robust_comparison.cost_s.robust_optimisation``)."""

    compile: float
    steps: float
    estimate: float
    total: float


def schedule(kind: str, learning_rate, steps: int):
    """The optax step-size schedule of :data:`SCHEDULES` ``kind`` from ``learning_rate`` (may be traced)
    over ``steps`` steps."""
    if kind == "cosine":
        return optax.cosine_decay_schedule(learning_rate, max(int(steps) - 1, 1), alpha=FINAL_RATE)
    if kind == "exponential":
        return optax.exponential_decay(learning_rate, max(int(steps) - 1, 1), FINAL_RATE)
    if kind == "constant":
        return optax.constant_schedule(learning_rate)
    raise ValueError(f"robust_schedule = {kind!r}; allowed: {', '.join(SCHEDULES)}")


def draw(key, mean, spread, uniform, n: int):
    """``n`` perturbation vectors (n, d), user units, from the random ``key``: mean + spread z with z
    standard normal, or mean + spread w with w uniform in [-1, 1] where ``uniform`` (the distributions
    of :func:`softjax.actuator.tolerance.spec.sample`, drawn by ``jax.random``). Pure JAX."""
    kz, kw = jax.random.split(key)
    d = jnp.shape(mean)[0]
    z = jax.random.normal(kz, (n, d), dtype=jnp.float64)
    w = jax.random.uniform(kw, (n, d), dtype=jnp.float64, minval=-1.0, maxval=1.0)
    return mean + jnp.where(uniform, spread * w, spread * z)


def keys(seed: int):
    """The mode's three keys from ``seed`` (``jax.random.split(PRNGKey(seed), 3)``, uint32 (3, 2)):
    the reference batch, the steps (split once per step), the independent estimate."""
    return np.asarray(jax.random.split(jax.random.PRNGKey(int(seed)), 3))


def _average_from(steps: int) -> int:
    return steps - max(1, int(round(AVERAGE_TAIL * steps)))


def loop(rp: RobustProblem, steps: int, kind: str):
    """The stochastic design loop of ``rp`` (``mode = "stochastic"``, K = the batch) as a function of
    its numbers ``values`` (:class:`LoopValues`, :func:`values_of`), for
    :class:`softjax.core.cache.Program`: the reference loss, then ONE ``lax.scan`` of ``steps`` Adam
    steps on fresh batches, the tail average alongside. The function returns a :class:`LoopOutput`.
    Pure JAX."""
    V, B = rp.variables, rp.K
    t0 = _average_from(steps)

    def run(values: LoopValues) -> LoopOutput:
        mean, spread, uni = values.mean, values.spread, values.uniform > 0.5

        def loss(u, D):
            r = rp.residuals_given({**values.robust, "deltas": D}, to_bounded(V, u))
            return jnp.sum(r * r)  # residuals / sqrt(B): the batch mean of the links objective

        u0 = jnp.asarray(values.u0, float)
        f_ref = loss(u0, draw(values.key_reference, mean, spread, uni, B))
        scale = jnp.where(jnp.isfinite(f_ref) & (f_ref > 0.0), f_ref, 1.0)
        rate = schedule(kind, values.learning_rate, steps)
        tx = optax.chain(optax.zero_nans(), optax.clip_by_global_norm(CLIP_NORM), optax.adam(rate))
        value_and_grad = jax.value_and_grad(loss)

        def step(carry, t):
            u, state, key, avg = carry
            key, sub = jax.random.split(key)
            f, g = value_and_grad(u, draw(sub, mean, spread, uni, B))
            upd, state = tx.update(g / scale, state, u)
            u_new = optax.apply_updates(u, upd)
            w = jnp.where(t >= t0, 1.0 / (t - t0 + 1.0), 0.0)  # running mean of the tail's iterates
            return (u_new, state, key, avg + w * (u_new - avg)), (f, g, rate(t))

        init = (u0, tx.init(u0), values.key_steps, u0)
        (u, _, _, avg), (F, G, LR) = jax.lax.scan(step, init, jnp.arange(steps))
        return LoopOutput(avg, u, F, G, LR, f_ref)

    return run


def values_of(rp: RobustProblem, tol: Tolerances, u0, seed: int, learning_rate: float) -> LoopValues:
    """The numbers :func:`loop` takes.

    Parameters
    ----------
    rp : RobustProblem
        ``mode = "stochastic"``.
    tol : Tolerances
        The tolerance components (:func:`~softjax.actuator.tolerance.spec.components`).
    u0 : array (n,)
        The start, unconstrained.
    seed : int
        The seed of :func:`keys` (the reference batch's key and the steps').
    learning_rate : float
        The initial step size (unconstrained units).

    Returns
    -------
    LoopValues
        NumPy.
    """
    comps = components(tol, rp.problem.actuator)
    k = keys(seed)
    return LoopValues(rp.values(), np.asarray(comps.mean, float), np.asarray(comps.spread, float),
                      np.asarray(comps.uniform, float), np.asarray(u0, float), k[0], k[1],
                      np.asarray(float(learning_rate)))


def _compiled(rp: RobustProblem, steps: int, kind: str, values: LoopValues):
    """The loop compiled ahead of time for ``values`` (their shapes): a
    :class:`softjax.core.cache.Program` keyed by the robust problem's structure, the steps and the
    schedule (kept on disk), compiled once per process; returns (callable of values, whether it was
    compiled here: False when already compiled in this process)."""
    key = ("robust_stochastic", rp.structure(), int(steps), kind, AVERAGE_TAIL, CLIP_NORM, FINAL_RATE)
    name = ("robust_stochastic", int(steps), kind)
    done = memoised((rp, name))
    prog = memo(key, lambda: Program(loop(rp, steps, kind), key, "robust_stochastic"))
    return compiled(rp, name, lambda: prog.compiled(values)), not done


def plateau(loss) -> tuple[bool, float, float, int]:
    """Whether the batch losses ``loss`` (steps,) have stopped falling: the least-squares trend line
    through the last :data:`PLATEAU_TAIL` of them (at least 4) changes over that window by ``change``
    with standard error ``se``; converged when ``change >= -PLATEAU_SE * se`` (no significant
    decrease). Returns (converged, change, se, window); (False, nan, nan, window) with fewer than 4
    steps in the window or a non-finite loss there."""
    y = np.asarray(loss, float)
    W = max(4, int(round(PLATEAU_TAIL * y.size)))
    if y.size < 8 or not np.all(np.isfinite(y[-W:])):
        return False, float("nan"), float("nan"), min(W, y.size)
    y = y[-W:]
    t = np.arange(W, dtype=float) - 0.5 * (W - 1)
    b = float(t @ (y - y.mean()) / (t @ t))
    res = y - y.mean() - b * t
    se_b = math.sqrt(float(res @ res) / (W - 2) / float(t @ t))
    change, se = b * (W - 1), se_b * (W - 1)
    return bool(change >= -PLATEAU_SE * se), change, se, W


def robust_design(problem, U0, tol: Tolerances, verbose=None, batch: int | None = None,
                  seed: int | None = None) -> StochasticResult:
    """Minimise the expected squared error of ``problem`` over the tolerances by Adam on fresh samples
    (see the module docstring). Eager. :func:`timed_design` without its :class:`Timing`.

    Parameters
    ----------
    problem : Problem
        The nominal problem (``objective = "links"``).
    U0 : array (n,) or (S, n)
        The start, unconstrained (the nominal optimum; of several starts the first).
    tol : Tolerances
        The tolerances, with the mode's ``robust_batch``, ``robust_steps``, ``robust_learning_rate``,
        ``robust_schedule``, ``robust_seed`` (the key) and ``samples`` (of the independent estimate).
    verbose : callable, optional
        Progress printer.
    batch, seed : int, optional
        Override ``tol.robust_batch`` and ``tol.robust_seed``.

    Returns
    -------
    StochasticResult
    """
    return timed_design(problem, U0, tol, verbose, batch, seed)[0]


def timed_design(problem, U0, tol: Tolerances, verbose=None, batch: int | None = None,
                 seed: int | None = None) -> tuple[StochasticResult, Timing]:
    """:func:`robust_design`, and the seconds of its parts, measured here around the calls (the driver
    of the mode: compile the loop, run it, estimate the final design, judge it).

    Parameters
    ----------
    problem, U0, tol, verbose, batch, seed
        As in :func:`robust_design`.

    Returns
    -------
    (StochasticResult, Timing)
        The numerical result (no timing) and the :class:`Timing` of the run.
    """
    rp = RobustProblem.of(problem, tol, "stochastic", batch, seed)
    steps, kind = int(tol.robust_steps), str(tol.robust_schedule)
    sd = int(tol.robust_seed if seed is None else seed)
    lr = float(tol.robust_learning_rate)
    if steps < 1 or rp.K < 1 or not lr > 0.0:
        raise ValueError(f"robust_steps = {steps}, robust_batch = {rp.K}, robust_learning_rate = {lr}: "
                         "each must be positive")
    schedule(kind, lr, steps)  # refuses an unknown schedule before anything is compiled
    u0 = np.atleast_2d(np.asarray(U0, float))[0]
    values = values_of(rp, tol, u0, sd, lr)
    if verbose is not None:
        verbose(f"  Adam (optax), {steps} steps of {rp.K} fresh samples each, learning rate {lr:g} "
                f"({kind}), seed {sd}")
    t_all = time.perf_counter()
    with Heartbeat(verbose, "compiling the stochastic design loop (first run; cached afterwards)",
                   "compiled in {s:.1f} s", short="compiling"):
        exe, fresh = _compiled(rp, steps, kind, values)
    compile_s = time.perf_counter() - t_all if fresh else 0.0
    t0 = time.perf_counter()
    with Heartbeat(verbose, f"running {steps} steps (one compiled scan)", "done in {s:.1f} s",
                   short="iterating"):
        out = jax.tree_util.tree_map(np.asarray, jax.block_until_ready(exe(values)))
    steps_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    ev, e, E = estimate(problem, tol, out.u, sd)
    estimate_s = time.perf_counter() - t0
    res = _result(rp, problem, out, ev, e, E, steps, kind, lr, sd)
    timing = Timing(compile_s, steps_s, estimate_s, time.perf_counter() - t_all)
    if verbose is not None:
        verbose(f"  Adam: {res.opt.message[0]} ({timing.total:.1f} s: compiling {timing.compile:.1f} s, "
                f"{steps} steps {timing.steps:.1f} s, estimate {timing.estimate:.1f} s)")
    return res, timing


def estimate(problem, tol: Tolerances, u, seed: int):
    """The design ``u`` (n,) unconstrained on ``tol.samples`` independent samples (the third key of
    :func:`keys` of ``seed``), by the tolerance analysis' own Monte Carlo program. Eager.

    Returns
    -------
    (Evaluation, ndarray, int)
        The nominal problem's evaluation of the design (delta = 0, NumPy), sum r^2 of every feasible
        sample, and the number of samples drawn.
    """
    x = np.asarray(to_bounded(problem.variables, jnp.asarray(u)))
    ev = jax.tree_util.tree_map(lambda a: a[0], evaluate_designs(problem, x[None]))
    comps = components(tol, problem.actuator)
    E = int(tol.samples)
    D = np.asarray(draw(jnp.asarray(keys(seed)[2]), jnp.asarray(comps.mean), jnp.asarray(comps.spread),
                        jnp.asarray(comps.uniform), E))
    mc = monte_carlo(problem, ev, D)
    return ev, np.sum(mc.residuals[mc.feasible] ** 2, axis=1), E


def _result(rp, problem, out: LoopOutput, ev, e, E: int, steps: int, kind: str, lr: float,
            sd: int) -> StochasticResult:
    """The :class:`StochasticResult` of a finished loop ``out`` and its estimate (``ev``, the feasible
    samples' sum r^2 ``e`` of ``E`` drawn): the outcome judged on the loss record (:func:`plateau`)."""
    est = float(e.mean()) if e.size else float("nan")
    se = float(e.std(ddof=1) / math.sqrt(e.size)) if e.size > 1 else float("nan")
    F, G = out.loss, out.grad
    ok, change, se_change, W = plateau(F)
    g_tail = float(np.linalg.norm(np.mean(G[-W:], axis=0)))
    n_inf = int(problem.infeasible_configurations(np.asarray(ev.residuals)[None])[0])
    rel = float(-change / np.mean(F[-W:])) if np.isfinite(change) else float("nan")
    finite = bool(np.all(np.isfinite(out.u))) and math.isfinite(est)
    tail = f"expected squared error {est:.4g} ± {se:.2g} on {int(e.size)} independent samples"
    if not finite:
        status, crit = "nonfinite", "nonfinite"
        msg = f"FAILED (a non-finite design or estimate) after {steps} steps"
    elif n_inf > 0:
        status, crit = "infeasible", "plateau" if ok else "iteration_limit"
        msg = f"INFEASIBLE ({n_inf} configuration(s) penalised at the design) after {steps} steps, {tail}"
    elif ok:
        status, crit = "converged", "plateau"
        msg = (f"converged (loss plateau: trend over the last {W} steps {change:+.2g}, within "
               f"{PLATEAU_SE:g} standard errors {PLATEAU_SE * se_change:.2g}) after {steps} steps, {tail}")
    else:
        status, crit = "iteration_limit", "iteration_limit"
        why = ("too few steps to judge" if not np.isfinite(change) else
               f"the loss still falls: trend over the last {W} steps {change:+.2g}, beyond "
               f"{PLATEAU_SE:g} standard errors {PLATEAU_SE * se_change:.2g}")
        msg = f"NOT CONVERGED (step limit {steps} reached; {why}), {tail}"
    gn = np.linalg.norm(G, axis=1)
    opt = OptResult(
        out.u[None], np.array([est]), np.array([g_tail]), steps, steps * rp.K + rp.K,
        [(int(t), float(F[t]), float(gn[t])) for t in range(steps)], OPTIMISER, 0,
        np.array([status == "converged"]), ("max_iter",), (status,), (crit,), np.array([rel]),
        np.array([steps]), (msg,), None,
    )
    settings = StochasticSettings(rp.K, steps, lr, kind, FINAL_RATE if kind != "constant" else 1.0, CLIP_NORM,
                                  _average_from(steps), sd)
    return StochasticResult(rp, opt, ev, out.u_last, F, G, out.learning_rate,
                            float(out.reference_loss), est, se, E, int(e.size), settings)
