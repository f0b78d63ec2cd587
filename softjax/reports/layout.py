"""The ranked table of a layout search (:mod:`softjax.actuator.layout.search`); its Pareto figure is
:func:`softjax.plots.layout.figure`.

``layouts.csv`` and ``layouts.json`` (schema ``softjax.layouts/1``) hold one row per candidate: ranked
candidates in rank order, then the pruned ones (rank empty / null). Columns (user units):

* ``rank``: 1 = the chosen layout (:func:`softjax.actuator.layout.search.rank`); empty when pruned;
* ``layout``: the segment sequence, e.g. ``T B(DS10) E B(DS10) E B(SS950) E`` (T twisting, E extending,
  B bending with its elastomer; DS10 Dragon Skin 10, SS950 Smooth-Sil 950);
* ``segments``, ``twisting``, ``extending``, ``bending``: counts; ``materials``: the joints' elastomers
  (``;``-separated);
* ``stage``: ``designed`` (multi-start design), ``screened`` (short fit only) or ``pruned``;
* ``objective``: sum of squared weighted errors (mm, deg) of the best start; ``rms_error``: its root
  mean square per residual (mm / deg); empty when pruned;
* ``fabrication_cost``: distinct fibre angles (1 deg) + elastomers beyond the first;
* ``pareto``: on the Pareto front of objective, segment count and fabrication cost;
* ``lower_bound`` and ``bound_reason``: the exact lower bound of the objective (0: none) and what gives it;
* ``status``, ``message``: the optimiser's outcome of the best start (``converged``, ``iteration_limit``,
  ...); ``pruned_because``: why a pruned candidate was not fitted;
* ``fibre_angles_deg``, ``lengths_mm``: the design's angles per segment and the free lengths (bending,
  twisting; extending lengths follow from the links and are in the chosen layout's recipe.json).

The JSON adds ``grammar``, ``structures``, ``candidates``, ``timings_s`` and ``chosen`` (the rank-1 row).
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from softjax.core import units
from softjax.io.jsonio import write_json as _write_json
from softjax.io.outputs import atomic_write

SCHEMA = "softjax.layouts/1"
COLUMNS = ("rank", "layout", "segments", "twisting", "extending", "bending", "materials", "stage",
           "objective", "rms_error", "fabrication_cost", "pareto", "lower_bound", "bound_reason", "status",
           "message",
           "pruned_because", "fibre_angles_deg", "lengths_mm")


def rows(result) -> list[dict]:
    """One dict per candidate (see the module docstring), JSON-ready."""
    out = []
    for c in result.candidates:
        k = c.layout.kinds
        angles, lengths = [], []
        for v, x in zip(c.variables, [] if c.x is None else c.x):
            if v.kind == "alpha":
                angles.append(round(float(units.rad_to_deg(x)), 3))
            elif v.kind == "length":
                lengths.append(round(float(x), 3))
        f = c.objective
        out.append({
            "rank": c.rank,
            "layout": c.layout.code(),
            "segments": c.layout.n_segments,
            "twisting": k.count("twisting"),
            "extending": k.count("extending"),
            "bending": k.count("bending"),
            "materials": list(c.layout.materials),
            "stage": c.stage,
            "objective": None if f is None else float(f),
            "rms_error": None if f is None else float(np.sqrt(f / max(result.n_residuals, 1))),
            "fabrication_cost": c.cost,
            "pareto": bool(c.pareto),
            "lower_bound": float(c.lower_bound),
            "bound_reason": c.bound_reason,
            "status": c.status,
            "message": c.message,
            "pruned_because": c.prune_reason,
            "fibre_angles_deg": angles,
            "lengths_mm": lengths,
        })
    return out


def build(result, design_file: str, targets: str, version: str) -> dict:
    """layouts.json's content."""
    g = result.grammar
    table = rows(result)
    return {
        "schema": SCHEMA,
        "softjax_version": version,
        "design_file": str(design_file),
        "targets": targets,
        "grammar": {"joints": g.n_joints, "first_link": g.first_link, "max_segments": g.max_segments,
                    "twist_allowed": g.twist, "max_extending_per_gap": g.max_extending_per_gap,
                    "tube_material": g.tube_material, "bending_materials": list(g.bending_materials)},
        "structures": result.n_structures,
        "candidates": len(table),
        "fitted": sum(1 for r in table if r["stage"] != "pruned"),
        "designed": sum(1 for r in table if r["stage"] == "designed"),
        "residuals": result.n_residuals,
        "timings_s": {k: float(v) for k, v in result.timings.items()},
        "chosen": table[0],
        "table": table,
    }


def write_csv(table: list[dict], path) -> Path:
    """Write the table as CSV (lists joined by ``;``) atomically."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in table:
        w.writerow({k: (";".join(str(v) for v in r[k]) if isinstance(r[k], list) else
                        ("" if r[k] is None else r[k])) for k in COLUMNS})
    return atomic_write(Path(path), lambda fh: fh.write(buf.getvalue()))


def write_json(rec: dict, path) -> Path:
    """Write layouts.json atomically."""
    return _write_json(rec, path)
