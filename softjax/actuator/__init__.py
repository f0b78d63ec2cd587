"""Trajectory-matching design of multi-segment elastomer actuators (docs/physics.md section 5).

Modules: :mod:`.segments` (segments, actuators, the model dispatch through the model contract's ``ok``
flag), :mod:`.chain` (the one chain walker: 3-D forward kinematics, plotting polylines, stick figures;
joint measures), :mod:`.problem` (targets, bounds, objectives; variables mapped by
:mod:`softjax.core.transforms`), :mod:`.optimise` (the optimisers a design file may name, on
:func:`softjax.core.optim.least_squares`), :mod:`.designfile` (TOML), :mod:`.targets` (forward
simulation, target generation), :mod:`.fabrication` (the fabrication rounding of a design and the
rounded recipe's check, typed results), :mod:`.verdict` (whether a design meets its targets),
:mod:`.run` (:func:`design_file`: load a file and design it; the library entry point behind
``softjax design``); subpackages :mod:`.tolerance` (fabrication tolerances, robust design) and
:mod:`.layout` (automatic layouts). The recipe.json document built from these results is
:mod:`softjax.reports.recipe`, the figures :mod:`softjax.plots.recipe`. The chapter-3 pipe crawler,
built on this package's design-file reading and optimisers, is :mod:`softjax.crawler`.
``softjax.design`` is this package's former name and re-exports it.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.actuator.chain import Measures, Pose, forward, link_matrix, measures
from softjax.actuator.problem import Bounds, Problem, Targets, Weights
from softjax.actuator.run import design, design_file
from softjax.actuator.segments import Actuator, ElastomerModels, Materials, SegmentSpec

__all__ = [
    "Actuator",
    "Bounds",
    "ElastomerModels",
    "Materials",
    "Measures",
    "Pose",
    "Problem",
    "SegmentSpec",
    "Targets",
    "Weights",
    "design",
    "design_file",
    "forward",
    "link_matrix",
    "measures",
]
