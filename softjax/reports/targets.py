"""targets.json of ``softjax targets`` (schema ``softjax.motion-targets/1``, docs/files.md and
docs/schemas/targets.json), built from the typed :class:`softjax.motion.measures.MotionTargets`.

Its TOML twin, targets.toml (the design file's ``[target_sets.NAME]`` table), is written by
:func:`softjax.motion.targets_file.target_table`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

SCHEMA = "softjax.motion-targets/1"


def _rounded(a):
    """``a`` rounded to 6 decimals as nested lists of floats (None stays None)."""
    return None if a is None else np.round(np.asarray(a, float), 6).tolist()


def build(mt) -> dict:
    """The targets.json document of a selection.

    Parameters
    ----------
    mt : softjax.motion.measures.MotionTargets
        The targets from a recording (:func:`softjax.motion.targets_from_recording`).

    Returns
    -------
    dict
        JSON-ready, user units (mm, deg, s): ``schema``, ``recording`` {file, sha256, samples, sensors,
        ignored_sensors, dropped_samples [{time_s, sensors, reason}]}, ``smoothing`` {method,
        window_samples, order}, ``selection`` {measure, stroke_s, time_s, arc_deg, fraction},
        ``line_offset_mm``, ``first_link``, ``joint_link_lengths_mm``, ``link_lengths_mm``,
        ``bend_angles_deg``, ``twist_angles_deg`` (None for a finger); arrays rounded to 6 decimals.
    """
    rec = mt.recording
    return {
        "schema": SCHEMA,
        "recording": {"file": Path(rec.source).name, "sha256": rec.sha256,
                      "samples": int(len(rec.time_s)), "sensors": list(rec.sensors),
                      "ignored_sensors": list(rec.ignored),
                      "dropped_samples": [{"time_s": o.time_s, "sensors": list(o.sensors), "reason": o.reason}
                                          for o in rec.dropped]},
        "smoothing": {"method": "savitzky-golay on positions", "window_samples": mt.window,
                      "order": mt.order},
        "selection": {"measure": "arc length in joint-angle space (deg)", "stroke_s": list(mt.stroke_s),
                      "time_s": _rounded(mt.time_s), "arc_deg": _rounded(mt.arc_deg),
                      "fraction": _rounded(mt.fraction)},
        "line_offset_mm": mt.offset_mm,
        "first_link": mt.first_link,
        "joint_link_lengths_mm": _rounded(mt.joint_links_mm),
        "link_lengths_mm": _rounded(mt.links_mm),
        "bend_angles_deg": _rounded(mt.bends_deg),
        "twist_angles_deg": _rounded(mt.twists_deg),
    }
