"""Motion recordings: sensor positions over time, read from CSV and checked.

A recording is what electromagnetic trackers on the hand give: the position of one sensor at the wrist,
one at each joint and one at the fingertip, sampled at common times while the hand opens and closes.

File format (CSV, long format, one row per sensor and time; lines starting with ``#`` are comments and
may precede the header)::

    time_s,sensor,x_mm,y_mm,z_mm
    0.00,wrist,0.0,0.0,0.0
    0.00,mcp,89.0,0.0,0.0
    ...

* ``time_s`` in seconds, positions in mm, in one frame fixed to the hand (the wrist sensor's frame for
  a real recording): ``x`` along the digit's base direction (wrist towards the fingers), the digit
  bending in the ``x``-``z`` plane towards ``-z`` when it has no twist. Only the thumb's twist and its
  first bend use this frame (:mod:`softjax.motion.measures`); a finger's links and angles do not
  depend on it.
* sensors are named base to tip; the defaults are :data:`FINGER_SENSORS` for a finger and
  :data:`THUMB_SENSORS` for a thumb (:data:`DIGITS`), any other names may be passed. Rows of sensors
  not asked for (another digit of the same recording) are skipped and reported in
  :attr:`Recording.ignored`.
* every sensor must be sampled at the same times, each sensor's times strictly increasing in file
  order (refused otherwise: unsorted, duplicated or mismatched times, a missing sensor, a
  non-finite value, a malformed row, fewer than :data:`MIN_SAMPLES` samples); every error is a
  :class:`softjax.core.errors.DesignFileError` naming the file, the line and the value.
* the numbers must also describe a hand (:func:`check_plausible`, refused otherwise, naming the
  lines, the time and the sensors): no coordinate beyond :data:`MAX_COORDINATE_MM` (a corrupt or
  sentinel value); every link (the distance between adjacent sensors, rigid on a hand) at least
  :data:`MIN_LINK_MM` long (coincident sensors, or positions not in mm) and at most
  :data:`softjax.core.defaults.MAX_LENGTH_MM`, the longest length a design file accepts (a units
  mistake), as its median over the recording; in every sample within :data:`LINK_TOLERANCE` of
  that median (a tracker glitch); and turning between samples no faster than
  :data:`MAX_LINK_TURN_DEG_S` (a glitch that keeps the link's length, a sensor swung about its
  neighbour).
* with ``drop_outliers=True`` (``softjax targets --drop-outliers``) the samples of a glitch (a bad
  coordinate, a link off its length, a turn into and out of a sample faster than a finger turns) are
  dropped instead, each listed in :attr:`Recording.dropped` and in the targets' provenance; what
  remains must pass every check.
"""

from __future__ import annotations

import csv
import hashlib
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from softjax.core import defaults
from softjax.core.errors import DesignFileError

__all__ = ["HEADER", "FINGER_SENSORS", "THUMB_SENSORS", "DIGITS", "MIN_SAMPLES", "MAX_COORDINATE_MM",
           "MIN_LINK_MM", "LINK_TOLERANCE", "LINK_TOLERANCE_MIN_MM", "Recording", "read_csv",
           "MAX_LINK_TURN_DEG_S", "Outlier", "write_csv", "digit_kind", "check_plausible", "find_outliers",
           "without_outliers"]

HEADER = ("time_s", "sensor", "x_mm", "y_mm", "z_mm")
FINGER_SENSORS = ("wrist", "mcp", "pip", "dip", "tip")
THUMB_SENSORS = ("wrist", "mcp", "ip", "tip")
DIGITS = {"index": FINGER_SENSORS, "middle": FINGER_SENSORS, "ring": FINGER_SENSORS,
          "little": FINGER_SENSORS, "thumb": THUMB_SENSORS}
