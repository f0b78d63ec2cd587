"""Run a design end to end: the library entry point behind ``softjax design`` (notebooks use it too).

:func:`design_file` loads a TOML design file and optimises it; :func:`design` takes an already loaded
file and models. Both return ``(problem, evaluation, simulation, OptimiseResult)``; units of the
simulation: mm, degrees, kPa. :func:`design_timed` (what ``softjax design`` runs) returns the same and
the :class:`Timing` of the run: the seconds are measured here, around the optimiser's call, not by the
optimiser (its result carries no timing); :func:`robust` / :func:`robust_timed` likewise for the robust
design. :func:`evaluate_rounded` re-evaluates the fabrication-rounded recipe of a design (whole fibre
counts) with the forward model.
"""

from __future__ import annotations

import dataclasses
import time
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.actuator import tolerance
from softjax.actuator.chain import forward
from softjax.actuator.optimise import compiled, evaluate_designs, evaluate_given, optimise
from softjax.actuator.segments import ElastomerModels
from softjax.core import units
from softjax.core.cache import Program
from softjax.core.optim import Heartbeat
from softjax.core.transforms import random_starts, to_bounded


class Timing(NamedTuple):
    """Seconds of a design run (:func:`design_timed`, :func:`robust_timed`), measured there around the
    optimiser's call: ``optimisation`` (compilation included where it happened inside; recipe.json's
    ``solver.wall_s``)."""

    optimisation: float


def design_file(path, targets="default", follow=None, objective=None, method=None, starts=None,
                max_iter=None, verbose=None, whole_fibres=None):
    """Load a ``softjax.actuator/1`` TOML design file and design it (see :func:`design`).

    Parameters
    ----------
    path : str or Path
        The design file (e.g. ``designs/index_finger.toml``).
    targets : str
        ``"default"`` (the ``[targets]`` table) or the name of a ``[target_sets.NAME]`` table.
    follow : str, optional
        ``"top"`` or ``"bottom"``: the line that follows the motion (default: the file's).
    objective : str, optional
        ``"links"`` or ``"source"`` (default: the file's).
    method : str, optional
        ``"lm"`` or ``"lbfgsb"`` (default: the file's ``[optimiser] method``).
    starts, max_iter : int, optional
        Override the file's ``[optimiser]`` (the source's initial guess is the first start).
    verbose : callable, optional
        ``print`` for progress (the compile phase, the optimiser's log, the evaluation of the best
        design, each with its elapsed time); None: silent.
    whole_fibres : bool, optional
        Design with whole fibre counts ``round(fibre_density sin|alpha|)`` (default: the file's
        ``[materials] whole_fibres``, itself false by default).

    Returns
    -------
    (Problem, Evaluation, Simulation, OptResult)
        See :func:`design`.

    Raises
    ------
    softjax.core.errors.DesignFileError
        A malformed design file (the message names the file and the key).
    FileNotFoundError
        No file at ``path``.
    """
    from softjax.actuator.designfile import load  # on use: not loaded by `import softjax` (start-up time)

    df = load(path)
    if whole_fibres is not None:
        df = df.with_whole_fibres(whole_fibres)
    return design(df, ElastomerModels(df.actuator.materials), targets, follow, objective, method, starts,
                  max_iter, verbose)


def design(df, models, targets="default", follow=None, objective=None, method=None, starts=None,
           max_iter=None, verbose=print):
    """Optimise a loaded design file with ``models`` and evaluate the best design. Eager.

    :func:`design_timed` without its :class:`Timing` (the same run).

    Parameters
    ----------
    df : DesignFile
        From :func:`softjax.actuator.designfile.load`.
    models : ElastomerModels
        The physics (or a stand-in with the same methods).
    targets, follow, objective, method, starts, max_iter, verbose
        As in :func:`design_file`.

    Returns
    -------
    problem : Problem
    evaluation : Evaluation
        ``problem.evaluate(x)`` (NumPy, internal units) at ``x = to_bounded(res.u[res.best])``: the
        design whose objective the optimiser minimised.
    simulation : Simulation
        The same design in user units (mm, degrees, kPa), with its 3-D poses.
    res : OptResult
        The optimiser's result (all starts; ``res.best`` the best). It is returned whatever the
        outcome: ``res.status[res.best]`` (``"converged"``, ``"iteration_limit"``, ``"stalled"``,
        ``"infeasible"``, ``"nonfinite"``), ``res.criterion`` and ``res.message`` say whether the
        design is an optimum; the CLI exits 1 unless it is ``"converged"``.

    Raises
    ------
    ValueError
        Objective weights that are negative, not finite, or all zero (an identically zero objective).
    """
    return design_timed(df, models, targets, follow, objective, method, starts, max_iter, verbose)[:4]


