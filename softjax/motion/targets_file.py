"""Targets from a recording as a design file's table, and a design file that carries them.

:func:`target_table` writes ``[target_sets.NAME]`` (or ``[targets]``) in the design-file schema
(docs/files.md, "Design files"): ``provenance`` (the recording, its SHA-256, the sensors, the smoothing,
the selection and the line mapping), ``link_lengths_mm``, ``bend_angles_deg`` and, for a thumb,
``twist_angles_deg``; one row per configuration. :func:`with_target_set` appends it to a design file's
text and checks the result with the design-file loader, so a table that does not fit the file's segment
layout is refused before anything is written. The same numbers as JSON (targets.json) are built by
:func:`softjax.reports.targets.build`.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from softjax.core.errors import DesignFileError
from softjax.motion.measures import MotionTargets

__all__ = ["target_table", "with_target_set", "NAME_PATTERN"]

NAME_PATTERN = r"[A-Za-z][A-Za-z0-9_-]*"
"""Allowed target-set names (a bare TOML key)."""


def _matrix(a, digits):
    rows = "".join("  [" + ", ".join(f"{v:.{digits}f}" for v in row) + "],\n" for row in np.asarray(a))
    return "[\n" + rows + "]"


def provenance(mt: MotionTargets, digit: str) -> str:
    """One paragraph: where the numbers come from, enough to redo them."""
    rec = mt.recording
    dt = np.diff(rec.time_s)
    rate = 1.0 / float(np.median(dt)) if len(dt) else math.nan
    return (
        f"From the motion recording {Path(rec.source).name} (sha256 {rec.sha256[:16]}..., {len(rec.time_s)} "
        f"samples at {rate:.4g} Hz, sensors {', '.join(rec.sensors)}) of a {digit}, by softjax targets "
        f"(softjax.motion): positions smoothed by Savitzky-Golay (window {mt.window} samples, order "
        f"{mt.order}); links = distances between adjacent sensors, bends = angles between adjacent links"
        + (", the first from the base axis x, twist = rotation about x of the plane fitted through the "
           "thumb's sensors" if mt.twists_deg is not None else "")
        + f"; {len(mt.time_s)} configurations equally spaced in joint-angle arc length along the closing "
        f"stroke {mt.stroke_s[0]:.3f}-{mt.stroke_s[1]:.3f} s (at {', '.join(f'{t:.3f}' for t in mt.time_s)} "
        f"s); links mapped to the following line at offset {mt.offset_mm:g} mm from the joints "
        "(link + offset x (bend_a + bend_b)/2)."
        + _dropped(rec)
    )


def _dropped(rec) -> str:
    """The outlier samples dropped from the recording (``--drop-outliers``), each with its time."""
    if not rec.dropped:
        return ""
    items = "; ".join(f"{o.time_s:.3f} s ({o.reason})" for o in rec.dropped)
    return f" {len(rec.dropped)} outlier sample{'s' if len(rec.dropped) != 1 else ''} dropped: {items}."


def target_table(mt: MotionTargets, name: str | None, digit: str, digits: int = 2) -> str:
    """The TOML table text (``[target_sets.NAME]``, or ``[targets]`` when ``name`` is None)."""
    if name is not None and not re.fullmatch(NAME_PATTERN, name):
        raise ValueError(f"target-set name '{name}' must match {NAME_PATTERN} (letters, digits, _ and -)")
    head = "[targets]" if name is None else f"[target_sets.{name}]"
    out = [
        head,
        f'provenance = """{provenance(mt, digit)}"""',
        "link_lengths_mm = " + _matrix(mt.links_mm, digits),
        "bend_angles_deg = " + _matrix(mt.bends_deg, digits),
    ]
    if mt.twists_deg is not None:
        out.append("twist_angles_deg = " + _matrix(mt.twists_deg, digits))
    return "\n".join(out) + "\n"


def with_target_set(design_path, table: str, name: str) -> str:
    """The text of the design file at ``design_path`` with ``table`` appended, checked by loading it.

    Raises
    ------
    DesignFileError
        The file already has ``[target_sets.NAME]``, or the table does not fit its segment layout
        (the loader's message names the key).
    """
    # on use: reading the design file is the only part that needs the actuator package
    from softjax.actuator import designfile
    from softjax.io.outputs import write_text

    path = Path(design_path)
    text = path.read_text(encoding="utf-8")
    existing = designfile.read_toml(path)
    if name in existing.get("target_sets", {}):
        raise DesignFileError(f"{path}: already has [target_sets.{name}]; choose another --name")
    merged = text.rstrip("\n") + "\n\n" + table
    # check through the real loader (a temporary copy beside nothing else: the text is the whole file)
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        probe = write_text(Path(tmp) / path.name, merged)
        try:
            designfile.load(probe)
        except DesignFileError as exc:
            raise DesignFileError(str(exc).replace(str(probe), f"{path} + [target_sets.{name}]")) from None
    return merged
