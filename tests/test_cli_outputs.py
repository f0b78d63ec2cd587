"""The command line checks --out and its counts before any work and writes its outputs as whole sets.

* ``--out`` an existing file, under a file, or unwritable -> exit 2 at once, one line naming --out;
  an existing folder holding files the command does not write is refused, not deleted;
* ``--starts 0``, ``--max-iter -1``, ``--chunk 0`` -> argparse errors naming the option (exit 2);
* ``softjax map`` writes only inside --out (a folder; default ``out/map_<name>``), replaces a previous
  set as a whole, and its files are mode 0644 under umask 022;
* :func:`softjax.plots.save_map` writes each file atomically: a writer that fails half-way leaves the
  previous file (or nothing) and no temporary file.
"""

from __future__ import annotations

import json
import os
import stat
import time
from pathlib import Path

import numpy as np
import pytest

from softjax import cli, plots
from softjax.maps import sweeps

ROOT = Path(__file__).resolve().parents[1]
DESIGN = str(ROOT / "designs" / "index_finger.toml")
GLOVE = str(ROOT / "designs" / "glove.toml")


@pytest.fixture(autouse=True)
def _no_process_handler(monkeypatch):
    """In-process runs: keep pytest's own Ctrl-C (the command line's handler is for a real process)."""
    import softjax.io.outputs as outputs

    monkeypatch.setattr(outputs, "install_interrupt_handler", lambda *a, **k: None)


@pytest.fixture
def umask022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def _fails(capsys, argv, *needles, code=2, seconds=5.0):
    """Run ``softjax argv`` in-process: exit ``code`` within ``seconds``, one stderr line with needles."""
    t0 = time.perf_counter()
    try:
        rc = cli.main(argv)
    except SystemExit as exc:  # argparse
        rc = exc.code
    dt = time.perf_counter() - t0
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == code, (rc, err)
    assert dt < seconds, f"took {dt:.1f} s: the check must come before any work"
    line = err[-1]
    assert line.startswith(f"softjax {argv[0]}: error: "), err
    for n in needles:
        assert n in line, (n, line)
    return line


def test_out_an_existing_file_is_refused_before_work(tmp_path, capsys):
    f = tmp_path / "notes.txt"
    f.write_text("keep me")
    for argv in (["design", DESIGN], ["glove", GLOVE], ["map", "bending"], ["demo"]):
        line = _fails(capsys, [*argv, "--out", str(f), "--no-cache"], "--out", str(f), "existing file")
        assert len(line.splitlines()) == 1
    assert f.read_text() == "keep me"


def test_out_under_a_file_or_unwritable_is_refused(tmp_path, capsys):
    f = tmp_path / "somefile"
    f.write_text("")
    _fails(capsys, ["design", DESIGN, "--out", str(f / "sub"), "--no-cache"], "--out",
           "is a file, not a folder")
    _fails(capsys, ["map", "twist", "--out", str(f / "a" / "b"), "--no-cache"], "--out", "not a folder")
    if os.geteuid() == 0:
        return  # root writes anywhere: the permission case cannot be shown
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        _fails(capsys, ["glove", GLOVE, "--out", str(ro / "g"), "--no-cache"], "--out", "permission denied")
    finally:
        ro.chmod(0o755)


def test_out_folder_with_other_files_is_refused_not_deleted(tmp_path, capsys, monkeypatch):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    (out / "recipe.json").write_text("{}")
    _fails(capsys, ["design", DESIGN, "--out", str(out), "--no-cache"], "--out", "thesis.tex",
           "replaced as a whole")
    assert (out / "thesis.tex").read_text() == "years of work"
    monkeypatch.chdir(tmp_path)
    _fails(capsys, ["demo", "--out", ".", "--no-cache"], "--out", "current folder")
    _fails(capsys, ["demo", "--out", "..", "--no-cache"], "--out", "current folder")


@pytest.mark.parametrize("argv, option, allowed, got", [
    (["design", DESIGN, "--out", "o", "--starts", "0"], "--starts", "an integer in [1, 1000]", "got 0"),
    (["design", DESIGN, "--out", "o", "--starts", "-2"], "--starts", "an integer in [1, 1000]", "got -2"),
    (["design", DESIGN, "--out", "o", "--max-iter", "-1"], "--max-iter", "an integer in [1, 1000000]",
     "got -1"),
    (["map", "extension", "--chunk", "0"], "--chunk", "a positive integer", "got 0"),
])
def test_counts_must_be_positive(capsys, argv, option, allowed, got):
    line = _fails(capsys, argv, f"argument {option}: {option} must be {allowed}", got)
    assert line.endswith(got)


def test_design_owns_the_fabrication_drawing_and_parses_whole_fibres():
    from softjax.cli import design as cli_design

    assert {"fabrication.png", "fabrication.svg", "recipe.json"} <= set(cli_design.OWNS)
    p = cli.build_parser()
    a = p.parse_args(["design", DESIGN, "--out", "o", "--whole-fibres"])
    b = p.parse_args(["design", DESIGN, "--out", "o"])
    assert a.whole_fibres is True and b.whole_fibres is None  # None: the file's [materials] whole_fibres