"""Default sensor names, base to tip, of each digit."""
MIN_SAMPLES = 5
"""Fewest samples (times) a recording may have."""
MAX_COORDINATE_MM = 1e9
"""Largest magnitude of a coordinate, mm (1000 km). No tracker reads this far; such a value is corrupt
or a tracker's "no signal" sentinel (e.g. 1e300 or 9.9e37), and squaring it in a distance would
overflow. Smaller but still implausible positions are caught by the link checks, which say what is
wrong (a units mistake, a glitch)."""
MIN_LINK_MM = 1.0
"""Shortest median link (distance between adjacent sensors), mm. The shortest bone a sensor pair spans
(a little finger's distal phalanx) is over 10 mm; a median below 1 mm means coincident sensors (a
degenerate recording, e.g. every sensor at the origin) or positions in metres rather than mm."""
LINK_TOLERANCE = 0.20
"""Largest relative deviation of any sample's link length from that link's median over the recording.
A link spans a bone, so its length is constant up to tracker noise (about 1 mm for electromagnetic
trackers; under 1 mm, 3.5 %, in the shipped synthetic recordings) and the skin moving over the joints
(a few mm); 20 % of a 26 mm distal link is 5.2 mm, well above both, and far below the jump a tracker
glitch gives (tens of mm to metres), which would otherwise pass into the targets."""
LINK_TOLERANCE_MIN_MM = 3.0
"""Floor of the deviation :data:`LINK_TOLERANCE` allows, mm, so that a short link (below 15 mm) is not
refused for the tracker noise and skin motion that do not shrink with its length."""
MAX_LINK_TURN_DEG_S = 3000.0
"""Fastest a link (the direction from one sensor to the next) may turn between two samples, deg/s.
The fastest voluntary finger motions turn a phalanx at roughly 1000-2000 deg/s; the shipped recordings
turn at most 330 deg/s. A sensor swung about its neighbour by a glitch keeps the link's length but turns
it by tens of degrees in one sample (at 100 Hz, 30 deg in one sample is 3000 deg/s)."""


class Outlier(NamedTuple):
    """One sample found implausible (:func:`find_outliers`).

    Attributes
    ----------
    index : int
        Sample index in the recording it was found in.
    time_s : float
        Its time, s.
    sensors : tuple of str
        The sensor(s) involved (a link's two ends, or the sensor with a bad coordinate).
    reason : str
        What is wrong, with the numbers (mm, deg/s).
    """

    index: int
    time_s: float
    sensors: tuple
    reason: str


class Recording(NamedTuple):
    """Sensor positions over time.

    Attributes
    ----------
    time_s : numpy.ndarray (T,)
        Sample times, s, strictly increasing.
    sensors : tuple of str (S,)
        Sensor names, base to tip.
    points_mm : numpy.ndarray (T, S, 3)
        Positions, mm.
    source : str
        Where it came from (file name), for provenance.
    sha256 : str
        SHA-256 of the file's bytes ('' when not read from a file).
    ignored : tuple of str
        Sensors present in the file but not asked for (skipped).
    dropped : tuple of Outlier
        Samples dropped as outliers (``read_csv(..., drop_outliers=True)``), their indices those of the
        file's samples; empty otherwise.
    """

    time_s: np.ndarray
    sensors: tuple
    points_mm: np.ndarray
    source: str = ""
    sha256: str = ""
    ignored: tuple = ()
    dropped: tuple = ()


def digit_kind(digit: str) -> str:
    """``"thumb"`` or ``"finger"`` for a digit name of :data:`DIGITS` (ValueError naming the allowed
    names)."""
    if digit not in DIGITS:
        raise ValueError(f"digit '{digit}' is not one of {', '.join(DIGITS)}")
    return "thumb" if digit == "thumb" else "finger"


def _err(path, line, msg):
    return DesignFileError(f"{path}: line {line}: {msg}")