def design_timed(df, models, targets="default", follow=None, objective=None, method=None, starts=None,
                 max_iter=None, verbose=print):
    """:func:`design`, and the seconds its optimisation took, measured here around the optimiser's call.

    Parameters
    ----------
    df, models, targets, follow, objective, method, starts, max_iter, verbose
        As in :func:`design`.

    Returns
    -------
    (Problem, Evaluation, Simulation, OptResult, Timing)
        :func:`design`'s four, then the run's :class:`Timing`.
    """

    pb = df.problem(models, targets, follow, objective)
    n_starts = df.starts if starts is None else starts
    u0 = pb.u_from_x(pb.x0_source())
    U0 = np.vstack([u0, random_starts(pb.variables, n_starts - 1, df.seed)]) if n_starts > 1 else u0[None]
    max_iter = df.max_iter if max_iter is None else max_iter
    t0 = time.perf_counter()
    res = optimise(pb, U0, method or df.method, max_iter=max_iter, verbose=verbose)
    timing = Timing(time.perf_counter() - t0)
    x = to_bounded(pb.variables, jnp.asarray(res.u[res.best]))
    with Heartbeat(verbose, f"optimiser done ({timing.optimisation:.1f} s); evaluating the best design "
                   "and its 3-D poses (compiles on the first run)", "evaluated in {s:.1f} s",
                   short="compiling / evaluating"):
        ev = evaluate_designs(pb, np.asarray(x)[None])  # the optimiser's own compiled program
        ev = jax.tree_util.tree_map(lambda a: np.asarray(a)[0], ev)
        sim = simulation_of(pb, ev)
    return pb, ev, sim, res, timing


def simulation_of(pb, ev):
    """:class:`~softjax.actuator.targets.Simulation` of an Evaluation (no further equilibrium solves).

    Parameters
    ----------
    pb : Problem
        The design problem.
    ev : Evaluation
        ``pb.evaluate(x)`` of one design (NumPy or JAX arrays, internal units).

    Returns
    -------
    Simulation
        User units (mm, degrees, kPa).
    """

    # on use: not loaded by `import softjax` (start-up time)
    from softjax.actuator.targets import as_simulation

    act = pb.actuator
    fwd = compiled(act, "forward", lambda: Program(jax.vmap(lambda e, p, t: forward(act, e, p, t)),
                                                   ("forward", act), "forward"))
    pose = fwd(ev.ell, ev.psi, ev.theta)
    return as_simulation(ev.links, ev.bends, ev.twists, ev.ell, ev.psi, ev.theta, ev.feasible, pose,
                         units.mpa_to_kpa(ev.pressures))


