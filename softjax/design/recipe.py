"""recipe.json and the figures of a finished design: the names kept here for notebooks and older callers.

The work is split by concern: :mod:`softjax.design.fabrication` (the fabrication rounding and the
rounded recipe's check, typed results), :mod:`softjax.design.recipe_report` (the recipe.json document,
:func:`build`) and :mod:`softjax.design.recipe_figures` (the configurations and errors figures,
:func:`figures`). This module only re-exports their names; new code imports them from there.
"""

from softjax.design.chain import joint_names, link_names
from softjax.design.fabrication import Fabrication, fabricated
from softjax.design.recipe_figures import (
    BASE,
    DESIGN_JOINT,
    DESIGN_LINE,
    DPI,
    TARGET_JOINT,
    TARGET_LINE,
    TARGET_REF_LINE,
    TOLERANCE_BAND,
    TOLERANCE_SAMPLES,
    configuration_lines,
    figures,
    plot,
)
from softjax.design.recipe_report import build, design_verdict, rounded_block

__all__ = [
    "BASE",
    "DESIGN_JOINT",
    "DESIGN_LINE",
    "DPI",
    "TARGET_JOINT",
    "TARGET_LINE",
    "TARGET_REF_LINE",
    "TOLERANCE_BAND",
    "TOLERANCE_SAMPLES",
    "Fabrication",
    "build",
    "configuration_lines",
    "design_verdict",
    "fabricated",
    "figures",
    "joint_names",
    "link_names",
    "plot",
    "rounded_block",
]
