"""Pipe crawler (source ch. 3): file validation, the CLI job (recipe.json + PNG) and the physics of every
segment: anchors press on the 13 mm pipe below their limit pressure, the extender's stroke is a KKT
maximum, the rotator turns the prongs by the requested angle."""

import ast
import dataclasses
import json
from pathlib import Path
from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax import tube
from softjax.actuator import designfile
from softjax.cli.design import main
from softjax.core.errors import DesignFileError
from softjax.crawler import file as crawler_file
from softjax.crawler import segments as pc
from softjax.plots import crawler as pcf
from softjax.reports import crawler as pcr

ROOT = Path(__file__).resolve().parents[1]
FILE = ROOT / "designs" / "pipe_crawler.toml"
KEYS = {
    "name",
    "role",
    "material",
    "length_mm",
    "fibre_angles_deg",
    "wall_mm",
    "operating_pressure_kpa",
    "limit_pressure_kpa",
    "below_limit",
    "predicted",
    "target",
    "objective",
    "converged",
    "solver",
}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("crawler")
    rc = main([str(FILE), "--out", str(out), "--quiet"])
    return rc, json.loads((out / "recipe.json").read_text()), out, crawler_file.load(FILE)


def test_file_parses_and_errors_name_the_key(tmp_path):
    c = crawler_file.load(FILE)
    assert [s.role for s in c.segments] == ["anchor", "extender", "anchor", "rotator"]
    assert c.pipe_diameter_mm == 13.0
    bad = tmp_path / "bad.toml"
    text = FILE.read_text()
    cases = [
        (('role = "rotator"', 'role = "spinner"'), r"bad.toml: key 'segments\[3\].role'"),
        (("twist_deg = -45.0", ""), r"missing key 'segments\[3\].twist_deg'"),
        (("pipe_diameter_mm = 13.0", "pipe_diameter_in = 0.5"), r"wrong unit 'in'"),
        (('kind = "pipe_crawler"', ""), r"bad.toml: missing key 'kind'"),
        (('kind = "pipe_crawler"', 'kind = "pipe_crawler"\ncolour = "red"'), r"unknown key 'colour'"),
        (("wall_bounds_mm = [0.5, 2.5]", "wall_bounds_mm = [0.5, 3.6]"), r"segments\[0\].wall_bounds_mm"),
        (("contact_pressure_kpa = 10.0", "contact_pressure_kpa = 120.0"), r"segments\[0\].contact_pressure"),
    ]
    for (a, b), msg in cases:
        bad.write_text(text.replace(a, b, 1))
        with pytest.raises(DesignFileError, match=msg):
            crawler_file.load(bad)
    bad.write_text(text)  # an actuator loader refuses a crawler file by its kind
    with pytest.raises(DesignFileError, match=r"key 'kind' = 'pipe_crawler'"):
        designfile.load(bad)


def test_cli_writes_the_recipe_and_the_png(run):
    rc, rec, out, c = run
    assert rc == 0 and rec["requirements_met"] and rec["failures"] == []
    assert rec["schema"] == "softjax.pipe_crawler/1" and rec["softjax_version"]
    assert [s["role"] for s in rec["segments"]] == ["anchor", "extender", "anchor", "rotator"]
    for s in rec["segments"]:
        assert KEYS <= set(s) and s["converged"] and s["below_limit"]
        assert s["operating_pressure_kpa"] < (s["limit_pressure_kpa"] or s["limit_searched_to_kpa"])
    png = out / "crawler.png"
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_anchors_press_on_the_pipe_wall_below_their_limit_pressure(run):
    _, rec, _, c = run
    R = 0.5 * c.pipe_diameter_mm
    solve = jax.jit(tube.solve)
    lim = jax.jit(tube.limit_pressure)
    for s, seg in zip(rec["segments"], c.segments):
        if s["role"] != "anchor":
            continue
        a = s["fibre_angles_deg"][0]
        p = tube.make_params(alpha_deg=(a, -a), Ri=c.Ri_mm, wall=s["wall_mm"], elastomer=c.elastomer)
        assert c.Ri_mm + s["wall_mm"] < R  # fits into the pipe at rest
        lp = lim(p)  # the limit from tube.limit_pressure (none found: no maximum up to lp.load)
        assert seg.pressure_kpa < float(lp.load) * 1000.0
        pr = s["predicted"]
        # the free tube reaches the wall at the touch pressure (independent pressure-controlled solve)
        st = solve(p, pr["touch_pressure_kpa"] / 1000.0)
        assert bool(st.ok)
        np.testing.assert_allclose(float(st.ro), R, atol=1e-8)
        np.testing.assert_allclose(float(st.lambda_z), pr["lambda_z_at_touch"], rtol=1e-9)
        # and would pass it at the operating pressure: the wall carries P - P_touch >= the required contact
        assert float(solve(p, seg.pressure_kpa / 1000.0).ro) > R == s["target"]["outer_radius_mm"]
        assert pr["contact_pressure_kpa"] >= seg.contact_pressure_kpa - 1e-4
        assert abs(pr["extension_at_touch_mm"]) < 0.05 * seg.length_mm  # little length change
        # KKT: every variable on a bound with the objective's gradient pointing out of the box
        assert np.all(np.asarray(s["solver"]["projected_gradient"]) == 0.0)


