"""recipe.json of a finished design: the document built from the design's typed results.

:func:`build` makes the recipe dictionary from the design, its fabrication rounding
(:func:`softjax.actuator.fabrication.fabricated`) and the rounded recipe's check
(:func:`softjax.actuator.fabrication.rounded_check`); write it with :func:`softjax.io.jsonio.write_json`
(atomic, standard JSON). The prose the document carries (notes, rules, reasons) is this module's
constants. The figures are drawn by :mod:`softjax.plots.recipe`.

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
total_s (the seconds the caller measured, passed in), history [[iteration, objective, grad norm]]}.

What to build (docs/physics.md sections 2.1, 3.1 and 5.1): ``geometry`` (inner radius, wall, fibre
layer, fibre, fibre density, continuous or whole fibre counts, neutral-axis angle); per segment its
``elastomer`` and model ``modulus_kpa``, ``fibres_per_family``, ``helix_pitch_mm``, where it starts and
ends on the mandrel (``start_mm``, ``end_mm``: the base allowance plus the initial lengths before it),
for a bending segment its ``strain_limiting_layer``, and ``rounded``: the same values rounded for
fabrication (:class:`softjax.actuator.fabrication.Fabrication`: lengths to ``length_step_mm``, fibre
angles to ``angle_step_deg``, fibres to whole fibres ``round(fibre_density sin|alpha|)`` of the rounded
angle; rounded positions are the sums of the rounded lengths, so they add up); ``mandrel`` (allowances
and total lengths); ``bounds`` (the bounds used, with the source's bending-length rule when chosen);
``rounded_recipe``: the rounded design re-evaluated by the forward model at the same pressures with
whole fibre counts (:func:`rounded_block`): its errors next to the exact recipe's and whether every
state is ``ok``;
``verdict`` (:func:`verdict_block`): whether every error is within the precision that matters
(``[objective] tolerance_link_mm`` / ``tolerance_bend_deg``, by default the fabrication rounding), the
answer ``softjax design`` gives in its ``RESULT:`` line and exit code (:mod:`softjax.actuator.verdict`).

With a tolerance analysis (``softjax design --tolerance`` / ``--robust``; docs/physics.md section 5.8):
``tolerance`` (:func:`softjax.reports.tolerance.report`: the tolerances used, per configuration the 1
sigma of every link length, bend and twist angle, linearised and Monte Carlo, with percentiles, the
feasible fraction of the samples and the sensitivity table) and, with ``--robust``,
``robust_comparison`` (:func:`softjax.reports.tolerance.compare`: nominal against robust design under the
same fresh samples).
"""

from __future__ import annotations

import numpy as np

from softjax.actuator.fabrication import Fabrication, fabricated, helix_pitch_mm, rounded_check
from softjax.actuator.segments import segment_elastomer, segment_modulus_kpa
from softjax.actuator.targets import max_errors
from softjax.actuator.verdict import Verdict, design_verdict
from softjax.core import units
from softjax.materials import get_material

#: recipe.json's prose: the rules and notes the document states next to its numbers
FIBRE_COUNT_RULE = "whole fibres: round(fibre_density sin|alpha|) of the rounded angle (half to even)"
POSITIONS_RULE = "start_mm = base_allowance_mm + the rounded lengths before the segment"
NOT_EVALUATED = "not evaluated (library call without the rounded design)"
NOT_OK_REASON = ("state not ok (no converged, stable, admissible equilibrium below the "
                 "limit pressure) in segment(s) {segments}")
FIBRE_LAYER_NOTE = ("effective (fitted) thickness of the fibre layer, not a physical one; the fibres "
                    "are wound on the elastomer's outer surface, radius outer_radius_mm")
MODULUS_RULES = {
    "tube": "elastomer shear modulus (materials library)",
    "own": "own bending_mu_kpa",
    "scaled": "materials.bending_mu_kpa x mu(elastomer) / mu(materials.elastomer)",
}
STRAIN_LIMITING_NOTE = ("the strain-limited half of the wall (|phi| < 90 deg, phi = 0 at the bottom line, "
                        "towards which the segment bends); the bending model gives both halves the one "
                        "effective modulus modulus_kpa, so it does not size a separate layer")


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


