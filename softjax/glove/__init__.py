"""Textile glove: one articulated textile actuator per finger (widths, layout, file, figures).

:mod:`.design` designs the glove (:func:`design_glove`: each finger's requirement, width and lengths, the
thumb); :mod:`.designer` is the :class:`TextileDesigner`, the narrowest width and the operating point of one
textile actuator, built on :mod:`.width` (the differentiable width for a required bend) and :mod:`.search`
(1-D search on a sampled curve); :mod:`.layout` the segment lengths; :mod:`.file` reads glove files;
:mod:`.thumb` is the twisting thumb. glove.json is built by :mod:`softjax.reports.glove`, the figures are
:mod:`softjax.plots.glove`.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.glove.design import (
    FingerDesign,
    GloveDesign,
    GloveTiming,
    ThumbDesign,
    design_glove,
    designer_for,
    required_bend,
    source_max_lengths,
)
from softjax.glove.designer import (
    N_RAMP,
    WIDTH_SAMPLES,
    CurveSample,
    GloveDesignError,
    OperatingPoint,
    TextileDesigner,
)
from softjax.glove.file import load as load_glove  # noqa: F401
from softjax.glove.search import first_crossing, refine_maximum
from softjax.glove.width import bend_per_length, width_and_gradient, width_for_bend

# the public names, in the order of the API page (the width search, the designer, the glove design)
__all__ = ["N_RAMP", "WIDTH_SAMPLES", "GloveDesignError", "bend_per_length", "width_for_bend",
           "width_and_gradient", "refine_maximum", "first_crossing", "OperatingPoint", "CurveSample",
           "TextileDesigner", "FingerDesign", "ThumbDesign", "GloveTiming", "GloveDesign", "designer_for",
           "required_bend", "source_max_lengths", "design_glove"]