def test_counts_reach_the_run_unchanged():
    """``--starts 1`` is one start and ``--max-iter 1`` one iteration (no ``x or default``)."""
    p = cli.build_parser()
    a = p.parse_args(["design", DESIGN, "--out", "o", "--starts", "1", "--max-iter", "1"])
    assert (a.starts, a.max_iter) == (1, 1)
    a = p.parse_args(["design", DESIGN, "--out", "o"])
    assert (a.starts, a.max_iter) == (None, None)  # the file's values apply
    assert p.parse_args(["map", "twist", "--chunk", "7"]).chunk == 7


def test_map_writes_only_inside_out_as_one_set(tmp_path, monkeypatch, capsys, umask022):
    monkeypatch.chdir(tmp_path)
    argv = ["map", "bending", "--x", "5", "45", "3", "--y", "0", "60", "3", "--quiet", "--no-cache"]
    assert cli.main([*argv, "--out", "maps/b", "--data", "csv"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["maps"]
    assert sorted(p.name for p in (tmp_path / "maps").iterdir()) == ["b"]
    out = tmp_path / "maps" / "b"
    assert sorted(p.name for p in out.iterdir()) == ["map_bending.csv", "map_bending.png"]
    rows = np.genfromtxt(out / "map_bending.csv", delimiter=",", names=True)
    assert rows.size == 9 and np.all(np.isfinite(rows["kappa"]))
    assert np.all(rows["kappa"][rows["pressure"] == 0.0] == 0.0)  # no pressure, no bend
    for p in out.iterdir():
        assert stat.S_IMODE(p.stat().st_mode) == 0o644, p
    assert stat.S_IMODE(out.stat().st_mode) == 0o755
    # a second run replaces the set as a whole (the CSV of the first run does not survive)
    assert cli.main([*argv, "--out", "maps/b", "--data", "npz"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["map_bending.npz", "map_bending.png"]
    back = plots.load_map(out / "map_bending.npz")
    np.testing.assert_allclose(back.outputs["kappa"].ravel(), rows["kappa"], rtol=1e-11)
    # the default --out is out/map_<name> under the current folder
    assert cli.main(argv) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["maps", "out"]
    assert sorted(p.name for p in (tmp_path / "out" / "map_bending").iterdir()) == [
        "map_bending.npz", "map_bending.png"]
    text = capsys.readouterr().out
    assert str(tmp_path / "out" / "map_bending" / "map_bending.png") in text


def test_glove_with_a_bad_file_creates_no_folder(tmp_path, capsys):
    bad = tmp_path / "g.toml"
    bad.write_text('name = "x"\n')
    out = tmp_path / "sub" / "g"
    assert cli.main(["glove", str(bad), "--out", str(out), "--no-cache"]) == 2
    assert "g.toml" in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / "sub").exists()


def _synthetic():
    x, y = np.linspace(10.0, 50.0, 5), np.linspace(0.0, 40.0, 4)
    tau = np.outer(np.cos(np.deg2rad(x)), y)
    return sweeps.finalize("alpha", "pressure", x, y, {"tau": tau}, np.isfinite(tau))


def test_save_map_is_atomic_per_file(tmp_path, monkeypatch, umask022):
    res = _synthetic()
    files = plots.save_map(res, None, tmp_path / "d", "m", data="csv")
    assert files == {"csv": str(tmp_path / "d" / "m.csv")}
    good = Path(files["csv"]).read_bytes()
    assert stat.S_IMODE(Path(files["csv"]).stat().st_mode) == 0o644

    import softjax.plots.maps as pm

    calls = []

    def broken(cols, fh):  # writes half the rows, then the user presses Ctrl-C
        fh.write(b"x,y\n1,2\n")
        calls.append(1)
        raise KeyboardInterrupt

    monkeypatch.setattr(pm, "_write_csv", broken)
    with pytest.raises(KeyboardInterrupt):
        plots.save_map(res, None, tmp_path / "d", "m", data="csv")
    with pytest.raises(KeyboardInterrupt):
        plots.save_map(res, None, tmp_path / "e", "m", data="csv")
    assert calls == [1, 1]
    assert Path(files["csv"]).read_bytes() == good  # the previous file, whole
    assert sorted(p.name for p in (tmp_path / "d").iterdir()) == ["m.csv"]  # no temporary left
    assert list((tmp_path / "e").iterdir()) == []  # nothing at the final path
    with pytest.raises(ValueError, match="plain file name"):
        plots.save_map(res, None, tmp_path, "sub/m")


def test_json_outputs_have_ordinary_permissions(tmp_path, umask022):
    from softjax.io.jsonio import write_json

    p = write_json({"a": 1.5}, tmp_path / "recipe.json")
    assert json.loads(p.read_text()) == {"a": 1.5}
    assert stat.S_IMODE(p.stat().st_mode) == 0o644
