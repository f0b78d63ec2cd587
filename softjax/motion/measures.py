"""From sensor positions to design targets: links, bends, twist, smoothing, selection, the line mapping.

Measures at every time (docs/physics.md section 5, "Targets from a recording"):

* **links**: distances between adjacent sensors, mm (joint to joint, as the source measures them);
* **bends**: angle between adjacent links at each joint, ``atan2(|a x b|, a . b)``, degrees (0 when
  straight). A finger (``first_link = "base"``) has a bend at every sensor between the first and the
  last; a thumb (``"first_joint"``) also at its first sensor, measured from the base axis (the
  recording frame's ``x``, :mod:`softjax.motion.recording`), because its actuator bends there too;
* **twist** (thumb): one least-squares plane through the thumb's sensors that contains the base axis
  through the first sensor (the source fits planes to the thumb's sensors); the twist is the rotation of
  that plane about the base axis from the untwisted bending plane ``x``-``z`` (right-handed about ``x``,
  the convention of :func:`softjax.actuator.chain.walk`). A thumb actuator twists only in its leading
  twisting segment, so the twist before every joint is this one angle.

**Smoothing**: Savitzky-Golay (:func:`scipy.signal.savgol_filter`, window ``window`` samples, polynomial
order ``order``) of the sensor *positions* along time, before the measures are taken: angles and lengths
are nonlinear in the positions, and smoothing them afterwards would keep the bias that noise gives
them (an angle between noisy vectors is never below its noise, so nearly straight joints read bent).

**Selection**: the closing stroke runs from the most open sample (smallest sum of bends) before the
most closed one (largest sum) to the most closed one (the opening stroke after it, read backwards, when
that spans a range of the sum more than 10 % larger: a recording that only opens),
less the still holds at its ends (samples within 1 % of the sum's range of either end, :data:`SETTLE`).
Along it, ``N`` configurations are **equally spaced in arc length of the smoothed trajectory in
joint-angle space** (bends and, for a thumb, the twist, degrees): the k-th at ``k/N`` of the stroke's
arc length, k = 1..N (the open end is the unpressurised actuator and is not a target; the closed end
is). Every measure and the time are interpolated linearly in arc length at those points.

**Line mapping** (from joints to the actuator's following line, :mod:`softjax.actuator.chain`): the
following line runs parallel to the line through the joints at a signed offset ``d`` (mm, positive on the
convex side of the bends, i.e. the back of a flexing finger); around a joint of bend beta it is a
circular arc of radius d and length d beta, centred over the joint, and the bending segment's middle sits
over the joint. Between the perpendiculars at two joints parallel lines have equal length, so::

    link on the line = link between joints + d (beta_a + beta_b) / 2       (beta in rad, 0 at base and tip)

and the bends and twists are unchanged (a parallel curve turns by the same angles). ``d = 0`` (the
default) takes the sensors as lying on the following line, as the source does.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from softjax.core import units
from softjax.motion.recording import Recording, check_plausible

__all__ = ["Series", "MotionTargets", "joint_measures", "line_matrix", "to_line", "smooth", "stroke",
           "select", "targets_from_recording", "DEFAULT_WINDOW", "DEFAULT_ORDER", "MIN_SPREAD_MM", "SETTLE"]

DEFAULT_WINDOW = 31
"""Savitzky-Golay window, samples (0.31 s at 100 Hz: well above tracker noise, below a finger's motion)."""
DEFAULT_ORDER = 3
"""Savitzky-Golay polynomial order."""
SETTLE = 0.01
"""The closing stroke starts and ends where the sum of bends is within this fraction of its range of the
open and closed ends (the still holds are left out)."""
MIN_SPREAD_MM = 1.0
"""A thumb whose sensors lie within this distance of its base axis has no defined bending plane (twist)."""

_EPS = 1e-12


class Series(NamedTuple):
    """Measures over time (joint to joint, before the line mapping).

    time_s (T,); links_mm (T, n_links); bends_deg (T, n_joints); twist_deg (T,) or None (fingers);
    points_mm (T, S, 3) the positions they were taken from.
    """

    time_s: np.ndarray
    links_mm: np.ndarray
    bends_deg: np.ndarray
    twist_deg: np.ndarray | None
    points_mm: np.ndarray


class MotionTargets(NamedTuple):
    """N design targets taken from a recording, and how.

    Attributes
    ----------
    links_mm : numpy.ndarray (N, n_links)
        Link lengths on the actuator's following line (after the line mapping), mm.
    bends_deg, twists_deg : numpy.ndarray (N, n_joints)
        Bend angles; twist before each joint (None for a finger), degrees.
    joint_links_mm : numpy.ndarray (N, n_links)
        Link lengths between joints (sensor to sensor), mm.
    time_s, arc_deg, fraction : numpy.ndarray (N,)
        Time of each configuration (s), its arc length from the open end (deg) and its fraction of the
        stroke's arc length (k/N).
    points_mm : numpy.ndarray (N, S, 3)
        Smoothed sensor positions at the configurations, mm.
    first_link : str
        ``"base"`` (finger) or ``"first_joint"`` (thumb).
    offset_mm : float
        The line mapping's offset d, mm.
    window, order : int
        The smoothing.
    stroke_s : tuple of float
        (start, end) times of the closing stroke, s.
    raw, smoothed : Series
        Every time, from the raw and from the smoothed positions.
    recording : Recording
    """

    links_mm: np.ndarray
    bends_deg: np.ndarray
    twists_deg: np.ndarray | None
    joint_links_mm: np.ndarray
    time_s: np.ndarray
    arc_deg: np.ndarray
    fraction: np.ndarray
    points_mm: np.ndarray
    first_link: str
    offset_mm: float
    window: int
    order: int
    stroke_s: tuple
    raw: Series
    smoothed: Series
    recording: Recording


def _unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), _EPS)


