"""Motion recordings to design targets (docs/physics.md section 5, "Targets from a recording").

Modules: :mod:`.recording` (the CSV format, reading and checking), :mod:`.measures` (links, bends and
twist over time, Savitzky-Golay smoothing, selection of configurations equally spaced along the
motion, the mapping from joints to the actuator's following line), :mod:`.targets_file` (the design
file's target table), :mod:`.synthetic` (documented synthetic recordings). The recording's figure is
:mod:`softjax.plots.motion`.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.motion.measures import MotionTargets, Series, targets_from_recording
from softjax.motion.recording import DIGITS, FINGER_SENSORS, THUMB_SENSORS, Recording, digit_kind, read_csv

__all__ = ["DIGITS", "FINGER_SENSORS", "THUMB_SENSORS", "MotionTargets", "Recording", "Series",
           "digit_kind", "read_csv", "targets_from_recording"]
