"""The tolerance analysis of a design: both propagations of :mod:`.propagation` for one design, the
spread statistics, and the seconds each compiled call took, measured here (the caller), not by the
numerics.

docs/physics.md section 5.8. :func:`analyse` is what ``softjax tolerance`` and ``softjax design
--tolerance`` run; :func:`softjax.reports.tolerance.report` turns its :class:`Analysis` into
JSON.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from softjax.actuator.tolerance.propagation import (
    Linearised,
    MonteCarlo,
    Spread,
    linearised,
    linearised_program,
    monte_carlo,
    monte_carlo_program,
    spread,
)
from softjax.actuator.tolerance.spec import Components, Tolerances, components, sample
from softjax.core import units


class Timing(NamedTuple):
    """Seconds of an analysis: ``linearised`` and ``monte_carlo`` (each compiled call),
    ``compile_linearised`` and ``compile_monte_carlo`` (compiling them here; 0 when already compiled
    in this process)."""

    linearised: float
    monte_carlo: float
    compile_linearised: float
    compile_monte_carlo: float

    @property
    def compile(self) -> float:
        """Seconds spent compiling, both programs."""
        return self.compile_linearised + self.compile_monte_carlo


@dataclass(frozen=True)
class Analysis:
    """A tolerance analysis (:func:`analyse`): the inputs and both propagations (NumPy, user units),
    and their :class:`Timing`."""

    problem: object
    tolerances: Tolerances
    components: Components
    linear: Linearised
    mc: MonteCarlo
    stats: Spread
    timing: Timing
    pressures_kpa: np.ndarray
    ell_mm: np.ndarray


def _timed_compile(get) -> float:
    """Seconds ``get()`` (a ``*_program`` of :mod:`.propagation`) took to compile its program; 0 when it
    was already compiled in this process."""
    t0 = time.perf_counter()
    _, fresh = get()
    return time.perf_counter() - t0 if fresh else 0.0


def _timed(run):
    """(``run()``, seconds it took)."""
    t0 = time.perf_counter()
    out = run()
    return out, time.perf_counter() - t0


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
    c_lin = _timed_compile(lambda: linearised_program(problem, ev, comps))
    lin, w_lin = _timed(lambda: linearised(problem, ev, comps))
    c_mc = _timed_compile(lambda: monte_carlo_program(problem, ev, deltas))
    mc, w_mc = _timed(lambda: monte_carlo(problem, ev, deltas))
    timing = Timing(w_lin, w_mc, c_lin, c_mc)
    if verbose is not None:
        verbose(f"  tolerances: linearised {timing.linearised:.2f} s, Monte Carlo of {S} samples "
                f"{timing.monte_carlo:.2f} s (one compiled call; compiling {timing.compile:.1f} s)")
    return Analysis(problem, tol, comps, lin, mc, spread(mc), timing,
                    np.asarray(units.mpa_to_kpa(np.asarray(ev.pressures, float))), np.asarray(ev.ell, float))