def read_csv(path, sensors=FINGER_SENSORS, *, drop_outliers: bool = False) -> Recording:
    """Read and check a recording.

    Parameters
    ----------
    path : str or Path
        CSV file (see the module docstring for the format).
    sensors : sequence of str
        Sensor names to read, base to tip (at least 3).
    drop_outliers : bool
        False (default): an implausible sample is refused (:func:`check_plausible`). True: the samples of
        glitches are dropped (:func:`without_outliers`, listed in :attr:`Recording.dropped`).

    Returns
    -------
    Recording
        Only the sensors asked for, in the order asked.

    Raises
    ------
    DesignFileError
        Naming the file, the line and the value, for any of the faults of the module docstring.
    FileNotFoundError
        The file does not exist.
    """
    path = Path(path)
    sensors = tuple(str(s) for s in sensors)
    if len(sensors) < 3 or len(set(sensors)) != len(sensors):
        raise ValueError(f"sensors must be at least 3 distinct names, base to tip; got {', '.join(sensors)}")
    if path.is_dir():
        raise DesignFileError(f"{path}: is a folder, not a recording (CSV)")
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DesignFileError(f"{path}: not UTF-8 text (byte {exc.start}): not a CSV recording") from None
    rows: dict[str, list] = {s: [] for s in sensors}
    ignored: set[str] = set()
    header_seen = False
    for line_no, row in enumerate(csv.reader(text.splitlines()), start=1):
        if not row or (row[0].lstrip().startswith("#")) or not "".join(row).strip():
            continue
        cells = [c.strip() for c in row]
        if not header_seen:
            if tuple(c.lower() for c in cells) != HEADER:
                raise _err(path, line_no, f"header must be '{','.join(HEADER)}', got '{','.join(cells)}'")
            header_seen = True
            continue
        if len(cells) != len(HEADER):
            raise _err(path, line_no, f"expected {len(HEADER)} fields ({','.join(HEADER)}), got {len(cells)}")
        name = cells[1]
        if name not in rows:
            ignored.add(name)
            continue
        vals = []
        for key, c in zip(("time_s", "x_mm", "y_mm", "z_mm"), (cells[0], *cells[2:])):
            try:
                v = float(c)
            except ValueError:
                raise _err(path, line_no, f"{key} = '{c}' is not a number") from None
            if not math.isfinite(v):
                raise _err(path, line_no, f"{key} = {c} is not finite (sensor '{name}')")
            vals.append(v)
        if rows[name] and not vals[0] > rows[name][-1][1][0]:
            what = "duplicated" if vals[0] == rows[name][-1][1][0] else "unsorted"
            raise _err(path, line_no, f"{what} time: sensor '{name}' at time_s = {vals[0]:g} after "
                       f"time_s = {rows[name][-1][1][0]:g} (line {rows[name][-1][0]}); each sensor's times "
                       "must increase strictly")
        rows[name].append((line_no, vals))
    if not header_seen:
        raise DesignFileError(f"{path}: no header '{','.join(HEADER)}' (empty recording)")
    missing = [s for s in sensors if not rows[s]]
    if missing:
        found = sorted({*ignored, *(s for s in sensors if rows[s])})
        raise DesignFileError(f"{path}: sensor(s) {', '.join(missing)} missing (the recording has "
                              f"{', '.join(found) or 'no rows'}; asked for {', '.join(sensors)})")
    t0 = np.array([v[0] for _, v in rows[sensors[0]]])
    for s in sensors[1:]:
        t = np.array([v[0] for _, v in rows[s]])
        if t.shape != t0.shape or not np.array_equal(t, t0):
            n = min(len(t), len(t0))
            k = int(np.argmax(t[:n] != t0[:n])) if np.any(t[:n] != t0[:n]) else n
            where = (f"at sample {k}: {sensors[0]} {t0[k]:g} s, {s} {t[k]:g} s" if k < n
                     else f"{sensors[0]} has {len(t0)} samples, {s} {len(t)}")
            raise DesignFileError(f"{path}: sensors must share their sample times; {where}")
    if len(t0) < MIN_SAMPLES:
        raise DesignFileError(f"{path}: {len(t0)} samples; a recording needs at least {MIN_SAMPLES}")
    pts = np.stack([np.array([v[1:] for _, v in rows[s]]) for s in sensors], axis=1)
    rec = Recording(t0, sensors, pts, str(path), hashlib.sha256(raw).hexdigest(), tuple(sorted(ignored)))
    lines = np.array([[ln for ln, _ in rows[s]] for s in sensors]).T
    if drop_outliers:
        return without_outliers(rec, lines)
    check_plausible(rec, lines)
    return rec


def _links(p):
    """Link lengths (T, S-1), mm, of positions (T, S, 3)."""
    return np.linalg.norm(np.diff(p, axis=1), axis=-1)


def _turn_rates(p, t):
    """How fast each link turns between consecutive samples, deg/s, shape (T-1, S-1), and the angle, deg."""
    d = np.diff(p, axis=1)
    a, b = d[:-1], d[1:]
    ang = np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1)))
    return ang / np.diff(t)[:, None], ang


