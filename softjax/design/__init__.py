"""Trajectory-matching design of multi-segment elastomer actuators (docs/physics.md section 5).

Modules: :mod:`.segments` (segments, actuators, the model dispatch through the model contract's ``ok``
flag), :mod:`.chain` (the one chain walker: 3-D forward kinematics, plotting polylines, stick figures;
joint measures), :mod:`.problem` (targets, bounds, objectives; variables mapped by
:mod:`softjax.core.transforms`), :mod:`.optimise` (the optimisers a design file may name, on
:func:`softjax.core.optim.least_squares`), :mod:`.designfile` (TOML), :mod:`.targets` (forward
simulation, target generation), :mod:`.fabrication` (the fabrication rounding of a design and the
rounded recipe's check, typed results), :mod:`.recipe_report` (the recipe.json document built from
them), :mod:`.recipe_figures` (the configurations and errors figures; :mod:`.recipe` re-exports the
names of these three for notebooks and older callers), :mod:`.run`
(:func:`design_file`: load a file and design it; the library entry point behind ``softjax design``).
The chapter-3 pipe crawler, built on this package's design-file reading and optimisers, is
:mod:`softjax.crawler`.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.design.chain import Measures, Pose, forward, link_matrix, measures
from softjax.design.problem import Bounds, Problem, Targets, Weights
from softjax.design.run import design, design_file
from softjax.design.segments import Actuator, ElastomerModels, Materials, SegmentSpec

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