def test_extender_stroke_is_a_kkt_maximum(run):
    _, rec, _, c = run
    (s,) = [s for s in rec["segments"] if s["role"] == "extender"]
    seg = [g for g in c.segments if g.role == "extender"][0]
    sp = pc.SegmentProblem(c, seg)
    a = np.deg2rad(s["fibre_angles_deg"][0])
    dS = float(jax.jit(jax.grad(lambda x: pc.stroke_of_x(sp, x)))(jnp.array([a]))[0])  # mm / rad
    lo, hi = np.deg2rad(seg.alpha_bounds_deg)
    span = hi - lo
    interior = lo + 1e-6 * span < a < hi - 1e-6 * span
    if interior:
        assert abs(dS) < 1e-6 * abs(s["predicted"]["stroke_mm"])
    else:  # on a bound the stroke's gradient points out of the box
        assert (a <= lo + 1e-6 * span and dS < 0) or (a >= hi - 1e-6 * span and dS > 0)
    assert s["predicted"]["stroke_mm"] > 0 and s["predicted"]["wall_gap_mm"] >= c.clearance_mm


def test_rotator_turns_the_prongs_by_the_target_angle(run):
    _, rec, _, c = run
    (s,) = [s for s in rec["segments"] if s["role"] == "rotator"]
    assert len(s["fibre_angles_deg"]) == 1
    assert abs(s["predicted"]["prong_rotation_deg"] - s["target"]["prong_rotation_deg"]) < 1e-6
    p = tube.make_params(alpha_deg=s["fibre_angles_deg"], Ri=c.Ri_mm, wall=s["wall_mm"])
    st = jax.jit(tube.solve)(p, s["operating_pressure_kpa"] / 1000.0)  # independent check
    turn = np.rad2deg(float(st.tau * st.lambda_z)) * s["length_mm"]
    assert abs(turn - (-45.0)) < 1e-6 and float(st.lambda_z) > 1.0  # it extends while it twists


def test_a_missed_requirement_names_segment_need_and_achievement():
    c = crawler_file.load(FILE)
    seg = dataclasses.replace(c.segments[0], alpha_bounds_deg=(20.0, 30.0), alpha_deg=30.0)
    # an anchor that reaches no wall (check reads only these fields of a SegmentResult)
    r = SimpleNamespace(below_limit=True, touches_wall=False, ro_mm=4.5, alpha_deg=30.0, wall_mm=2.5,
                        limit_pressure_kpa=None)
    (msg,) = pc.check(c, seg, r)
    assert "segment 'rear_anchor' (anchor)" in msg and "6.5 mm" in msg and "90 kPa" in msg
    assert "achieved" in msg and "4.500 mm" in msg


@pytest.fixture(scope="module")
def designed(run):
    # the CLI's design again in this process (its compiled programs reused): typed results
    return pc.design(run[3])