def _frame(base_axis, zero_normal):
    """Orthonormal (x, u, w): x the base axis, u the untwisted bending plane's normal, w = x cross u."""
    x = _unit(np.asarray(base_axis, float))
    u = np.asarray(zero_normal, float)
    u = _unit(u - np.dot(u, x) * x)
    return x, u, np.cross(x, u)


def joint_measures(points_mm, first_link="base", twist=False, base_axis=(1.0, 0.0, 0.0),
                   zero_normal=(0.0, 1.0, 0.0)):
    """Links, bends and (optionally) twist at every time from sensor positions.

    Parameters
    ----------
    points_mm : array (T, S, 3)
        Sensor positions base to tip, mm.
    first_link : {"base", "first_joint"}
        A finger (bends at the S - 2 inner sensors) or a thumb (bends at the first S - 1 sensors, the
        first from ``base_axis``).
    twist : bool
        Compute the twist (plane fit, module docstring).
    base_axis, zero_normal : (3,)
        The base axis and the normal of the untwisted bending plane, in the recording's frame.

    Returns
    -------
    links_mm (T, S - 1), bends_deg (T, n_joints), twist_deg (T,) or None
    """
    p = np.asarray(points_mm, float)
    seg = np.diff(p, axis=1)  # (T, S-1, 3)
    links = np.linalg.norm(seg, axis=-1)
    t = _unit(seg)
    x, u, w = _frame(base_axis, zero_normal)
    if first_link == "first_joint":
        t = np.concatenate([np.broadcast_to(x, t[:, :1].shape), t], axis=1)
    elif first_link != "base":
        raise ValueError(f"first_link '{first_link}' is not 'base' or 'first_joint'")
    a, b = t[:, :-1], t[:, 1:]
    bends = np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))
    tw = None
    if twist:
        q = p - p[:, :1]
        q2 = np.stack([q @ u, q @ w], axis=-1)  # (T, S, 2): components across the base axis
        spread = np.max(np.linalg.norm(q2, axis=-1), axis=1)
        if np.any(spread < MIN_SPREAD_MM):
            k = int(np.argmax(spread < MIN_SPREAD_MM))
            raise ValueError(f"the thumb's sensors lie within {MIN_SPREAD_MM:g} mm of the base axis at "
                             "sample "
                             f"{k} ({spread[k]:.3g} mm): no bending plane, so no twist can be measured; "
                             "check base_axis / the recording's frame")
        # line through the first sensor in the (u, w) plane: principal direction of sum q q^T
        M = np.einsum("tsi,tsj->tij", q2, q2)
        _, vecs = np.linalg.eigh(M)
        d = vecs[..., -1]  # (T, 2) largest-eigenvalue direction
        sign = np.sign(np.sum(q2 @ d[..., None], axis=(1, 2)))
        d = d * np.where(sign == 0, 1.0, sign)[:, None]  # towards the points
        # bending direction -n = sin(theta) u - cos(theta) w  (chain.walk's right-handed twist about x)
        tw = units.rad_to_deg(np.arctan2(d[:, 0], -d[:, 1]))
    return links, units.rad_to_deg(bends), (None if tw is None else np.asarray(tw))


