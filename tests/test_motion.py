"""Motion recordings to design targets (softjax.motion): measures, smoothing, selection, line mapping,
the CSV reader's refusals, the design-file table and the ``softjax targets`` command."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from softjax.core.errors import DesignFileError
from softjax.motion import measures as me
from softjax.motion import read_csv, targets_from_recording
from softjax.motion import synthetic as sy
from softjax.motion import targets_file as tf
from softjax.motion.recording import FINGER_SENSORS, THUMB_SENSORS, Recording, write_csv

ROOT = Path(__file__).resolve().parents[1]
DESIGNS = ROOT / "designs"
SHIPPED = {"index": DESIGNS / "index_finger_recording.csv", "thumb": DESIGNS / "thumb_recording.csv"}
MODELS = [sy.INDEX, sy.THUMB]
ids = lambda m: m.name  # noqa: E731


def _targets(model, rec, **kw):
    return targets_from_recording(rec, 4, model.first_link, model.name == "thumb", **kw)


# ------------------------------------------------------------------------- measures: exact identities
@pytest.mark.parametrize("model", MODELS, ids=ids)
def test_noise_free_measures_are_the_model_exactly(model):
    rec = sy.synthetic_recording(model, noise_mm=0.0)
    links, bends, twist = me.joint_measures(rec.points_mm, model.first_link, model.name == "thumb")
    L, B, T = sy.truth(model, rec.time_s)
    np.testing.assert_allclose(links, L, atol=1e-10)
    np.testing.assert_allclose(bends, B, atol=1e-10)
    if model.name == "thumb":
        np.testing.assert_allclose(twist, T, atol=1e-10)
    else:
        assert twist is None


def _rotation(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def test_finger_measures_are_invariant_under_rigid_motions():
    rec = sy.synthetic_recording(sy.INDEX)
    Q = _rotation((0.3, -1.0, 2.0), 1.1)
    moved = rec.points_mm @ Q.T + np.array([12.0, -40.0, 7.0])
    a = me.joint_measures(rec.points_mm)
    b = me.joint_measures(moved)
    np.testing.assert_allclose(a[0], b[0], atol=1e-9)
    np.testing.assert_allclose(a[1], b[1], atol=1e-9)


@pytest.mark.parametrize("angle_deg", [-40.0, -10.0, 25.0, 70.0])
def test_thumb_twist_follows_a_rotation_about_the_base_axis(angle_deg):
    """Turning the whole (noise-free) thumb about x by an angle adds that angle to its twist, with its sign;
    bends and links do not change."""
    rec = sy.synthetic_recording(sy.THUMB, noise_mm=0.0)
    k = 200
    p = rec.points_mm[k:k + 1]
    Q = _rotation((1.0, 0.0, 0.0), math.radians(angle_deg))
    l0, b0, t0 = me.joint_measures(p, "first_joint", True)
    l1, b1, t1 = me.joint_measures(p @ Q.T, "first_joint", True)
    np.testing.assert_allclose(l1, l0, atol=1e-10)
    np.testing.assert_allclose(b1, b0, atol=1e-10)
    np.testing.assert_allclose(t1 - t0, angle_deg, atol=1e-9)


def test_straight_thumb_has_no_twist_and_says_so():
    p = np.zeros((1, 4, 3))
    p[0, :, 0] = [0.0, 40.0, 75.0, 100.0]
    with pytest.raises(ValueError, match="no bending plane"):
        me.joint_measures(p, "first_joint", True)


def test_savitzky_golay_keeps_a_cubic_motion_exactly():
    t = np.linspace(0.0, 2.0, 101)
    cubic = (1.0 + 2.0 * t - 3.0 * t**2 + 0.7 * t**3)[:, None, None] * np.array([1.0, -2.0, 0.5])
    pts = np.repeat(cubic, 3, axis=1)
    np.testing.assert_allclose(me.smooth(pts, 21, 3), pts, atol=1e-9)


@pytest.mark.parametrize("window, order, match", [(20, 3, "odd"), (1, 0, "odd"), (21, 21, "order"),
                                                   (21, -1, "order"), (999, 3, "longer than the recording")])
def test_bad_smoothing_options_are_named(window, order, match):
    with pytest.raises(ValueError, match=match):
        me.smooth(np.zeros((100, 3, 3)), window, order)


# ------------------------------------------------------------------------- the line mapping
def _offset_lengths(links, bends_deg, d, rho=1e-3, n_arc=400, n_line=50):
    """Link lengths on the curve parallel at distance d (outside of the bends) to the planar joint polyline
    with its corners rounded to radius rho, split at the middles of the corner arcs: measured numerically
    from dense points of the offset curve with their exact tangents (independent of the closed form)."""
    heading, p = 0.0, np.zeros(2)
    pts, tans, marks = [], [], []

    def add(q, h):
        pts.append(q.copy())
        tans.append(np.array([math.cos(h), math.sin(h)]))

    for k, L in enumerate(links):
        beta_in = math.radians(bends_deg[k - 1]) if 0 < k <= len(bends_deg) else 0.0
        beta_out = math.radians(bends_deg[k]) if k < len(bends_deg) else 0.0
        cut_in, cut_out = rho * math.tan(beta_in / 2), rho * math.tan(beta_out / 2)
        t = np.array([math.cos(heading), math.sin(heading)])
        for u in np.linspace(cut_in, L - cut_out, n_line):
            add(p + u * t, heading)
        if k < len(bends_deg):  # clockwise arc of radius rho about the centre right of the tangent
            s0 = p + (L - cut_out) * t
            c = s0 + rho * np.array([t[1], -t[0]])
            for j, u in enumerate(np.linspace(0.0, 1.0, n_arc + 1)[1:]):
                h = heading - u * beta_out
                add(c + rho * np.array([-math.sin(h), math.cos(h)]), h)
                if j == n_arc // 2 - 1:
                    marks.append(len(pts) - 1)
            heading -= beta_out
        p = p + L * t
    P, T = np.array(pts), np.array(tans)
    off = P + d * np.stack([-T[:, 1], T[:, 0]], 1)  # left normal = outside of clockwise bends
    cuts = [0] + marks + [len(P) - 1]
    seg = np.linalg.norm(np.diff(off, axis=0), axis=1)
    return [float(np.sum(seg[a:b])) for a, b in zip(cuts[:-1], cuts[1:])]


@pytest.mark.parametrize("d, rho", [(8.0, 1e-3), (8.0, 10.0), (-6.0, 10.0)])
def test_line_mapping_is_the_parallel_curve_length(d, rho):
    """Steiner's formula for parallel curves, checked numerically: the following line at offset d is longer
    than the joint line by d times the turning between the two split points, d (beta_a + beta_b)/2 per
    link, whatever the joints' rounding radius rho (on the inside, d < 0, a curve has a regular parallel
    only when rho > |d|: a line cannot fold sharply inside a joint)."""
    links, bends = [60.0, 40.0, 25.0, 20.0], [40.0, 55.0, 30.0]
    base = np.array(_offset_lengths(links, bends, 0.0, rho))
    numeric = np.array(_offset_lengths(links, bends, d, rho))
    closed = me.to_line(np.array([base]), np.array([bends]), "base", d)[0]
    np.testing.assert_allclose(numeric, closed, atol=1e-3)  # chords of the dense arcs
    if rho < 0.01:  # sharp joints: the joint line between the split points is the links themselves
        np.testing.assert_allclose(base, links, atol=1e-3)
    assert np.all(np.sign(closed - base) == np.sign(d))


def test_line_matrix_shapes_and_sums():
    for n, first in ((4, "base"), (3, "first_joint")):
        M = me.line_matrix(n, first)
        assert M.shape == (n, n - 1 if first == "base" else n)
        # every joint's arc is split in half between the two links that meet there; a thumb's first
        # link starts at the middle of its first joint, so only half of that arc is on a link
        np.testing.assert_allclose(M.sum(axis=0), 1.0 if first == "base" else [0.5] + [1.0] * (n - 1))


# ------------------------------------------------------------------------- the shipped recordings
@pytest.fixture(scope="module", params=MODELS, ids=ids)
def shipped(request):
    model = request.param
    rec = read_csv(SHIPPED[model.name], model.sensors)
    return model, rec, _targets(model, rec)


def test_shipped_recording_targets_match_the_model(shipped):
    """Issue 14: from the synthetic noisy recording, the targets match the known links and angles
    within 0.5 mm and 1 deg (the truth evaluated at the selected times)."""
    model, rec, mt = shipped
    L, B, T = sy.truth(model, mt.time_s)
    assert np.max(np.abs(mt.links_mm - L)) < 0.5
    assert np.max(np.abs(mt.bends_deg - B)) < 1.0
    if model.name == "thumb":
        assert np.max(np.abs(mt.twists_deg - T[:, None])) < 1.0
    # the shipped file is exactly what its header says made it
    again = sy.synthetic_recording(model)
    np.testing.assert_allclose(rec.points_mm, again.points_mm, atol=5e-4)  # written to 0.001 mm


def test_selection_is_equally_spaced_in_joint_angle_arc_length(shipped):
    model, rec, mt = shipped
    n = len(mt.time_s)
    np.testing.assert_allclose(mt.fraction, np.arange(1, n + 1) / n, atol=1e-12)
    # recompute the arc length independently: along the smoothed measures up to each selected time
    sm = mt.smoothed
    q = sm.bends_deg if sm.twist_deg is None else np.column_stack([sm.bends_deg, sm.twist_deg])
    i0 = int(np.searchsorted(rec.time_s, mt.stroke_s[0]))
    arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(q[i0:], axis=0), axis=1))])
    at = np.interp(mt.time_s, rec.time_s[i0:], arc)
    np.testing.assert_allclose(np.diff(np.concatenate([[0], at])), mt.arc_deg[-1] / n, rtol=1e-6)
    # and the selection means the same thing for the noise-free motion: truth's arc-length fractions
    _, B, T = sy.truth(model, np.linspace(mt.stroke_s[0], mt.stroke_s[1], 4001))
    qt = B if model.name != "thumb" else np.column_stack([B, T])
    arc_t = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(qt, axis=0), axis=1))])
    frac_t = np.interp(mt.time_s, np.linspace(mt.stroke_s[0], mt.stroke_s[1], 4001), arc_t) / arc_t[-1]
    np.testing.assert_allclose(frac_t, mt.fraction, atol=0.03)


def test_selection_of_an_opening_only_recording_runs_backwards():
    rec = sy.synthetic_recording(sy.INDEX)
    sl = slice(230, None)  # from the closed hold to the end: it only opens
    part = Recording(rec.time_s[sl], rec.sensors, rec.points_mm[sl])
    mt = targets_from_recording(part, 3)
    assert np.all(np.diff(mt.bends_deg.sum(axis=1)) > 0)  # open to closed
    assert mt.stroke_s[0] > mt.stroke_s[1]


# ------------------------------------------------------------------------- the reader's refusals
def _write(tmp_path, rows, header="time_s,sensor,x_mm,y_mm,z_mm"):
    p = tmp_path / "rec.csv"
    p.write_text("# test\n" + header + "\n" + "\n".join(rows) + "\n")
    return p


def _good_rows(n=8, sensors=FINGER_SENSORS):
    return [f"{0.01 * k:.2f},{s},{10.0 * j},{0.0},{0.0}" for k in range(n) for j, s in enumerate(sensors)]


@pytest.mark.parametrize("mutate, match", [
    (lambda r: [x for x in r if ",dip," not in x], "sensor\\(s\\) dip missing"),
    (lambda r: r[:5] + r[10:15] + r[5:10] + r[15:], "unsorted time"),
    (lambda r: r[:10] + r[5:10] + r[10:], "duplicated time"),
    (lambda r: [r[0].replace("0.0,0.0", "nan,0.0")] + r[1:], "not finite"),
    (lambda r: [r[0].replace(",0.0,0.0", ",abc,0.0")] + r[1:], "'abc' is not a number"),
    (lambda r: [r[0] + ",7"] + r[1:], "expected 5 fields"),
    (lambda r: [x for x in r if not (",tip," in x and x.startswith("0.03"))], "share their sample times"),
    (lambda r: r[:15], "needs at least 5"),
])
def test_reader_refuses_bad_recordings_naming_file_and_line(tmp_path, mutate, match):
    p = _write(tmp_path, mutate(_good_rows()))
    with pytest.raises(DesignFileError, match=match) as e:
        read_csv(p)
    assert "rec.csv" in str(e.value)


def test_reader_refuses_a_wrong_header_and_lists_ignored_sensors(tmp_path):
    with pytest.raises(DesignFileError, match="header must be"):
        read_csv(_write(tmp_path, _good_rows(), header="t,sensor,x,y,z"))
    rows = _good_rows() + [f"{0.01 * k:.2f},thumb_tip,1,2,3" for k in range(8)]
    rec = read_csv(_write(tmp_path, rows))
    assert rec.ignored == ("thumb_tip",) and rec.points_mm.shape == (8, 5, 3)


def test_write_then_read_round_trip(tmp_path):
    rec = sy.synthetic_recording(sy.THUMB)
    back = read_csv(write_csv(rec, tmp_path / "t.csv", ["a comment"]), THUMB_SENSORS)
    np.testing.assert_allclose(back.points_mm, rec.points_mm, atol=5e-4)
    np.testing.assert_allclose(back.time_s, rec.time_s, atol=5e-7)


# ------------------------------------------------------------------------- the design-file table
def test_target_table_loads_into_the_design_file_unchanged(shipped, tmp_path):
    from softjax.actuator import designfile

    model, rec, mt = shipped
    design = DESIGNS / ("thumb.toml" if model.name == "thumb" else "index_finger.toml")
    table = tf.target_table(mt, "recording", model.name)
    merged = tf.with_target_set(design, table, "recording")
    p = tmp_path / design.name
    p.write_text(merged)
    designfile.load(p)  # raises on any fault
    raw = designfile.read_toml(p)["target_sets"]["recording"]
    np.testing.assert_allclose(raw["link_lengths_mm"], mt.links_mm, atol=0.005 + 1e-12)
    np.testing.assert_allclose(raw["bend_angles_deg"], mt.bends_deg, atol=0.005 + 1e-12)
    assert "sha256" in raw["provenance"] and rec.sha256[:16] in raw["provenance"]
    with pytest.raises(DesignFileError, match="already has"):
        tf.with_target_set(p, table, "recording")


def test_targets_json_carries_the_table_numbers(shipped):
    """targets.json (softjax.reports.targets.build) and targets.toml (target_table) are two views of one
    MotionTargets: the JSON holds its arrays to 6 decimals, the TOML the same numbers to 2."""
    from softjax.io.toml import tomllib  # the standard library's, or tomli on Python 3.10
    from softjax.reports import targets as targets_report

    model, rec, mt = shipped
    doc = targets_report.build(mt)
    assert doc["schema"] == targets_report.SCHEMA == "softjax.motion-targets/1"
    table = tomllib.loads(tf.target_table(mt, "recording", model.name))["target_sets"]["recording"]
    for key, arr in (("link_lengths_mm", mt.links_mm), ("bend_angles_deg", mt.bends_deg),
                     ("twist_angles_deg", mt.twists_deg)):
        if arr is None:
            assert doc[key] is None and key not in table
            continue
        np.testing.assert_allclose(doc[key], arr, atol=5e-7 + 1e-12)
        np.testing.assert_allclose(table[key], doc[key], atol=0.005 + 1e-9)
    sel = doc["selection"]
    np.testing.assert_allclose(sel["time_s"], mt.time_s, atol=5e-7 + 1e-12)
    np.testing.assert_allclose(sel["fraction"], np.arange(1, len(mt.time_s) + 1) / len(mt.time_s), atol=1e-6)
    assert doc["recording"]["samples"] == len(rec.time_s) and doc["recording"]["sha256"] == rec.sha256


def test_a_table_that_does_not_fit_the_layout_is_refused():
    rec = read_csv(SHIPPED["thumb"], THUMB_SENSORS)
    mt = _targets(sy.THUMB, rec)
    with pytest.raises(DesignFileError, match="link_lengths_mm"):
        tf.with_target_set(DESIGNS / "index_finger.toml", tf.target_table(mt, "thumbs", "thumb"), "thumbs")


# ------------------------------------------------------------------------- the command
def test_cli_targets_writes_a_complete_set(tmp_path, capsys):
    from softjax.cli import main

    out = tmp_path / "t"
    rc = main(["targets", str(SHIPPED["index"]), "--finger", "index", "--configurations", "4",
               "--design", str(DESIGNS / "index_finger.toml"), "--out", str(out), "--no-plots"])
    assert rc == 0
    assert sorted(p.name for p in out.iterdir()) == ["index_finger.toml", "targets.json", "targets.toml"]
    js = json.loads((out / "targets.json").read_text())
    assert js["schema"] == "softjax.motion-targets/1" and len(js["link_lengths_mm"]) == 4
    assert "softjax design" in capsys.readouterr().out


def test_cli_targets_bad_input_is_one_line_exit_2(tmp_path, capsys):
    from softjax.cli import main

    rc = main(["targets", str(SHIPPED["thumb"]), "--finger", "index", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "pip" in err and "missing" in err
    assert not (tmp_path / "x").exists()
