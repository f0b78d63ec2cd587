"""recipe.json and the PNG plots of a finished design.

:func:`build` makes the recipe dictionary; write it with :func:`softjax.io.jsonio.write_json` (atomic,
standard JSON). :func:`figures` draws the configurations (the design's line,
:func:`softjax.design.chain.polyline`, on its target drawn the way the measures are defined,
:func:`softjax.design.chain.measured_line`) and the errors per named link and joint; :func:`plot` saves
them, each PNG atomically (complete or absent).

recipe.json (schema ``softjax.recipe/1``, user units mm, kPa, degrees; documented in docs/files.md):
``softjax_version``, ``design_file``, ``name``, ``target_set``, ``follow``, ``first_link``;
``segments``: per segment ``name``, ``type``, ``initial_length_mm``, ``fibre_angles_deg`` (one entry
per family: [a, -a], or [a] for twisting), ``material``, ``length_is_design_variable``, ``published``
({alpha_deg, length_mm} or null); ``configurations``: per configuration ``pressure_kpa``, ``feasible``,
``target`` / ``predicted`` / ``error`` ({link_lengths_mm, bend_angles_deg, twist_angles_deg}),
``chord_lengths_mm``, ``joint_positions_mm``; ``max_abs_error`` {link_mm, bend_deg, twist_deg};
``objective`` {kind, value, weights}; ``optimiser`` (the outcome of the best start: ``status`` one of
converged / iteration_limit / stalled / infeasible / nonfinite, ``criterion`` that decided it,
``iterations``, ``objective``, ``grad_norm``, ``relative_change`` (null if unknown), ``method``,
``message``; see :func:`optimiser_status`); ``solver`` {method, starts, best_start, values_per_start,
status_per_start, iterations, evaluations, grad_norm, converged, stopped_by (of the best start), wall_s,
total_s, history [[iteration, objective, grad norm]]}.

What to build (docs/physics.md sections 2.1, 3.1 and 5.1): ``geometry`` (inner radius, wall, fibre
layer, fibre, fibre density, continuous or whole fibre counts, neutral-axis angle); per segment its
``elastomer`` and model ``modulus_kpa``, ``fibres_per_family``, ``helix_pitch_mm``, where it starts and
ends on the mandrel (``start_mm``, ``end_mm``: the base allowance plus the initial lengths before it),
for a bending segment its ``strain_limiting_layer``, and ``rounded``: the same values rounded for
fabrication (:class:`Fabrication`: lengths to ``length_step_mm``, fibre angles to ``angle_step_deg``,
fibres to whole fibres ``round(fibre_density sin|alpha|)`` of the rounded angle; rounded positions are
the sums of the rounded lengths, so they add up); ``mandrel`` (allowances and total lengths);
``bounds`` (the bounds used, with the source's bending-length rule when chosen); ``rounded_recipe``:
the rounded design re-evaluated by the forward model at the same pressures with whole fibre counts
(:func:`rounded_block`): its errors next to the exact recipe's and whether every state is ``ok``;
``verdict`` (:func:`verdict_block`): whether every error is within the precision that matters
(``[objective] tolerance_link_mm`` / ``tolerance_bend_deg``, by default the fabrication rounding), the
answer ``softjax design`` gives in its ``RESULT:`` line and exit code (:mod:`softjax.design.verdict`).

With a tolerance analysis (``softjax design --tolerance`` / ``--robust``; docs/physics.md section 5.8):
``tolerance`` (:func:`softjax.design.tolerance.report`: the tolerances used, per configuration the 1
sigma of every link length, bend and twist angle, linearised and Monte Carlo, with percentiles, the
feasible fraction of the samples and the sensitivity table) and, with ``--robust``,
``robust_comparison`` (:func:`softjax.design.tolerance.compare`: nominal against robust design under the
same fresh samples).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from softjax.core import units
from softjax.design.chain import BASE_FRAME, measured_line, polyline
from softjax.design.segments import segment_elastomer, segment_modulus_kpa
from softjax.design.verdict import Verdict, verdict
from softjax.plots import style


@dataclass(frozen=True)
class Fabrication:
    """How a recipe is rounded and laid out on the mandrel (user units; the design file's
    ``[fabrication]`` table).

    Attributes
    ----------
    length_step_mm : float
        Segment lengths are rounded to multiples of this, mm (default 0.5).
    angle_step_deg : float
        Fibre angles are rounded to multiples of this, deg (default 1).
    base_allowance_mm : float
        Mandrel length before the first segment (base cap, inlet, clamping), mm (default 0).
    tip_allowance_mm : float
        Mandrel length after the last segment (tip cap), mm (default 0).
    """

    length_step_mm: float = 0.5
    angle_step_deg: float = 1.0
    base_allowance_mm: float = 0.0
    tip_allowance_mm: float = 0.0


def round_to(value, step: float):
    """``value`` rounded to the nearest multiple of ``step`` (half to even), same shape; within
    ``step / 2`` of ``value``."""
    return step * np.round(np.asarray(value, float) / step)


def fibres_per_family(density: float, alpha_deg, whole: bool):
    """Fibres per family ``density sin|alpha|`` (alpha in deg), or ``round(...)`` as ints when
    ``whole`` (docs/physics.md section 2.1)."""
    n = float(density) * np.abs(np.sin(np.radians(np.asarray(alpha_deg, float))))
    return np.round(n).astype(int) if whole else n


def helix_pitch_mm(radius_mm: float, alpha_deg):
    """Axial advance per turn of one fibre wound at ``alpha_deg`` from the hoop direction on a
    cylinder of radius ``radius_mm``: ``2 pi R tan|alpha|``, mm (inf for an axial fibre)."""
    a = np.radians(np.abs(np.asarray(alpha_deg, float)))
    t = np.tan(np.minimum(a, np.pi / 2 - 1e-15))
    return np.where(a < np.pi / 2, 2.0 * np.pi * radius_mm * t, np.inf)


def positions_mm(lengths_mm, base_allowance_mm: float = 0.0):
    """Start and end of every segment on the mandrel, mm: ``start_i = base + sum_{j<i} l_j``,
    ``end_i = start_i + l_i``. Returns (starts (n,), ends (n,))."""
    L = np.asarray(lengths_mm, float)
    ends = base_allowance_mm + np.cumsum(L)
    return ends - L, ends


def fabricated(problem, ev, fab: Fabrication | None = None) -> dict:
    """The exact and the fabrication-rounded values of a design (user units, NumPy).

    Parameters
    ----------
    problem : Problem
        The design problem (its actuator's materials: fibre density, whole fibres or not).
    ev : Evaluation
        The design (internal units; ``ev.l0`` every initial length).
    fab : Fabrication, optional
        Rounding steps and allowances (default :class:`Fabrication`).

    Returns
    -------
    dict
        ``alpha_deg`` / ``alpha_rounded_deg`` (n_seg,), ``length_mm`` / ``length_rounded_mm``,
        ``start_mm`` / ``end_mm`` and their rounded versions (from the rounded lengths),
        ``fibres`` (what the design's model used: continuous, or whole when ``whole_fibres``),
        ``fibres_continuous`` (``density sin|alpha|``), ``fibres_rounded`` (ints, of the rounded
        angle), ``total_mm`` / ``total_rounded_mm`` (allowances included).
    """
    fab = fab or Fabrication()
    m = problem.actuator.materials
    a = np.asarray(units.rad_to_deg(np.asarray(ev.alpha, float)))
    L = np.asarray(ev.l0, float)
    a_r, L_r = round_to(a, fab.angle_step_deg), round_to(L, fab.length_step_mm)
    s, e = positions_mm(L, fab.base_allowance_mm)
    s_r, e_r = positions_mm(L_r, fab.base_allowance_mm)
    return {
        "alpha_deg": a,
        "alpha_rounded_deg": a_r,
        "length_mm": L,
        "length_rounded_mm": L_r,
        "start_mm": s,
        "end_mm": e,
        "start_rounded_mm": s_r,
        "end_rounded_mm": e_r,
        "fibres": fibres_per_family(m.fibre_density, a, m.whole_fibres),
        "fibres_continuous": fibres_per_family(m.fibre_density, a, False),
        "fibres_rounded": fibres_per_family(m.fibre_density, a_r, True),
        "total_mm": float(e[-1] + fab.tip_allowance_mm),
        "total_rounded_mm": float(e_r[-1] + fab.tip_allowance_mm),
    }


def _errors(problem, sim, c):
    """predicted / error dicts of configuration c (mm, deg)."""
    t = problem.targets
    pred = {
        "link_lengths_mm": sim.links_mm[c].tolist(),
        "bend_angles_deg": sim.bends_deg[c].tolist(),
        "twist_angles_deg": sim.twists_deg[c].tolist(),
    }
    err = {
        "link_lengths_mm": (sim.links_mm[c] - np.asarray(t.links_mm[c])).tolist(),
        "bend_angles_deg": (sim.bends_deg[c] - np.asarray(t.bends_deg[c])).tolist(),
    }
    if t.twists_deg is not None:
        err["twist_angles_deg"] = (sim.twists_deg[c] - np.asarray(t.twists_deg[c])).tolist()
    return pred, err


def max_errors(problem, sim, configurations=None) -> dict:
    """Largest |achieved - target| over the given configurations (default all): ``link_mm``,
    ``bend_deg`` (and ``twist_deg`` when twists are targets); each None when no configuration is given."""
    t = problem.targets
    cs = list(range(t.n)) if configurations is None else list(configurations)
    twist = t.twists_deg is not None
    if not cs:
        return {"link_mm": None, "bend_deg": None, **({"twist_deg": None} if twist else {})}
    mx = {
        "link_mm": float(np.max(np.abs(sim.links_mm[cs] - np.asarray(t.links_mm)[cs]))),
        "bend_deg": float(np.max(np.abs(sim.bends_deg[cs] - np.asarray(t.bends_deg)[cs]))),
    }
    if twist:
        mx["twist_deg"] = float(np.max(np.abs(sim.twists_deg[cs] - np.asarray(t.twists_deg)[cs])))
    return mx


def rounded_block(problem, sim, rounded, fab: Fabrication | None = None) -> dict:
    """recipe.json's ``rounded_recipe``: the rounded design re-evaluated by the forward model.

    Parameters
    ----------
    problem : Problem
        The design problem.
    sim : Simulation
        The exact design's simulation (mm, deg, kPa).
    rounded : (Problem, Evaluation, Simulation) or None
        :func:`softjax.design.run.evaluate_rounded` of the design: the rounded lengths and angles with
        whole fibre counts at the same pressures. None: not evaluated (the block says so).
    fab : Fabrication, optional
        The rounding (default :class:`Fabrication`).

    Returns
    -------
    dict
        ``evaluated``, ``rounding`` (the steps), ``fibre_counts`` (``"whole"``), ``pressures_kpa``,
        ``all_states_ok``, ``not_ok`` ([{configuration, pressure_kpa, segments}]), ``max_abs_error``
        {exact, rounded, change (rounded - exact)} over the configurations where every state is
        ``ok`` in both, ``configurations`` [{pressure_kpa, feasible, predicted, error, reason}] with
        predicted / error null (and a reason) where a state is not ok.
    """
    fab = fab or Fabrication()
    rnd = {
        "length_step_mm": fab.length_step_mm,
        "angle_step_deg": fab.angle_step_deg,
        "fibre_count": "whole fibres: round(fibre_density sin|alpha|) of the rounded angle (half to even)",
        "positions": "start_mm = base_allowance_mm + the rounded lengths before the segment",
    }
    if rounded is None:
        return {"evaluated": False, "reason": "not evaluated (library call without the rounded design)",
                "rounding": rnd}
    pr, ev_r, sim_r = rounded
    names = [s.name for s in problem.actuator.segments]
    feas = np.asarray(sim_r.feasible, bool)
    cfgs, not_ok = [], []
    for c in range(problem.targets.n):
        ok = bool(np.all(feas[c]))
        p = float(sim_r.pressures_kpa[c])
        if ok:
            pred, err = _errors(problem, sim_r, c)
            cfgs.append({"pressure_kpa": p, "feasible": True, "predicted": pred, "error": err,
                         "reason": None})
        else:
            bad = [names[i] for i in np.flatnonzero(~feas[c])]
            not_ok.append({"configuration": c, "pressure_kpa": p, "segments": bad})
            cfgs.append({"pressure_kpa": p, "feasible": False, "predicted": None, "error": None,
                         "reason": "state not ok (no converged, stable, admissible equilibrium below the "
                                   f"limit pressure) in segment(s) {', '.join(bad)}"})
    both = [c for c in range(problem.targets.n)
            if np.all(feas[c]) and np.all(np.asarray(sim.feasible[c], bool))]
    ex, ro = max_errors(problem, sim, both), max_errors(problem, sim_r, both)
    change = {k: (None if ex[k] is None or ro[k] is None else ro[k] - ex[k]) for k in ex}
    return {
        "evaluated": True,
        "rounding": rnd,
        "fibre_counts": "whole",
        "pressures_kpa": [float(p) for p in sim_r.pressures_kpa],
        "all_states_ok": bool(np.all(feas)),
        "not_ok": not_ok,
        "max_abs_error": {"exact": ex, "rounded": ro, "change": change, "configurations": both},
        "configurations": cfgs,
    }


def _num(v) -> float | None:
    """A finite float, or None (JSON null) for NaN / inf."""
    v = float(v)
    return v if np.isfinite(v) else None


def optimiser_status(opt) -> dict:
    """The optimiser's outcome at its best start, as recipe.json's ``optimiser`` block.

    Parameters
    ----------
    opt : softjax.core.optim.OptResult
        The optimiser's result.

    Returns
    -------
    dict
        ``status`` (:data:`softjax.core.optim.STATUSES`; only ``"converged"`` is a success),
        ``criterion`` (what decided it: gradient, relative_change, step, objective_floor,
        projected_gradient; iteration_limit, patience, line_search, nonfinite), ``iterations`` (of the
        best start), ``objective`` (sum r^2), ``grad_norm`` (|grad| in the optimiser's coordinates),
        ``relative_change`` (last relative change of the objective, None if unknown), ``method``,
        ``message`` (one line with the numbers).
    """
    b = int(opt.best)
    its = opt.start_iterations[b] if opt.start_iterations is not None else opt.iterations
    return {
        "status": str(opt.status[b]),
        "criterion": str(opt.criterion[b]),
        "iterations": int(its),
        "objective": _num(opt.value[b]),
        "grad_norm": _num(opt.grad_norm[b]),
        "relative_change": _num(opt.relative_change[b]) if opt.relative_change is not None else None,
        "method": str(opt.method),
        "message": str(opt.message[b]),
    }


def geometry(materials) -> dict:
    """recipe.json's ``geometry`` block of the actuator's :class:`.segments.Materials` (mm, kPa, deg)."""
    from softjax.materials import get_material

    fib = get_material(materials.fibre, law="linear fibre").params
    return {
        "inner_radius_mm": float(materials.Ri_mm),
        "wall_mm": float(materials.wall_mm),
        "outer_radius_mm": float(materials.Ri_mm + materials.wall_mm),
        "fibre_layer_mm": float(materials.fibre_layer_mm),
        "fibre_layer_note": "effective (fitted) thickness of the fibre layer, not a physical one; the fibres "
                            "are wound on the elastomer's outer surface, radius outer_radius_mm",
        "elastomer": materials.elastomer,
        "fibre": materials.fibre,
        "fibre_radius_mm": float(fib.radius),
        "fibre_modulus_mpa": float(fib.E),
        "fibre_density": float(materials.fibre_density),
        "fibre_counts": "whole" if materials.whole_fibres else "continuous",
        "bending_mu_kpa": float(materials.bending_mu_kpa),
        "phi_bar_deg": float(materials.phi_bar_deg),
    }


def _bounds_block(problem) -> dict:
    b, rule = problem.bounds, problem.length_rule
    out = {
        "alpha_deg": list(b.alpha_deg),
        "bending_length_mm": list(b.bending_length_mm),
        "twisting_length_mm": list(b.twisting_length_mm),
        "pressure_kpa": list(b.pressure_kpa),
        "bending_length_rule": b.bending_length_rule,
        "source_rule": None,
    }
    if rule is not None:
        out["source_rule"] = {
            "largest_bend_deg": rule.largest_bend_deg,
            "pressure_kpa": rule.pressure_kpa,
            "segments": list(rule.segments),
            "alpha_deg": list(rule.alpha_deg),
            "bend_per_length_deg_per_mm": list(rule.bend_per_length_deg_per_mm),
            "max_length_mm": list(rule.max_length_mm),
        }
    return out


def _int_or_float(v, whole):
    return int(v) if whole else float(v)


def build(problem, design_file, ev, sim, opt, target_set: str, version: str, total_s: float,
          rounded=None, tolerance=None, robust_comparison=None) -> dict:
    """The recipe dictionary (the module docstring lists its fields).

    Parameters
    ----------
    problem : Problem
        The design problem.
    design_file : DesignFile
        The loaded file (name, path, ``fabrication``).
    ev : Evaluation
        Evaluation of the best design (internal units).
    sim : Simulation
        The best design at the optimised pressures (mm, deg, kPa).
    opt : OptResult
        The optimiser's result.
    target_set : str
        The target set's name.
    version : str
        softjax's version.
    total_s : float
        Wall time of the job so far, s.
    rounded : (Problem, Evaluation, Simulation), optional
        :func:`softjax.design.run.evaluate_rounded` of the design (``rounded_recipe``; None: the block
        says it was not evaluated).
    tolerance : dict, optional
        :func:`softjax.design.tolerance.report` of the design (``tolerance``: tolerances, 1 sigma of
        every measure per configuration, linearised and Monte Carlo, feasible fraction, sensitivity
        table); None: no ``tolerance`` key.
    robust_comparison : dict, optional
        :func:`softjax.design.tolerance.compare` of the nominal and this (robust) design
        (``robust_comparison``); None: no such key.

    Returns
    -------
    dict
        JSON-ready (finite numbers or null).
    """
    act, t = problem.actuator, problem.targets
    mats = act.materials
    fab = getattr(design_file, "fabrication", None) or Fabrication()
    fx = fabricated(problem, ev, fab)
    r_layer = float(mats.Ri_mm + mats.wall_mm)
    var_bounds = {v.segment: (v.lo, v.hi) for v in problem.variables if v.kind == "length"}
    segs = []
    for i, s in enumerate(act.segments):
        a = float(fx["alpha_deg"][i])
        a_r = float(fx["alpha_rounded_deg"][i])
        fam = [a] if s.kind == "twisting" else [a, -a]
        fam_r = [a_r] if s.kind == "twisting" else [a_r, -a_r]
        el = segment_elastomer(mats, s)
        mod = segment_modulus_kpa(mats, s)
        mat = (
            f"bending model, effective modulus {mod:g} kPa ({el}); {mats.fibre}"
            if s.kind == "bending"
            else f"{el}; {mats.fibre}"
        )
        pub = (
            None
            if s.published_alpha_deg is None
            else {"alpha_deg": s.published_alpha_deg, "length_mm": s.published_length_mm}
        )
        seg = {
            "name": s.name,
            "type": s.kind,
            "initial_length_mm": float(ev.l0[i]),
            "fibre_angles_deg": fam,
            "material": mat,
            "elastomer": el,
            "modulus_kpa": mod,
            "modulus_rule": (
                "elastomer shear modulus (materials library)" if s.kind != "bending"
                else "own bending_mu_kpa" if s.bending_mu_kpa is not None
                else "materials.bending_mu_kpa x mu(elastomer) / mu(materials.elastomer)"
            ),
            "fibre_families": s.families,
            "fibres_per_family": _int_or_float(fx["fibres"][i], mats.whole_fibres),
            "fibres_per_family_continuous": float(fx["fibres_continuous"][i]),
            "helix_pitch_mm": _num(helix_pitch_mm(r_layer, a)),
            "start_mm": float(fx["start_mm"][i]),
            "end_mm": float(fx["end_mm"][i]),
            "length_is_design_variable": bool(problem.free_length(i)),
            "length_bounds_mm": list(var_bounds[i]) if i in var_bounds else None,
            "strain_limiting_layer": None,
            "rounded": {
                "initial_length_mm": float(fx["length_rounded_mm"][i]),
                "fibre_angles_deg": fam_r,
                "fibres_per_family": int(fx["fibres_rounded"][i]),
                "helix_pitch_mm": _num(helix_pitch_mm(r_layer, a_r)),
                "start_mm": float(fx["start_rounded_mm"][i]),
                "end_mm": float(fx["end_rounded_mm"][i]),
            },
            "published": pub,
        }
        if s.kind == "bending":
            phib = float(mats.phi_bar_deg)
            seg["strain_limiting_layer"] = {
                "side": "bottom",
                "phi_range_deg": [-90.0, 90.0],
                "neutral_axis_angle_deg": phib,
                "neutral_axis_offset_mm": float(mats.Ri_mm * np.cos(np.radians(phib))),
                "elastomer": el,
                "modulus_kpa": mod,
                "note": "the strain-limited half of the wall (|phi| < 90 deg, phi = 0 at the bottom line, "
                        "towards which the segment bends); the bending model gives both halves the one "
                        "effective modulus modulus_kpa, so it does not size a separate layer",
            }
        segs.append(seg)
    cfgs = []
    tw_t = np.asarray(t.twists_deg) if t.twists_deg is not None else None
    for c in range(t.n):
        tgt = {
            "link_lengths_mm": list(map(float, t.links_mm[c])),
            "bend_angles_deg": list(map(float, t.bends_deg[c])),
        }
        pred, err = _errors(problem, sim, c)
        if tw_t is not None:
            tgt["twist_angles_deg"] = tw_t[c].tolist()
        cfgs.append(
            {
                "pressure_kpa": float(units.mpa_to_kpa(ev.pressures[c])),
                "feasible": bool(np.all(sim.feasible[c])),
                "target": tgt,
                "predicted": pred,
                "error": err,
                "chord_lengths_mm": sim.pose.chords[c].tolist(),
                "joint_positions_mm": sim.pose.joints[c].tolist(),
            }
        )
    mx = {
        "link_mm": float(np.max(np.abs(sim.links_mm - np.asarray(t.links_mm)))),
        "bend_deg": float(np.max(np.abs(sim.bends_deg - np.asarray(t.bends_deg)))),
    }
    if tw_t is not None:
        mx["twist_deg"] = float(np.max(np.abs(sim.twists_deg - tw_t)))
    w = problem.weights
    out = {
        "schema": "softjax.recipe/1",
        "softjax_version": version,
        "design_file": str(design_file.path),
        "name": design_file.name,
        "target_set": target_set,
        "target_provenance": t.provenance,
        "follow": act.follow,
        "first_link": act.first_link,
        "units": {"length": "mm", "angle": "deg", "pressure": "kPa", "modulus": "kPa"},
        "geometry": geometry(mats),
        "mandrel": {
            "base_allowance_mm": fab.base_allowance_mm,
            "tip_allowance_mm": fab.tip_allowance_mm,
            "length_mm": fx["total_mm"],
            "length_rounded_mm": fx["total_rounded_mm"],
        },
        "bounds": _bounds_block(problem),
        "segments": segs,
        "configurations": cfgs,
        "max_abs_error": mx,
        "objective": {
            "kind": problem.objective,
            "value": float(opt.value[opt.best]),
            "weights": {"link_per_mm": w.link_mm, "bend_per_deg": w.bend_deg, "twist_per_deg": w.twist_deg},
        },
        "optimiser": optimiser_status(opt),
        "solver": {
            "method": opt.method,
            "starts": int(len(opt.value)),
            "best_start": int(opt.best),
            "values_per_start": [float(v) for v in opt.value],
            "status_per_start": [str(v) for v in opt.status],
            "iterations": int(opt.iterations),
            "evaluations": int(opt.evaluations),
            "grad_norm": float(opt.grad_norm[opt.best]),
            "converged": bool(opt.converged[opt.best]),
            "stopped_by": str(opt.stopped_by[opt.best]),
            "wall_s": float(opt.wall_s),
            "total_s": float(total_s),
            "history": [[int(i), float(f), float(g)] for i, f, g in opt.history],
        },
    }
    out["rounded_recipe"] = rr = rounded_block(problem, sim, rounded, fab)
    out["verdict"] = verdict_block(design_verdict(design_file, mx, rr))
    if tolerance is not None:
        out["tolerance"] = tolerance
    if robust_comparison is not None:
        out["robust_comparison"] = robust_comparison
    return out


def design_verdict(design_file, max_abs_error: dict, rounded: dict) -> Verdict:
    """The design's :class:`~softjax.design.verdict.Verdict`: its largest errors against the design file's
    precision (``[objective] tolerance_link_mm`` / ``tolerance_bend_deg``, by default the fabrication
    rounding), with the rounded recipe's errors (``rounded_recipe`` block) beside."""
    fab = getattr(design_file, "fabrication", None) or Fabrication()
    tl = getattr(design_file, "tolerance_link_mm", None)
    ta = getattr(design_file, "tolerance_angle_deg", None)
    tl = fab.length_step_mm if tl is None else tl
    ta = fab.angle_step_deg if ta is None else ta
    ro = rounded["max_abs_error"]["rounded"] if rounded.get("evaluated") else None
    return verdict(max_abs_error, tl, ta, ro)


def verdict_block(v: Verdict) -> dict:
    """recipe.json's ``verdict``: ``targets_met`` (every error of the exact design within its precision),
    ``tolerance_link_mm``, ``tolerance_angle_deg``, ``max_abs_error`` (exact design),
    ``rounded_targets_met`` (null: the rounded recipe was not evaluated) and ``failing`` (one phrase per
    quantity outside its precision)."""
    return {"targets_met": bool(v.targets_met), "tolerance_link_mm": v.tolerance_link_mm,
            "tolerance_angle_deg": v.tolerance_angle_deg, "max_abs_error": v.max_abs_error,
            "rounded_targets_met": v.rounded_targets_met, "failing": list(v.failing)}


#: dots per inch of the saved PNGs
DPI = 110

#: legend labels of the elements of the configuration figures (each drawn line carries its label as ``gid``)
TARGET_LINE = "target (band): its link lengths along the line,\nbend and twist angles, drawn as arcs"
TARGET_REF_LINE = "target (band): the reference design's line\nat the target pressure"
DESIGN_LINE = "design (thin line): the model's followed line"
TARGET_JOINT = "target joint (open circle)"
DESIGN_JOINT = "design joint (dot): middle of a bending segment"
BASE = "base (actuator fixed here)"
TOLERANCE_BAND = "1σ band (ellipse) of joints and tip of the\nfabricated actuators (Monte Carlo)"
TOLERANCE_SAMPLES = "fabricated samples (faint lines)"


def joint_names(actuator) -> list[str]:
    """Names of the joints (the bending segments' names, upper case: MCP, PIP, DIP)."""
    return [actuator.segments[i].name.upper() for i in actuator.joints]


def link_names(actuator) -> list[str]:
    """Names of the links, from joint to joint: ``base–MCP``, ``MCP–PIP``, ..., ``DIP–tip``."""
    j = joint_names(actuator)
    ends = (["base"] if actuator.first_link == "base" else []) + j + ["tip"]
    return [f"{a}–{b}" for a, b in zip(ends[:-1], ends[1:])]


def is_planar(problem, sim, tol_deg: float = 1e-6) -> bool:
    """True when neither the targets nor the design twist (every twist below ``tol_deg``): the whole
    motion then lies in the x-z plane and one side view shows all of it."""
    t = problem.targets
    tw = [np.asarray(sim.twists_deg, float), np.asarray(sim.theta_deg, float)]
    if t.twists_deg is not None:
        tw.append(np.asarray(t.twists_deg, float))
    return all(float(np.max(np.abs(a))) < tol_deg if a.size else True for a in tw)


def configuration_lines(problem, sim, reference=None) -> list[dict]:
    """What the configuration figures draw, per configuration (mm).

    Parameters
    ----------
    problem : Problem
        The design problem (actuator, targets).
    sim : Simulation
        The design at its pressures (mm, degrees, kPa).
    reference : Simulation, optional
        A design that defines the target (e.g. the published design at the target pressures,
        :func:`softjax.design.targets.simulate`): the target is then its line and joints. Default: the
        target measures drawn as they are defined (:func:`softjax.design.chain.measured_line`, with the
        design's bending-segment line lengths as arc lengths), so a design with zero error coincides
        with its target.

    Returns
    -------
    list of dict
        ``pressure_kpa``, ``design_line`` (m, 3), ``design_joints`` (nj, 3), ``target_line``,
        ``target_joints``.
    """
    act, t = problem.actuator, problem.targets
    tw_t = np.asarray(t.twists_deg) if t.twists_deg is not None else None
    out = []
    for c in range(t.n):
        psi, theta = units.deg_to_rad(sim.psi_deg[c]), units.deg_to_rad(sim.theta_deg[c])
        d = {"pressure_kpa": sim_p(problem, sim, c),
             "design_line": polyline(act, sim.ell_mm[c], psi, theta),
             "design_joints": np.asarray(sim.pose.joints[c], float)}
        if reference is not None:
            rp, rt = units.deg_to_rad(reference.psi_deg[c]), units.deg_to_rad(reference.theta_deg[c])
            d["target_line"] = polyline(act, reference.ell_mm[c], rp, rt)
            d["target_joints"] = np.asarray(reference.pose.joints[c], float)
        else:
            d["target_line"], d["target_joints"] = measured_line(
                act, sim.ell_mm[c], t.links_mm[c], t.bends_deg[c], None if tw_t is None else tw_t[c])
        out.append(d)
    return out


def _max_error_lines(problem, sim, rounded=None) -> list[str]:
    """Caption lines: the largest errors of the exact design and (``rounded``, a Simulation) of the
    fabrication-rounded recipe, each named."""
    out = [f"largest |design − target| over {problem.targets.n} configurations:"]
    for label, s in (("exact design", sim), ("rounded recipe (as built)", rounded)):
        if s is None:
            continue
        mx = max_errors(problem, s)
        line = (f"{label}: link length {style.fmt(mx['link_mm'], 'mm', 2)}, "
                f"bend angle {style.fmt(mx['bend_deg'], 'deg', 2)}")
        if "twist_deg" in mx:
            line += f", twist angle {style.fmt(mx['twist_deg'], 'deg', 2)}"
        out.append(line)
    return out


def _ellipse(points, n: int = 48):
    """The 1-sigma ellipse (n + 1, 2) of 2-D sample points (s, 2): mean + chol(cov) (cos t, sin t)."""
    P = np.asarray(points, float)
    if P.shape[0] < 3:
        return None
    c = np.cov(P.T) + 1e-12 * np.eye(2)
    w, V = np.linalg.eigh(c)
    t = np.linspace(0.0, 2.0 * np.pi, n + 1)
    return P.mean(0) + (np.stack([np.cos(t), np.sin(t)], 1) * np.sqrt(np.maximum(w, 0.0))) @ V.T


def _draw_bands(ax, bands, colors, axes_ij):
    """Tolerance bands (see :func:`figures`) on ``ax``: faint sample lines and, in 2-D, the 1-sigma
    ellipse of every joint and the tip."""
    for c, b in enumerate(bands):
        col = colors[c]
        for ln in b["lines"]:
            ax.plot(*(ln[:, i] for i in axes_ij), color=col, lw=0.5, alpha=0.18, zorder=2,
                    gid=TOLERANCE_SAMPLES)
        if len(axes_ij) == 2:
            i, j = axes_ij
            for k in range(b["points"].shape[1] if b["points"].ndim == 3 else 0):
                e = _ellipse(b["points"][:, k][:, [i, j]])
                if e is not None:
                    ax.plot(e[:, 0], e[:, 1], color=col, lw=1.0, ls="--", zorder=4, gid=TOLERANCE_BAND)


def _merge_equal_joints(group, built, target):
    """One bar group for joints whose twists (target, design and rounded recipe) are all the same:
    with no twisting segment between them each carries the twist of the segments before it, and
    three identical groups would say nothing more. Returns the (possibly merged) group and built."""
    e, q, unit, labels, what_ = group
    cols = [e] + [target] + ([built] if built is not None else [])
    same = [j for j in range(e.shape[1])
            if all(np.allclose(c[:, j], c[:, 0], rtol=1e-12, atol=1e-12) for c in cols)]
    if e.shape[1] < 2 or len(same) != e.shape[1]:
        return group, built
    merged = (e[:, :1], q, unit, [" = ".join(labels) + "\n(one twist: no twisting segment between them)"],
              what_)
    return merged, None if built is None else built[:, :1]


def _legend_handles(colors, lines, reference, bands=None, ellipses=True):
    """Legend entries of the configuration figures; ``ellipses``: the view draws the 1-sigma ellipses
    of :func:`_draw_bands` (the 2-D views; the 3-D view draws only the sample lines)."""
    from matplotlib.lines import Line2D

    h = [Line2D([], [], color=colors[c], lw=2.2,
                label=f"configuration {c + 1}: P = {d['pressure_kpa']:.1f} kPa") for c, d in enumerate(lines)]
    h += [Line2D([], [], color="0.45", lw=7, alpha=0.3, solid_capstyle="round",
                 label=TARGET_REF_LINE if reference is not None else TARGET_LINE),
          Line2D([], [], color="0.2", lw=1.4, label=DESIGN_LINE),
          Line2D([], [], ls="none", marker="o", ms=9, mfc="none", mec="0.2", mew=1.3, label=TARGET_JOINT),
          Line2D([], [], ls="none", marker="o", ms=3.5, color="0.2", label=DESIGN_JOINT),
          Line2D([], [], ls="none", marker=">", ms=8, color="k", label=BASE)]
    if bands is not None:
        h += [Line2D([], [], color="0.2", lw=1.0, ls="--", label=TOLERANCE_BAND)] if ellipses else []
        h += [Line2D([], [], color="0.2", lw=0.5, alpha=0.4, label=TOLERANCE_SAMPLES)]
    return h


def _legend_column(fig, rect, handles, caption):
    """A column of ``fig`` (an axes without frame at ``rect``) holding the legend and the caption."""
    lax = fig.add_axes(rect)
    lax.axis("off")
    lax.legend(handles=handles, loc="upper left", borderaxespad=0.0)
    style.caption(lax, caption, loc="lower left")
    return lax


def _draw_configurations(ax, lines, colors, axes_ij, names):
    """Target bands, design lines and both sets of joints of every configuration on ``ax``; ``axes_ij``
    (i, j[, k]) the coordinates drawn (0 x, 1 y, 2 z)."""
    for c, d in enumerate(lines):
        col = colors[c]
        T, D = d["target_line"], d["design_line"]
        ax.plot(*(T[:, i] for i in axes_ij), color=col, lw=7, alpha=0.3, solid_capstyle="round", zorder=1,
                gid=TARGET_REF_LINE if d.get("reference") else TARGET_LINE)
        ax.plot(*(D[:, i] for i in axes_ij), color=col, lw=1.4, zorder=3, gid=DESIGN_LINE)
        ax.plot(*(d["target_joints"][:, i] for i in axes_ij), ls="none", marker="o", ms=9, mfc="none",
                mec=col, mew=1.3, zorder=4, gid=TARGET_JOINT)
        ax.plot(*(d["design_joints"][:, i] for i in axes_ij), ls="none", marker="o", ms=3.5, color=col,
                zorder=5, gid=DESIGN_JOINT)
    ax.plot(*([0.0] for _ in axes_ij), ls="none", marker=">", ms=8, color="k", zorder=6, gid=BASE)
    if names is not None and len(axes_ij) == 2:  # joint names at the first (least bent) configuration
        i, j = axes_ij
        for name, p in zip(names, lines[0]["target_joints"]):
            ax.annotate(name, (p[i], p[j]), xytext=(0, 9), textcoords="offset points", ha="center",
                        va="bottom", fontsize=8, fontweight="bold", color="0.15", zorder=7)


def figures(problem, sim, reference=None, title: str | None = None, bands=None, rounded=None) -> list:
    """The figures of a finished design, not saved.

    The target of every configuration is drawn as what it is (:func:`configuration_lines`): its link
    lengths measured along the followed line, its bend angles as arcs and its twists as turns of the
    bending plane (or, with ``reference``, that design's line), as a broad pale band; the design's line
    is a thin line of the same colour on top, so a design that meets its targets lies inside the band
    and one that misses leaves it. Target joints are open circles, the design's joints dots inside them.

    Parameters
    ----------
    problem : softjax.design.problem.Problem
        The design problem (actuator and targets).
    sim : softjax.design.targets.Simulation
        The simulation at the optimised pressures (mm, degrees).
    reference : Simulation, optional
        A design that defines the targets (see :func:`configuration_lines`).
    title : str, optional
        Name of the design, for the titles.
    bands : list of dict, optional
        Fabrication scatter per configuration (:func:`softjax.design.tolerance.sample_chains`:
        ``points`` (s, n_joints + 1, 3) joints and tip of feasible Monte Carlo samples, ``lines`` a few
        sample lines, mm): drawn as faint lines and, in the 2-D views, dashed 1-sigma ellipses.
    rounded : Simulation, optional
        The fabrication-rounded recipe at the same pressures (:func:`softjax.design.run.evaluate_rounded`):
        its errors are drawn in ``errors.png`` (black diamonds on the exact design's bars) and named
        in the captions next to the exact design's, since the rounded recipe is what gets built.

    Returns
    -------
    list of (str, matplotlib.figure.Figure)
        ``("configurations_3d.png", fig)`` (the followed line in 3-D, mm), ``("configurations_2d.png",
        fig)`` (a planar design: one side view x-z; a design that twists: side view x-z and top view x-y,
        mm) and ``("errors.png", fig)`` (design - target per link, mm, and per joint, degrees, by name).
        Each is laid out already (:func:`softjax.plots.style.tight_once`), so saving it draws it once.
        The caller saves and closes them (:func:`plot` does both).
    """
    import matplotlib.pyplot as plt  # the backend is the caller's (the CLI selects Agg)

    act, t = problem.actuator, problem.targets
    name = title or "design"
    lines = configuration_lines(problem, sim, reference)
    for d in lines:
        d["reference"] = reference is not None
    colors = [style.CYCLE[c % (len(style.CYCLE) - 1)] for c in range(t.n)]  # no yellow
    names = joint_names(act)
    planar = is_planar(problem, sim)
    handles = _legend_handles(colors, lines, reference, bands)
    caption = _max_error_lines(problem, sim, rounded)
    what = "a design that meets its targets lies inside the bands, its dots inside the circles"
    pts = np.vstack([d[k] for d in lines for k in ("target_line", "design_line")] + [np.zeros((1, 3))])
    figs = []
    with style.context():
        # --- 3-D
        fig = plt.figure(figsize=(10.5, 6.4))
        ax = fig.add_axes((0.0, 0.02, 0.62, 0.86), projection="3d")
        _draw_configurations(ax, lines, colors, (0, 1, 2), None)
        if bands is not None:
            _draw_bands(ax, bands, colors, (0, 1, 2))
        ax.set_xlabel(style.label("x", "mm"))
        ax.set_ylabel(style.label("y", "mm"))
        ax.set_zlabel(style.label("z", "mm"))
        _equal3d(ax, pts)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=18, azim=-62)
        fig.suptitle(f"{name}: {act.follow} line in 3-D at the {t.n} configuration pressures\n{what}")
        _legend_column(fig, (0.62, 0.06, 0.37, 0.82),
                       _legend_handles(colors, lines, reference, bands, ellipses=False), caption)
        figs.append(("configurations_3d.png", fig))
        # --- side view (planar) or side and top views (a design that twists)
        views = [((0, 2), "side view (x–z): the bending plane")]
        if not planar:
            views.append(((0, 1), "top view (x–y): the twist turns the bending plane out of x–z"))
        fig, axs = plt.subplots(1, len(views) + 1, figsize=(10.5 if planar else 15.0, 6.0), squeeze=False,
                                width_ratios=[1.0] * len(views) + [0.62 if planar else 0.5])
        for ax, ((i, j), vname) in zip(axs[0], views):
            _draw_configurations(ax, lines, colors, (i, j), names)
            if bands is not None:
                _draw_bands(ax, bands, colors, (i, j))
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel(style.label("x", "mm"))
            ax.set_ylabel(style.label("zy"[j == 1], "mm"))
            ax.set_title(vname)
        lax = axs[0][-1]
        lax.axis("off")
        lax.legend(handles=handles, loc="upper left", borderaxespad=0.0)
        style.caption(lax, caption, loc="lower left")
        fig.suptitle(f"{name}: {act.follow} line at the {t.n} configuration pressures\n{what}"
                     + ("\n(planar: no segment twists, so one side view shows the whole motion)"
                        if planar else ""))
        style.tight_once(fig)
        figs.append(("configurations_2d.png", fig))
        # --- errors per link and per joint, by name
        def errs(s):
            out = [s.links_mm - np.asarray(t.links_mm), s.bends_deg - np.asarray(t.bends_deg)]
            if t.twists_deg is not None:
                out.append(s.twists_deg - np.asarray(t.twists_deg))
            return out

        groups = [(e, q, unit, lab, w_) for e, (q, unit, lab, w_) in zip(errs(sim), [
            ("link length", "mm", link_names(act), "link"), ("bend angle", "°", names, "joint"),
            ("twist angle", "°", names, "joint")])]
        built = errs(rounded) if rounded is not None else [None] * len(groups)
        if t.twists_deg is not None:  # joints that share one twist (no twisting segment between them)
            groups[2], built[2] = _merge_equal_joints(groups[2], built[2], np.asarray(t.twists_deg))
        fig, axs = plt.subplots(1, len(groups), figsize=(4.6 * len(groups) + 1.6, 4.2), squeeze=False)
        axs = axs[0]
        for ax, (e, q, unit, labels, what_), eb in zip(axs, groups, built):
            n = e.shape[1]
            wdt = 0.8 / t.n
            for c in range(t.n):
                xs = np.arange(n) + (c - (t.n - 1) / 2) * wdt
                ax.bar(xs, e[c], wdt, color=colors[c], label=f"configuration {c + 1}: P = "
                       f"{lines[c]['pressure_kpa']:.1f} kPa (bar: exact design)")
                if eb is not None:
                    ax.plot(xs, eb[c], "D", color="k", ms=4,
                            label="rounded recipe, as built" if c == 0 else None)
            ax.axhline(0.0, color="k", lw=0.8)
            ax.set_xticks(np.arange(n), labels)
            ax.set_xlabel(what_)
            ax.set_ylabel(style.label(f"{q} error, design − target", "deg" if unit == "°" else unit))
            u_ = "deg" if unit == "°" else unit
            big = float(np.max(np.abs(e))) if e.size else 0.0
            title = f"{q}: largest |error| {style.fmt(big, u_, 2)} (exact)"
            if eb is not None:
                big_b = float(np.max(np.abs(eb))) if eb.size else 0.0
                title = (f"{q}: largest |error|\nexact {style.fmt(big, u_, 2)}, "
                         f"rounded recipe {style.fmt(big_b, u_, 2)}")
                big = max(big, big_b)
            ax.set_ylim(-1.25 * big - 1e-12, 1.25 * big + 1e-12)
            ax.set_title(title)
            ax.grid(axis="x", visible=False)
        fig.legend(*axs[0].get_legend_handles_labels(), loc="lower center",
                   ncol=min(t.n + (rounded is not None), 3))
        fig.suptitle(f"{name}: design − target per link and joint, at each configuration pressure")
        style.tight_once(fig, rect=(0.0, 0.1, 1.0, 1.0))
        figs.append(("errors.png", fig))
    return figs


def plot(problem, sim, out, reference=None, title: str | None = None, bands=None,
         rounded=None) -> list[Path]:
    """Save :func:`figures` into the folder ``out`` (each PNG atomically: complete or absent).

    Parameters
    ----------
    problem, sim, reference, title, bands, rounded
        As for :func:`figures`.
    out : str or Path
        Output folder (created if needed).

    Returns
    -------
    list of Path
        configurations_3d.png, configurations_2d.png and errors.png in ``out``.
    """
    import matplotlib.pyplot as plt

    from softjax.io.outputs import save_figure

    figs = figures(problem, sim, reference, title, bands, rounded)
    try:
        return [save_figure(fig, Path(out) / name, dpi=DPI) for name, fig in figs]
    finally:
        for _, fig in figs:
            plt.close(fig)


def sim_p(problem, sim, c):
    return float(sim.pressures_kpa[c]) if hasattr(sim, "pressures_kpa") else float("nan")


def _align(sk, j0, pose, c, act):
    """Place a first-joint skeleton at the achieved first joint, in the frame there (rotate the
    skeleton's base frame onto the achieved frame at the start of the first bending segment)."""
    i0 = act.joints[0]
    R = np.asarray(pose.frames[c][i0]) @ BASE_FRAME.T
    return j0 + (sk - sk[0]) @ R.T


def _equal3d(ax, pts):
    """Equal axis limits in 3-D: a cube around ``pts`` (n, 3), mm."""
    c = 0.5 * (pts.max(0) + pts.min(0))
    r = 0.5 * np.max(pts.max(0) - pts.min(0))
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