def line_matrix(n_links: int, first_link: str) -> np.ndarray:
    """(n_links, n_joints) matrix M with ``links_line = links_joint + d M beta`` (module docstring)."""
    nj = n_links - 1 if first_link == "base" else n_links
    M = np.zeros((n_links, nj))
    for k in range(n_links):
        a, b = (k - 1, k) if first_link == "base" else (k, k + 1)
        for j in (a, b):
            if 0 <= j < nj:
                M[k, j] += 0.5
    return M


def to_line(links_mm, bends_deg, first_link: str, offset_mm: float):
    """Link lengths on the following line at signed offset ``offset_mm`` from the joints (mm)."""
    L = np.asarray(links_mm, float)
    M = line_matrix(L.shape[-1], first_link)
    return L + float(offset_mm) * np.asarray(units.deg_to_rad(np.asarray(bends_deg, float))) @ M.T


def smooth(points_mm, window=DEFAULT_WINDOW, order=DEFAULT_ORDER):
    """Savitzky-Golay smoothing of positions (T, S, 3) along time (``mode="interp"`` at the ends)."""
    from scipy.signal import savgol_filter  # on use: scipy only for the smoothing (start-up time)

    p = np.asarray(points_mm, float)
    _check_smoothing(len(p), window, order)
    return savgol_filter(p, int(window), int(order), axis=0, mode="interp")


def _check_smoothing(n, window, order):
    if isinstance(window, bool) or int(window) != window or window < 3 or window % 2 == 0:
        raise ValueError(f"window = {window}: the smoothing window must be an odd whole number of "
                         "samples >= 3")
    if isinstance(order, bool) or int(order) != order or not 0 <= order < window:
        raise ValueError(f"order = {order}: the polynomial order must be a whole number in [0, window - 1] = "
                         f"[0, {int(window) - 1}]")
    if window > n:
        raise ValueError(f"window = {window} samples is longer than the recording ({n} samples); pass a "
                         "smaller "
                         "window (odd, >= 3)")


def _angles(series: Series):
    q = series.bends_deg
    return q if series.twist_deg is None else np.column_stack([q, series.twist_deg])


def stroke(series: Series, settle: float = SETTLE):
    """(i_open, i_closed): the closing stroke's first and last sample (module docstring).

    From the most open sample before the most closed one, the stroke starts at the last sample whose
    sum of bends is within ``settle`` of the range of that sum from the open end, and ends at the first
    sample as close to the closed end: the still holds at both ends carry only noise, which would
    otherwise count as arc length.
    """
    total = np.sum(series.bends_deg, axis=1)
    ic = int(np.argmax(total))
    before = int(np.argmin(total[: ic + 1]))  # closing stroke: most open sample before the most closed
    after = int(ic + np.argmin(total[ic:]))  # opening stroke after it
    # the closing stroke unless the opening one spans clearly more (a recording that only opens)
    io = before if total[ic] - total[before] >= 0.9 * (total[ic] - total[after]) else after
    lo, hi = sorted((io, ic))
    seg = total[lo:hi + 1]
    tol = settle * (total[ic] - total[io])
    near_open = np.flatnonzero(seg <= total[io] + tol)
    near_closed = np.flatnonzero(seg >= total[ic] - tol)
    if io < ic:
        return lo + int(near_open[near_open < near_closed[0]].max()), lo + int(near_closed[0])
    return lo + int(near_open[near_open > near_closed[-1]].min()), lo + int(near_closed[-1])


