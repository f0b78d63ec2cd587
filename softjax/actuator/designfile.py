"""Design files (TOML): parsing and validation.

Every error is a :class:`softjax.core.errors.DesignFileError` whose message names the file, the key
(``segments[2].alpha_deg``) and the value. Units are part of the key (``_mm``, ``_kpa``, ``_deg``): a
known key written with another unit (``length_cm``, ``pressure_bar``) is reported as a wrong unit. The
generic reading and checking (bytes, TOML syntax, unknown keys, types, shapes, finiteness, ranges) is
:mod:`softjax.io.toml`; this module adds the design file's keys, their physical ranges and the checks
between keys. The schema is documented in docs/files.md; designs/index_finger.toml is a complete example.

Allowed ranges (user units; the upper ends are far beyond any actuator these models describe, so a value
past them is almost always a unit mistake):

* ``schema``: ``"softjax.actuator/1"`` (optional);
* ``[materials]``: ``Ri_mm``, ``wall_mm`` in (0, 100] mm; ``fibre_layer_mm`` in (0, 10] mm;
  ``fibre_density`` in [0, 1000] fibres per family per sin|alpha|; ``bending_mu_kpa`` in (0, 1e5] kPa;
  ``phi_bar_deg`` in (0, 90) deg; ``whole_fibres`` true / false (design with whole fibre counts
  round(fibre_density sin|alpha|));
* ``[bounds]``: pairs lo < hi; ``alpha_deg`` within [0, 90] deg, ``pressure_kpa`` within [0, 1e4] kPa,
  the lengths within [1e-3, 1000] mm; ``bending_length_rule`` ``"bounds"`` (default) or ``"source"``
  (the upper bending length becomes the source's rule, docs/physics.md section 5.3);
* ``[[segments]]``: ``alpha_deg`` within its (or the actuator's) alpha bounds, a bending or twisting
  ``length_mm`` within its length bounds, any ``length_mm`` in (0, 1000] mm; ``published_alpha_deg`` in
  [-90, 90] deg, ``published_length_mm`` in (0, 1000] mm; ``elastomer`` a neo-Hookean library name
  (default: ``[materials] elastomer``); ``bending_mu_kpa`` (bending segments only) in (0, 1e5] kPa;
* ``[fabrication]`` (the recipe's rounding and mandrel, softjax.actuator.fabrication): ``length_step_mm`` in
  (0, 10] mm, ``angle_step_deg`` in (0, 10] deg, ``base_allowance_mm`` and ``tip_allowance_mm`` in
  [0, 1000] mm;
* ``[targets]`` and ``[target_sets.NAME]``: ``link_lengths_mm`` in (0, 1000] mm, ``bend_angles_deg`` and
  ``twist_angles_deg`` in [-360, 360] deg, one row per configuration, one column per link / joint;
  ``pressures_kpa`` in [0, 1e4] kPa, one per configuration;
* ``[objective]``: weights in [0, 1e6] per mm / per deg, not all zero; the precision that matters,
  ``tolerance_link_mm`` in (0, 100] mm and ``tolerance_bend_deg`` in (0, 90] deg (bends and twists;
  default: the ``[fabrication]`` rounding), below which a design's errors meet its targets
  (:mod:`softjax.actuator.verdict`);
* ``[optimiser]``: ``starts`` in [1, 1000], ``max_iter`` in [1, 1e6], ``seed`` in [0, 2**63);
* ``[tolerances]`` (softjax.actuator.tolerance, docs/physics.md section 5.8; every key optional, the
  defaults of :class:`softjax.actuator.tolerance.Tolerances`): per quantity either a standard deviation
  (``*_sd_*``, normal) or a half width (``*_bound_*``, uniform), not both: ``alpha_sd_deg`` /
  ``alpha_bound_deg`` in [0, 10] deg and ``length_sd_mm`` / ``length_bound_mm`` in [0, 20] mm, a number
  for every segment or a list of one per segment; ``winding_sd_mm`` / ``winding_bound_mm`` in [0, 20] mm,
  a number or one per boundary between consecutive segments; ``winding_mean_mm`` in [-20, 20] mm;
  ``elastomer_mu_sd_rel`` / ``elastomer_mu_bound_rel`` and ``bending_mu_sd_rel`` / ``bending_mu_bound_rel``
  in [0, 0.5] (fractions); ``samples`` in [10, 1e6], ``seed``; ``robust_mode`` ``"linearised"``,
  ``"samples"`` or ``"stochastic"``, ``robust_samples`` in [1, 1e4], ``robust_seed``; the
  ``"stochastic"`` mode's ``robust_batch`` in [1, 1e4] samples per step, ``robust_steps`` in [1, 1e5],
  ``robust_learning_rate`` in (0, 1] (unconstrained units) and ``robust_schedule`` ``"cosine"``,
  ``"exponential"`` or ``"constant"`` (softjax.actuator.tolerance.stochastic).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from softjax.actuator.fabrication import Fabrication
from softjax.actuator.optimise import METHODS
from softjax.actuator.problem import BENDING_LENGTH_RULES, Bounds, Problem, Targets, Weights, with_length_rule
from softjax.actuator.segments import FOLLOW, KINDS, Actuator, Materials, SegmentSpec
from softjax.actuator.tolerance import ROBUST_MODES, ROBUST_SCHEDULES, Tolerances
from softjax.core import defaults
from softjax.core.errors import DesignFileError
from softjax.io.toml import (  # noqa: F401  (re-exported: the CLI and older callers import them here)
    UNIT_TOKENS,
    Key,
    check_in_range,
    check_keys,
    check_schema,
    check_type,
    read_toml,
    tomllib,
)
from softjax.materials import LIBRARY, get_material

SCHEMAS = ("softjax.actuator/1",)
"""The design-file schema versions this loader reads."""
LMAX = defaults.MAX_LENGTH_MM
INF = math.inf

TOP = {
    "kind": Key("str"),  # "actuator" (default); pipe-crawler files: softjax.crawler.segments
    "schema": Key("str"),
    "name": Key("str", True),
    "description": Key("str"),
    "follow": Key("str", True),
    "first_link": Key("str"),
    "materials": Key("table"),
    "bounds": Key("table"),
    "segments": Key("array", True),
    "targets": Key("table", True),
    "target_sets": Key("table"),
    "objective": Key("table"),
    "optimiser": Key("table"),
    "fabrication": Key("table"),
    "tolerances": Key("table"),
}
MATERIALS = {
    "elastomer": Key("str"),
    "fibre": Key("str"),
    "Ri_mm": Key("num", False, 0.0, 100.0, "mm", lo_inc=False),
    "wall_mm": Key("num", False, 0.0, 100.0, "mm", lo_inc=False),
    "fibre_layer_mm": Key("num", False, 0.0, 10.0, "mm", lo_inc=False),
    "fibre_density": Key("num", False, 0.0, defaults.MAX_FIBRE_DENSITY, "fibres per family per sin|alpha|"),
    "bending_mu_kpa": Key("num", False, 0.0, 1e5, "kPa", lo_inc=False),
    "phi_bar_deg": Key("num", False, 0.0, 90.0, "deg", lo_inc=False, hi_inc=False),
    "whole_fibres": Key("bool"),
}
BOUNDS = {
    "alpha_deg": Key("pair", False, 0.0, 90.0, "deg"),
    "bending_length_mm": Key("pair", False, 1e-3, LMAX, "mm"),
    "twisting_length_mm": Key("pair", False, 1e-3, LMAX, "mm"),
    "pressure_kpa": Key("pair", False, 0.0, 1e4, "kPa"),
    "bending_length_rule": Key("str"),
}
SEGMENT = {
    "type": Key("str", True),
    "name": Key("str"),
    "alpha_deg": Key("num", False, -90.0, 90.0, "deg"),
    "length_mm": Key("num", False, 0.0, LMAX, "mm", lo_inc=False),
    "alpha_bounds_deg": Key("pair", False, 0.0, 90.0, "deg"),
    "length_bounds_mm": Key("pair", False, 1e-3, LMAX, "mm"),
    "published_alpha_deg": Key("num", False, -90.0, 90.0, "deg"),
    "published_length_mm": Key("num", False, 0.0, LMAX, "mm", lo_inc=False),
    "elastomer": Key("str"),
    "bending_mu_kpa": Key("num", False, 0.0, 1e5, "kPa", lo_inc=False),
}
FABRICATION = {
    "length_step_mm": Key("num", False, 0.0, 10.0, "mm", lo_inc=False),
    "angle_step_deg": Key("num", False, 0.0, 10.0, "deg", lo_inc=False),
    "base_allowance_mm": Key("num", False, 0.0, LMAX, "mm"),
    "tip_allowance_mm": Key("num", False, 0.0, LMAX, "mm"),
}
TOLERANCE_SPREADS = {  # quantity -> (sd key, bound key, unit, upper end, entries: "seg" / "boundary" / 1)
    "alpha": ("alpha_sd_deg", "alpha_bound_deg", "deg", 10.0, "seg"),
    "length": ("length_sd_mm", "length_bound_mm", "mm", 20.0, "seg"),
    "winding": ("winding_sd_mm", "winding_bound_mm", "mm", 20.0, "boundary"),
    "elastomer_mu": ("elastomer_mu_sd_rel", "elastomer_mu_bound_rel", "", 0.5, 1),
    "bending_mu": ("bending_mu_sd_rel", "bending_mu_bound_rel", "", 0.5, 1),
}
TOLERANCES = {
    **{k: Key("num", False, 0.0, hi, unit) for (sd, bd, unit, hi, _) in TOLERANCE_SPREADS.values()
       for k in (sd, bd)},
    "winding_mean_mm": Key("num", False, -20.0, 20.0, "mm"),
    "samples": Key("int", False, 10, 1_000_000),
    "seed": Key("int", False, 0, 2**63, hi_inc=False),
    "robust_mode": Key("str"),
    "robust_samples": Key("int", False, 1, 10_000),
    "robust_seed": Key("int", False, 0, 2**63, hi_inc=False),
    "robust_batch": Key("int", False, 1, 10_000),
    "robust_steps": Key("int", False, 1, 100_000),
    "robust_learning_rate": Key("num", False, 0.0, 1.0, lo_inc=False),
    "robust_schedule": Key("str"),
}
TARGETS = {
    "provenance": Key("str", True),
    "pressures_kpa": Key("list", False, 0.0, 1e4, "kPa"),
    "link_lengths_mm": Key("matrix", True, 0.0, LMAX, "mm", lo_inc=False),
    "bend_angles_deg": Key("matrix", True, -360.0, 360.0, "deg"),
    "twist_angles_deg": Key("matrix", False, -360.0, 360.0, "deg"),
}
OBJECTIVE = {
    "kind": Key("str"),
    "link_weight_per_mm": Key("num", False, 0.0, 1e6, "per mm"),
    "bend_weight_per_deg": Key("num", False, 0.0, 1e6, "per deg"),
    "twist_weight_per_deg": Key("num", False, 0.0, 1e6, "per deg"),
    # the precision that matters (softjax.actuator.verdict): default the [fabrication] rounding
    "tolerance_link_mm": Key("num", False, 0.0, 100.0, "mm", lo_inc=False),
    "tolerance_bend_deg": Key("num", False, 0.0, 90.0, "deg", lo_inc=False),
}
OPTIMISER = {
    "method": Key("str"),
    "starts": Key("int", False, 1, 1000),
    "max_iter": Key("int", False, 1, 1_000_000),
    "seed": Key("int", False, 0, 2**63, hi_inc=False),
}


@dataclass(frozen=True)
class DesignFile:
    """A parsed, validated design file (user units)."""

    path: str
    name: str
    description: str
    actuator: Actuator
    bounds: Bounds
    weights: Weights
    objective: str
    targets: dict
    method: str = "lm"
    starts: int = 6
    max_iter: int = 100
    seed: int = 0
    raw: dict = field(default_factory=dict, repr=False)
    fabrication: Fabrication = field(default_factory=Fabrication)
    tolerances: object = None
    robust_mode: str = "linearised"
    tolerance_link_mm: float | None = None
    tolerance_angle_deg: float | None = None

    def with_whole_fibres(self, whole: bool = True) -> DesignFile:
        """This file with ``[materials] whole_fibres = whole`` (design with whole fibre counts)."""

        mats = dataclasses.replace(self.actuator.materials, whole_fibres=bool(whole))
        return dataclasses.replace(self, actuator=dataclasses.replace(self.actuator, materials=mats))

    def problem(
        self, models, targets: str = "default", follow: str | None = None, objective: str | None = None
    ) -> Problem:
        """The :class:`Problem` for target set ``targets`` with ``models`` (see segments.py); with
        ``[bounds] bending_length_rule = "source"`` the source's bending-length rule applied
        (:func:`softjax.actuator.problem.with_length_rule`; its failure is a DesignFileError naming the
        key)."""
        if targets not in self.targets:
            raise DesignFileError(
                f"{self.path}: no target set {targets!r}; available: {', '.join(self.targets)}"
            )
        act = self.actuator if follow is None else self.actuator.with_follow(follow)
        obj = objective or self.objective
        pb = Problem(act, self.targets[targets], self.bounds, self.weights, obj, models)
        try:
            return with_length_rule(pb)
        except ValueError as exc:
            raise DesignFileError(f"{self.path}: key {exc}") from exc


def _targets(path, key, t, act: Actuator, twist_required: bool) -> Targets:
    check_keys(path, key, t, TARGETS)
    L, B = np.asarray(t["link_lengths_mm"], float), np.asarray(t["bend_angles_deg"], float)
    nl = len(act.joints) + (1 if act.first_link == "base" else 0)
    nj = len(act.joints)
    if L.shape[1] != nl:
        raise DesignFileError(
            f"{path}: key '{key}.link_lengths_mm' has {L.shape[1]} links per configuration, "
            f"the segment layout has {nl} (joints at {nj} bending segments, first_link = "
            f"'{act.first_link}')"
        )
    if B.shape != (L.shape[0], nj):
        raise DesignFileError(
            f"{path}: key '{key}.bend_angles_deg' must be {L.shape[0]} configurations x {nj} "
            f"joints, got {B.shape[0]} x {B.shape[1]}"
        )
    tw = None
    if "twist_angles_deg" in t:
        tw = np.asarray(t["twist_angles_deg"], float)
        if tw.shape != B.shape:
            raise DesignFileError(
                f"{path}: key '{key}.twist_angles_deg' must be {B.shape[0]} x {nj}, got "
                f"{tw.shape[0]} x {tw.shape[1]}"
            )
        tw = tuple(map(tuple, tw))
    elif twist_required:
        raise DesignFileError(
            f"{path}: missing key '{key}.twist_angles_deg' (the layout has a twisting segment)"
        )
    P = None
    if "pressures_kpa" in t:
        if len(t["pressures_kpa"]) != L.shape[0]:
            raise DesignFileError(
                f"{path}: key '{key}.pressures_kpa' has {len(t['pressures_kpa'])} entries for "
                f"{L.shape[0]} configurations"
            )
        P = tuple(float(p) for p in t["pressures_kpa"])
    return Targets(tuple(map(tuple, L)), tuple(map(tuple, B)), tw, P, key, t["provenance"])


def load(path) -> DesignFile:
    """Parse and validate a design file.

    Parameters
    ----------
    path : str or os.PathLike
        The design file (TOML, schema ``"softjax.actuator/1"``; ranges in the module docstring).

    Returns
    -------
    DesignFile
        User units (mm, kPa, deg).

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    DesignFileError
        Anything wrong in the file: the message names the file, the key and the value.
    """
    d = read_toml(path, "design file")
    path = str(path)
    kind = d.get("kind", "actuator")
    if kind != "actuator":
        raise DesignFileError(
            f"{path}: key 'kind' = {kind!r}; an actuator design file has kind = 'actuator' "
            "(pipe-crawler files: kind = 'pipe_crawler')"
        )
    check_keys(path, "", d, TOP)
    check_schema(path, d, SCHEMAS)
    if d["follow"] not in FOLLOW:
        raise DesignFileError(f"{path}: key 'follow' = {d['follow']!r}; allowed: {', '.join(FOLLOW)}")
    mat_t = d.get("materials", {})
    check_keys(path, "materials", mat_t, MATERIALS)
    mat_t = dict(mat_t)
    for k, law in (("elastomer", "neo-hookean"), ("fibre", "linear fibre")):
        if k in mat_t:
            mat_t[k] = _check_material(path, f"materials.{k}", mat_t[k], law)
    mats = Materials(**mat_t)
    b_t = d.get("bounds", {})
    check_keys(path, "bounds", b_t, BOUNDS)
    rule = b_t.get("bending_length_rule", "bounds")
    if rule not in BENDING_LENGTH_RULES:
        raise DesignFileError(
            f"{path}: key 'bounds.bending_length_rule' = {rule!r}; allowed: {', '.join(BENDING_LENGTH_RULES)}"
        )
    bounds = Bounds(
        **{k: tuple(float(x) for x in v) for k, v in b_t.items() if k != "bending_length_rule"},
        bending_length_rule=rule,
    )
    segs, names = [], set()
    for i, s in enumerate(d["segments"]):
        key = f"segments[{i}]"
        check_keys(path, key, s, SEGMENT)
        if s["type"] not in KINDS:
            raise DesignFileError(f"{path}: key '{key}.type' = {s['type']!r}; allowed: {', '.join(KINDS)}")
        name = s.get("name", f"{s['type'][:4]}{i + 1}")
        if name in names:
            raise DesignFileError(f"{path}: key '{key}.name' = {name!r} is used twice")
        names.add(name)
        kw = {k: (tuple(v) if isinstance(v, list) else v) for k, v in s.items() if k not in ("type", "name")}
        if "elastomer" in s:
            kw["elastomer"] = _check_material(path, f"{key}.elastomer", s["elastomer"], "neo-hookean")
        if "bending_mu_kpa" in s and s["type"] != "bending":
            raise DesignFileError(
                f"{path}: key '{key}.bending_mu_kpa' = {s['bending_mu_kpa']!r}: only a bending segment has "
                f"a bending model modulus (this segment is {s['type']}); a tube segment's wall modulus is "
                "its elastomer's (key 'elastomer')"
            )
        seg = SegmentSpec(s["type"], name, **kw)
        lo, hi = seg.alpha_bounds_deg or bounds.alpha_deg
        check_in_range(path, f"{key}.alpha_deg", seg.alpha_deg, lo, hi, "deg")
        if seg.kind in ("bending", "twisting"):
            lo, hi = seg.length_bounds_mm or (
                bounds.bending_length_mm if seg.kind == "bending" else bounds.twisting_length_mm
            )
            check_in_range(path, f"{key}.length_mm", seg.length_mm, lo, hi, "mm")
        segs.append(seg)
    first = d.get("first_link")
    if first is None:  # default (docs/physics.md section 5): after a leading twisting segment, joint 1
        k0 = [s.kind for s in segs]
        first = "first_joint" if k0[0] == "twisting" and "bending" in k0 else "base"
    if first not in ("base", "first_joint"):
        raise DesignFileError(f"{path}: key 'first_link' = {first!r}; allowed: base, first_joint")
    if not any(s.kind == "bending" for s in segs):
        raise DesignFileError(
            f"{path}: key 'segments': the layout needs at least one bending segment (a joint)"
        )
    act = Actuator(tuple(segs), mats, d["follow"], first)
    jn = act.joints
    for i, s in enumerate(segs):
        if s.kind in ("extending", "expanding") and (first == "first_joint" and i < jn[0]):
            raise DesignFileError(
                f"{path}: key 'segments[{i}]': a {s.kind} segment before the first joint lies "
                "in no link when first_link = 'first_joint'"
            )
    twist = any(s.kind == "twisting" for s in segs)
    targets = {"default": _targets(path, "targets", d["targets"], act, twist)}
    for name, t in d.get("target_sets", {}).items():
        targets[name] = _targets(path, f"target_sets.{name}", t, act, twist)
    o_t = d.get("objective", {})
    check_keys(path, "objective", o_t, OBJECTIVE)
    kind = o_t.get("kind", "links")
    if kind not in ("links", "source"):
        raise DesignFileError(f"{path}: key 'objective.kind' = {kind!r}; allowed: links, source")
    weights = Weights(
        o_t.get("link_weight_per_mm", 1.0),
        o_t.get("bend_weight_per_deg", 1.0),
        o_t.get("twist_weight_per_deg", 1.0),
    )
    used = {"link_weight_per_mm": weights.link_mm, "bend_weight_per_deg": weights.bend_deg}
    if twist:
        used["twist_weight_per_deg"] = weights.twist_deg
    if not any(w > 0 for w in used.values()):
        keys = ", ".join(f"key 'objective.{k}' = {w:g}" for k, w in used.items())
        raise DesignFileError(
            f"{path}: {keys}: the weights "
            "are all zero, so there is nothing to optimise; at least one must be > 0"
        )
    fab_t = d.get("fabrication", {})
    check_keys(path, "fabrication", fab_t, FABRICATION)
    fab = Fabrication(**{k: float(v) for k, v in fab_t.items()})
    op = d.get("optimiser", {})
    check_keys(path, "optimiser", op, OPTIMISER)
    method = op.get("method", "lm")
    if method not in METHODS:
        raise DesignFileError(
            f"{path}: key 'optimiser.method' = {method!r}; allowed: {', '.join(METHODS)}"
        )
    return DesignFile(
        path,
        d["name"],
        d.get("description", ""),
        act,
        bounds,
        weights,
        kind,
        targets,
        method,
        op.get("starts", 6),
        op.get("max_iter", 100),
        op.get("seed", 0),
        d,
        fab,
        *_tolerances(path, d.get("tolerances"), act),
        float(o_t.get("tolerance_link_mm", fab.length_step_mm)),
        float(o_t.get("tolerance_bend_deg", fab.angle_step_deg)),
    )


def _tolerances(path, t, act: Actuator):
    """(Tolerances or None, robust mode) of the ``[tolerances]`` table (None: no table)."""

    if t is None:
        return None, "linearised"
    if not isinstance(t, dict):
        raise DesignFileError(f"{path}: 'tolerances' must be a table, got {t!r}")
    n = len(act.segments)
    lists = {}
    for sd, bd, unit, hi, per in TOLERANCE_SPREADS.values():
        for k in (sd, bd):
            if isinstance(t.get(k), list):
                if per == 1:
                    raise DesignFileError(f"{path}: key 'tolerances.{k}' must be a number (one spread for "
                                          f"the actuator), got a list {t[k]!r}")
                want = n if per == "seg" else n - 1
                what = "segment" if per == "seg" else "winding between consecutive segments"
                check_type(path, f"tolerances.{k}", t[k], Key("list", False, 0.0, hi, unit))
                if len(t[k]) != want:
                    raise DesignFileError(f"{path}: key 'tolerances.{k}' has {len(t[k])} entries; the layout "
                                          f"needs one per {what} ({want}) or one number for all")
                lists[k] = tuple(float(x) for x in t[k])
    check_keys(path, "tolerances", {k: v for k, v in t.items() if k not in lists}, TOLERANCES)
    kw, dist = {}, []
    field_of = {"alpha": "alpha_deg", "length": "length_mm", "winding": "winding_mm",
                "elastomer_mu": "elastomer_mu_rel", "bending_mu": "bending_mu_rel"}
    for q, (sd, bd, _, _, _) in TOLERANCE_SPREADS.items():
        if sd in t and bd in t:
            raise DesignFileError(f"{path}: keys 'tolerances.{sd}' and 'tolerances.{bd}' both given: a "
                                  "quantity is either normal (standard deviation) or uniform (± bound)")
        k = bd if bd in t else sd
        dist.append((q, "uniform" if bd in t else "normal"))
        if k in t:
            kw[field_of[q]] = lists.get(k, float(t[k]) if not isinstance(t[k], list) else None)
    mode = t.get("robust_mode", "linearised")
    if mode not in ROBUST_MODES:
        raise DesignFileError(f"{path}: key 'tolerances.robust_mode' = {mode!r}; allowed: "
                              f"{', '.join(ROBUST_MODES)}")
    sched = t.get("robust_schedule", Tolerances.robust_schedule)
    if sched not in ROBUST_SCHEDULES:
        raise DesignFileError(f"{path}: key 'tolerances.robust_schedule' = {sched!r}; allowed: "
                              f"{', '.join(ROBUST_SCHEDULES)}")
    kw["robust_schedule"] = sched
    for k in ("samples", "seed", "robust_samples", "robust_seed", "robust_batch", "robust_steps"):
        if k in t:
            kw[k] = int(t[k])
    if "robust_learning_rate" in t:
        kw["robust_learning_rate"] = float(t["robust_learning_rate"])
    if "winding_mean_mm" in t:
        kw["winding_mean_mm"] = float(t["winding_mean_mm"])
    return Tolerances(distributions=tuple(dist), **kw), mode


def _check_material(path, key: str, name, law: str) -> str:
    """The library's spelling of material ``name``, or a DesignFileError naming file, key, value and
    the allowed names (materials of ``law``)."""

    allowed = ", ".join(m.name for m in LIBRARY.values() if m.law == law)
    try:
        return get_material(name, law=law).name
    except ValueError as exc:
        raise DesignFileError(f"{path}: key '{key}' = {name!r}: {exc}; allowed: {allowed}") from exc
