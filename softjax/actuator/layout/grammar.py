"""Segment layouts of an actuator: the grammar, the enumeration within a budget, and the cheap lower
bounds that prune layouts before any fitting (docs/physics.md section 5, "Automatic layouts").

Grammar. The targets fix the number of joints, and every joint is exactly one bending segment. The
joints split the actuator into *gaps*: gap 0 before the first joint, gap g between joints g and g + 1,
and the last gap after the last joint. A gap holds tube segments only:

* up to ``max_extending_per_gap`` extending segments (default 2) -- none in gap 0 when the first link
  starts at the first joint (``first_link = "first_joint"``: segments there lie in no link, so an
  extending length could not follow from the link lengths);
* at most one twisting segment, and only where twisting is allowed (``twist``; by default exactly when
  the targets measure twist angles: in-plane targets ask for no twist) and only before the last
  joint (a twist after the last joint turns no joint; its measured twist would not change).

Within a gap the order of the straight segments does not change the chain (docs/physics.md section 5.2:
every straight piece translates along the same tangent and twists about it, so they commute), so a gap
is a pair of counts ``(n_twisting, n_extending)`` and a layout's *structure* is one pair per gap; its
segments are written twisting first. Expanding segments behave axially like extending ones
(docs/physics.md section 5.1) and are used by the pipe-crawler design kind only, so the actuator grammar
does not enumerate them. Budget: the total number of segments (joints included) is at most
``max_segments``.

Materials (the source's rule, Connolly 2018): extending and twisting segments are made of the actuator's
elastomer (Dragon Skin 10 in the shipped files); each bending segment of one of ``bending_materials``
(default: the actuator's elastomer and Smooth-Sil 950). A *candidate* is a structure with one material
per joint.

Lower bounds (:func:`lower_bound`, exact inequalities, no fitting), on the ``"links"`` objective:

* twist: a joint with no twisting segment before it has twist 0 exactly (extending segments have
  symmetric fibre families and bending segments do not twist), so its residual is the target twist;
* bare links: a link that holds no tube segment is made of halves of bending segments; a bending
  segment's following line is at most ``l_hi + s psi`` (``l_hi`` the upper bending length, ``s = Ri (1 +
  cos phi_bar)`` on the top line, ``-Ri (1 - cos phi_bar)`` on the bottom line, psi its bend). With the
  bends at their targets plus deviations delta the link falls short of its target by at least ``g -
  c . delta`` (c = s / 2 per half), and the least squares of link and bend residuals is at least
  ``w_L^2 g^2 beta / (beta + w_L^2 |c|^2)``, beta = (w_b 180 / pi)^2, summed over configurations. Bends
  are shared by neighbouring links, so the largest single-link bound is used, added to the twist bound.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from softjax.core import units

SMOOTH_SIL = "Smooth-Sil 950"


@dataclass(frozen=True)
class Grammar:
    """The allowed layouts (user units).

    n_joints: joints of the targets (bending segments); first_link: ``"base"`` or ``"first_joint"``;
    max_segments: budget on the total number of segments; twist: twisting segments allowed;
    max_extending_per_gap: extending segments per gap; tube_material: the elastomer of every tube
    segment; bending_materials: the elastomers a bending segment may be made of.
    """

    n_joints: int
    first_link: str = "base"
    max_segments: int = 8
    twist: bool = False
    max_extending_per_gap: int = 2
    tube_material: str = "Dragon Skin 10"
    bending_materials: tuple[str, ...] = ("Dragon Skin 10", SMOOTH_SIL)

    def __post_init__(self):
        if self.first_link not in ("base", "first_joint"):
            raise ValueError(f"first_link = {self.first_link!r}; allowed: 'base', 'first_joint'")
        if self.n_joints < 1:
            raise ValueError(f"n_joints = {self.n_joints}: the targets need at least one joint")
        if self.max_extending_per_gap < 0:
            raise ValueError(f"max_extending_per_gap = {self.max_extending_per_gap}: must be >= 0")
        if not self.bending_materials:
            raise ValueError("bending_materials is empty: a bending segment needs a material")

    @property
    def n_gaps(self) -> int:
        return self.n_joints + 1

    def gap_choices(self, g: int) -> list[tuple[int, int]]:
        """The allowed ``(n_twisting, n_extending)`` of gap ``g`` (before the budget)."""
        n_e = 0 if (g == 0 and self.first_link == "first_joint") else self.max_extending_per_gap
        n_t = 1 if (self.twist and g < self.n_joints) else 0
        return [(t, e) for t in range(n_t + 1) for e in range(n_e + 1)]


@dataclass(frozen=True)
class Layout:
    """One candidate: ``gaps`` ((n_twisting, n_extending) per gap) and ``materials`` (one elastomer
    per joint, in joint order)."""

    gaps: tuple[tuple[int, int], ...]
    materials: tuple[str, ...]

    @property
    def kinds(self) -> tuple[str, ...]:
        """Segment kinds in order (twisting before extending within a gap)."""
        return kinds_of(self.gaps)

    @property
    def n_segments(self) -> int:
        return len(self.kinds)

    @property
    def has_twist(self) -> bool:
        return any(t for t, _ in self.gaps)

    def code(self) -> str:
        """A short label: ``E B(DS10) E B(SS950) B E`` style (materials abbreviated)."""
        out, j = [], 0
        for k in self.kinds:
            if k == "bending":
                out.append(f"B({abbreviate(self.materials[j])})")
                j += 1
            else:
                out.append(k[0].upper())
        return " ".join(out)


def abbreviate(material: str) -> str:
    """``"Dragon Skin 10"`` -> ``"DS10"``, ``"Smooth-Sil 950"`` -> ``"SS950"`` (initials and digits)."""
    words = material.replace("-", " ").split()
    return "".join(w if w.isdigit() else w[0].upper() for w in words)


def kinds_of(gaps) -> tuple[str, ...]:
    """Segment kinds of a structure: per gap its twisting then extending segments, a bending
    segment between consecutive gaps."""
    out = []
    for g, (t, e) in enumerate(gaps):
        out += ["twisting"] * t + ["extending"] * e
        if g < len(gaps) - 1:
            out.append("bending")
    return tuple(out)


def structures(grammar: Grammar) -> list[tuple[tuple[int, int], ...]]:
    """Every structure of the grammar within its budget, fewest segments first.

    Returns
    -------
    list of tuple
        One ``(n_twisting, n_extending)`` pair per gap.
    """
    room = grammar.max_segments - grammar.n_joints
    out = []
    for gaps in itertools.product(*(grammar.gap_choices(g) for g in range(grammar.n_gaps))):
        if sum(t + e for t, e in gaps) <= room:
            out.append(tuple(gaps))
    return sorted(out, key=lambda s: (sum(t + e for t, e in s), s))


def candidates(grammar: Grammar, structure) -> list[Layout]:
    """Every material assignment of one structure (one of ``grammar.bending_materials`` per joint)."""
    mats = tuple(dict.fromkeys(grammar.bending_materials))
    return [Layout(tuple(structure), m) for m in itertools.product(mats, repeat=grammar.n_joints)]


def link_gaps(n_joints: int, first_link: str) -> list[int]:
    """The gap each link holds (link k: gap k from the base, gap k + 1 from the first joint)."""
    n_links = n_joints + (1 if first_link == "base" else 0)
    return [k if first_link == "base" else k + 1 for k in range(n_links)]


def link_joints(n_joints: int, first_link: str) -> list[list[int]]:
    """The joints (0-based) whose bending halves a link holds."""
    out = []
    for g in link_gaps(n_joints, first_link):
        out.append([j for j in (g - 1, g) if 0 <= j < n_joints])
    return out


@dataclass(frozen=True)
class BoundData:
    """What the lower bounds need (user units): targets links_mm (N, n_links), bends_deg (N, nj),
    twists_deg (N, nj) or None; weights per mm / per degree; the upper bending length (mm); Ri (mm);
    phi_bar (deg); follow (``"top"`` / ``"bottom"``)."""

    links_mm: np.ndarray
    bends_deg: np.ndarray
    twists_deg: np.ndarray | None
    w_link: float
    w_bend: float
    w_twist: float
    bending_length_hi_mm: float
    Ri_mm: float
    phi_bar_deg: float
    follow: str = "top"
    first_link: str = "base"


def lower_bound(structure, data: BoundData) -> tuple[float, str]:
    """A lower bound on the ``"links"`` objective (sum of squares; mm, deg) of every design of a
    structure, whatever its materials (see the module docstring).

    Parameters
    ----------
    structure : tuple of (int, int)
        (n_twisting, n_extending) per gap.
    data : BoundData
        Targets, weights, bending bounds and section.

    Returns
    -------
    (float, str)
        The bound and what gives it (``""`` when it is 0).
    """
    L = np.asarray(data.links_mm, float)
    B = np.asarray(data.bends_deg, float)
    nj = B.shape[1]
    why, lb_twist = [], 0.0
    if data.twists_deg is not None and data.w_twist > 0:
        tw = np.asarray(data.twists_deg, float)
        before = np.cumsum([t for t, _ in structure])  # twisting segments in gaps 0..g
        bare = [j for j in range(nj) if before[j] == 0]
        if bare:
            lb_twist = float(np.sum((data.w_twist * tw[:, bare]) ** 2))
            if lb_twist > 0:
                why.append(f"no twisting segment before joint(s) {', '.join(str(j + 1) for j in bare)}")
    phi = float(units.deg_to_rad(data.phi_bar_deg))
    s = data.Ri_mm * (1.0 + np.cos(phi)) if data.follow == "top" else -data.Ri_mm * (1.0 - np.cos(phi))
    beta = (data.w_bend * 180.0 / np.pi) ** 2
    lb_link, which = 0.0, None
    for k, (g, js) in enumerate(zip(link_gaps(nj, data.first_link), link_joints(nj, data.first_link))):
        if sum(structure[g]) > 0:
            continue  # a tube segment in the link: no bound
        psi = np.asarray(units.deg_to_rad(B[:, js]))  # (N, halves)
        l_max = np.sum(0.5 * (data.bending_length_hi_mm + s * psi), axis=1)
        gap = np.maximum(L[:, k] - l_max, 0.0)
        c2 = len(js) * (0.5 * s) ** 2
        a = data.w_link**2
        f = a * gap**2 * (beta / (beta + a * c2)) if beta > 0 else 0.0 * gap
        val = float(np.sum(f))
        if val > lb_link:
            lb_link, which = val, k
    if which is not None:
        why.append(f"link {which + 1} holds no tube segment and cannot reach its target length")
    return lb_twist + lb_link, "; ".join(why)
