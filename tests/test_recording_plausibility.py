"""``softjax targets`` refuses recordings made of valid numbers that do not describe a hand ("nothing
silent"): a tracker glitch, a units mistake, a corrupt coordinate, coincident sensors. Each bad
recording is the shipped one with one change; each must exit 2 with one line naming the file, the
line(s), the sensor(s) and what is wrong, and write nothing. The clean recordings still give the
library's targets."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from softjax.core import defaults
from softjax.core.errors import DesignFileError
from softjax.motion import read_csv, targets_from_recording
from softjax.motion import recording as rc

ROOT = Path(__file__).resolve().parents[1]
DESIGNS = ROOT / "designs"
INDEX = DESIGNS / "index_finger_recording.csv"
THUMB = DESIGNS / "thumb_recording.csv"
HOLD_T, STROKE_T = "0.200000", "1.500000"  # in the open hold / inside the closing stroke (0.5-2.0 s)


@pytest.fixture(autouse=True)
def _in_process(monkeypatch):
    import softjax.io.outputs as outputs

    monkeypatch.setattr(outputs, "install_interrupt_handler", lambda *a, **k: None)


def _variant(tmp_path, edit):
    """The shipped index recording with ``edit(cells) -> cells`` applied to every data row; returns the
    new file and the line numbers (1-based) of the rows ``edit`` changed."""
    lines, changed = [], []
    for n, line in enumerate(INDEX.read_text().splitlines(), start=1):
        if not line.startswith(("#", "time_s")):
            new = ",".join(edit(line.split(",")))
            if new != line:
                changed.append(n)
            line = new
        lines.append(line)
    p = tmp_path / "bad.csv"
    p.write_text("\n".join(lines) + "\n")
    return p, changed


def _tip_jump(t):
    def edit(c):
        return [c[0], c[1], f"{float(c[2]) + 1000.0:.3f}", *c[3:]] if c[:2] == [t, "tip"] else c
    return edit


def _huge_y(t):
    def edit(c):
        return [c[0], c[1], c[2], "1e300", c[4]] if c[:2] == [t, "pip"] else c
    return edit


def _times_1e6(c):
    return c[:2] + [f"{float(v) * 1e6:.6g}" for v in c[2:]]


def _zeros(c):
    return c[:2] + ["0", "0", "0"]


def _run(argv, capsys):
    from softjax.cli import main

    rc_ = main(argv + ["--no-cache"])
    cap = capsys.readouterr()
    return rc_, cap.err.strip().splitlines()


CASES = [  # id, edit, needles in the error line ({line} the first changed line, {next} the one after)
    ("glitch-in-hold", _tip_jump(HOLD_T),
     ["lines {prev} and {line}", "link dip-tip", "time_s = 0.2", "1024.01 mm", "26.02 mm", "glitch",
      "at most 5.20 mm"]),
    ("glitch-in-stroke", _tip_jump(STROKE_T),
     ["lines {prev} and {line}", "link dip-tip", "time_s = 1.5", "26.02 mm", "glitch"]),
    ("units-1e6", _times_1e6,
     ["link wrist-mcp", "8.89802e+07 mm", "time_s = 0", f"{defaults.MAX_LENGTH_MM:g} mm",
      "units mistake", "x_mm"]),
    ("huge-in-hold", _huge_y(HOLD_T), ["line {line}:", "y_mm = 1e+300", "sensor 'pip'", "time_s = 0.2",
                                       "finite"]),
    ("huge-in-stroke", _huge_y(STROKE_T), ["line {line}:", "y_mm = 1e+300", "sensor 'pip'", "time_s = 1.5"]),
    ("all-zeros", _zeros, ["link wrist-mcp", "is 0 mm", "coincident sensors", "time_s = 0"]),
]


@pytest.mark.parametrize("edit,needles", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_implausible_recording_is_refused_in_one_line(tmp_path, capsys, edit, needles):
    bad, changed = _variant(tmp_path, edit)
    out = tmp_path / "out"
    code, err = _run(["targets", str(bad), "--finger", "index", "--configurations", "4",
                      "--design", str(DESIGNS / "index_finger.toml"), "--out", str(out), "--no-plots"],
                     capsys)
    assert code == 2, err
    assert len(err) == 1, err  # one line, no warning, no traceback
    line = err[0]
    assert line.startswith(f"softjax targets: error: {bad}: "), line
    for n in needles:
        n = n.format(line=changed[0], prev=changed[0] - 1)
        assert n in line, (n, line)
    assert not out.exists()  # nothing written


def test_check_plausible_covers_recordings_made_in_code():
    rec = read_csv(INDEX)
    p = rec.points_mm.copy()
    p[20, 4, 0] += 1000.0
    with pytest.raises(DesignFileError, match="sample 20: link dip-tip"):
        targets_from_recording(rec._replace(points_mm=p))
    p[20, 4, 0] = np.nan
    with pytest.raises(DesignFileError, match="sample 20: x_mm = nan"):
        targets_from_recording(rec._replace(points_mm=p))


def test_tolerance_allows_noise_and_skin_motion_below_it(tmp_path):
    """A link 15 % longer in one sample (below LINK_TOLERANCE) is accepted; 25 % is refused."""
    rec = read_csv(INDEX)
    assert rc.LINK_TOLERANCE == pytest.approx(0.20)
    for factor, ok in ((1.15, True), (1.25, False)):
        p = rec.points_mm.copy()
        seg = p[20, 4] - p[20, 3]
        p[20, 4] = p[20, 3] + factor * seg * (26.02 / np.linalg.norm(seg))
        if ok:
            rc.check_plausible(rec._replace(points_mm=p))
        else:
            with pytest.raises(DesignFileError, match="link dip-tip"):
                rc.check_plausible(rec._replace(points_mm=p))


@pytest.mark.parametrize("digit,path,design", [("index", INDEX, "index_finger.toml"),
                                                ("thumb", THUMB, "thumb.toml")])
def test_clean_recordings_still_give_the_library_targets(tmp_path, capsys, digit, path, design):
    thumb = digit == "thumb"
    rec = read_csv(path, rc.DIGITS[digit])
    mt = targets_from_recording(rec, 4, "first_joint" if thumb else "base", thumb)
    out = tmp_path / "out"
    code, err = _run(["targets", str(path), "--finger", digit, "--configurations", "4",
                      "--design", str(DESIGNS / design), "--out", str(out), "--no-plots"], capsys)
    assert code == 0, err
    js = json.loads((out / "targets.json").read_text())
    np.testing.assert_allclose(js["link_lengths_mm"], mt.links_mm, atol=1e-6)
    np.testing.assert_allclose(js["bend_angles_deg"], mt.bends_deg, atol=1e-6)
    if thumb:
        np.testing.assert_allclose(js["twist_angles_deg"], mt.twists_deg, atol=1e-6)
    assert js["recording"]["sha256"] == rec.sha256
    # sanity against the synthetic truth (index links 89, 46, 27, 26 mm; thumb 42.5, 34, 28 mm)
    truth = [42.5, 34.0, 28.0] if thumb else [89.0, 46.0, 27.0, 26.0]
    np.testing.assert_allclose(mt.joint_links_mm, np.broadcast_to(truth, mt.joint_links_mm.shape), atol=0.5)


# ------------------------------------------------------------------ a glitch that keeps the link's length
def _swung(rec, k, deg=60.0):
    """``rec`` with the tip swung about the DIP sensor by ``deg`` in sample ``k`` (the DIP-tip link keeps
    its length, so only its turn rate shows the glitch)."""
    p = rec.points_mm.copy()
    d = p[k, 4] - p[k, 3]
    n = np.cross(d, p[k, 3] - p[k, 2])
    n /= np.linalg.norm(n)
    th = np.radians(deg)
    p[k, 4] = p[k, 3] + d * np.cos(th) + np.cross(n, d) * np.sin(th) + n * np.dot(n, d) * (1 - np.cos(th))
    return rec._replace(points_mm=p)


def _write(tmp_path, rec, name="swung.csv"):
    path = tmp_path / name
    rc.write_csv(rec, path)
    return path


@pytest.mark.parametrize("k,t", [(20, 0.2), (150, 1.5)], ids=["in-hold", "in-stroke"])
def test_a_length_keeping_swing_is_refused_at_its_time_and_sensor(tmp_path, capsys, k, t):
    path = _write(tmp_path, _swung(read_csv(INDEX), k))
    out = tmp_path / "out"
    code, err = _run(["targets", str(path), "--out", str(out), "--no-plots"], capsys)
    assert code == 2 and len(err) == 1, err
    line = err[0]
    for n in ("link dip-tip turns", f"and {t:g} (", "deg/s", f"at most {rc.MAX_LINK_TURN_DEG_S:g} deg/s",
              "sensor 'dip' or 'tip'", "--drop-outliers"):
        assert n in line, (n, line)
    assert not out.exists()


def test_shipped_recordings_turn_well_below_the_limit():
    for path, sensors in ((INDEX, rc.FINGER_SENSORS), (THUMB, rc.THUMB_SENSORS)):
        rec = read_csv(path, sensors)
        rate, _ = rc._turn_rates(rec.points_mm, rec.time_s)
        assert rate.max() < rc.MAX_LINK_TURN_DEG_S / 5
        assert rc.find_outliers(rec) == []


def test_drop_outliers_finds_each_glitch_at_its_time_and_sensor_and_keeps_the_targets(tmp_path, capsys):
    rec = read_csv(INDEX)
    p = _swung(rec, 20).points_mm
    p[60, 2, 1] += 500.0  # the PIP sensor 0.5 m off in one sample (two links off)
    p[210, 4, 0] = 1e300  # a corrupt coordinate of the tip
    path = _write(tmp_path, rec._replace(points_mm=p))
    clean = read_csv(path, drop_outliers=True)
    assert [(o.index, o.time_s, o.sensors) for o in clean.dropped] == [
        (20, 0.2, ("dip", "tip")), (60, 0.6, ("mcp", "pip")), (210, 2.1, ("tip",))], clean.dropped
    assert len(clean.time_s) == len(rec.time_s) - 3
    out = tmp_path / "out"
    code, err = _run(["targets", str(path), "--drop-outliers", "--out", str(out), "--no-plots"], capsys)
    assert code == 0, err
    js = json.loads((out / "targets.json").read_text())
    assert [d["time_s"] for d in js["recording"]["dropped_samples"]] == [0.2, 0.6, 2.1]
    assert "3 outlier samples dropped: 0.200 s (link dip-tip turns" in (out / "targets.toml").read_text()
    # three samples of 471 dropped outside the closing stroke's configurations: the targets barely move
    mt = targets_from_recording(rec, 4)
    np.testing.assert_allclose(js["link_lengths_mm"], mt.links_mm, atol=0.05)
    np.testing.assert_allclose(js["bend_angles_deg"], mt.bends_deg, atol=0.2)


def test_drop_outliers_does_not_excuse_a_units_mistake_and_drops_nothing_from_a_clean_recording(tmp_path):
    bad, _ = _variant(tmp_path, _times_1e6)
    with pytest.raises(DesignFileError, match="units mistake"):
        read_csv(bad, drop_outliers=True)
    clean = read_csv(INDEX, drop_outliers=True)
    assert clean.dropped == () and np.array_equal(clean.points_mm, read_csv(INDEX).points_mm)
