"""Optimisers: the one least-squares solver and bounded minimisation (the only :mod:`jaxopt` entry point).

* :func:`least_squares` -- the package's Levenberg-Marquardt: a trust-region LM batched over starting
  points (Moré 1978; Nielsen 1999 radius updates), residuals and Jacobians from one jitted, vmapped
  ``jax.jacfwd`` (exact derivatives, also through the implicit equilibrium solves), a host loop that
  can report progress per iteration. The design (:mod:`softjax.actuator`), the pipe crawler and the
  model fits (:mod:`softjax.bending.fit`, :mod:`softjax.textile.fit`) all use it.
* :func:`minimize_bounded` -- L-BFGS-B (jaxopt) on a box, jittable and vmappable.

jaxopt is unmaintained: it is imported here and nowhere else, on first use (its deprecation warning silenced),
so replacing it is a one-file change.
"""

from __future__ import annotations

import threading
import time
import warnings
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np


def _jaxopt():
    """jaxopt, imported on first use (it pulls in scipy.optimize: ~0.35 s of every ``import softjax``
    otherwise), its deprecation warnings silenced."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        warnings.simplefilter("ignore", FutureWarning)
        import jaxopt  # on use: jaxopt (unmaintained) loads only when its solver runs
    return jaxopt

class Heartbeat:
    """Progress on a wait: ``with Heartbeat(say, "compiling the design program"):``.

    Prints ``what ...`` on entry, then ``  ... short, 5 s`` every ``every`` seconds (from a daemon
    thread) while the block runs, and ``done`` (with ``{s}`` the elapsed seconds, e.g.
    ``"compiled in {s:.1f} s"``) on a normal exit. Silent when ``say`` is None. ``elapsed`` is the time
    spent in the block. No effect on what the block computes.
    """

    def __init__(self, say: Callable | None, what: str, done: str | None = None, every: float = 5.0,
                 indent: str = "  ", short: str = "still working"):
        self.say, self.what, self.done, self.every, self.indent = say, what, done, float(every), indent
        self.short = short
        self.elapsed = 0.0
        self._stop = threading.Event()
        self._thread = None

    def _tick(self):
        while not self._stop.wait(self.every):
            self.say(f"{self.indent}  ... {self.short}, {time.perf_counter() - self._t0:.0f} s")

    def __enter__(self):
        self._t0 = time.perf_counter()
        if self.say is not None:
            self.say(f"{self.indent}{self.what} ...")
            self._thread = threading.Thread(target=self._tick, daemon=True)
            self._thread.start()
        return self

    def __exit__(self, exc_type, exc, tb):
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        self.elapsed = time.perf_counter() - self._t0
        if self.say is not None and exc_type is None and self.done:
            self.say(f"{self.indent}{self.done.format(s=self.elapsed)}")
        return False


LOG_LEGEND = (
    "log: a line when the best objective falls by more than {rel:.0%}, when the number of active starts "
    "changes, or every {every:g} s\n"
    "  columns: iter = iteration/limit; objective = sum of squared residuals (best start);\n"
    "           |grad| = its gradient norm; accepted k/n = starts whose last step was accepted;\n"
    "           active k = starts still iterating; s = elapsed time")
"""The column legend the Levenberg-Marquardt log prints once (``verbose`` of :func:`least_squares`)."""

STOP_REASONS = ("r_abs", "f_abs", "ftol", "gtol", "xtol", "stalled", "max_iter", "nonfinite")
"""Why a start of :func:`least_squares` stopped (``OptResult.stopped_by``, the test that fired first); the
first five are convergence criteria (see :data:`CRITERIA`)."""

STATUSES = ("converged", "iteration_limit", "stalled", "infeasible", "nonfinite")
"""The outcome of one start (``OptResult.status``): ``"converged"`` (a convergence criterion decided it,
``OptResult.criterion`` says which), ``"iteration_limit"`` (``max_iter`` reached first), ``"stalled"``
(no progress over the patience window without meeting a convergence criterion), ``"infeasible"`` (the
point reached still has infeasible configurations, i.e. penalty residuals, whatever stopped it),
``"nonfinite"`` (the objective at the start is not finite). Only ``"converged"`` is a success."""

CRITERIA = {
    "r_abs": "residual_tolerance",
    "f_abs": "objective_floor",
    "ftol": "relative_change",
    "gtol": "gradient",
    "xtol": "step",
    "stalled": "patience",
    "max_iter": "iteration_limit",
    "nonfinite": "nonfinite",
}
"""``OptResult.criterion`` of each stop reason: the convergence criteria ``"gradient"`` (``|grad f| <
gtol``), ``"relative_change"`` (``|f_k - f_{k-1}| <= ftol f``), ``"step"`` (trust radius ``<= xtol (1 +
|u|)``), ``"objective_floor"`` (``f < f_abs``), ``"residual_tolerance"`` (every ``|r_i| <= r_abs_i``:
the question the residuals ask is answered, e.g. every design target met); and the criteria of a
failure, ``"iteration_limit"``, ``"patience"`` (the stall window), ``"nonfinite"``."""


class OptResult(NamedTuple):
    """Result of a batched optimisation over S starts (every design optimiser returns one).

    u : ndarray (S, n)
        Optimum per start, in the optimiser's coordinates (the design's unconstrained variables).
    value : ndarray (S,)
        Objective ``sum r^2`` at ``u`` (for least squares), or the minimised function.
    grad_norm : ndarray (S,)
        Euclidean norm of the objective's gradient with respect to ``u`` there (the projected gradient
        in the unit box for L-BFGS-B).
    iterations : int
        Iterations of the batched loop (the largest over starts).
    evaluations : int
        Residual + Jacobian (or value + gradient) evaluations, summed over starts.
    history : list of (int, float, float)
        Per iteration: (iteration, best objective, its gradient norm).
    method : str
        ``"lm"`` or ``"lbfgsb"``.
    best : int
        Index of the start with the smallest objective.
    converged : ndarray (S,) of bool
        ``status == "converged"``.
    stopped_by : tuple of str (S,)
        One of :data:`STOP_REASONS` per start.
    status : tuple of str (S,)
        One of :data:`STATUSES` per start.
    criterion : tuple of str (S,)
        The criterion that decided the status (a value of :data:`CRITERIA`; ``"projected_gradient"``
        or ``"line_search"`` for L-BFGS-B).
    relative_change : ndarray (S,)
        The relative change of the objective the last iteration measured, ``|f_k - f_{k-1}| / f_k``
        (for a rejected step the larger of that and the predicted relative decrease); NaN if unknown.
    start_iterations : ndarray (S,) of int
        Iterations each start took before it stopped.
    message : tuple of str (S,)
        One line per start: the status and the numbers that decided it (e.g. ``"converged
        (relative change 3e-13 < 1e-10) after 23 iterations, objective 1.406e-04"``).
    trace : ndarray (iterations + 1, S)
        Objective of every start after each iteration (row 0: at the starts; constant after a start
        stopped).

    No timing: the seconds an optimisation took are the caller's to measure (``time.perf_counter()``
    around the call, where a time is reported), not part of the numerical result.
    """

    u: np.ndarray
    value: np.ndarray
    grad_norm: np.ndarray
    iterations: int
    evaluations: int
    history: list
    method: str
    best: int
    converged: np.ndarray
    stopped_by: tuple
    status: tuple = ()
    criterion: tuple = ()
    relative_change: np.ndarray | None = None
    start_iterations: np.ndarray | None = None
    message: tuple = ()
    trace: np.ndarray | None = None


def describe(status: str, criterion: str, iterations: int, value: float, grad_norm: float,
             relative_change: float, tolerance: float | None = None, infeasible: int = 0,
             ratio: float | None = None) -> str:
    """One line stating an optimisation outcome and the numbers that decided it.

    Parameters
    ----------
    status : str
        One of :data:`STATUSES`.
    criterion : str
        The deciding criterion (a value of :data:`CRITERIA`, ``"projected_gradient"``, ``"line_search"``).
    iterations : int
        Iterations taken.
    value, grad_norm, relative_change : float
        Final objective, its gradient norm and last relative change.
    tolerance : float, optional
        The tolerance the criterion compared against (the iteration limit for ``"iteration_limit"``).
    infeasible : int
        Number of infeasible (penalised) configurations at the point reached.
    ratio : float, optional
        ``max_i |r_i| / r_abs_i`` at the point reached (the ``"residual_tolerance"`` criterion).

    Returns
    -------
    str
        E.g. ``"converged (relative change 3e-13 < 1e-10) after 23 iterations, objective 1.406e-04"``
        or ``"NOT CONVERGED (iteration limit 5 reached; |grad| 2.1e+04), objective 3.2e+01"``.
    """
    tol = "" if tolerance is None else f" < {tolerance:.0e}"
    why = {
        "relative_change": f"relative change {relative_change:.0e}{tol}",
        "gradient": f"|grad| {grad_norm:.1e}{tol}",
        "projected_gradient": f"|projected grad| {grad_norm:.1e}{tol}",
        "step": f"step{tol.replace('<', '<=')} (1 + |u|)",
        "objective_floor": f"objective {value:.1e}{tol}",
        "residual_tolerance": "every residual within its tolerance"
        + ("" if ratio is None else f", largest |r|/tolerance {ratio:.2f}"),
        "iteration_limit": f"iteration limit {tolerance if tolerance is not None else iterations:g} reached; "
        f"|grad| {grad_norm:.1e}, relative change {relative_change:.0e}",
        "patience": f"stalled: no progress over the patience window; |grad| {grad_norm:.1e}, "
        f"relative change {relative_change:.0e}",
        "line_search": f"stalled: line search failed; |projected grad| {grad_norm:.1e}",
        "nonfinite": "objective not finite at the start",
    }.get(criterion, criterion)
    if status == "converged":
        return f"converged ({why}) after {iterations} iterations, objective {value:.3e}"
    head = {"iteration_limit": "NOT CONVERGED", "stalled": "NOT CONVERGED",
            "infeasible": "INFEASIBLE", "nonfinite": "FAILED"}.get(status, status.upper())
    extra = f"{infeasible} configuration(s) penalised; stopped by " if status == "infeasible" else ""
    return f"{head} ({extra}{why}) after {iterations} iterations, objective {value:.3e}"


class BoundedResult(NamedTuple):
    """Result of :func:`minimize_bounded` (jittable): params (optimum, pytree), value, grad_norm
    (of ``fun`` at the optimum), iterations, converged (projected-gradient norm <= tol), grad (the
    gradient there, a pytree like params), failed_linesearch (the last iteration's line search
    failed: no decrease found along the search direction)."""

    params: Any
    value: jax.Array
    grad_norm: jax.Array
    iterations: jax.Array
    converged: jax.Array
    grad: Any = None
    failed_linesearch: Any = None


def residual_and_jacobian(residual_fun: Callable) -> Callable:
    """Batched residuals and Jacobians of ``residual_fun(u, *args) -> r`` (m,), ``u`` (n,).

    Parameters
    ----------
    residual_fun : callable
        ``(u, *args) -> r``: a JAX function of ``u`` (n,) returning the residual vector (m,).

    Returns
    -------
    callable
        ``(U, args) -> (J, r)``, jitted: ``U`` (S, n) points, ``args`` a tuple shared by all of them;
        ``J`` (S, m, n) = dr/du by forward mode (``jax.jacfwd``), ``r`` (S, m). Build it once and pass it
        to :func:`least_squares` as ``jacobian=`` so that repeated calls reuse the compiled program.
    """

    def f(u, args):
        r = residual_fun(u, *args)
        return r, r

    return jax.jit(jax.vmap(jax.jacfwd(f, has_aux=True), in_axes=(0, None)))


def _tr_step(J, r, delta):
    """Levenberg-Marquardt step of the trust-region subproblem min |r + J d|, |d| <= delta:
    d(lam) = -V diag(s / (s^2 + lam)) U^T r, lam >= 0 chosen so |d| = delta when the Gauss-Newton
    step is longer (Moré 1978), by bisection on log(lam) with the SVD of J."""
    U, sv, Vt = np.linalg.svd(J, full_matrices=False)
    c = U.T @ r
    keep = sv > sv[0] * 1e-12

    def d_of(lam):
        return -Vt.T[:, keep] @ (sv[keep] * c[keep] / (sv[keep] ** 2 + lam))

    d = d_of(0.0)
    if np.linalg.norm(d) <= delta:
        return d
    lo, hi = -30.0, np.log(sv[0] ** 2 * 1e8 + 1e-300)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if np.linalg.norm(d_of(np.exp(mid))) > delta:
            lo = mid
        else:
            hi = mid
    return d_of(np.exp(hi))


def least_squares(
    residual_fun: Callable | None,
    U0,
    *,
    args=(),
    max_iter: int = 100,
    ftol: float = 1e-10,
    gtol: float = 1e-8,
    xtol: float = 1e-10,
    f_abs: float = 1e-14,
    r_abs=None,
    delta0: float = 1.0,
    patience: int = 10,
    jacobian: Callable | None = None,
    verbose: Callable | None = None,
    infeasible: Callable | None = None,
) -> OptResult:
    """Minimise ``f(u) = sum r(u)^2`` by batched trust-region Levenberg-Marquardt from the starts ``U0``.

    Each iteration solves the trust-region subproblem (:func:`_tr_step`, SVD of J) for every active
    start, evaluates residuals and Jacobians of all trial points in one batched call, and updates
    the radius by the gain ratio rho (< 1/4: shrink to a quarter of the step; > 3/4 with the step at
    the boundary: double). A spherical region in ``u`` keeps early steps from throwing variables far
    along their transforms.

    A start stops at the first of these tests that holds (:data:`STOP_REASONS`, :data:`CRITERIA`):
    every ``|r_i| <= r_abs_i`` (residual tolerance, when ``r_abs`` is given; also tested at the start);
    ``f < f_abs`` (objective floor); relative change ``<= ftol``: an accepted step decreased f by
    less than ``ftol f``, or a rejected step changed f by at most ``ftol f`` while the model predicted
    at most that decrease (Moré's MINPACK test: at the rounding floor no step can decrease f any
    more); ``|grad f| < gtol``; trust radius ``<= xtol (1 + |u|)`` (step size); a relative decrease
    ``<= 1e-8`` over the last ``patience`` iterations (stalled: *not* converged); ``max_iter``
    iterations (not converged). A start whose final residuals still penalise infeasible
    configurations (``infeasible``) has status ``"infeasible"`` whatever stopped it.

    Parameters
    ----------
    residual_fun : callable or None
        ``(u, *args) -> r`` (m,) with ``u`` (n,): a JAX function (jacfwd-differentiable). May be None
        when ``jacobian`` is given.
    U0 : array (S, n) or (n,)
        Starting points (one row per start).
    args : tuple
        Extra arguments of ``residual_fun``, shared by all starts (arrays are traced, not baked in).
    max_iter : int
        Iteration limit of the batched loop.
    ftol, gtol, xtol, f_abs : float
        Stopping tolerances (see above); ``ftol = 0`` disables the relative-change test.
    r_abs : float or array (m,), optional
        Tolerance of every residual: a start whose residuals are all within it has answered the
        question they ask (a design: every target met to the precision that matters) and stops as
        converged. None (default): no such test.
    delta0 : float
        Initial trust radius in ``u``.
    patience : int
        Window of the stall test, iterations.
    jacobian : callable, optional
        A compiled ``(U, args) -> (J, r)`` from :func:`residual_and_jacobian` to reuse (built here from
        ``residual_fun`` otherwise).
    verbose : callable, optional
        Called with progress lines (e.g. ``print``): once a legend of the columns (:data:`LOG_LEGEND`),
        then a line at an iteration where the best objective fell by more than 10 % since the last line or the
        number of active starts changed, or at least every 5 s (a heartbeat), and once per start when it
        stops (its outcome); None: silent. Logging only: the iterations are the same either way.
    infeasible : callable, optional
        ``r (S, m) ndarray -> (S,) int``: the number of infeasible (penalised) configurations in each
        start's residuals, 0 when feasible. None: every point counts as feasible.

    Returns
    -------
    OptResult
        ``u`` (S, n), ``value`` = sum r^2 (S,), ``grad_norm`` = |2 J^T r| (S,), ``status``,
        ``criterion``, ``converged``, ``stopped_by``, ``relative_change``, ``start_iterations``,
        ``message``, ``history``, ``trace``, ``best`` (index of the smallest value), ``method = "lm"``.
    """
    t0 = time.perf_counter()  # the progress lines' elapsed seconds only: the result carries no timing
    if jacobian is None:
        jacobian = residual_and_jacobian(residual_fun)
    args = tuple(args)

    def fun(U):
        return jacobian(jnp.asarray(U), args)

    U = np.array(np.atleast_2d(np.asarray(U0, float)))
    S, n = U.shape
    J, r = (np.array(a) for a in fun(U))
    f = np.sum(r * r, axis=1)
    delta = np.full(S, float(delta0))
    reason = np.where(np.isfinite(f), "", "nonfinite").astype(object)
    done = ~np.isfinite(f)
    r_tol = None if r_abs is None else np.broadcast_to(np.asarray(r_abs, float), r.shape[1:])

    def within(res):  # every residual within its tolerance (S,)
        return np.zeros(S, bool) if r_tol is None else np.all(np.abs(res) <= r_tol, axis=1)

    met = within(r) & ~done
    reason[met] = "r_abs"
    done = done | met
    stop_it = np.zeros(S, int)
    relchg = np.full(S, np.nan)
    evals = S
    history = []
    f_hist = [f.copy()]
    shown, t_shown = None, t0  # (best objective, active starts) of the last progress line, and when
    if verbose is not None:
        for line in LOG_LEGEND.format(rel=_LOG_REL, every=_LOG_EVERY_S).splitlines():
            verbose("  " + line)
    it = 0
    for it in range(1, max_iter + 1):
        if np.all(done):
            it -= 1
            break
        active = ~done
        step = np.zeros_like(U)
        for s in range(S):
            if active[s]:
                step[s] = _tr_step(J[s], r[s], delta[s])
        Ut = U + step
        Jt, rt = (np.asarray(a) for a in fun(Ut))
        evals += int(np.sum(active))
        ft = np.sum(rt * rt, axis=1)
        lin = r + np.einsum("smn,sn->sm", J, step)
        pred = f - np.sum(lin * lin, axis=1)
        rho = np.where(pred > 0, (f - ft) / np.where(pred > 0, pred, 1.0), -1.0)
        acc = active & np.isfinite(ft) & (ft < f)
        fs = np.maximum(f, 1e-300)
        with np.errstate(invalid="ignore"):
            # accepted: the actual relative decrease; rejected: the larger of |actual| and predicted
            chg = np.where(acc, (f - ft) / fs, np.maximum(np.abs(f - ft), pred) / fs)
        chg = np.where(np.isfinite(chg), chg, np.inf)
        relchg = np.where(active, chg, relchg)
        U[acc], J[acc], r[acc] = Ut[acc], Jt[acc], rt[acc]
        f[acc] = ft[acc]
        snorm = np.linalg.norm(step, axis=1)
        delta = np.where(
            rho < 0.25, 0.25 * snorm, np.where((rho > 0.75) & (snorm > 0.95 * delta), 2.0 * delta, delta)
        )
        delta = np.where(done, delta, np.maximum(delta, 0.0))
        gn = 2.0 * np.linalg.norm(np.einsum("smn,sm->sn", J, r), axis=1)
        f_hist.append(f.copy())
        stalled = (f_hist[max(0, it - patience)] - f) <= 1e-8 * f if it >= patience else np.zeros(S, bool)
        unorm = np.linalg.norm(U, axis=1)
        for name, hit in (("r_abs", within(r)), ("f_abs", f < f_abs), ("ftol", chg <= ftol),
                          ("gtol", gn < gtol), ("xtol", delta <= xtol * (1.0 + unorm)), ("stalled", stalled)):
            new = hit & ~done  # the first test a start meets is why it stopped
            reason[new] = name
            stop_it[new] = it
            done = done | new
        b = int(np.argmin(f))
        history.append((it, float(f[b]), float(gn[b])))
        if verbose is not None:
            now = (float(f[b]), int((~done).sum()))
            tick = time.perf_counter()
            if (shown is None or now[1] != shown[1] or now[0] < shown[0] * (1.0 - _LOG_REL)
                    or tick - t_shown >= _LOG_EVERY_S or np.all(done)):
                verbose(f"  iter {it:3d}/{max_iter}  objective {f[b]:.6e}  |grad| {gn[b]:.2e}  "
                        f"accepted {int(acc.sum())}/{S}  active {now[1]}  {tick - t0:6.1f} s")
                shown, t_shown = now, tick
            for s in np.flatnonzero(active & done):
                verbose(f"  start {s} stopped: " + _describe_lm(reason[s], it, f[s], gn[s], relchg[s], 0,
                                                                  ftol, gtol, xtol, f_abs, max_iter,
                                                                  _ratio(r[s], r_tol)))
        if np.all(done):
            break
    gn = 2.0 * np.linalg.norm(np.einsum("smn,sm->sn", J, r), axis=1)
    stop_it[reason == ""] = it
    reason[reason == ""] = "max_iter"
    n_inf = np.zeros(S, int) if infeasible is None else np.asarray(infeasible(r), int).reshape(S)
    stopped = tuple(str(x) for x in reason)
    status = tuple(_lm_status(x, k) for x, k in zip(stopped, n_inf))
    criterion = tuple(CRITERIA[x] for x in stopped)
    message = tuple(
        _describe_lm(stopped[s], int(stop_it[s]), f[s], gn[s], relchg[s], int(n_inf[s]), ftol, gtol, xtol,
                     f_abs, max_iter, _ratio(r[s], r_tol))
        for s in range(S)
    )
    if verbose is not None:
        for s in np.flatnonzero(reason == "max_iter"):
            verbose(f"  start {s} stopped: {message[s]}")
    converged = np.array([x == "converged" for x in status])
    return OptResult(U, f, gn, it, evals, history, "lm", int(np.argmin(f)),
                     converged, stopped, status, criterion, relchg, stop_it, message, np.array(f_hist))


_LOG_REL = 0.1  # a new best objective is logged when it falls by more than this, relative
_LOG_EVERY_S = 5.0  # ... and at least this often (s)


def _lm_status(reason: str, n_infeasible: int) -> str:
    """:data:`STATUSES` entry of a stop reason (``"infeasible"`` when configurations are penalised)."""
    st = "converged" if reason in ("r_abs", "f_abs", "ftol", "gtol", "xtol") else {
        "stalled": "stalled", "max_iter": "iteration_limit"}.get(reason, "nonfinite")
    return "infeasible" if n_infeasible > 0 and st != "nonfinite" else st


def _ratio(r, r_tol) -> float | None:
    """``max_i |r_i| / r_abs_i`` of one residual vector (None without tolerances; residuals with a zero
    tolerance count only when they are not zero)."""
    if r_tol is None:
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(r_tol > 0, np.abs(r) / np.where(r_tol > 0, r_tol, 1.0), np.where(r == 0, 0.0, np.inf))
    return float(np.max(q)) if q.size else 0.0


def _describe_lm(reason, iterations, value, grad_norm, relative_change, n_infeasible, ftol, gtol, xtol, f_abs,
                 max_iter, ratio=None) -> str:
    tol = {"f_abs": f_abs, "ftol": ftol, "gtol": gtol, "xtol": xtol, "max_iter": max_iter}.get(reason)
    return describe(_lm_status(reason, n_infeasible), CRITERIA[reason], int(iterations), float(value),
                    float(grad_norm), float(relative_change), tol, int(n_infeasible),
                    ratio if reason == "r_abs" else None)


def minimize_bounded(fun: Callable, x0, bounds, args=(), maxiter: int = 200, tol: float = 1e-9,
                     value_and_grad: bool = False) -> BoundedResult:
    """Minimise ``fun(x, *args)`` subject to ``bounds = (lower, upper)`` with L-BFGS-B (jaxopt).

    Parameters
    ----------
    fun : callable
        ``(x, *args) -> value`` differentiable with ``jax.grad``; or, with ``value_and_grad``,
        ``(x, *args) -> (value, gradient)`` (e.g. a forward-mode gradient).
    x0 : pytree
        Start (inside the bounds).
    bounds : (pytree, pytree)
        Lower and upper bounds of the shape of ``x0`` (``-inf`` / ``inf`` allowed).
    args : tuple
        Extra arguments of ``fun``.
    maxiter : int
        Iteration limit.
    tol : float
        Stop when the norm of the projected gradient is <= ``tol``.
    value_and_grad : bool
        ``fun`` returns (value, gradient) itself (static). Such a ``fun`` may be a
        ``jax.pure_callback`` to an already compiled function (as the design's L-BFGS-B does), so that
        a large program is not compiled again inside the loop.

    Returns
    -------
    BoundedResult
        Jittable and vmappable.
    """
    solver = _jaxopt().LBFGSB(fun=fun, value_and_grad=value_and_grad, maxiter=maxiter, tol=tol)
    res = solver.run(x0, bounds, *args)
    g = fun(res.params, *args)[1] if value_and_grad else jax.grad(fun)(res.params, *args)
    gn = jnp.sqrt(sum(jnp.sum(v * v) for v in jax.tree_util.tree_leaves(g)))
    return BoundedResult(res.params, res.state.value, gn, res.state.iter_num, res.state.error <= tol, g,
                         res.state.failed_linesearch)
