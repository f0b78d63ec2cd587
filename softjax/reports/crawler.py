"""recipe.json of a designed pipe crawler (:mod:`softjax.crawler.segments`; its PNG:
:mod:`softjax.plots.crawler`).

:func:`build` makes the recipe dictionary, :func:`write_json` writes it atomically.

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


def build(crawler, results, version: str, total_s: float) -> dict:
    segs = []
    for seg, r in zip(crawler.segments, results):
        pred = {
            "lambda_z": r["lambda_z"],
            "outer_radius_mm": r["ro_mm"],
            "extension_mm": r["extension_mm"],
            "twist_deg": r["twist_deg"],
        }
        pred.update({k: r[k] for k in PRED[seg.role]})
        segs.append(
            {
                "name": seg.name,
                "role": seg.role,
                "material": f"{crawler.elastomer}; {crawler.fibre}",
                "length_mm": seg.length_mm,
                "fibre_angles_deg": r["fibre_angles_deg"],
                "alpha_bounds_deg": r["alpha_bounds_deg"],
                "wall_mm": r["wall_mm"],
                "wall_bounds_mm": r["wall_bounds_mm"],
                "outer_radius_rest_mm": r["outer_radius_rest_mm"],
                "operating_pressure_kpa": seg.pressure_kpa,
                "limit_pressure_kpa": r["limit_pressure_kpa"],
                "limit_searched_to_kpa": r["limit_searched_to_kpa"],
                "below_limit": r["below_limit"],
                "ok": r["ok"],
                "predicted": pred,
                "target": _target(crawler, seg),
                "objective": r["objective"],
                "converged": r["converged"],
                "requirements_met": r["requirements_met"],
                "failures": r["failures"],
                "solver": r["solver"],
            }
        )
    fails = [f for r in results for f in r["failures"]]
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