def check_plausible(rec: Recording, lines=None) -> None:
    """Refuse a recording whose numbers do not describe a hand (module docstring).

    Checks, in this order: every coordinate finite and within :data:`MAX_COORDINATE_MM`; each link's
    (adjacent sensors' distance) median over the recording within [:data:`MIN_LINK_MM`,
    :data:`softjax.core.defaults.MAX_LENGTH_MM`]; and every sample's link within
    ``max(LINK_TOLERANCE * median, LINK_TOLERANCE_MIN_MM)`` of its median. The first fault found (the
    earliest sample) is reported.

    Parameters
    ----------
    rec : Recording
        The recording; ``rec.source`` names it in the messages.
    lines : array (T, S) of int, optional
        The file's line of each sample and sensor (:func:`read_csv`); without it the messages name the
        sample's index.

    Raises
    ------
    DesignFileError
        Naming the recording, the line(s) or sample, the time, the sensor(s) and the value.
    """
    p = np.asarray(rec.points_mm, float)
    t = np.asarray(rec.time_s, float)
    names = tuple(rec.sensors)
    src = rec.source or "recording"

    def where(k, js):
        if lines is None:
            return f"sample {k}"
        ls = sorted({int(lines[k][j]) for j in js})
        return f"line{'s' if len(ls) > 1 else ''} {' and '.join(str(x) for x in ls)}"

    bad = ~(np.abs(p) <= MAX_COORDINATE_MM)  # also NaN
    if np.any(bad):
        k, j, c = (int(i[0]) for i in np.nonzero(bad))
        raise DesignFileError(f"{src}: {where(k, [j])}: {'xyz'[c]}_mm = {p[k, j, c]:g} (sensor '{names[j]}', "
                              f"time_s = {t[k]:g}) is not a position: a coordinate must be finite and "
                              f"within +-{MAX_COORDINATE_MM:g} mm (a corrupt or 'no signal' value?)")
    links = np.linalg.norm(np.diff(p, axis=1), axis=-1)  # (T, S-1)
    med = np.median(links, axis=0)
    unit = "mm, as the columns x_mm, y_mm, z_mm state"
    for i, m in enumerate(med):
        pair = f"{names[i]}-{names[i + 1]}"
        if m < MIN_LINK_MM:
            k = int(np.argmax(links[:, i] < MIN_LINK_MM))
            raise DesignFileError(f"{src}: link {pair} (the distance between sensors '{names[i]}' and "
                                  f"'{names[i + 1]}') is {m:.3g} mm (median over {len(t)} samples; "
                                  f"{links[k, i]:.3g} mm at {where(k, [i, i + 1])}, time_s = {t[k]:g}), "
                                  f"shorter than {MIN_LINK_MM:g} mm: coincident sensors (a degenerate "
                                  f"recording) or positions not in {unit} (in m?)")
        if m > defaults.MAX_LENGTH_MM:
            k = int(np.argmax(links[:, i] > defaults.MAX_LENGTH_MM))
            raise DesignFileError(f"{src}: link {pair} is {m:.6g} mm (median over {len(t)} samples; "
                                  f"{links[k, i]:.6g} mm at {where(k, [i, i + 1])}, time_s = {t[k]:g}), "
                                  f"longer than the {defaults.MAX_LENGTH_MM:g} mm a design file accepts: "
                                  f"a units mistake? positions must be in {unit}")
    tol = np.maximum(LINK_TOLERANCE * med, LINK_TOLERANCE_MIN_MM)
    off = np.abs(links - med) > tol
    if np.any(off):
        k = int(np.argmax(np.any(off, axis=1)))
        i = int(np.argmax(off[k]))
        n = int(np.count_nonzero(np.any(off, axis=1)))
        raise DesignFileError(f"{src}: {where(k, [i, i + 1])}: link {names[i]}-{names[i + 1]} is "
                              f"{links[k, i]:.2f} mm at time_s = {t[k]:g} but {med[i]:.2f} mm over the "
                              f"recording (median); a rigid link may deviate by at most {tol[i]:.2f} mm "
                              f"({LINK_TOLERANCE:.0%}, at least {LINK_TOLERANCE_MIN_MM:g} mm): a tracker "
                              f"glitch of sensor '{names[i]}' or '{names[i + 1]}'? ({n} sample"
                              f"{'s' if n != 1 else ''} with a link off, this the first; --drop-outliers "
                              f"drops such samples)")
    rate, ang = _turn_rates(p, t)
    fast = rate > MAX_LINK_TURN_DEG_S
    if np.any(fast):
        k = int(np.argmax(np.any(fast, axis=1)))
        i = int(np.argmax(fast[k]))
        n = int(np.count_nonzero(np.any(fast, axis=1)))
        raise DesignFileError(f"{src}: {where(k + 1, [i, i + 1])}: link {names[i]}-{names[i + 1]} turns "
                              f"{ang[k, i]:.1f} deg between time_s = {t[k]:g} and {t[k + 1]:g} "
                              f"({rate[k, i]:.0f} deg/s), faster than a finger turns (at most "
                              f"{MAX_LINK_TURN_DEG_S:g} deg/s): a tracker glitch of sensor '{names[i]}' or "
                              f"'{names[i + 1]}'? ({n} step{'s' if n != 1 else ''} too fast, this the first; "
                              f"--drop-outliers drops such samples)")