def evaluate_rounded(pb, ev, fab=None):
    """The fabrication-rounded recipe of a design, re-evaluated by the forward model. Eager.

    The fibre angles are rounded to ``fab.angle_step_deg``, every initial length (extending ones
    included) to ``fab.length_step_mm`` (:func:`softjax.actuator.fabrication.fabricated`), and the models
    use whole fibre counts ``round(fibre_density sin|alpha|)`` of the rounded angles; the pressures
    are the design's. No length is projected: the recipe is evaluated as it would be built.

    Parameters
    ----------
    pb : Problem
        The design problem.
    ev : Evaluation
        The exact design (internal units).
    fab : softjax.actuator.fabrication.Fabrication, optional
        The rounding (default: 0.5 mm, 1 deg).

    Returns
    -------
    (Problem, Evaluation, Simulation)
        The problem with whole-fibre models, the rounded design's Evaluation (NumPy, internal units;
        ``feasible`` the ``ok`` of every state) and its Simulation (mm, degrees, kPa).
    """

    # on use: not loaded by `import softjax` (start-up time)
    from softjax.actuator.fabrication import fabricated

    fx = fabricated(pb, ev, fab)
    models = pb.models
    if isinstance(models, ElastomerModels) and not models.materials.whole_fibres:
        mats = dataclasses.replace(models.materials, whole_fibres=True)
        models = ElastomerModels(mats, models.tube_opts, models.bending_opts)
    act = dataclasses.replace(
        pb.actuator, materials=dataclasses.replace(pb.actuator.materials, whole_fibres=True)
    )
    pr = dataclasses.replace(pb, actuator=act, models=models)
    alpha = np.asarray(units.deg_to_rad(fx.alpha_rounded_deg))
    ev_r = evaluate_given(pb, alpha, fx.length_rounded_mm, np.asarray(ev.pressures), whole=True)
    return pr, ev_r, simulation_of(pr, ev_r)


def tolerance_of(pb, ev, tol=None, verbose=None):
    """Tolerance analysis of a design (linearised and Monte Carlo, docs/physics.md section 5.8). Eager.

    Parameters
    ----------
    pb : Problem
        The design problem.
    ev : Evaluation
        The design (internal units).
    tol : softjax.actuator.tolerance.Tolerances, optional
        The tolerances (default: the documented defaults).
    verbose : callable, optional
        Progress printer.

    Returns
    -------
    softjax.actuator.tolerance.Analysis
        ``softjax.reports.tolerance.report(an)`` is recipe.json's ``tolerance`` block.
    """

    tol = tol or tolerance.Tolerances()
    with Heartbeat(verbose, f"tolerances: linearised propagation and Monte Carlo of {tol.samples} samples "
                   "(compiles on the first run)", "tolerance analysis done in {s:.1f} s",
                   short="propagating tolerances"):
        return tolerance.analyse(pb, ev, tol, verbose=verbose)


def robust(pb, res, tol=None, mode="linearised", max_iter=None, method="lm", verbose=None):
    """The robust design of ``pb``, started from the nominal optimum ``res`` (its best start). Eager.

    Parameters
    ----------
    pb : Problem
        The nominal problem (objective ``"links"``).
    res : OptResult
        The nominal optimisation (``res.u[res.best]`` the start).
    tol : Tolerances, optional
        The tolerances (default: the documented defaults).
    mode : str
        ``"linearised"`` or ``"samples"`` (:class:`softjax.actuator.tolerance.RobustProblem`).
    max_iter : int, optional
        Iteration limit (default 60).
    method : str
        ``"lm"`` or ``"lbfgsb"``.
    verbose : callable, optional
        Progress printer.

    Returns
    -------
    (RobustProblem, Evaluation, Simulation, OptResult)
        The robust problem, the robust design's nominal evaluation (delta = 0) and simulation (mm,
        degrees, kPa), and the optimiser's result (objective: the robust one).
    """
    return robust_timed(pb, res, tol, mode, max_iter, method, verbose)[:4]


def robust_timed(pb, res, tol=None, mode="linearised", max_iter=None, method="lm", verbose=None):
    """:func:`robust`, and the seconds the robust design took, measured here around its call
    (:func:`softjax.actuator.tolerance.robust_design`: the robust optimisation and the nominal
    evaluation of its optimum).

    Parameters
    ----------
    pb, res, tol, mode, max_iter, method, verbose
        As in :func:`robust`.

    Returns
    -------
    (RobustProblem, Evaluation, Simulation, OptResult, Timing)
        :func:`robust`'s four, then the run's :class:`Timing`.
    """

    tol = tol or tolerance.Tolerances()
    if verbose is not None:
        verbose(f"robust design ({mode}) from the nominal optimum")
    t0 = time.perf_counter()
    rp, r_res, ev = tolerance.robust_design(pb, np.asarray(res.u[res.best])[None], tol,
                                            60 if max_iter is None else max_iter, method, verbose, mode)
    timing = Timing(time.perf_counter() - t0)
    return rp, ev, simulation_of(pb, ev), r_res, timing
