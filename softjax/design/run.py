"""Run a design end to end: the library entry point behind ``softjax design`` (notebooks use it too).

:func:`design_file` loads a TOML design file and optimises it; :func:`design` takes an already loaded
file and models. Both return ``(problem, evaluation, simulation, OptimiseResult)``; units of the
simulation: mm, degrees, kPa.
"""

from __future__ import annotations


def design_file(path, targets="default", follow=None, objective=None, method=None, starts=None,
                max_iter=None, verbose=None):
    """Load a ``softjax.design/1`` TOML design file and design it (see :func:`design`).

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
        ``print`` for per-iteration progress; None: silent.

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
    from softjax.design.designfile import load
    from softjax.design.segments import ElastomerModels

    df = load(path)
    return design(df, ElastomerModels(df.actuator.materials), targets, follow, objective, method, starts,
                  max_iter, verbose)


def design(df, models, targets="default", follow=None, objective=None, method=None, starts=None,
           max_iter=None, verbose=print):
    """Optimise a loaded design file with ``models`` and evaluate the best design. Eager.

    Parameters
    ----------
    df : DesignFile
        From :func:`softjax.design.designfile.load`.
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
    import jax
    import jax.numpy as jnp
    import numpy as np

    from softjax.core.transforms import random_starts, to_bounded
    from softjax.design.optimise import compiled, optimise

    pb = df.problem(models, targets, follow, objective)
    n_starts = df.starts if starts is None else starts
    u0 = pb.u_from_x(pb.x0_source())
    U0 = np.vstack([u0, random_starts(pb.variables, n_starts - 1, df.seed)]) if n_starts > 1 else u0[None]
    max_iter = df.max_iter if max_iter is None else max_iter
    res = optimise(pb, U0, method or df.method, max_iter=max_iter, verbose=verbose)
    x = to_bounded(pb.variables, jnp.asarray(res.u[res.best]))
    ev = jax.tree_util.tree_map(np.asarray, compiled(pb, "evaluate", lambda: jax.jit(pb.evaluate))(x))
    return pb, ev, simulation_of(pb, ev), res


def simulation_of(pb, ev):
    """:class:`~softjax.design.targets.Simulation` of an Evaluation (no further equilibrium solves).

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
    import jax

    from softjax.core import units
    from softjax.design.chain import forward
    from softjax.design.optimise import compiled
    from softjax.design.targets import as_simulation

    act = pb.actuator
    fwd = compiled(act, "forward", lambda: jax.jit(jax.vmap(lambda e, p, t: forward(act, e, p, t))))
    pose = fwd(ev.ell, ev.psi, ev.theta)
    return as_simulation(ev.links, ev.bends, ev.twists, ev.ell, ev.psi, ev.theta, ev.feasible, pose,
                         units.mpa_to_kpa(ev.pressures))
