"""glove.json, the result document of ``softjax glove`` (schema ``softjax.glove-result/1``,
docs/files.md), built from a :class:`softjax.glove.GloveDesign`."""

from __future__ import annotations

RESULT_SCHEMA = "softjax.glove-result/1"


def _op(op) -> dict:
    return {"width_mm": op.width_mm, "operating_pressure_kpa": op.pressure_kpa,
            "bend_per_length_deg_per_mm": op.omega_deg_per_mm,
            "critical_pressure_kpa": op.critical_pressure_kpa,
            "stable": op.stable, "converged": op.converged, "residual_norm": op.residual_norm}


def _seg(s) -> dict:
    return {"type": s.kind, "name": s.name, "length_mm": s.length_mm, "bend_deg": s.bend_deg,
            "joints": list(s.joints)}


def build(design) -> dict:
    """The JSON-able glove.json content of a :class:`softjax.glove.GloveDesign` (schema in docs/files.md)."""
    spec = design.spec
    fingers = []
    for f in design.fingers:
        lay = f.layout
        fingers.append({
            "name": f.name, **_op(f.op),
            "required_bend_per_length_deg_per_mm": f.required_omega_deg_per_mm,
            "governing_joint": f.governing_joint,
            "own_width_mm": f.own.width_mm, "own_limited_by": f.own.limited_by,
            "dwidth_dbend_mm_per_deg_per_mm": f.own.dW_domega,
            "dwidth_dpressure_limit_mm_per_kpa": f.own.dW_dplimit,
            "joints": [{"name": n, "angle_deg": a, "max_bending_length_mm": lm}
                       for n, a, lm in zip(f.spec.joint_names, f.spec.joint_angles_deg,
                                           f.max_bending_lengths_mm)],
            "max_bending_lengths_mm": list(f.max_bending_lengths_mm),
            "link_lengths_mm": list(f.spec.link_lengths_mm),
            "segments": [_seg(s) for s in lay.segments],
            "section6_segments": [_seg(s) for s in lay.raw],
            "dropped": [{"name": d.name, "length_mm": d.length_mm, "between": list(d.between)}
                        for d in lay.dropped],
            "tip_closure_mm": lay.closure_mm,
            "total_length_mm": sum(s.length_mm for s in lay.segments),
            "tip_mm": [float(x) for x in lay.tip_mm], "target_tip_mm": [float(x) for x in lay.target_tip_mm],
            "tip_error_mm": lay.tip_error_mm,
        })
    thumb = None
    if design.thumb is not None:
        t = design.thumb
        thumb = {**_op(t.op), "segments": [{"type": "bending", "name": "thumb", "length_mm": t.length_mm,
                                            "bend_deg": t.bend_deg, "joints": []}]}
    om, W, P = design.max_bend
    c = design.curve
    tw = getattr(design, "twist_thumb", None)
    return {
        "schema": RESULT_SCHEMA, "design_file": spec.path, "name": spec.name, "definition": spec.definition,
        "units": {"length": "mm", "pressure": "kPa", "angle": "deg"},
        "requirement_set": spec.requirement_set, "requirement_provenance": spec.requirement_provenance,
        "requirements": {"pressure_limit_kpa": spec.pressure_limit_kpa,
                         "width_range_mm": list(spec.width_range_mm),
                         "bending_length_rule": design.bending_length_rule,
                         "bend_per_length_deg_per_mm": spec.bend_per_length_deg_per_mm,
                         "max_bending_length_mm": design.max_bending_length_mm,
                         "joint_max_bending_lengths_mm": dict(design.joint_max_lengths_mm),
                         "min_straight_length_mm": spec.min_straight_length_mm,
                         "balloon_margin": spec.balloon_margin,
                         "width_samples": spec.width_samples,
                         "shared_width": design.shared_width_mm is not None},
        "shared_width_mm": design.shared_width_mm,
        "max_achievable": {"bend_per_length_deg_per_mm": om, "width_mm": W, "pressure_kpa": P},
        "kink_width_mm": design.kink_mm,
        # omega(W, P_op(W)) as sampled; bend per unit length null where the state is not ok (no model state)
        "width_curve": {"width_mm": [s.width_mm for s in c],
                        "bend_per_length_deg_per_mm": [s.omega_deg_per_mm for s in c],
                        "operating_pressure_kpa": [s.pressure_kpa for s in c],
                        "critical_pressure_kpa": [s.critical_pressure_kpa for s in c],
                        "ok": [s.ok for s in c], "governed_by": [s.governed_by for s in c]},
        "fingers": fingers, "thumb": thumb,
        "thumb_twist": None if tw is None else twist_thumb_dict(tw, _twist_thumb_s(design)),
    }