def find_outliers(rec: Recording) -> list:
    """The samples of glitches in ``rec``, in time order (empty for a clean recording).

    A sample is an outlier when a coordinate is not a position (not finite or beyond
    :data:`MAX_COORDINATE_MM`), when a link is off its median length by more than the tolerance of
    :func:`check_plausible`, or when a link turns faster than :data:`MAX_LINK_TURN_DEG_S` both into the
    sample and out of it (a sample swung away and back). Faults of the whole recording (a units mistake,
    coincident sensors) are not sample outliers: :func:`check_plausible` refuses them.

    Parameters
    ----------
    rec : Recording

    Returns
    -------
    list of Outlier
    """
    p = np.asarray(rec.points_mm, float)
    t = np.asarray(rec.time_s, float)
    names = tuple(rec.sensors)
    found = {}
    bad = ~np.all(np.abs(p) <= MAX_COORDINATE_MM, axis=-1)  # (T, S)
    for k, j in zip(*np.nonzero(bad)):
        found.setdefault(int(k), ((names[j],), f"sensor '{names[j]}' has no valid position"))
    good = ~np.any(bad, axis=1)
    if np.count_nonzero(good) >= 2:
        links = _links(np.where(bad[..., None], 0.0, p))
        med = np.median(links[good], axis=0)
        tol = np.maximum(LINK_TOLERANCE * med, LINK_TOLERANCE_MIN_MM)
        for k, i in zip(*np.nonzero(good[:, None] & (np.abs(links - med) > tol))):
            found.setdefault(int(k), ((names[i], names[i + 1]), f"link {names[i]}-{names[i + 1]} "
                                      f"{links[k, i]:.2f} mm (median {med[i]:.2f} mm)"))
        keep = np.array(sorted(set(np.flatnonzero(good)) - set(found)), int)
        if keep.size >= 3:
            rate, _ = _turn_rates(p[keep], t[keep])
            fast = rate > MAX_LINK_TURN_DEG_S
            for m in range(1, keep.size - 1):
                both = fast[m - 1] & fast[m]
                if np.any(both):
                    i = int(np.argmax(both))
                    found.setdefault(int(keep[m]), ((names[i], names[i + 1]), f"link {names[i]}-"
                                                    f"{names[i + 1]} turns {rate[m - 1, i]:.0f} deg/s into "
                                                    f"and {rate[m, i]:.0f} deg/s out of it"))
    return [Outlier(k, float(t[k]), *found[k]) for k in sorted(found)]


def without_outliers(rec: Recording, lines=None) -> Recording:
    """``rec`` without the samples of :func:`find_outliers`, which are listed in ``dropped``; what
    remains must pass :func:`check_plausible` (so a recording whose every link is off, or that is in
    the wrong units, is still refused).

    Parameters
    ----------
    rec : Recording
    lines : array (T, S) of int, optional
        As in :func:`check_plausible`.

    Returns
    -------
    Recording

    Raises
    ------
    DesignFileError
        What remains is implausible, or fewer than :data:`MIN_SAMPLES` samples remain.
    """
    out = find_outliers(rec)
    keep = np.setdiff1d(np.arange(len(rec.time_s)), [o.index for o in out])
    if keep.size < MIN_SAMPLES:
        raise DesignFileError(f"{rec.source or 'recording'}: {len(out)} of {len(rec.time_s)} samples are "
                              f"outliers; fewer than the {MIN_SAMPLES} a recording needs remain")
    clean = rec._replace(time_s=np.asarray(rec.time_s)[keep], points_mm=np.asarray(rec.points_mm)[keep],
                         dropped=tuple(rec.dropped) + tuple(out))
    check_plausible(clean, None if lines is None else np.asarray(lines)[keep])
    return clean


def write_csv(rec: Recording, path, comments=()) -> Path:
    """Write a recording in the format of :func:`read_csv` (atomically), with ``#`` comment lines first.

    Positions to 0.001 mm, times to 1e-6 s. Returns the path.
    """
    from softjax.io.outputs import write_text  # on use: only when writing a recording

    lines = [f"# {c}" if c else "#" for c in comments] + [",".join(HEADER)]
    for k, t in enumerate(rec.time_s):
        for j, s in enumerate(rec.sensors):
            x, y, z = rec.points_mm[k, j]
            lines.append(f"{t:.6f},{s},{x:.3f},{y:.3f},{z:.3f}")
    return write_text(path, "\n".join(lines) + "\n")
