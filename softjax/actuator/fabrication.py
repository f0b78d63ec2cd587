"""Fabrication rounding of a finished design (docs/physics.md sections 2.1 and 5.1; user units mm, deg).

A design is built with lengths cut to a step, fibre angles laid to a step and whole fibres wound:
:class:`Fabrication` holds the steps and the mandrel's allowances, :func:`fabricated` the exact and the
rounded values of a design (:class:`Fabricated`: lengths to ``length_step_mm``, fibre angles to
``angle_step_deg``, fibres to whole fibres ``round(fibre_density sin|alpha|)`` of the rounded angle;
rounded positions on the mandrel are the sums of the rounded lengths, so they add up), and
:func:`rounded_check` what the rounded design, re-evaluated by the forward model
(:func:`softjax.actuator.run.evaluate_rounded`), achieves next to the exact one (:class:`RoundedCheck`).
The recipe.json blocks built from these are :mod:`softjax.reports.recipe`'s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from softjax.actuator.targets import max_errors
from softjax.actuator.verdict import MaxErrors
from softjax.core import units


@dataclass(frozen=True)
class Fabrication:
    """How a recipe is rounded and laid out on the mandrel (user units; the design file's
    ``[fabrication]`` table).

    Attributes
    ----------
    length_step_mm : float
        Segment lengths are rounded to multiples of this, mm (default 0.5).
    angle_step_deg : float
        Fibre angles are rounded to multiples of this, deg (default 1).
    base_allowance_mm : float
        Mandrel length before the first segment (base cap, inlet, clamping), mm (default 0).
    tip_allowance_mm : float
        Mandrel length after the last segment (tip cap), mm (default 0).
    """

    length_step_mm: float = 0.5
    angle_step_deg: float = 1.0
    base_allowance_mm: float = 0.0
    tip_allowance_mm: float = 0.0


def round_to(value, step: float):
    """``value`` rounded to the nearest multiple of ``step`` (half to even), same shape; within
    ``step / 2`` of ``value``."""
    return step * np.round(np.asarray(value, float) / step)


def fibres_per_family(density: float, alpha_deg, whole: bool):
    """Fibres per family ``density sin|alpha|`` (alpha in deg), or ``round(...)`` as ints when
    ``whole`` (docs/physics.md section 2.1)."""
    n = float(density) * np.abs(np.sin(np.radians(np.asarray(alpha_deg, float))))
    return np.round(n).astype(int) if whole else n


def helix_pitch_mm(radius_mm: float, alpha_deg):
    """Axial advance per turn of one fibre wound at ``alpha_deg`` from the hoop direction on a
    cylinder of radius ``radius_mm``: ``2 pi R tan|alpha|``, mm (inf for an axial fibre)."""
    a = np.radians(np.abs(np.asarray(alpha_deg, float)))
    t = np.tan(np.minimum(a, np.pi / 2 - 1e-15))
    return np.where(a < np.pi / 2, 2.0 * np.pi * radius_mm * t, np.inf)


def positions_mm(lengths_mm, base_allowance_mm: float = 0.0):
    """Start and end of every segment on the mandrel, mm: ``start_i = base + sum_{j<i} l_j``,
    ``end_i = start_i + l_i``. Returns (starts (n,), ends (n,))."""
    L = np.asarray(lengths_mm, float)
    ends = base_allowance_mm + np.cumsum(L)
    return ends - L, ends


class Fabricated(NamedTuple):
    """The exact and the fabrication-rounded values of a design (user units, NumPy; :func:`fabricated`).

    Attributes
    ----------
    alpha_deg, alpha_rounded_deg : ndarray (n_seg,)
        Fibre angles, exact and rounded to ``angle_step_deg``, deg.
    length_mm, length_rounded_mm : ndarray (n_seg,)
        Initial lengths, exact and rounded to ``length_step_mm``, mm.
    start_mm, end_mm, start_rounded_mm, end_rounded_mm : ndarray (n_seg,)
        Where every segment starts and ends on the mandrel (:func:`positions_mm`; the rounded ones from
        the rounded lengths), mm.
    fibres : ndarray (n_seg,)
        Fibres per family the design's model used: continuous, or whole (ints) when ``whole_fibres``.
    fibres_continuous : ndarray (n_seg,)
        ``density sin|alpha|``.
    fibres_rounded : ndarray (n_seg,) of int
        Whole fibres of the rounded angle.
    total_mm, total_rounded_mm : float
        Mandrel length, allowances included, mm.
    """

    alpha_deg: np.ndarray
    alpha_rounded_deg: np.ndarray
    length_mm: np.ndarray
    length_rounded_mm: np.ndarray
    start_mm: np.ndarray
    end_mm: np.ndarray
    start_rounded_mm: np.ndarray
    end_rounded_mm: np.ndarray
    fibres: np.ndarray
    fibres_continuous: np.ndarray
    fibres_rounded: np.ndarray
    total_mm: float
    total_rounded_mm: float


def fabricated(problem, ev, fab: Fabrication | None = None) -> Fabricated:
    """The exact and the fabrication-rounded values of a design (user units, NumPy).

    Parameters
    ----------
    problem : Problem
        The design problem (its actuator's materials: fibre density, whole fibres or not).
    ev : Evaluation
        The design (internal units; ``ev.l0`` every initial length).
    fab : Fabrication, optional
        Rounding steps and allowances (default :class:`Fabrication`).

    Returns
    -------
    Fabricated
        The exact and rounded angles, lengths, positions on the mandrel, fibre counts and mandrel
        lengths.
    """
    fab = fab or Fabrication()
    m = problem.actuator.materials
    a = np.asarray(units.rad_to_deg(np.asarray(ev.alpha, float)))
    L = np.asarray(ev.l0, float)
    a_r, L_r = round_to(a, fab.angle_step_deg), round_to(L, fab.length_step_mm)
    s, e = positions_mm(L, fab.base_allowance_mm)
    s_r, e_r = positions_mm(L_r, fab.base_allowance_mm)
    return Fabricated(
        alpha_deg=a,
        alpha_rounded_deg=a_r,
        length_mm=L,
        length_rounded_mm=L_r,
        start_mm=s,
        end_mm=e,
        start_rounded_mm=s_r,
        end_rounded_mm=e_r,
        fibres=fibres_per_family(m.fibre_density, a, m.whole_fibres),
        fibres_continuous=fibres_per_family(m.fibre_density, a, False),
        fibres_rounded=fibres_per_family(m.fibre_density, a_r, True),
        total_mm=float(e[-1] + fab.tip_allowance_mm),
        total_rounded_mm=float(e_r[-1] + fab.tip_allowance_mm),
    )


class NotOk(NamedTuple):
    """A configuration of the rounded recipe where some state is not ``ok``."""

    configuration: int
    pressure_kpa: float
    segments: tuple[str, ...]
    """Names of the segments whose state is not ok."""


class RoundedCheck(NamedTuple):
    """What the fabrication-rounded recipe achieves next to the exact design (:func:`rounded_check`).

    Attributes
    ----------
    pressures_kpa : tuple of float
        The pressure of every configuration, kPa.
    ok : tuple of bool
        Per configuration: every state of the rounded recipe ``ok``.
    all_states_ok : bool
        Every state of every configuration ``ok``.
    not_ok : tuple of NotOk
        The configurations where some state is not ok, in order.
    configurations : tuple of int
        The configurations where every state is ok in both designs: the errors below are over these.
    exact, rounded : MaxErrors
        :func:`softjax.actuator.targets.max_errors` of the exact design and of the rounded recipe.
    change : MaxErrors
        ``rounded - exact`` per quantity (None where either is None).
    """

    pressures_kpa: tuple[float, ...]
    ok: tuple[bool, ...]
    all_states_ok: bool
    not_ok: tuple[NotOk, ...]
    configurations: tuple[int, ...]
    exact: MaxErrors
    rounded: MaxErrors
    change: MaxErrors


def rounded_check(problem, sim, rounded) -> RoundedCheck:
    """The rounded recipe's states and largest errors next to the exact design's.

    Parameters
    ----------
    problem : Problem
        The design problem.
    sim : Simulation
        The exact design's simulation (mm, deg, kPa).
    rounded : (Problem, Evaluation, Simulation)
        :func:`softjax.actuator.run.evaluate_rounded` of the design: the rounded lengths and angles with
        whole fibre counts at the same pressures.

    Returns
    -------
    RoundedCheck
    """
    _, _, sim_r = rounded
    names = [s.name for s in problem.actuator.segments]
    feas = np.asarray(sim_r.feasible, bool)
    n = problem.targets.n
    ok = tuple(bool(np.all(feas[c])) for c in range(n))
    pressures = tuple(float(p) for p in sim_r.pressures_kpa)
    not_ok = tuple(NotOk(c, float(sim_r.pressures_kpa[c]), tuple(names[i] for i in np.flatnonzero(~feas[c])))
                   for c in range(n) if not ok[c])
    both = tuple(c for c in range(n) if np.all(feas[c]) and np.all(np.asarray(sim.feasible[c], bool)))
    ex, ro = max_errors(problem, sim, both), max_errors(problem, sim_r, both)
    return RoundedCheck(pressures, ok, bool(np.all(feas)), not_ok, both, ex, ro, ro.minus(ex))