def rounded_block(problem, sim, rounded, fab: Fabrication | None = None) -> dict:
    """recipe.json's ``rounded_recipe``: the rounded design re-evaluated by the forward model.

    Parameters
    ----------
    problem : Problem
        The design problem.
    sim : Simulation
        The exact design's simulation (mm, deg, kPa).
    rounded : (Problem, Evaluation, Simulation) or None
        :func:`softjax.actuator.run.evaluate_rounded` of the design: the rounded lengths and angles with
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
        "fibre_count": FIBRE_COUNT_RULE,
        "positions": POSITIONS_RULE,
    }
    if rounded is None:
        return {"evaluated": False, "reason": NOT_EVALUATED, "rounding": rnd}
    chk = rounded_check(problem, sim, rounded)
    sim_r = rounded[2]
    bad = {b.configuration: b for b in chk.not_ok}
    cfgs = []
    for c in range(problem.targets.n):
        p = chk.pressures_kpa[c]
        if chk.ok[c]:
            pred, err = _errors(problem, sim_r, c)
            cfgs.append({"pressure_kpa": p, "feasible": True, "predicted": pred, "error": err,
                         "reason": None})
        else:
            cfgs.append({"pressure_kpa": p, "feasible": False, "predicted": None, "error": None,
                         "reason": NOT_OK_REASON.format(segments=", ".join(bad[c].segments))})
    return {
        "evaluated": True,
        "rounding": rnd,
        "fibre_counts": "whole",
        "pressures_kpa": list(chk.pressures_kpa),
        "all_states_ok": chk.all_states_ok,
        "not_ok": [{"configuration": b.configuration, "pressure_kpa": b.pressure_kpa,
                    "segments": list(b.segments)} for b in chk.not_ok],
        "max_abs_error": {"exact": chk.exact.as_dict(), "rounded": chk.rounded.as_dict(),
                          "change": chk.change.as_dict(),
                          "configurations": list(chk.configurations)},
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
    fib = get_material(materials.fibre, law="linear fibre").params
    return {
        "inner_radius_mm": float(materials.Ri_mm),
        "wall_mm": float(materials.wall_mm),
        "outer_radius_mm": float(materials.Ri_mm + materials.wall_mm),
        "fibre_layer_mm": float(materials.fibre_layer_mm),
        "fibre_layer_note": FIBRE_LAYER_NOTE,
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
          wall_s: float = 0.0, rounded=None, tolerance=None, robust_comparison=None) -> dict:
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
        The optimiser's result (no timing).
    target_set : str
        The target set's name.
    version : str
        softjax's version.
    total_s : float
        Wall time of the job so far, s (``solver.total_s``), measured by the caller.
    wall_s : float
        Wall time of the optimisation, s (``solver.wall_s``), measured by the caller
        (:func:`softjax.actuator.run.design_timed`'s ``Timing.optimisation``); 0 when not timed.
    rounded : (Problem, Evaluation, Simulation), optional
        :func:`softjax.actuator.run.evaluate_rounded` of the design (``rounded_recipe``; None: the block
        says it was not evaluated).
    tolerance : dict, optional
        :func:`softjax.reports.tolerance.report` of the design (``tolerance``: tolerances, 1 sigma of
        every measure per configuration, linearised and Monte Carlo, feasible fraction, sensitivity
        table); None: no ``tolerance`` key.
    robust_comparison : dict, optional
        :func:`softjax.reports.tolerance.compare` of the nominal and this (robust) design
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
        a = float(fx.alpha_deg[i])
        a_r = float(fx.alpha_rounded_deg[i])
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
            "modulus_rule": MODULUS_RULES[
                "tube" if s.kind != "bending" else "own" if s.bending_mu_kpa is not None else "scaled"
            ],
            "fibre_families": s.families,
            "fibres_per_family": _int_or_float(fx.fibres[i], mats.whole_fibres),
            "fibres_per_family_continuous": float(fx.fibres_continuous[i]),
            "helix_pitch_mm": _num(helix_pitch_mm(r_layer, a)),
            "start_mm": float(fx.start_mm[i]),
            "end_mm": float(fx.end_mm[i]),
            "length_is_design_variable": bool(problem.free_length(i)),
            "length_bounds_mm": list(var_bounds[i]) if i in var_bounds else None,
            "strain_limiting_layer": None,
            "rounded": {
                "initial_length_mm": float(fx.length_rounded_mm[i]),
                "fibre_angles_deg": fam_r,
                "fibres_per_family": int(fx.fibres_rounded[i]),
                "helix_pitch_mm": _num(helix_pitch_mm(r_layer, a_r)),
                "start_mm": float(fx.start_rounded_mm[i]),
                "end_mm": float(fx.end_rounded_mm[i]),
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
                "note": STRAIN_LIMITING_NOTE,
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
    mx = max_errors(problem, sim)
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
            "length_mm": fx.total_mm,
            "length_rounded_mm": fx.total_rounded_mm,
        },
        "bounds": _bounds_block(problem),
        "segments": segs,
        "configurations": cfgs,
        "max_abs_error": mx.as_dict(),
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
            "wall_s": float(wall_s),
            "total_s": float(total_s),
            "history": [[int(i), float(f), float(g)] for i, f, g in opt.history],
        },
    }
    out["rounded_recipe"] = rounded_block(problem, sim, rounded, fab)
    chk = None if rounded is None else rounded_check(problem, sim, rounded)
    out["verdict"] = verdict_block(design_verdict(design_file, mx, chk))
    if tolerance is not None:
        out["tolerance"] = tolerance
    if robust_comparison is not None:
        out["robust_comparison"] = robust_comparison
    return out


def verdict_block(v: Verdict) -> dict:
    """recipe.json's ``verdict``: ``targets_met`` (every error of the exact design within its precision),
    ``tolerance_link_mm``, ``tolerance_angle_deg``, ``max_abs_error`` (exact design),
    ``rounded_targets_met`` (null: the rounded recipe was not evaluated) and ``failing`` (one phrase per
    quantity outside its precision)."""
    return {"targets_met": bool(v.targets_met), "tolerance_link_mm": v.tolerance_link_mm,
            "tolerance_angle_deg": v.tolerance_angle_deg, "max_abs_error": v.max_abs_error.as_dict(),
            "rounded_targets_met": v.rounded_targets_met, "failing": list(v.failing)}
