"""Every figure softjax draws, in one style (:mod:`.style`): design-space maps (:mod:`.maps`, re-exported
here), an actuator design's configurations and errors (:mod:`.recipe`), tolerance bands
(:mod:`.tolerance`), the layout search's Pareto figure (:mod:`.layout`), fabrication drawings
(:mod:`.drawing`), the glove (:mod:`.glove`), the pipe crawler and its GIF (:mod:`.crawler`,
:mod:`.animation`) and motion recordings (:mod:`.motion`). Figures are drawn from typed results and
never change them; matplotlib is imported on use."""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.plots.maps import *  # noqa: F401,F403
from softjax.plots.maps import __all__  # noqa: F401