def _thumb_eval(e, names) -> dict:
    err = e.errors
    segs = []
    gaps = [float(g) for g in e.gaps_mm]
    if len(gaps) > len(names):
        segs.append({"type": "straight", "name": "s0", "length_mm": gaps[0], "bend_deg": 0.0,
                     "twist_deg": 0.0, "wale_angle_deg": 0.0, "joints": []})
    for j, name in enumerate(names):
        segs.append({"type": "bending", "name": name, "length_mm": float(e.lengths_mm[j]),
                     "bend_deg": float(e.omega_deg_per_mm[j] * e.lengths_mm[j]),
                     "twist_deg": float(e.twist_per_length_deg_per_mm[j] * e.lengths_mm[j]),
                     "wale_angle_deg": float(e.wale_deg[j]), "joints": [name]})
        segs.append({"type": "straight", "name": f"s{j + 1}", "length_mm": gaps[j - len(names)],
                     "bend_deg": 0.0, "twist_deg": 0.0, "wale_angle_deg": 0.0, "joints": []})
    return {"wale_angles_deg": [float(x) for x in e.wale_deg],
            "bending_lengths_mm": [float(x) for x in e.lengths_mm],
            "segments": segs,
            "link_lengths_mm": [float(x) for x in e.links_mm],
            "bend_angles_deg": [float(x) for x in e.bends_deg],
            "twist_angles_deg": [float(x) for x in e.twists_deg],
            "joints_mm": [[float(v) for v in p] for p in e.joints_mm], "tip_mm": [float(v) for v in e.tip_mm],
            "max_link_error_mm": err.link_mm, "max_bend_error_deg": err.bend_deg,
            "max_twist_error_deg": err.twist_deg, "ok": e.ok}


def _twist_thumb_s(design) -> float:
    """The seconds the twisting thumb's least squares took, as :func:`softjax.glove.design_glove`
    measured them (``GloveDesign.timing``); 0 when not timed."""
    s = getattr(getattr(design, "timing", None), "twist_thumb", None)
    return 0.0 if s is None else float(s)


def twist_thumb_dict(t, wall_s: float) -> dict:
    """glove.json's ``thumb_twist`` of a :class:`softjax.glove.thumb.TwistThumbDesign` (docs/files.md);
    ``wall_s``: the seconds its least squares took, measured by the caller (``optimiser.wall_s``)."""
    tg = t.targets
    names = list(tg.joint_names)
    return {"targets": {"source": tg.source, "configuration": "last (closed)", "joint_names": names,
                        "first_link": tg.first_link, "link_lengths_mm": list(tg.links_mm),
                        "bend_angles_deg": list(tg.bends_deg), "twist_angles_deg": list(tg.twists_deg),
                        "weights": {"link_per_mm": tg.weights[0], "bend_per_deg": tg.weights[1],
                                    "twist_per_deg": tg.weights[2]}},
            "bounds": {"wale_angle_deg": list(tg.wale_range_deg),
                       "bending_length_mm": list(tg.length_range_mm)},
            "width_mm": t.op.width_mm, "operating_pressure_kpa": t.op.pressure_kpa, "wale_knit": "top",
            "optimiser": {"method": "lm", "status": t.status, "converged": t.converged,
                          "objective": t.objective, "iterations": t.iterations, "wall_s": float(wall_s)},
            "twisting": _thumb_eval(t.twisting, names), "plain": _thumb_eval(t.plain, names),
            "comparison": {k: {"twisting": getattr(t.twisting.errors, f), "plain": getattr(t.plain.errors, f)}
                           for k, f in (("max_link_error_mm", "link_mm"), ("max_bend_error_deg", "bend_deg"),
                                        ("max_twist_error_deg", "twist_deg"))}}