def select(series: Series, n: int):
    """N configurations equally spaced in joint-angle arc length along the closing stroke.

    Returns
    -------
    s : numpy.ndarray (N,)
        Arc length from the open end of each configuration, deg.
    stroke_arc : numpy.ndarray (m,)
        Arc length at the stroke's samples (increasing), deg.
    idx : numpy.ndarray (m,)
        The stroke's sample indices, open end first.
    """
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ValueError(f"configurations = {n}: must be a whole number >= 1")
    io, ic = stroke(series)
    idx = np.arange(io, ic + 1) if io <= ic else np.arange(io, ic - 1, -1)
    q = _angles(series)[idx]
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
    if len(idx) < 2 or arc[-1] <= 0:
        raise ValueError("the recording does not move (no closing stroke): no configurations to select")
    return arc[-1] * np.arange(1, int(n) + 1) / int(n), arc, idx


def _at(arc, values, s):
    """values (m, ...) at arc lengths s (N,), linear in arc length."""
    v = np.asarray(values, float)
    flat = v.reshape(len(v), -1)
    out = np.stack([np.interp(s, arc, flat[:, j]) for j in range(flat.shape[1])], axis=-1)
    return out.reshape((len(s),) + v.shape[1:])


def _series(rec: Recording, points, first_link, twist, base_axis, zero_normal) -> Series:
    links, bends, tw = joint_measures(points, first_link, twist, base_axis, zero_normal)
    return Series(rec.time_s, links, bends, tw, points)


def targets_from_recording(rec: Recording, n_configurations: int = 4, first_link: str = "base",
                           twist: bool = False, window: int = DEFAULT_WINDOW, order: int = DEFAULT_ORDER,
                           offset_mm: float = 0.0, base_axis=(1.0, 0.0, 0.0),
                           zero_normal=(0.0, 1.0, 0.0)) -> MotionTargets:
    """Design targets from a recording: smooth, measure, select, map to the following line.

    Parameters
    ----------
    rec : Recording
        From :func:`softjax.motion.read_csv`.
    n_configurations : int
        N (the source uses 4).
    first_link, twist : str, bool
        ``"base"``/False for a finger, ``"first_joint"``/True for a thumb.
    window, order : int
        Savitzky-Golay window (odd, samples) and order.
    offset_mm : float
        Signed offset d of the actuator's following line from the joints, mm (module docstring).
    base_axis, zero_normal : (3,)
        The recording frame's base axis and untwisted bending-plane normal (thumb only).

    Returns
    -------
    MotionTargets

    Raises
    ------
    DesignFileError
        The recording is implausible (:func:`softjax.motion.recording.check_plausible`: a corrupt
        coordinate, coincident sensors, a units mistake, a glitch); :func:`~softjax.motion.read_csv`
        checks the same, this also covers a :class:`Recording` made in code.
    ValueError
        A bad option (offset, smoothing, number of configurations) or a recording that does not move.
    """
    if not np.isfinite(offset_mm) or abs(offset_mm) > 100.0:
        raise ValueError(f"offset_mm = {offset_mm}: must be a finite offset in [-100, 100] mm")
    check_plausible(rec)
    raw = _series(rec, rec.points_mm, first_link, twist, base_axis, zero_normal)
    sm = _series(rec, smooth(rec.points_mm, window, order), first_link, twist, base_axis, zero_normal)
    s, arc, idx = select(sm, n_configurations)
    keep = np.concatenate([[True], np.diff(arc) > 0])  # np.interp needs increasing abscissae
    arc_k, idx_k = arc[keep], idx[keep]
    joint_links = _at(arc_k, sm.links_mm[idx_k], s)
    bends = _at(arc_k, sm.bends_deg[idx_k], s)
    tw = None
    if twist:
        tw1 = _at(arc_k, sm.twist_deg[idx_k], s)
        tw = np.repeat(tw1[:, None], bends.shape[1], axis=1)
    return MotionTargets(
        links_mm=to_line(joint_links, bends, first_link, offset_mm),
        bends_deg=bends,
        twists_deg=tw,
        joint_links_mm=joint_links,
        time_s=_at(arc_k, rec.time_s[idx_k], s),
        arc_deg=s,
        fraction=s / arc[-1],
        points_mm=_at(arc_k, sm.points_mm[idx_k], s),
        first_link=first_link,
        offset_mm=float(offset_mm),
        window=int(window),
        order=int(order),
        stroke_s=(float(rec.time_s[idx[0]]), float(rec.time_s[idx[-1]])),
        raw=raw,
        smoothed=sm,
        recording=rec,
    )
