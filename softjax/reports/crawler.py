"""recipe.json of a designed pipe crawler (:mod:`softjax.crawler.segments`; its PNG:
:mod:`softjax.plots.crawler`).

:func:`build` makes the recipe dictionary from the typed segment results
(:class:`~softjax.crawler.segments.SegmentResult`) and the seconds the caller measured,
:func:`write_json` writes it atomically; :func:`build_gait` makes ``softjax crawl``'s gait.json
(schema ``softjax.crawl/1``) from :class:`~softjax.crawler.plan.GaitEvaluation` and
:class:`~softjax.crawler.plan.PublishedAnchor`.

recipe.json, schema ``softjax.pipe_crawler/1`` (user units mm, kPa, degrees): ``schema``, ``kind``,
``softjax_version``, ``design_file``, ``name``, ``pipe_diameter_mm``, ``pipe_inner_radius_mm``,
``clearance_mm``, ``tube`` {Ri_mm, wall_mm, material}, ``segments`` (per segment, in the file's order:
``name``, ``role``, ``material``, ``length_mm``, ``fibre_angles_deg``, ``alpha_bounds_deg``, ``wall_mm``,
``wall_bounds_mm``, ``outer_radius_rest_mm``, ``operating_pressure_kpa``, ``limit_pressure_kpa`` (null:
none found up to ``limit_searched_to_kpa``), ``below_limit``, ``ok`` (the free state at the operating
pressure is converged, stable and admissible, :mod:`softjax.core.contract`), ``predicted`` {lambda_z,
outer_radius_mm (free tube at the operating pressure), extension_mm, twist_deg; anchors: touches_wall,
touch_pressure_kpa, contact_pressure_kpa, lambda_z_at_touch, extension_at_touch_mm, wall_gap_mm;
extender: stroke_mm, wall_gap_mm; rotator: prong_rotation_deg}, ``target`` (the requirement),
``objective``, ``converged``, ``requirements_met``, ``failures``, ``solver`` {...}),
``requirements_met``, ``failures``, ``total_s``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from softjax.io.jsonio import write_json as _write_json

SCHEMA = "softjax.pipe_crawler/1"
PRED = {
    "anchor": (
        "touches_wall",
        "touch_pressure_kpa",
        "contact_pressure_kpa",
        "lambda_z_at_touch",
        "extension_at_touch_mm",
        "wall_gap_mm",
    ),
    "extender": ("stroke_mm", "wall_gap_mm"),
    "rotator": ("prong_rotation_deg",),
}


def _target(crawler, seg):
    R = 0.5 * crawler.pipe_diameter_mm
    if seg.role == "anchor":
        return {
            "outer_radius_mm": R,
            "touch_pressure_at_most_kpa": seg.pressure_kpa - seg.contact_pressure_kpa,
            "contact_pressure_at_least_kpa": seg.contact_pressure_kpa,
            "objective": "least |lambda_z - 1| at the touch state",
        }
    if seg.role == "extender":
        return {"outer_radius_at_most_mm": R - crawler.clearance_mm, "objective": "largest stroke"}
    return {"prong_rotation_deg": seg.twist_deg}


def _solver(sv, wall_s: float) -> dict:
    """recipe.json's ``solver`` block of one segment (:class:`~softjax.crawler.segments.SolverRecord`,
    and the seconds the caller measured)."""
    return {
        "method": sv.method,
        "starts": sv.starts,
        "best_start": sv.best_start,
        "values_per_start": list(sv.values_per_start),
        "iterations": sv.iterations,
        "max_iter": sv.max_iter,
        "evaluations": sv.evaluations,
        "grad_norm_u": sv.grad_norm_u,
        "wall_s": float(wall_s),
        "projected_gradient": list(sv.projected_gradient),
        "status": sv.status,
        "criterion": sv.criterion,
        "stopped_by": sv.stopped_by,
        "iterations_best_start": sv.iterations_best_start,
        "relative_change": sv.relative_change,
        "message": sv.message,
    }


def build(crawler, results, version: str, total_s: float, wall_s) -> dict:
    """The recipe.json document (schema ``softjax.pipe_crawler/1``, see the module docstring).

    Parameters
    ----------
    crawler : softjax.crawler.file.Crawler
        The parsed crawler file.
    results : sequence of softjax.crawler.segments.SegmentResult
        :func:`softjax.crawler.segments.design`, one per segment in the file's order.
    version : str
        The softjax version that designed it.
    total_s : float
        Seconds of the whole job, measured by the caller.
    wall_s : sequence of float
        Seconds each segment's design took, measured by the caller (``solver.wall_s``).

    Returns
    -------
    dict
        JSON-ready (Python floats, lists, None).
    """
    segs = []
    for seg, r, t in zip(crawler.segments, results, wall_s, strict=True):
        pred = {
            "lambda_z": r.lambda_z,
            "outer_radius_mm": r.ro_mm,
            "extension_mm": r.extension_mm,
            "twist_deg": r.twist_deg,
        }
        pred.update({k: getattr(r, k) for k in PRED[seg.role]})
        segs.append(
            {
                "name": seg.name,
                "role": seg.role,
                "material": f"{crawler.elastomer}; {crawler.fibre}",
                "length_mm": seg.length_mm,
                "fibre_angles_deg": list(r.fibre_angles_deg),
                "alpha_bounds_deg": list(r.alpha_bounds_deg),
                "wall_mm": r.wall_mm,
                "wall_bounds_mm": None if r.wall_bounds_mm is None else list(r.wall_bounds_mm),
                "outer_radius_rest_mm": r.outer_radius_rest_mm,
                "operating_pressure_kpa": seg.pressure_kpa,
                "limit_pressure_kpa": r.limit_pressure_kpa,
                "limit_searched_to_kpa": r.limit_searched_to_kpa,
                "below_limit": r.below_limit,
                "ok": r.ok,
                "predicted": pred,
                "target": _target(crawler, seg),
                "objective": r.objective,
                "converged": r.converged,
                "requirements_met": r.requirements_met,
                "failures": list(r.failures),
                "solver": _solver(r.solver, t),
            }
        )
    fails = [f for r in results for f in r.failures]
    return {
        "schema": SCHEMA,
        "kind": "pipe_crawler",
        "softjax_version": version,
        "design_file": str(crawler.path),
        "name": crawler.name,
        "pipe_diameter_mm": crawler.pipe_diameter_mm,
        "pipe_inner_radius_mm": 0.5 * crawler.pipe_diameter_mm,
        "clearance_mm": crawler.clearance_mm,
        "tube": {"Ri_mm": crawler.Ri_mm, "wall_mm": crawler.wall_mm, "material": f"{crawler.elastomer}"},
        "segments": segs,
        "requirements_met": not fails,
        "failures": fails,
        "total_s": float(total_s),
    }


def write_json(recipe: dict, out: Path) -> Path:
    """Write ``recipe`` to ``out/recipe.json`` with :func:`softjax.io.jsonio.write_json` (atomic:
    complete or absent).

    Parameters
    ----------
    recipe : dict
        From :func:`build`.
    out : path
        Output folder.

    Returns
    -------
    Path
        The file written.
    """
    return _write_json(recipe, Path(out) / "recipe.json")


# --------------------------------------------------------------------------------------------
# gait.json of `softjax crawl`
# --------------------------------------------------------------------------------------------

GAIT_SCHEMA = "softjax.crawl/1"


def _record(obj) -> dict:
    """The fields of a flat result record (a dataclass of numbers, text and None), in field order."""
    return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}


def published_anchor(pa) -> dict:
    """gait.json's ``published_anchor`` (:class:`softjax.crawler.plan.PublishedAnchor`)."""
    return _record(pa)


