"""The worm-like pipe crawler of the source's chapter 3 (Connolly 2018; docs/physics.md section 5.6).

Modules: :mod:`.file` reads and checks a pipe-crawler file; :mod:`.segments` designs each segment on
its own for its role (behind ``softjax design``); :mod:`.grip` is the anchoring mechanics of the
four-segment worm against the pipe wall; :mod:`.gait` turns the pressure schedule into the positions
of both ends; :mod:`.plan` evaluates and designs the file's gait in user units (behind ``softjax
crawl``). Every result is typed
(:class:`~softjax.crawler.segments.SegmentResult`, :class:`~softjax.crawler.plan.GaitEvaluation`,
:class:`~softjax.crawler.plan.PublishedAnchor`, :class:`~softjax.crawler.gait.Timeline`). The crawler's
recipe.json (schema ``softjax.pipe_crawler/1``) is built by :mod:`softjax.reports.crawler`; its PNG is
:mod:`softjax.plots.crawler`, the gait diagram and the GIF of the worm in its pipe
:mod:`softjax.plots.animation`.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.crawler.file import Crawler, CrawlerSegment, Gait, load
from softjax.crawler.gait import Timeline, timeline
from softjax.crawler.grip import GripSetup, mechanics
from softjax.crawler.plan import GaitEvaluation, PublishedAnchor, design_gait, evaluate, setup_of
from softjax.crawler.segments import SegmentResult, SolverRecord, check, design, design_segment

__all__ = [
    "Crawler",
    "CrawlerSegment",
    "Gait",
    "GaitEvaluation",
    "GripSetup",
    "PublishedAnchor",
    "SegmentResult",
    "SolverRecord",
    "Timeline",
    "check",
    "design",
    "design_gait",
    "design_segment",
    "evaluate",
    "load",
    "mechanics",
    "setup_of",
    "timeline",
]
