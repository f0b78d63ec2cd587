"""Optimisers for a design :class:`~.problem.Problem`, batched over starting points.

* ``"lm"`` (default): the package's Levenberg-Marquardt (:func:`softjax.core.optim.least_squares`) on
  the residual vector in the unconstrained coordinates of :mod:`softjax.core.transforms`. Residuals
  and their Jacobian come from one jitted, vmapped ``jax.jacfwd`` (:class:`ResidualJacobian`: exact
  derivatives through the implicit equilibrium solves, forward mode: 10-20 variables); every start
  takes one step per iteration in the same batched call, and the host loop prints progress (best
  objective, its gradient norm).
* ``"lbfgsb"``: L-BFGS-B (:func:`softjax.core.optim.minimize_bounded`) on the objective sum r^2
  over the box of the bounded design (its affine unit box), with the gradient from the same
  compiled Jacobian, one start after the other (:func:`lbfgsb`). The design written to the recipe,
  ``to_bounded(u)``, is the one whose objective was minimised.

Both return :class:`softjax.core.optim.OptResult` (:data:`OptimiseResult`), with ``best`` the index of
the start with the smallest objective and, per start, an explicit outcome: ``status`` one of
:data:`softjax.core.optim.STATUSES` (``"converged"``, ``"iteration_limit"``, ``"stalled"``,
``"infeasible"``: the point reached still has penalised configurations, ``"nonfinite"``), the
``criterion`` that decided it, and a one-line ``message`` with the numbers; no timing (the caller times
the call where it reports a time: :func:`softjax.actuator.run.design_timed`). Adam was offered once and
is gone: a first-order method with a fixed step does not reach the least-squares optimum in a useful
number of iterations.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from softjax.actuator.problem import Problem, point
from softjax.actuator.segments import response_table
from softjax.core.cache import Program, memo
from softjax.core.optim import (
    Heartbeat,
    OptResult,
    describe,
    least_squares,
    minimize_bounded,
    residual_and_jacobian,
)
from softjax.core.problem import LeastSquaresProblem, StructuredProblem
from softjax.core.transforms import to_bounded, to_unconstrained, unit_scaling

OptimiseResult = OptResult
"""The result of every design optimiser (alias of :class:`softjax.core.optim.OptResult`)."""


class DesignProgram:
    """The one compiled program of a design problem's structure: residuals, their Jacobian and the
    full evaluation of a batch of designs, from one set of equilibrium solves.

    ``jax.vmap`` over the rows of ``jax.jacfwd`` of :func:`softjax.actuator.problem.point` (exact
    derivatives through the implicit equilibrium solves, forward mode), with the problem's numbers
    (targets, weights: ``Problem.values()``) and two switches as traced arguments: ``use_given``
    (every initial length given, no projection) and ``whole`` (whole fibre counts, the
    fabrication-rounded recipe's). Every problem of the same ``Problem.structure()`` (a design file
    run again, new targets of the same layout), the optimisers, the evaluation of the optimum and of
    its rounded recipe all run this one executable; it is traced once per softjax version (kept on
    disk, :class:`softjax.core.cache.Program`).

    Batches smaller than the largest one compiled so far are padded to it (rows are independent), so
    evaluating one design after optimising S starts runs the same executable.

    Parameters
    ----------
    problem : Problem
        The design problem whose static parts the program closes over (its structure).
    """

    def __init__(self, problem):
        tmpl = problem

        def batch(X, L0, G, W, values):
            pb = tmpl.with_values(values, W)
            # every segment state of every start and configuration in one flat batch of solves, with
            # its derivatives w.r.t. (angle, pressure); the rest of the design (chain, projection,
            # residuals) is differentiated per start by jacfwd through the linearised responses
            alpha, _, P = jax.vmap(pb.split)(X)
            table = response_table(pb.models, pb.actuator, alpha, P)

            def one(x, l0_given, row):
                r, ev = point(pb, x, l0_given, G, row)
                return r, (r, ev)

            J, (r, ev) = jax.vmap(jax.jacfwd(one, has_aux=True))(X, L0, table)
            return J, r, ev

        self.n_seg = len(problem.actuator.kinds)
        self.program = Program(batch, ("design", problem.structure()), "design")
        self.rows = 0

    def __call__(self, values, X, l0_given=None, whole=False):
        """``values`` (``Problem.values()``), ``X`` (S, n) bounded designs -> (J (S, m, n) = dr/dx,
        r (S, m), Evaluation with leading axis S). ``l0_given`` (S, n_seg) mm: evaluate the designs
        with every initial length given (no projection; :func:`softjax.actuator.problem.evaluate_design`).
        ``whole``: with whole fibre counts ``round(fibre_density sin|alpha|)`` (the rounded recipe)."""
        X = np.atleast_2d(np.asarray(X, float))
        S = X.shape[0]
        rows = max(S, self.rows)
        L0 = np.zeros((S, self.n_seg)) if l0_given is None else np.atleast_2d(np.asarray(l0_given, float))
        G = np.asarray(l0_given is not None)  # one switch for the batch
        W = np.asarray(bool(whole))
        if rows > S:  # pad to the compiled batch: the same executable, the extra rows discarded
            pad = lambda a: np.concatenate([a, np.repeat(a[:1], rows - S, axis=0)])
            X, L0 = pad(X), pad(L0)
        self.rows = rows
        out = self.program(X, L0, G, W, values)
        return out if rows == S else jax.tree_util.tree_map(lambda a: a[:S], out)


def values_program(problem):
    """The compiled batched residuals and Jacobian ``(X (S, n), values) -> (J (S, m, n), r (S, m))``
    of a problem with ``structure()``, ``values()`` and ``residuals_given(values, x)`` (a
    :class:`~softjax.actuator.tolerance.RobustProblem`): a :class:`softjax.core.cache.Program` keyed by
    the structure, so the numbers are arguments and the traced program is kept on disk."""

    def f(x, values):
        r = problem.residuals_given(values, x)
        return r, r

    name = type(problem).__name__
    return Program(jax.vmap(jax.jacfwd(f, has_aux=True), in_axes=(0, None)), (name, problem.structure()),
                   name.lower())


def design_program(problem) -> DesignProgram:
    """The :class:`DesignProgram` of ``problem``'s structure (``Problem.structure()``), built once per
    structure (:func:`softjax.core.cache.memo`) and shared by every problem of that structure."""
    return memo(("design_program", problem.structure()), lambda: DesignProgram(problem))


def _is_design_problem(problem) -> bool:
    return isinstance(problem, Problem)


class ResidualJacobian:
    """Compiled residuals and Jacobians of a problem, batched over points: the one compiled program
    every design optimiser uses.

    The residuals are differentiated with respect to the bounded design ``x`` (one jitted, vmapped
    ``jax.jacfwd``; for a design :class:`~.problem.Problem` its :class:`DesignProgram`, shared by
    every problem of the same structure); the Jacobian in the unconstrained coordinates follows by the
    chain rule with the diagonal slope dx/du of the transforms.

    Parameters
    ----------
    problem : softjax.core.problem.LeastSquaresProblem
        A design :class:`~.problem.Problem` (its :class:`DesignProgram`), a
        :class:`~softjax.core.problem.StructuredProblem` (one program per structure, kept on disk: the
        robust design, the crawler's gait) or any other least-squares problem (its residuals jitted).
    """

    def __init__(self, problem):
        if not isinstance(problem, LeastSquaresProblem):
            raise TypeError(f"{type(problem).__name__} is not a least-squares problem: it needs "
                            "'variables' and 'residuals_of_x(x)' (softjax.core.problem.LeastSquaresProblem)")
        V = problem.variables
        self.variables = V
        if _is_design_problem(problem):
            self.design = design_program(problem)
            self.values = problem.values()
            self.problem = problem
            self._of_x = None
        elif isinstance(problem, StructuredProblem):
            # structure (static) and values (traced) like a design problem: one program per
            # structure, kept on disk, so a later process loads it instead of tracing it again
            self.design = None
            prog = memo((type(problem).__name__, problem.structure()), lambda: values_program(problem))
            vals = problem.values()
            self._of_x = lambda X, args: prog(X, vals)
        else:
            self.design = None
            self._of_x = residual_and_jacobian(problem.residuals_of_x)
        self._slope = memo(("bound_slope", V), lambda: Program(jax.vmap(
            lambda u: (to_bounded(V, u), jnp.diagonal(jax.jacfwd(lambda w: to_bounded(V, w))(u)))),
            ("bound_slope", V), "slope"))

    def of_x(self, X):
        """``X`` (S, n) bounded designs -> (J (S, m, n) = dr/dx, r (S, m))."""
        if self.design is not None:
            J, r, _ = self.design(self.values, X)
            return J, r
        return self._of_x(jnp.asarray(X, float), ())

    def evaluate(self, X, l0_given=None, whole=False):
        """Evaluations (leading axis S) of the bounded designs ``X`` (S, n) by the same compiled
        program (design problems only); ``l0_given``, ``whole`` as in :meth:`DesignProgram.__call__`."""
        return self.design(self.values, X, l0_given, whole)[2]

    def __call__(self, U):
        """``U`` (S, n) unconstrained points -> (J (S, m, n) = dr/du, r (S, m))."""
        X, slope = self._slope(np.atleast_2d(np.asarray(U, float)))
        J, r = self.of_x(X)
        return J * slope[:, None, :], r


def compiled(problem, name, build: Callable):
    """``build()`` once per (equal) problem and ``name``, then reused (:func:`softjax.core.cache.memo`,
    the one table of compiled programs): the compiled programs of a problem built again from the same
    file (a second ``design_file`` call, a notebook cell run again) are not traced or compiled again.
    Problems that cannot be hashed are not cached."""
    return memo((problem, name), build)


def residual_jacobian(problem) -> ResidualJacobian:
    """The compiled batched residuals and Jacobian of ``problem`` (:class:`ResidualJacobian`):
    ``fun(U)`` with ``U`` (S, n) unconstrained returns ``(J (S, m, n), r (S, m))``. Built once per
    problem (:func:`compiled`; the heavy program of a design problem once per structure) and reused."""
    return compiled(problem, "residual_jacobian", lambda: ResidualJacobian(problem))


def levenberg_marquardt(problem, U0, max_iter: int = 100, verbose: Callable | None = print,
                        fun: ResidualJacobian | None = None, **tolerances) -> OptResult:
    """Batched trust-region Levenberg-Marquardt on the residuals of ``problem`` from the starts ``U0``.

    A thin wrapper of :func:`softjax.core.optim.least_squares` (see there for the algorithm and the
    stopping tests); f = sum r^2 in the unconstrained coordinates. A start whose final residuals still
    penalise configurations (``problem.infeasible_configurations``, where the problem has it) ends
    ``"infeasible"``.

    Parameters
    ----------
    problem : Problem
        Anything with ``variables`` and ``residuals_of_x(x)`` (see :class:`ResidualJacobian`).
    U0 : array (S, n)
        Unconstrained starting points.
    max_iter : int
        Iteration limit.
    verbose : callable or None
        Progress printer: a line when the best objective changes, and each start's outcome.
    fun : ResidualJacobian, optional
        The compiled ``residual_jacobian(problem)`` to reuse (else built here).
    **tolerances
        ``ftol``, ``gtol``, ``xtol``, ``f_abs``, ``r_abs``, ``delta0``, ``patience`` of
        :func:`softjax.core.optim.least_squares` (its defaults otherwise; ``r_abs`` defaults to the
        problem's ``residual_tolerances()`` where it has them: a design meeting every target to
        1 micrometre and 0.001 degree has converged).

    Returns
    -------
    OptResult
        ``method = "lm"``, with ``status``, ``criterion``, ``message`` per start.
    """
    fun = fun or residual_jacobian(problem)
    first = [True]

    def jacobian(U, args):
        if not first[0]:
            return fun(U)
        first[0] = False  # the first call compiles the program (or loads it from JAX's cache)
        S = len(np.atleast_2d(U))
        with Heartbeat(verbose, "compiling the design program (first run; cached afterwards) and "
                       f"evaluating {S} start(s)", "compiled and evaluated in {s:.1f} s", short="compiling"):
            return jax.block_until_ready(fun(U))

    if verbose is not None:
        verbose(f"  Levenberg-Marquardt, {len(np.atleast_2d(U0))} start(s), at most {max_iter} iterations")
    if "r_abs" not in tolerances and callable(getattr(problem, "residual_tolerances", None)):
        tolerances["r_abs"] = problem.residual_tolerances()  # every target met: converged
    return least_squares(None, U0, max_iter=max_iter, jacobian=jacobian, verbose=verbose,
                         infeasible=getattr(problem, "infeasible_configurations", None), **tolerances)


def lbfgsb(problem, U0, max_iter: int = 500, tol: float = 1e-9, verbose: Callable | None = print,
           fun: ResidualJacobian | None = None) -> OptResult:
    """L-BFGS-B on f(x) = sum r(x)^2 over the box of the bounded design, one start after the other.

    The optimiser works in the affine unit box of the bounds
    (:func:`softjax.core.transforms.unit_scaling`: x = lo + (hi - lo) s, s in [0, 1]), where a
    design on a bound is an active constraint, not a flat point of a transform. The objective and
    its gradient ``2 (dr/dx)^T r (hi - lo)`` come from the same compiled residual Jacobian as the
    Levenberg-Marquardt method (:class:`ResidualJacobian`), reached from jaxopt's compiled loop through
    a ``jax.pure_callback`` (the residual program is compiled once, not again inside the loop). The
    optimum is returned in unconstrained coordinates by the inverse transform with no margin, so
    ``to_bounded(u)`` is the design L-BFGS-B minimised.

    Parameters
    ----------
    problem : Problem
        Needs ``variables`` and ``residuals_of_x(x)``.
    U0 : array (S, n)
        Unconstrained starting points.
    max_iter : int
        Iteration limit of each start.
    tol : float
        Stop when the projected gradient norm in the unit box is <= ``tol``.
    verbose : callable or None
        Printer of one line per start.
    fun : ResidualJacobian, optional
        The compiled ``residual_jacobian(problem)`` to reuse.

    Returns
    -------
    OptResult
        ``method = "lbfgsb"``; ``u`` = ``to_unconstrained(x_opt, margin=0)``; ``value`` the objective
        there; ``grad_norm`` the projected gradient norm in the unit box; ``iterations`` the largest
        over starts; ``history`` one entry per start (its iterations, objective, gradient norm).
        ``status``: ``"converged"`` (criterion ``"projected_gradient"``: its norm <= ``tol``),
        ``"stalled"`` (criterion ``"line_search"``: the last line search found no decrease),
        ``"iteration_limit"``, or ``"infeasible"`` (penalised configurations at the optimum);
        ``relative_change`` the relative decrease of the objective at its last improvement.
    """

    t0 = time.perf_counter()  # the progress lines' elapsed seconds only: the result carries no timing
    fun = fun or residual_jacobian(problem)
    V = problem.variables
    offset, scale, lower, upper = unit_scaling(V)
    evals, seen = [0], []

    def host(s):
        evals[0] += 1
        J, r = (np.asarray(a)[0] for a in fun.of_x((offset + scale * np.asarray(s))[None]))
        seen.append(float(r @ r))
        return np.asarray(r @ r), 2.0 * (J.T @ r) * scale

    shapes = (jax.ShapeDtypeStruct((), jnp.float64), jax.ShapeDtypeStruct((len(V),), jnp.float64))

    def value_and_grad(s):
        return jax.pure_callback(host, shapes, s)

    lo, hi = jnp.asarray(lower), jnp.asarray(upper)

    @jax.jit
    def run(s0):
        res = minimize_bounded(value_and_grad, jnp.clip(s0, lo, hi), (lo, hi), maxiter=max_iter, tol=tol,
                               value_and_grad=True)
        pg = jnp.where(((res.params <= lo) & (res.grad > 0)) | ((res.params >= hi) & (res.grad < 0)),
                       0.0, res.grad)  # projected gradient
        return res, jnp.linalg.norm(pg)

    count = getattr(problem, "infeasible_configurations", None)
    U, val, gn, its, history, status, crit, rel, msg, why = ([] for _ in range(10))
    for k, u0 in enumerate(np.atleast_2d(np.asarray(U0, float))):
        s0 = (np.asarray(to_bounded(V, jnp.asarray(u0))) - offset) / scale
        seen.clear()
        what = (f"L-BFGS-B start {k}: compiling (first run; cached afterwards) and iterating" if k == 0
                else f"L-BFGS-B start {k}: iterating")
        with Heartbeat(verbose, what, None, short="iterating"):
            res, pgn = jax.block_until_ready(run(jnp.asarray(s0)))
        x = offset + scale * np.asarray(res.params)
        U.append(np.asarray(to_unconstrained(V, x, margin=0.0)))
        val.append(float(res.value))
        gn.append(float(pgn))
        its.append(int(res.iterations))
        rel.append(_last_improvement(seen, val[-1]))
        n_inf = 0 if count is None else int(np.asarray(count(np.asarray(fun.of_x(x[None])[1])))[0])
        if bool(res.converged):
            st, c, reason, t = "converged", "projected_gradient", "gtol", tol
        elif bool(res.failed_linesearch) and its[-1] < max_iter:
            st, c, reason, t = "stalled", "line_search", "stalled", None
        else:
            st, c, reason, t = "iteration_limit", "iteration_limit", "max_iter", max_iter
        if n_inf > 0 and bool(np.isfinite(val[-1])):
            st = "infeasible"
        status.append(st)
        crit.append(c)
        why.append(reason)
        msg.append(describe(st, c, its[-1], val[-1], gn[-1], rel[-1], t, n_inf))
        history.append((its[-1], val[-1], gn[-1]))
        if verbose is not None:
            verbose(f"  L-BFGS-B start {k}: {msg[-1]} ({time.perf_counter() - t0:.1f} s)")
    val = np.array(val)
    return OptResult(
        np.array(U), val, np.array(gn), max(its), evals[0], history, "lbfgsb",
        int(np.argmin(val)), np.array([s == "converged" for s in status]), tuple(why), tuple(status),
        tuple(crit), np.array(rel), np.array(its), tuple(msg), None,
    )


def _last_improvement(values, final: float) -> float:
    """Relative decrease of the objective at its last improvement: (best value evaluated before the
    final one was first reached - final) / final; NaN if nothing was evaluated before it."""
    v = np.asarray(values, float)
    hit = np.flatnonzero(v <= final * (1.0 + 1e-15) + 1e-300)
    if not hit.size or hit[0] == 0:
        return float("nan")
    return float((np.min(v[: hit[0]]) - final) / max(abs(final), 1e-300))


METHODS = {"lm": levenberg_marquardt, "lbfgsb": lbfgsb}
"""The optimisers a design file may name (``[optimiser] method``)."""


def optimise(problem, U0, method: str = "lm", **kw) -> OptResult:
    """Run ``method`` (a key of :data:`METHODS`) from the starts ``U0`` (S, n).

    Parameters
    ----------
    problem : Problem
        The design problem.
    U0 : array (S, n) or (n,)
        Unconstrained starting points.
    method : str
        ``"lm"`` or ``"lbfgsb"``.
    **kw
        Passed to the method (``max_iter``, ``verbose``, ...).

    Returns
    -------
    OptResult
    """
    if method not in METHODS:
        raise ValueError(f"method = {method!r}; allowed: {', '.join(METHODS)}")
    return METHODS[method](problem, np.atleast_2d(np.asarray(U0, float)), **kw)


def evaluate_designs(problem, X):
    """Evaluations of the bounded designs ``X`` (S, n) of a design problem (leading axis S, NumPy),
    by the problem's compiled :class:`DesignProgram` (the optimiser's own program: nothing is traced
    or compiled again after an optimisation of the same problem structure)."""
    ev = residual_jacobian(problem).evaluate(X)
    return jax.tree_util.tree_map(np.asarray, ev)


def evaluate_given(problem, alpha, l0, pressures, whole: bool = False):
    """The design with every initial length given (no projection), evaluated by the problem's compiled
    :class:`DesignProgram`: :func:`softjax.actuator.problem.evaluate_design` with, for ``whole``, whole
    fibre counts. alpha (n_seg,) rad, l0 (n_seg,) mm, pressures (N,) MPa; returns the Evaluation (NumPy)."""
    alpha, l0, P = (np.asarray(a, float) for a in (alpha, l0, pressures))
    x = np.array([alpha[v.segment] if v.kind == "alpha" else l0[v.segment] if v.kind == "length"
                  else P[v.config] for v in problem.variables])
    ev = residual_jacobian(problem).evaluate(x[None], l0[None], whole)
    return jax.tree_util.tree_map(lambda a: np.asarray(a)[0], ev)
