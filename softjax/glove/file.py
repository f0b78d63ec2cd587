"""Glove design files (TOML, docs/physics.md section 6): parsing and validation.

Uses the shared TOML helpers of :mod:`softjax.io.toml` (``read_toml``, ``check_keys``: bytes and TOML
syntax, unknown keys, wrong units, missing keys, value types, shapes, finiteness and ranges), so the
project has one TOML validator; every error is a :class:`softjax.core.errors.DesignFileError` naming the
file, the key and the value. designs/glove.toml is the example (allowed ranges in brackets, user units):

    schema ("softjax.glove/1", optional), name, description, provenance, definition ("hoop" | "energy")
    [requirements] pressure_limit_kpa (0, 1e4], width_range_mm = [lo, hi] within (0, 100] mm (lo < hi:
                   a finger actuator wider than 100 mm does not fit a hand), max_bending_length_mm
                   (0, 1000] (rule "fixed": required unless every finger gives its own),
                   min_straight_length_mm [0, 1000], balloon_margin (0, 1], shared_width (bool),
                   bending_length_rule ("fixed" default | "source"), bend_per_length_deg_per_mm (0, 100]
                   (required with, and only with, rule "source"), width_samples [3, 2001] (int, default 41:
                   equally spaced widths sampling omega(W, P_op(W)))
    [requirement_sets.NAME]  any [requirements] key, plus provenance: a named variant selected with
                   ``load(path, requirements=NAME)`` (CLI ``--requirements NAME``); its keys replace those
                   of [requirements], the others are kept
    [textiles]     top, bottom (library names, HGO law), thickness_mm (0, 10] (a textile composite),
                   length_mm (0, 1000] (any: omega = psi/L does not depend on L, docs/physics.md section 4)
    [thumb]        bending_length_mm (0, 1000] (the plain bending thumb; required without twist targets);
                   twist targets (the twisting thumb, docs/physics.md section 6.5): targets = FILE (a design
                   file, path relative to this one; its [targets], or [target_sets.NAME] with target_set =
                   NAME; the LAST configuration is matched) or inline link_lengths_mm (n or n + 1, each in
                   (0, 1000]), bend_angles_deg (n, each in (0, 180)), twist_angles_deg (n, each in [-360,
                   360]); joint_names (n distinct strings), wale_angle_range_deg [lo, hi] within [-60, 60]
                   (default [-30, 30]), bending_length_range_mm [lo, hi] within (0, 1000] (default [10,
                   30]), link_weight_per_mm, bend_weight_per_deg, twist_weight_per_deg [0, 1e6] (default 1)
    [fingers.NAME] joint_angles_deg (n, each in (0, 180) deg), link_lengths_mm (n + 1, each in (0, 1000]),
                   joint_names (n distinct strings, default MCP, PIP, DIP), max_bending_length_mm (0, 1000]
                   (optional per-finger override) or max_bending_lengths_mm (n, each in (0, 1000]: one per
                   joint, e.g. the longest MCP segment the hand leaves room for)

Bending-length rules (docs/physics.md section 6): "fixed" takes the largest bending segment over each joint
from the file and requires omega_req = max_j psi_j / L_max,j of each finger; "source" (thesis B.5) takes the
bend per unit length at the pressure limit (``bend_per_length_deg_per_mm``) as the requirement and derives
the largest bending segment, L_max = ceil(largest required angle / omega) in whole mm (per joint name over
the fingers, and glove-wide); the file's fixed lengths are then not used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from softjax.core import defaults
from softjax.core.errors import DesignFileError
from softjax.io.toml import Key, check_keys, check_schema, check_type, read_toml
from softjax.materials import get_material

SCHEMAS = ("softjax.glove/1",)
"""The glove-file schema versions this loader reads."""
LMAX = defaults.MAX_LENGTH_MM
TOP = {"schema": Key("str"), "name": Key("str", True), "description": Key("str"),
       "provenance": Key("str"), "definition": Key("str"), "requirements": Key("table", True),
       "textiles": Key("table"), "thumb": Key("table"), "fingers": Key("table", True),
       "requirement_sets": Key("table")}
REQUIREMENTS = {"pressure_limit_kpa": Key("num", True, 0.0, 1e4, "kPa", lo_inc=False),
                "width_range_mm": Key("pair", True, 0.0, 100.0, "mm", lo_inc=False),
                "max_bending_length_mm": Key("num", False, 0.0, LMAX, "mm", lo_inc=False),
                "min_straight_length_mm": Key("num", True, 0.0, LMAX, "mm"),
                "balloon_margin": Key("num", False, 0.0, 1.0, lo_inc=False),
                "shared_width": Key("bool"),
                "bending_length_rule": Key("str"),
                "bend_per_length_deg_per_mm": Key("num", False, 0.0, 100.0, "deg/mm", lo_inc=False),
                "width_samples": Key("int", False, 3, 2001)}
# a requirement set: any requirements key (none required), and where its numbers come from
REQUIREMENT_SET = {**{k: Key(*v)._replace(required=False) for k, v in REQUIREMENTS.items()},
                   "provenance": Key("str"), "description": Key("str")}
RULES = ("fixed", "source")
TEXTILES = {"top": Key("str"), "bottom": Key("str"),
            "thickness_mm": Key("num", False, 0.0, 10.0, "mm", lo_inc=False),
            "length_mm": Key("num", False, 0.0, LMAX, "mm", lo_inc=False)}
THUMB = {"bending_length_mm": Key("num", False, 0.0, LMAX, "mm", lo_inc=False),
         "targets": Key("str"), "target_set": Key("str"),
         "link_lengths_mm": Key("list", False, 0.0, LMAX, "mm", lo_inc=False),
         "bend_angles_deg": Key("list", False, 0.0, 180.0, "deg", lo_inc=False, hi_inc=False),
         "twist_angles_deg": Key("list", False, -360.0, 360.0, "deg"),
         "joint_names": Key("strlist"),
         "wale_angle_range_deg": Key("pair", False, -60.0, 60.0, "deg"),
         "bending_length_range_mm": Key("pair", False, 0.0, LMAX, "mm", lo_inc=False),
         "link_weight_per_mm": Key("num", False, 0.0, 1e6, "1/mm"),
         "bend_weight_per_deg": Key("num", False, 0.0, 1e6, "1/deg"),
         "twist_weight_per_deg": Key("num", False, 0.0, 1e6, "1/deg")}
# the [targets] / [target_sets.NAME] matrices of a design file (softjax.actuator/1) read for the thumb
TARGET_MATRICES = {"link_lengths_mm": Key("matrix", True, 0.0, LMAX, "mm", lo_inc=False),
                   "bend_angles_deg": Key("matrix", True, 0.0, 180.0, "deg", lo_inc=False, hi_inc=False),
                   "twist_angles_deg": Key("matrix", True, -360.0, 360.0, "deg")}
FINGER = {"joint_angles_deg": Key("list", True, 0.0, 180.0, "deg", lo_inc=False, hi_inc=False),
          "link_lengths_mm": Key("list", True, 0.0, LMAX, "mm", lo_inc=False),
          "joint_names": Key("strlist"),
          "max_bending_length_mm": Key("num", False, 0.0, LMAX, "mm", lo_inc=False),
          "max_bending_lengths_mm": Key("list", False, 0.0, LMAX, "mm", lo_inc=False)}
JOINTS = ("MCP", "PIP", "DIP")


@dataclass(frozen=True)
class FingerSpec:
    """One finger: name; joint_angles_deg (n,) at the grasp; link_lengths_mm (n + 1,); joint_names (n,);
    max_bending_lengths_mm (n,): the largest bending segment that fits over each of its joints (mm; ()
    when the file gives none, rule "source")."""

    name: str
    joint_angles_deg: tuple
    link_lengths_mm: tuple
    joint_names: tuple
    max_bending_lengths_mm: tuple

    @property
    def max_bending_length_mm(self):
        """The largest of :attr:`max_bending_lengths_mm` (mm), None when there are none."""
        return max(self.max_bending_lengths_mm) if self.max_bending_lengths_mm else None


@dataclass(frozen=True)
class ThumbTargets:
    """The twisting thumb's targets, one configuration (the closed one: the last of a target file), user
    units: links_mm (n or n + 1: from the first joint, or from the base), bends_deg (n,), twists_deg (n,)
    (the twist accumulated before each joint, docs/physics.md section 5.2), joint_names (n,), source (where
    they come from), wale_range_deg and length_range_mm (the design variables' bounds), weights (per mm,
    per deg, per deg: link, bend, twist)."""

    links_mm: tuple
    bends_deg: tuple
    twists_deg: tuple
    joint_names: tuple
    source: str
    wale_range_deg: tuple = (-30.0, 30.0)
    length_range_mm: tuple = (10.0, 30.0)
    weights: tuple = (1.0, 1.0, 1.0)

    @property
    def first_link(self):
        """"first_joint" (n links) or "base" (n + 1 links)."""
        return "first_joint" if len(self.links_mm) == len(self.bends_deg) else "base"


@dataclass(frozen=True)
class GloveSpec:
    """A parsed, validated glove design file (user units: mm, kPa, degrees)."""

    path: str
    name: str
    description: str
    definition: str
    pressure_limit_kpa: float
    width_range_mm: tuple
    max_bending_length_mm: float | None
    min_straight_length_mm: float
    balloon_margin: float
    shared_width: bool
    fingers: tuple
    thumb_length_mm: float | None
    top: str = "top"
    bottom: str = "bottom"
    thickness_mm: float = defaults.TEXTILE_THICKNESS_MM
    length_mm: float = 30.0
    raw: dict = field(default_factory=dict, repr=False)
    bending_length_rule: str = "fixed"
    bend_per_length_deg_per_mm: float | None = None
    width_samples: int = 41
    requirement_set: str = "default"
    requirement_provenance: str = ""
    thumb_targets: ThumbTargets | None = None


def _err(path, key, msg):
    return DesignFileError(f"{path}: key '{key}' {msg}")


def _finger(path, name, t, default_lmax) -> FingerSpec:
    key = f"fingers.{name}"
    check_keys(path, key, t, FINGER)
    ang, links = [float(x) for x in t["joint_angles_deg"]], [float(x) for x in t["link_lengths_mm"]]
    if not ang:
        raise _err(path, f"{key}.joint_angles_deg", "must name at least one joint, got []")
    if len(links) != len(ang) + 1:
        raise _err(path, f"{key}.link_lengths_mm",
                   f"has {len(links)} links; {len(ang)} joints need {len(ang) + 1}")
    names = t.get("joint_names")
    if names is None:
        if len(ang) > len(JOINTS):
            raise _err(path, f"{key}.joint_names", f"is required for more than {len(JOINTS)} joints")
        names = JOINTS[:len(ang)]
    elif not (len(names) == len(ang) and len(set(names)) == len(names)):
        raise _err(path, f"{key}.joint_names", f"must be {len(ang)} distinct strings, got {names!r}")
    if "max_bending_length_mm" in t and "max_bending_lengths_mm" in t:
        raise _err(path, f"{key}.max_bending_lengths_mm", "and max_bending_length_mm both given; give one "
                   "(one length per joint, or one for every joint)")
    if "max_bending_lengths_mm" in t:
        lmax = tuple(float(x) for x in t["max_bending_lengths_mm"])
        if len(lmax) != len(ang):
            raise _err(path, f"{key}.max_bending_lengths_mm",
                       f"has {len(lmax)} lengths; {len(ang)} joints need {len(ang)}")
    elif "max_bending_length_mm" in t or default_lmax is not None:
        lmax = (float(t.get("max_bending_length_mm", default_lmax)),) * len(ang)
    else:
        lmax = ()
    return FingerSpec(name, tuple(ang), tuple(links), tuple(names), lmax)


def _requirements(path, d, name):
    """The [requirements] table with requirement set ``name`` applied: (table, where, provenance), where(key)
    naming the table a key came from (the set's, for a key missing from both)."""
    check_keys(path, "requirements", d["requirements"], REQUIREMENTS)
    sets = d.get("requirement_sets", {})
    for n, t in sets.items():
        check_keys(path, f"requirement_sets.{n}", t, REQUIREMENT_SET)
    r = dict(d["requirements"])
    if name in (None, "default"):
        return r, (lambda k: f"requirements.{k}"), ""
    if name not in sets:
        avail = ", ".join(["default", *sets]) if sets else "default (the file has no [requirement_sets])"
        raise _err(path, "requirement_sets", f"has no set {name!r}; available: {avail}")
    s = sets[name]
    r.update({k: v for k, v in s.items() if k in REQUIREMENTS})
    # a key from the set, or missing from both tables: the set's key; else the [requirements] one
    base = d["requirements"]
    where = lambda k: f"requirements.{k}" if k in base and k not in s else f"requirement_sets.{name}.{k}"  # noqa: E731
    return r, where, s.get("provenance", "")


def load(path, requirements: str = "default") -> GloveSpec:
    """Parse and validate a glove design file.

    Parameters
    ----------
    path : str or os.PathLike
        The glove file (TOML, schema ``"softjax.glove/1"``; keys and ranges in the module docstring).
    requirements : str
        ``"default"`` (the [requirements] table) or the name of a ``[requirement_sets.NAME]`` table,
        whose keys replace those of [requirements].

    Returns
    -------
    GloveSpec
        User units (mm, kPa, deg).

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    DesignFileError
        Anything wrong in the file: the message names the file, the key and the value.
    """
    d = read_toml(path, "glove file")
    path = str(path)
    check_keys(path, "", d, TOP)
    check_schema(path, d, SCHEMAS)
    definition = d.get("definition", "hoop")
    if definition not in ("hoop", "energy"):
        raise _err(path, "definition", f"= {definition!r}; allowed: hoop, energy")
    r, where, set_provenance = _requirements(path, d, requirements)
    rule = r.get("bending_length_rule", "fixed")
    if rule not in RULES:
        raise _err(path, where("bending_length_rule"), f"= {rule!r}; allowed: {', '.join(RULES)}")
    omega = r.get("bend_per_length_deg_per_mm")
    if rule == "source" and omega is None:
        raise _err(path, where("bend_per_length_deg_per_mm"), "is missing: bending_length_rule = 'source' "
                   "takes the bend per unit length at the pressure limit as the requirement")
    if rule == "fixed" and omega is not None:
        raise _err(path, where("bend_per_length_deg_per_mm"), f"= {omega!r} is only used with "
                   "bending_length_rule = 'source' (rule 'fixed' derives it from the maximum bending "
                   "lengths)")
    lo, hi = (float(x) for x in r["width_range_mm"])
    margin = float(r.get("balloon_margin", 0.95))
    tex = d.get("textiles", {})
    check_keys(path, "textiles", tex, TEXTILES)
    for k in ("top", "bottom"):
        if k in tex:
            try:
                get_material(tex[k], law="hgo")
            except ValueError as exc:
                raise _err(path, f"textiles.{k}", f": {exc}") from exc
    # the inflated chamber's radius W/pi must exceed the composite's own thickness: a narrower chamber
    # is thinner than its wall, outside the thin-walled torus model (and almost always a unit mistake)
    t_mm = float(tex.get("thickness_mm", defaults.TEXTILE_THICKNESS_MM))
    if lo < math.pi * t_mm:
        raise _err(path, where("width_range_mm"), f"= [{lo:g}, {hi:g}] mm starts below pi x the textile "
                   f"thickness {t_mm:g} mm = {math.pi * t_mm:.3g} mm: a chamber that narrow is thinner "
                   f"than its own wall; allowed widths [{math.pi * t_mm:.3g}, 100] mm")
    thumb, thumb_targets = None, None
    if "thumb" in d:
        check_keys(path, "thumb", d["thumb"], THUMB)
        thumb_targets = _thumb_targets(path, d["thumb"])
        if "bending_length_mm" in d["thumb"]:
            thumb = float(d["thumb"]["bending_length_mm"])
        elif thumb_targets is None:
            raise _err(path, "thumb.bending_length_mm", "is missing: a [thumb] needs a bending length (the "
                       "plain bending thumb) or twist targets (targets = FILE, or link_lengths_mm, "
                       "bend_angles_deg and twist_angles_deg)")
    fingers_t = d["fingers"]
    if not fingers_t:
        raise _err(path, "fingers", "must hold at least one finger table ([fingers.index])")
    lmax = float(r["max_bending_length_mm"]) if "max_bending_length_mm" in r else None
    fingers = tuple(_finger(path, n, t, lmax) for n, t in fingers_t.items())
    if rule == "fixed":
        lacking = [f.name for f in fingers if not f.max_bending_lengths_mm]
        if lacking:
            raise _err(path, where("max_bending_length_mm"), "is missing: bending_length_rule = 'fixed' "
                       f"needs the largest bending segment over the joints (fingers without their own: "
                       f"{', '.join(lacking)})")
    return GloveSpec(path, d["name"], d.get("description", ""), definition, float(r["pressure_limit_kpa"]),
                     (lo, hi), lmax, float(r["min_straight_length_mm"]), margin,
                     bool(r.get("shared_width", True)), fingers, thumb, tex.get("top", "top"),
                     tex.get("bottom", "bottom"),
                     float(tex.get("thickness_mm", defaults.TEXTILE_THICKNESS_MM)),
                     float(tex.get("length_mm", 30.0)), d, rule,
                     None if omega is None else float(omega), int(r.get("width_samples", 41)),
                     requirements or "default", set_provenance, thumb_targets)


_INLINE = ("link_lengths_mm", "bend_angles_deg", "twist_angles_deg")


def _thumb_targets(path, t) -> ThumbTargets | None:
    """The twisting thumb's targets of a validated [thumb] table (None: no twist targets, the plain thumb).

    ``targets = FILE`` (a design file, softjax.actuator/1, path relative to the glove file): its [targets]
    table, or [target_sets.NAME] with ``target_set = NAME``; the LAST configuration (the closed thumb) is
    matched. Or inline: ``link_lengths_mm``, ``bend_angles_deg``, ``twist_angles_deg`` (one configuration).
    """
    inline = [k for k in _INLINE if k in t]
    if "targets" in t and inline:
        raise _err(path, f"thumb.{inline[0]}", "and thumb.targets both given; give the targets one way "
                   "(a target file, or the three inline lists)")
    if "target_set" in t and "targets" not in t:
        raise _err(path, "thumb.target_set", f"= {t['target_set']!r} needs thumb.targets (the target file)")
    if "targets" in t:
        links, bends, twists, names, source = _target_file(path, t)
    elif inline:
        missing = [k for k in _INLINE if k not in t]
        if missing:
            raise _err(path, f"thumb.{missing[0]}", "is missing: inline thumb targets need "
                       + ", ".join(_INLINE))
        links, bends, twists = (tuple(float(x) for x in t[k]) for k in _INLINE)
        names, source = None, f"{path} [thumb]"
    else:
        for k in ("joint_names", "wale_angle_range_deg", "bending_length_range_mm", "link_weight_per_mm",
                  "bend_weight_per_deg", "twist_weight_per_deg"):
            if k in t:
                raise _err(path, f"thumb.{k}", "is only used with twist targets (thumb.targets or the "
                           "inline link_lengths_mm, bend_angles_deg, twist_angles_deg)")
        return None
    n = len(bends)
    where = "thumb.targets" if "targets" in t else "thumb"
    if n == 0:
        raise _err(path, f"{where}.bend_angles_deg", "must name at least one joint, got []")
    if len(twists) != n:
        raise _err(path, f"{where}.twist_angles_deg", f"has {len(twists)} twists; {n} joints need {n}")
    if len(links) not in (n, n + 1):
        raise _err(path, f"{where}.link_lengths_mm", f"has {len(links)} links; {n} joints need {n} (from "
                   f"the first joint) or {n + 1} (from the base)")
    if "joint_names" in t:
        names = tuple(t["joint_names"])
    if names is None:
        names = tuple(f"j{i + 1}" for i in range(n))
    if not (len(names) == n and len(set(names)) == n):
        raise _err(path, "thumb.joint_names", f"must be {n} distinct strings, got {list(names)!r}")
    wr = tuple(float(x) for x in t.get("wale_angle_range_deg", (-30.0, 30.0)))
    lr = tuple(float(x) for x in t.get("bending_length_range_mm", (10.0, 30.0)))
    w = tuple(float(t.get(k, 1.0)) for k in ("link_weight_per_mm", "bend_weight_per_deg",
                                               "twist_weight_per_deg"))
    if not any(w):
        raise _err(path, "thumb.link_weight_per_mm", "bend_weight_per_deg and twist_weight_per_deg are all "
                   "0; "
                   "at least one weight must be > 0")
    return ThumbTargets(links, bends, twists, names, source, wr, lr, w)


def _target_file(path, t):
    """(links, bends, twists, joint names or None, source) of the last configuration of a target file."""

    tp = Path(t["targets"])
    if not tp.is_absolute():
        tp = Path(path).parent / tp
    try:
        d = read_toml(tp, "thumb target file")
    except FileNotFoundError as exc:
        raise _err(path, "thumb.targets", f"= {t['targets']!r}: no such file ({tp})") from exc
    tp = str(tp)
    name = t.get("target_set")
    if name is None:
        if "targets" not in d:
            raise _err(path, "thumb.targets", f"= {t['targets']!r} has no [targets] table")
        table, key = d["targets"], "targets"
    else:
        sets = d.get("target_sets", {})
        if name not in sets:
            avail = ", ".join(sets) if sets else "none (the file has no [target_sets])"
            raise _err(path, "thumb.target_set",
                       f"= {name!r} is not a target set of {tp}; available: {avail}")
        table, key = sets[name], f"target_sets.{name}"
    if not isinstance(table, dict):
        raise DesignFileError(f"{tp}: '{key}' must be a table")

    for k, spec in TARGET_MATRICES.items():
        if k not in table:
            raise DesignFileError(f"{tp}: missing key '{key}.{k}' (the twisting thumb of {path} needs it)")
        check_type(tp, f"{key}.{k}", table[k], spec)
    links, bends, twists = (tuple(float(x) for x in table[k][-1]) for k in TARGET_MATRICES)
    names = None
    segs = d.get("segments")
    if isinstance(segs, list):
        bn = [s.get("name") for s in segs if isinstance(s, dict) and s.get("type") == "bending"]
        if len(bn) == len(bends) and all(isinstance(x, str) for x in bn):
            names = tuple(bn)
    return links, bends, twists, names, f"{tp} [{key}], configuration {len(table['link_lengths_mm'])} (last)"
