"""The tolerance specification: :class:`Tolerances` (the design file's ``[tolerances]`` table), the
perturbation vector's components and samples, and the design a recipe.json describes.

docs/physics.md section 5.8. The quantities and their order are described in the package docstring
(:mod:`softjax.actuator.tolerance`). NumPy only: nothing here is traced.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from softjax.core import units

#: quantities of a :class:`Tolerances`, their design-file key stem and unit
QUANTITIES = (
    ("alpha", "alpha", "deg"),
    ("length", "length", "mm"),
    ("winding", "winding", "mm"),
    ("elastomer_mu", "elastomer_mu", "rel"),
    ("bending_mu", "bending_mu", "rel"),
)
DISTRIBUTIONS = ("normal", "uniform")

ROBUST_MODES = ("linearised", "samples", "stochastic")
"""Robust objectives: ``"linearised"`` (mean plus variance of the linearisation), ``"samples"``
(sample average over K common random numbers; both minimised by Levenberg-Marquardt) and
``"stochastic"`` (the expected squared error over fresh samples every step, minimised by Adam:
:mod:`softjax.actuator.tolerance.stochastic`)."""
ROBUST_SCHEDULES = ("cosine", "exponential", "constant")
"""Step-size schedules of the ``"stochastic"`` mode (``robust_schedule``;
:func:`softjax.actuator.tolerance.stochastic.schedule`)."""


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


def per_entry(value, n: int, what: str) -> np.ndarray:
    """``value`` (one number or ``n`` of them) as ``n`` numbers (n,); ValueError naming ``tolerances.what``
    for another count."""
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

    for s, v in zip(segs, per_entry(tol.alpha_deg, n, "alpha")):
        add("alpha", f"alpha[{s.name}]", f"{s.name}'s fibre angle", "deg", 0.0, v)
    for s, v in zip(segs, per_entry(tol.length_mm, n, "length")):
        add("length", f"length[{s.name}]", f"{s.name}'s length", "mm", 0.0, v)
    for k, v in enumerate(per_entry(tol.winding_mm, n - 1, "winding")):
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
