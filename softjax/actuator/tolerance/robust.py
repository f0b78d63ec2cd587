"""Robust design: the robust least-squares problem (:class:`RobustProblem`), its minimisation
(:func:`robust_design`) and the comparison of a nominal and a robust design under the same fresh
Monte Carlo samples (:func:`comparison`).

docs/physics.md section 5.8. :class:`RobustProblem`'s residuals of K common-random-number samples
divided by sqrt(K) let the unchanged least-squares optimiser minimise the sample-average squared
error; the ``"stochastic"`` mode is :mod:`softjax.actuator.tolerance.stochastic` (Adam on fresh samples).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.actuator.optimise import evaluate_designs, optimise
from softjax.actuator.problem import PENALTY
from softjax.actuator.tolerance.propagation import MonteCarlo, Spread, measures_of, monte_carlo, spread
from softjax.actuator.tolerance.spec import ROBUST_MODES, Tolerances, components, sample
from softjax.core.problem import LeastSquaresObjective
from softjax.core.transforms import to_bounded

ROBUST_FTOL = 1e-8
"""Relative-change tolerance of the Levenberg-Marquardt robust design."""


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
      draws afresh and passes as ``values["deltas"]`` (:mod:`softjax.actuator.tolerance.stochastic`, which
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
        drawn by :mod:`softjax.actuator.tolerance.stochastic`.)"""
        if self.mode == "stochastic":
            return self.residuals_given({**self.values(), "deltas": np.asarray(self.mean, float)[None]}, x)
        return self.residuals_given(self.values(), x)

    # ---- compiled programs: structure (static) and values (traced), as Problem --------------------
    def structure(self):
        """Hashable key of everything that shapes the compiled robust program: the nominal problem's
        :meth:`~softjax.actuator.problem.Problem.structure`, the mode, the number of tolerance
        components and of samples. Robust problems of equal structure share one compiled program
        (kept on disk, :class:`softjax.core.cache.Program`) whatever their :meth:`values`."""
        return (self.problem.structure(), self.mode, len(self.mean), self.K)

    def values(self) -> dict:
        """The numbers the compiled program takes as arguments (NumPy pytree): the nominal problem's
        :meth:`~softjax.actuator.problem.Problem.values`, the components' mean and standard deviation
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
    (:func:`softjax.actuator.tolerance.stochastic.robust_design`, from the first start; ``max_iter`` and
    ``method`` do not apply: ``tol.robust_steps`` steps).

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
        ``"lm"`` or ``"lbfgsb"`` (:func:`softjax.actuator.optimise.optimise`).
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
    if mode == "stochastic":
        # optax is imported for this mode only (start-up time); stochastic imports this module
        from softjax.actuator.tolerance import stochastic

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


class Comparison(NamedTuple):
    """Two designs under the same fresh Monte Carlo samples (:func:`comparison`): ``samples`` and
    ``seed`` of those samples; per design (``nominal``, ``robust``) the :class:`MonteCarlo` and its
    :class:`Spread` over the feasible samples."""

    samples: int
    seed: int
    nominal: MonteCarlo
    robust: MonteCarlo
    nominal_stats: Spread
    robust_stats: Spread


def comparison(problem, nominal_ev, robust_ev, tol: Tolerances, samples: int | None = None,
               seed: int | None = None) -> Comparison:
    """The nominal and the robust design under the same fresh Monte Carlo samples (``tol.samples``
    samples of ``tol.seed``, not the robust objective's; ``samples``, ``seed`` override them). Eager."""
    comps = components(tol, problem.actuator)
    S = int(tol.samples if samples is None else samples)
    sd = int(tol.seed if seed is None else seed)
    D = sample(comps, S, sd)
    a, b = monte_carlo(problem, nominal_ev, D), monte_carlo(problem, robust_ev, D)
    return Comparison(S, sd, a, b, spread(a), spread(b))