def design_block(ev) -> dict:
    """gait.json's ``design``: per segment name, its ``alpha_deg`` (deg) and ``pressure_kpa`` (kPa) in the
    gait evaluated (:class:`softjax.crawler.plan.GaitEvaluation`)."""
    return {s.name: {"alpha_deg": s.alpha_deg, "pressure_kpa": s.pressure_kpa} for s in ev.segments}


def gait(ev) -> dict:
    """gait.json's ``gait`` block of a :class:`softjax.crawler.plan.GaitEvaluation` (user units)."""
    return {
        "segments": [_record(s) for s in ev.segments],
        "anchors": [_record(a) for a in ev.anchors],
        "extender": _record(ev.extender),
        "rotator": _record(ev.rotator),
        "friction": ev.friction,
        "load_n": ev.load_n,
        "contact_fraction": ev.contact_fraction,
        "slip_friction": ev.slip_friction,
        "grip_margin": ev.grip_margin,
        "realised_stroke_mm": ev.realised_stroke_mm,
        "distance_per_cycle_mm": ev.distance_per_cycle_mm,
        "worm_length_mm": ev.worm_length_mm,
        "pipe_length_mm": ev.pipe_length_mm,
        "cycles_for_pipe": ev.cycles_for_pipe,
        "final_prong_twist_deg": ev.final_prong_twist_deg,
        "slip_per_phase_mm": [list(row) for row in ev.slip_per_phase_mm],
    }


def build_gait(crawler, design_file: str, version: str, anchor, ev, optimised=None) -> dict:
    """The gait.json document of ``softjax crawl`` (schema ``softjax.crawl/1``, docs/files.md).

    Parameters
    ----------
    crawler : softjax.crawler.file.Crawler
        The crawler (its name).
    design_file : str
        The file as given on the command line.
    version : str
        The softjax version.
    anchor : softjax.crawler.plan.PublishedAnchor
        The source's anchor check.
    ev : softjax.crawler.plan.GaitEvaluation
        The gait of the file's design (its ``design`` block: the segments' angles and pressures).
    optimised : tuple, optional
        ``(GaitEvaluation, OptResult)`` of the gait design (:func:`softjax.crawler.plan.design_gait`,
        ``--optimise``): the ``optimised`` block.

    Returns
    -------
    dict
        JSON-ready.
    """
    out = {"schema": GAIT_SCHEMA, "softjax_version": version, "design_file": str(design_file),
           "name": crawler.name, "published_anchor": published_anchor(anchor),
           "design": design_block(ev), "gait": gait(ev)}
    if optimised is not None:
        ev2, res = optimised
        b = int(res.best)
        out["optimised"] = {"design": design_block(ev2), "gait": gait(ev2),
                            "status": str(res.status[b]), "message": str(res.message[b]),
                            "objective": float(res.value[b]), "iterations": int(res.start_iterations[b])}
    return out