def test_segment_results_are_consistent(run, designed):
    """Every typed field that is a function of others equals its recomputation; the failures are
    check()'s; the status is the solver's."""
    c = run[3]
    R = 0.5 * c.pipe_diameter_mm
    assert [r.name for r in designed] == [s.name for s in c.segments]
    for seg, r in zip(c.segments, designed, strict=True):
        assert isinstance(r, pc.SegmentResult) and isinstance(r.solver, pc.SolverRecord)
        assert r.extension_mm == pytest.approx((r.lambda_z - 1.0) * seg.length_mm, rel=1e-12)
        a = r.alpha_deg
        assert r.fibre_angles_deg == ((a,) if seg.role == "rotator" else (a, -a))
        assert seg.alpha_bounds_deg[0] <= a <= seg.alpha_bounds_deg[1]
        assert r.failures == tuple(pc.check(c, seg, r)) and r.requirements_met == (not r.failures)
        assert r.status == r.solver.status and r.converged == (r.status == "converged")
        assert r.objective == r.solver.values_per_start[r.solver.best_start] == min(r.solver.values_per_start)
        assert r.below_limit == (r.ok and r.pressure_kpa < r.limit_searched_to_kpa)
        if r.limit_pressure_kpa is not None:
            assert r.limit_pressure_kpa == r.limit_searched_to_kpa
        if seg.role == "anchor":
            assert r.touches_wall and r.required_contact_pressure_kpa == seg.contact_pressure_kpa
            assert r.contact_pressure_kpa == pytest.approx(r.pressure_kpa - r.touch_pressure_kpa, abs=1e-12)
            assert r.extension_at_touch_mm == pytest.approx((r.lambda_z_at_touch - 1.0) * seg.length_mm,
                                                            rel=1e-12)
            assert r.wall_gap_mm == pytest.approx(R - r.ro_mm, abs=1e-12) and r.stroke_mm is None
        elif seg.role == "extender":
            assert r.stroke_mm == r.extension_mm and r.wall_gap_mm == pytest.approx(R - r.ro_mm, abs=1e-12)
            assert r.touches_wall is None and r.prong_rotation_deg is None
        else:
            assert r.prong_rotation_deg == r.twist_deg and r.target_twist_deg == seg.twist_deg
            assert r.wall_gap_mm is None and r.touches_wall is None


def test_recipe_is_built_from_the_typed_results_and_the_callers_timings(run, designed):
    """recipe.json holds the typed results' numbers and nothing else: the CLI's file equals
    softjax.reports.crawler.build of the same design but for the seconds, which are the caller's
    (solver.wall_s per segment, total_s)."""
    _, rec, _, c = run
    secs = [1.0 + k for k in range(len(designed))]
    doc = json.loads(json.dumps(pcr.build(c, designed, rec["softjax_version"], 7.5, secs)))
    assert doc["total_s"] == 7.5 and [s["solver"]["wall_s"] for s in doc["segments"]] == secs
    assert all(f.name != "wall_s" for f in dataclasses.fields(pc.SolverRecord))

    def untimed(d):
        d = json.loads(json.dumps(d))
        d.pop("total_s")
        for s in d["segments"]:
            s["solver"].pop("wall_s")
        return d

    assert untimed(doc) == untimed(rec)
    with pytest.raises(ValueError):  # one time per segment
        pcr.build(c, designed, "0", 1.0, secs[:-1])


def test_crawler_uses_only_the_public_tube_api():
    # the crawler reaches the tube model through softjax.tube's public names (the contract), never
    # through softjax.tube.model, and takes its constants from softjax.core.defaults
    for mod in (pc, pcr, pcf):
        src = Path(mod.__file__).read_text()
        for node in ast.walk(ast.parse(src)):
            if isinstance(node, ast.ImportFrom):
                assert not (node.module or "").startswith("softjax.tube."), (mod.__name__, node.module)
                if node.module == "softjax.tube":
                    assert {a.name for a in node.names} <= set(tube.__all__)
            elif isinstance(node, ast.Import):
                assert not any(a.name.startswith("softjax.tube.") for a in node.names)
            elif isinstance(node, ast.Attribute) and getattr(node.value, "id", None) == "tube":
                assert node.attr in tube.__all__, (mod.__name__, node.attr)
        assert "8.89e-4" not in src and "6.35" not in src


def test_touch_state_of_a_designed_anchor(run):
    # the recipe's touch numbers are tube.touch_state at the pipe radius, and the state is an answer
    _, rec, _, c = run
    R = 0.5 * c.pipe_diameter_mm
    s = next(s for s in rec["segments"] if s["role"] == "anchor")
    a = s["fibre_angles_deg"][0]
    p = tube.make_params(alpha_deg=(a, -a), Ri=c.Ri_mm, wall=s["wall_mm"], elastomer=c.elastomer)
    free = jax.jit(tube.solve)(p, s["operating_pressure_kpa"] / 1000.0)
    t = jax.jit(tube.touch_state)(p, R, y0=free, p0=s["operating_pressure_kpa"] / 1000.0)
    assert bool(t.converged & t.stable & t.admissible & t.ok)
    np.testing.assert_allclose(float(t.ro), R, atol=1e-10)
    np.testing.assert_allclose(float(t.pressure) * 1000.0, s["predicted"]["touch_pressure_kpa"], rtol=1e-9)
    np.testing.assert_allclose(float(t.lambda_z), s["predicted"]["lambda_z_at_touch"], rtol=1e-9)
    assert s["ok"] is True
