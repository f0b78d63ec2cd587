"""Forward kinematics of a segment chain in 3-D, and the joint measures the design matches.

The line that follows the motion (top or bottom line, docs/physics.md section 5) is modelled as a curve
carried by an orthonormal frame R = [t, n, b]: t the tangent, n the normal pointing from the
actuator axis to the following (top) side, b = t x n the bending axis. The base frame is
t = +x, n = +z, so the straight actuator lies along +x with its top towards +z and it bends
towards -z (towards the strain-limited side).

* straight segment (extending / twisting / expanding): translate by its line length ``ell`` along t,
  then turn the frame about t by its end twist ``theta`` (right-handed);
* bending segment: an arc of the line of length ``ell`` and angle ``psi`` (radius ell / psi) in the
  segment's local (t, n) plane, the tangent turning towards -n: the bending plane is fixed in the
  local frame, so twist accumulated before a bending segment turns its bending plane (this gives
  the thumb's out-of-plane motion).

Measures, decided here (and used by the objective):

* joints: the middle of each bending segment, on the following line;
* link lengths: arc length along the following line between consecutive joints; the first link
  starts at the base (``first_link = "base"``) or at the first joint (``"first_joint"``, thumb),
  the last ends at the tip. A link is half of each bending segment at its ends plus the whole
  segments between: ``links = A @ ell`` with the static matrix of :func:`link_matrix`;
* bend angle at a joint: psi of its bending segment (= angle between the tangents entering and
  leaving the segment, checked in the tests);
* twist angle at a joint: accumulated twist of all segments before the joint's segment.

Chord distances between joints are reported by :func:`forward` as well. Every chain drawn or measured
here is a walk of :func:`walk` (the one walker): :func:`forward` (the segments), :func:`polyline` (the
segments with sub-divided arcs, for plots), :func:`skeleton` (the stick figure of a set of measures) and
:func:`measured_line` (a set of target measures drawn the way they are defined: arcs along the line).
The joints and links are named by :func:`joint_names` and :func:`link_names`.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from softjax.actuator.segments import Actuator
from softjax.core import units


def link_matrix(actuator: Actuator) -> np.ndarray:
    """(n_links, n_seg) matrix of 0, 1/2 and 1 with ``link_lengths = A @ ell``."""
    kinds, joints = actuator.kinds, actuator.joints
    n = len(kinds)
    rows = []
    if actuator.first_link == "base":
        r = np.zeros(n)
        r[: joints[0]] = 1.0
        r[joints[0]] = 0.5
        rows.append(r)
    for a, b in zip(joints[:-1], joints[1:]):
        r = np.zeros(n)
        r[a] += 0.5
        r[a + 1 : b] = 1.0
        r[b] += 0.5
        rows.append(r)
    r = np.zeros(n)
    r[joints[-1]] = 0.5
    r[joints[-1] + 1 :] = 1.0
    rows.append(r)
    return np.array(rows)


def joint_names(actuator: Actuator) -> list[str]:
    """Names of the joints (the bending segments' names, upper case: MCP, PIP, DIP)."""
    return [actuator.segments[i].name.upper() for i in actuator.joints]


def link_names(actuator: Actuator) -> list[str]:
    """Names of the links, from joint to joint: ``base–MCP``, ``MCP–PIP``, ..., ``DIP–tip``."""
    j = joint_names(actuator)
    ends = (["base"] if actuator.first_link == "base" else []) + j + ["tip"]
    return [f"{a}–{b}" for a, b in zip(ends[:-1], ends[1:])]


def twist_matrix(actuator: Actuator) -> np.ndarray:
    """(n_joints, n_seg) 0/1 matrix: twist angle at each joint = T @ theta."""
    n = len(actuator.kinds)
    return np.array([[1.0 if i < j else 0.0 for i in range(n)] for j in actuator.joints])


class Measures(NamedTuple):
    """links (n_links,) mm; bends (n_joints,) rad; twists (n_joints,) rad."""

    links: jnp.ndarray
    bends: jnp.ndarray
    twists: jnp.ndarray


def measures(actuator: Actuator, ell, psi, theta) -> Measures:
    """Link lengths, bend and twist angles from per-segment line lengths ``ell`` (n_seg,) mm,
    bends ``psi`` (n_seg,) rad and end twists ``theta`` (n_seg,) rad. Pure JAX."""
    A = jnp.asarray(link_matrix(actuator))
    T = jnp.asarray(twist_matrix(actuator))
    j = np.array(actuator.joints)
    return Measures(A @ ell, psi[j], T @ theta)


def _xp(*arrays):
    """NumPy for plain (eager) NumPy input, else jax.numpy: the eager plotting walks run in NumPy
    (no JAX dispatch per small operation), traced code in JAX."""
    return np if all(isinstance(a, (np.ndarray, np.generic, float, int)) for a in arrays) else jnp


def _rot_t(theta, xp=jnp):
    """Rotation about the local tangent (first axis) by theta, in local coordinates."""
    c, s = xp.cos(theta), xp.sin(theta)
    o, z = xp.ones_like(c), xp.zeros_like(c)
    return xp.array([[o, z, z], [z, c, -s], [z, s, c]])


def _rot_bend(psi, xp=jnp):
    """Tangent turning towards -n by psi (rotation about b by -psi), local coordinates."""
    c, s = xp.cos(psi), xp.sin(psi)
    o, z = xp.ones_like(c), xp.zeros_like(c)
    return xp.array([[c, s, z], [-s, c, z], [z, z, o]])


def arc_offset(ell, psi, xp=None):
    """Local displacement along an arc of length ell and angle psi: (ell sin psi/psi,
    -ell (1 - cos psi)/psi, 0), written with sinc so psi = 0 is regular (and differentiable)."""
    xp = _xp(ell, psi) if xp is None else xp
    s_half = xp.sinc(psi / (2.0 * np.pi))
    return xp.stack([ell * xp.sinc(psi / np.pi), -ell * psi * s_half**2 / 2.0, 0.0 * ell])


# columns t = +x, n = +z, b = t x n = -y
BASE_FRAME = np.column_stack([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


class Pose(NamedTuple):
    """3-D chain at one pressure (mm): ``points`` (n_seg + 1, 3) segment boundaries on the line from
    the base; ``joints`` (n_joints, 3) middles of the bending segments; ``frames`` (n_seg + 1, 3, 3)
    frames [t, n, b] as columns at the boundaries; ``chords`` (n_links,) straight distances
    between the ends of each link (base/first joint, joints, tip)."""

    points: jnp.ndarray
    joints: jnp.ndarray
    frames: jnp.ndarray
    chords: jnp.ndarray


def walk(kinds, ell, psi, theta):
    """The one chain walker: points and frames along a sequence of pieces, from the base frame.

    A ``"bending"`` piece is an arc of length ``ell`` and angle ``psi`` in the local (t, n) plane
    (tangent turning towards -n); any other piece is straight: a translation by ``ell`` along t, then
    a turn of the frame about t by ``theta`` (see the module docstring). A zero-length bending piece is
    a pure bend of the frame. :func:`forward`, :func:`polyline` and :func:`skeleton` are walks.

    Parameters
    ----------
    kinds : sequence of str, length k
        Kind of each piece (static).
    ell, psi, theta : array (k,)
        Length (mm), bend angle (rad, bending pieces) and end twist (rad, straight pieces).

    Returns
    -------
    points : jax.Array (k + 1, 3)
        Piece boundaries, mm (``points[0]`` the origin).
    frames : jax.Array (k + 1, 3, 3)
        Frames [t, n, b] as columns at the boundaries.
    """
    xp = _xp(ell, psi, theta)  # NumPy for the eager plotting walks (NumPy input)
    p = xp.zeros(3)
    R = xp.asarray(BASE_FRAME)
    points, frames = [p], [R]
    for i, kind in enumerate(kinds):
        if kind == "bending":
            p = p + R @ arc_offset(ell[i], psi[i], xp)
            R = R @ _rot_bend(psi[i], xp)
        else:
            p = p + ell[i] * R[:, 0]
            R = R @ _rot_t(theta[i], xp)
        points.append(p)
        frames.append(R)
    return xp.stack(points), xp.stack(frames)


def forward(actuator: Actuator, ell, psi, theta) -> Pose:
    """3-D forward kinematics of the following line (see module docstring). Pure JAX.

    Parameters
    ----------
    actuator : Actuator
        The segment layout.
    ell, psi, theta : array (n_seg,)
        Per-segment following-line length (mm), bend (rad) and end twist (rad); vmap for several
        configurations.

    Returns
    -------
    Pose
        Segment boundaries, joints (middles of the bending segments), frames and chord lengths.
    """
    points, frames = walk(actuator.kinds, ell, psi, theta)
    joints = jnp.stack([points[i] + frames[i] @ arc_offset(ell[i] / 2.0, psi[i] / 2.0)
                        for i in actuator.joints])
    ends = [points[0]] if actuator.first_link == "base" else []
    ends = jnp.stack(ends + list(joints) + [points[-1]])
    chords = jnp.linalg.norm(ends[1:] - ends[:-1], axis=-1)
    return Pose(points, joints, frames, chords)


def polyline(actuator: Actuator, ell, psi, theta, n_arc: int = 16) -> np.ndarray:
    """Points along the following line for plotting (eager): a walk with every bending segment split
    into ``n_arc`` sub-arcs.

    Parameters
    ----------
    actuator : Actuator
        The segment layout.
    ell, psi, theta : array (n_seg,)
        As in :func:`forward` (mm, rad).
    n_arc : int
        Sub-arcs per bending segment.

    Returns
    -------
    numpy.ndarray (m, 3)
        Points, mm.
    """
    kinds, e, s, t = [], [], [], []
    for i, kind in enumerate(actuator.kinds):
        m = n_arc if kind == "bending" else 1
        kinds += [kind] * m
        e += [float(ell[i]) / m] * m
        s += [float(psi[i]) / m] * m
        t += [float(theta[i]) / m] * m
    return np.asarray(walk(tuple(kinds), np.array(e), np.array(s), np.array(t))[0])


def skeleton(links, bends_deg, twists_deg, first_link: str) -> np.ndarray:
    """Joint polyline of a set of measures (eager, for plotting): a walk of straight links with, at
    each joint, the frame turned about the tangent by the twist increment and then bent by the bend
    angle (a zero-length bending piece). Starts at the base, or at the first joint (the origin), along
    +x, bending towards -z.

    Parameters
    ----------
    links : sequence of float (n_links,)
        Link lengths, mm.
    bends_deg, twists_deg : sequence of float (n_joints,)
        Bend and twist angles at the joints, degrees.
    first_link : str
        ``"base"`` or ``"first_joint"`` (then the frame at joint 1 already carries the twist before it).

    Returns
    -------
    numpy.ndarray (n_points, 3)
        Base (if any), joints and tip, mm.
    """
    links = [float(v) for v in links]
    tw = [float(v) for v in twists_deg]
    tw_prev = 0.0
    if first_link == "first_joint":
        links = [0.0] + links
        tw_prev = tw[0]
    kinds, e, s, t = [], [], [], []
    for k, L in enumerate(links):
        turn = k < len(bends_deg)
        kinds.append("straight")
        e.append(L)
        s.append(0.0)
        t.append(float(units.deg_to_rad(tw[k] - tw_prev)) if turn else 0.0)
        if turn:
            tw_prev = tw[k]
            kinds.append("bending")
            e.append(0.0)
            s.append(float(units.deg_to_rad(bends_deg[k])))
            t.append(0.0)
    pts = np.asarray(walk(tuple(kinds), np.array(e), np.array(s), np.array(t))[0])
    keep = [0] + [j + 1 for j, kind in enumerate(kinds) if kind == "straight"]
    pts = pts[keep]
    return pts[1:] if first_link == "first_joint" else pts


def measured_pieces(actuator: Actuator, ell_mm, links_mm, bends_deg, twists_deg):
    """The pieces of a chain whose measures are given, built the way the measures are defined (eager).

    Every joint is an arc of the line of the given bending segment's line length ``ell_mm[j]`` (usually
    an achieved design's) and of the measured bend angle; the straight piece between two joints is
    the link length less half of each arc, and it turns the frame by the twist increment between the
    joints. The first link starts at the base (``first_link = "base"``) or at the first joint; in the
    latter case the chain before the first joint is one straight piece of the segments' total line
    length ``sum(ell_mm[:j0])`` turning by the twist at the first joint. So a design whose measures
    equal the given ones walks exactly the same line (:func:`walk`), and a design that misses them
    walks visibly elsewhere.

    Parameters
    ----------
    actuator : Actuator
        The segment layout (kinds, joints, first_link).
    ell_mm : array (n_seg,)
        Line lengths per segment, mm (only the bending segments' and, for ``"first_joint"``, those
        before the first joint are used).
    links_mm : array (n_links,)
        Link lengths, mm.
    bends_deg, twists_deg : array (n_joints,)
        Bend angles and accumulated twists before the joints, degrees (twists None: zero).

    Returns
    -------
    kinds : tuple of str
        ``"straight"`` or ``"bending"`` per piece.
    ell, psi, theta : numpy.ndarray (k,)
        Piece lengths (mm), bends and end twists (rad), as :func:`walk` takes them.
    arcs : list of int
        Index of each joint's arc among the pieces.
    """
    ell = np.asarray(ell_mm, float)
    L = [float(v) for v in links_mm]
    B = [float(units.deg_to_rad(v)) for v in bends_deg]
    T = [0.0] * len(B) if twists_deg is None else [float(units.deg_to_rad(v)) for v in twists_deg]
    j = list(actuator.joints)
    kinds, e, s, t, arcs = [], [], [], [], []

    def add(kind, length, psi=0.0, theta=0.0):
        kinds.append(kind)
        e.append(float(length))
        s.append(float(psi))
        t.append(float(theta))

    if actuator.first_link == "base":
        add("straight", L[0] - 0.5 * ell[j[0]], theta=T[0])
        between = L[1:-1]
    else:
        add("straight", float(np.sum(ell[: j[0]])), theta=T[0])
        between = L[:-1]
    for k, seg in enumerate(j):
        arcs.append(len(kinds))
        add("bending", ell[seg], B[k])
        if k + 1 < len(j):
            add("straight", between[k] - 0.5 * ell[seg] - 0.5 * ell[j[k + 1]], theta=T[k + 1] - T[k])
    add("straight", L[-1] - 0.5 * ell[j[-1]])
    return tuple(kinds), np.array(e), np.array(s), np.array(t), arcs


def measured_line(actuator: Actuator, ell_mm, links_mm, bends_deg, twists_deg, n_arc: int = 16):
    """Points and joints of :func:`measured_pieces` for plotting (eager).

    Parameters
    ----------
    actuator, ell_mm, links_mm, bends_deg, twists_deg
        As in :func:`measured_pieces` (mm, degrees).
    n_arc : int
        Sub-arcs per joint arc.

    Returns
    -------
    line : numpy.ndarray (m, 3)
        Points along the line, mm.
    joints : numpy.ndarray (n_joints, 3)
        The middles of the joint arcs, mm (where :func:`forward` puts a design's joints).
    """
    kinds, e, s, t, arcs = measured_pieces(actuator, ell_mm, links_mm, bends_deg, twists_deg)
    pts, frames = walk(kinds, np.asarray(e, float), np.asarray(s, float), np.asarray(t, float))
    pts, frames = np.asarray(pts), np.asarray(frames)
    joints = np.stack([pts[i] + frames[i] @ np.asarray(arc_offset(e[i] / 2.0, s[i] / 2.0)) for i in arcs])
    fk, fe, fs, ft = [], [], [], []
    for kind, a, b, c in zip(kinds, e, s, t):
        m = n_arc if kind == "bending" else 1
        fk += [kind] * m
        fe += [a / m] * m
        fs += [b / m] * m
        ft += [c / m] * m
    line = np.asarray(walk(tuple(fk), np.asarray(fe, float), np.asarray(fs, float), np.asarray(ft, float))[0])
    return line, joints
