"""Plausible-looking but wrong command lines are refused before any work, not run into masked maps.

Each refused case runs ``softjax.cli.main`` in-process (as the CLI cases of ``tests/test_bad_input.py``)
and must exit 2 with one line on stderr naming the option, the offending value and the allowed range,
with nothing written to ``--out``. Each fix has a positive case next to it: a valid nearby input that
still runs (tiny grids) and prints a sensible ``RESULT:`` line.
"""

import re
from pathlib import Path

import numpy as np
import pytest

from softjax import cli
from softjax.actuator.designfile import MATERIALS, TOLERANCES
from softjax.cli import map as map_cli
from softjax.maps import MODELS, sweep_map

INDEX = str(Path(__file__).resolve().parents[1] / "designs" / "index_finger.toml")
TINY = ["--y", "0", "20", "2", "--quiet"]


@pytest.fixture
def cli_tmp(tmp_path, monkeypatch):
    import softjax.io.outputs as outputs

    monkeypatch.setattr(outputs, "install_interrupt_handler", lambda *a, **k: None)  # in-process
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _refused(capsys, argv, out, needles):
    """``softjax argv`` exits 2 with one stderr line holding every needle; nothing in ``out``."""
    capsys.readouterr()
    parsed = True
    try:
        rc = cli.main(argv)
    except SystemExit as exc:  # argparse errors: the usage, then the one error line
        rc, parsed = exc.code, False
    cap = capsys.readouterr()
    err = [ln for ln in cap.err.splitlines() if ln.strip()]
    assert rc == 2, (rc, err)
    assert not parsed or len(err) == 1, err  # one line, no traceback
    line = err[-1]
    assert line.startswith(f"softjax {argv[0]}: error: "), line
    for n in needles:
        assert n in line, (n, line)
    assert not cap.out.strip(), cap.out  # refused before any work: no progress, no RESULT
    assert not out.exists()
    return line


def _ran(capsys, argv):
    """``softjax argv`` exits 0; returns its RESULT line."""
    capsys.readouterr()
    rc = cli.main(argv)
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.strip()]
    assert rc == 0, lines[-5:]
    assert lines[-1].startswith("RESULT: "), lines[-1]
    return lines[-1]


def _ok_cells(line):
    m = re.search(r"over the (\d+) of (\d+) ok cells", line)
    assert m, line
    return int(m.group(1)), int(m.group(2))


# ------------------------------------------------------------------ 1. the swept range is a valid design
@pytest.mark.parametrize("argv,needles", [
    (["--model", "bending", "--xparam", "Ro", "--x", "1", "5", "4", "--y", "0", "40", "4"],
     ["--x", "Ro = 1 mm", "low end", "bending", "Ro > Ri", "Ri = 6.35 mm"]),
    (["--model", "bending", "--xparam", "Ri", "--x", "4", "10", "2"],  # the swept Ri passes the fixed Ro
     ["--x", "Ri = 10 mm", "high end", "Ro = 8.35 mm", "Ro > Ri"]),
    (["--model", "bending", "--xparam", "Ri", "--x", "4", "8", "2", "--yparam", "Ro", "--y", "7", "9", "2",
      "--pressure", "20"], ["--x and --y", "Ri = 8 mm with Ro = 7 mm", "corner", "Ro > Ri"]),
    (["--model", "tube", "--xparam", "Ri", "--x", "4", "2000", "2"],
     ["--x", "Ri = 2000 mm", "tube", "allowed range (0, 1000] mm"]),
    (["--model", "tube", "--xparam", "bogus", "--x", "1", "2", "2"],
     ["--xparam bogus", "allowed: pressure, alpha, Ri, wall, mu, E, fibre_density"]),
], ids=["Ro-below-Ri", "Ri-past-Ro", "Ri-x-Ro-corner", "Ri-too-large", "unknown-xparam"])
def test_custom_map_refuses_a_range_the_model_refuses(cli_tmp, capsys, argv, needles):
    out = cli_tmp / "o"
    _refused(capsys, ["map", "custom", *argv, "--out", str(out)], out, needles)


def test_custom_map_valid_Ro_range_still_runs(cli_tmp, capsys):
    out = cli_tmp / "o"
    line = _ran(capsys, ["map", "custom", "--model", "bending", "--xparam", "Ro", "--x", "7", "9", "2",
                         *TINY, "--out", str(out)])
    assert line.startswith("RESULT: kappa from ") and "Ro 7..9 mm x pressure 0..20 kPa" in line, line
    k, n = _ok_cells(line)
    assert n == 4 and k >= 2, line  # the cells at 0 kPa at least are ok
    with np.load(out / "map_bending_Ro_pressure.npz") as z:
        assert np.nanmax(z["kappa"]) > 0


def test_every_sweepable_parameter_has_its_make_params_keyword():
    for name, m in MODELS.items():
        assert {k for (mo, k) in map_cli.MAKE_PARAMS_KEY if mo == name} == set(m.SWEEPABLE), name


# ------------------------------------------------------------------ 2. fibre density: the design files' cap
def test_custom_map_refuses_fibre_density_past_the_design_file_cap(cli_tmp, capsys):
    out = cli_tmp / "o"
    cap = MATERIALS["fibre_density"].hi
    line = _refused(capsys, ["map", "custom", "--model", "tube", "--xparam", "fibre_density",
                             "--x", "0", "1e9", "4", "--out", str(out)], out,
                    ["--x", "fibre_density = 1e+09", f"[0, {cap:g}]"])
    assert "design file" in line


def test_custom_map_fibre_density_at_the_cap_still_runs(cli_tmp, capsys):
    out = cli_tmp / "o"
    cap = MATERIALS["fibre_density"].hi
    line = _ran(capsys, ["map", "custom", "--model", "tube", "--xparam", "fibre_density", "--x", "13",
                         f"{cap:g}", "2", "--output", "lambda_z", *TINY, "--out", str(out)])
    assert f"fibre_density 13..{cap:g} (dimensionless)" in line, line
    k, n = _ok_cells(line)
    assert n == 4 and k >= 2, line
    with np.load(out / "map_tube_fibre_density_pressure.npz") as z:
        lz = z["lambda_z"]
        assert np.all(np.isfinite(lz[:, 0])) and np.allclose(lz[:, 0], 1.0)  # unloaded at 0 kPa


# ------------------------------------------------------------------ 3. options the model does not take
@pytest.mark.parametrize("argv,needles", [
    (["custom", "--model", "textile", "--xparam", "width", "--x", "10", "20", "2", "--alpha", "30"],
     ["--alpha 30", "textile model", "tube and bending"]),
    (["custom", "--model", "tube", "--xparam", "Ri", "--x", "5", "7", "2", "--Ro", "9"],
     ["--Ro 9", "tube model", "bending model only"]),
    (["custom", "--model", "bending", "--xparam", "Ri", "--x", "5", "7", "2", "--definition", "energy"],
     ["--definition energy", "bending model", "textile model only"]),
    (["textile", "--elastomer", "Dragon Skin 10"], ["--elastomer Dragon Skin 10", "textile map", "tube"]),
    (["extension", "--model", "bending"], ["--model bending", "custom map"]),
    (["twist", "--pressure", "30"], ["--pressure 30 kPa", "no axis is the pressure"]),
], ids=["textile-alpha", "tube-Ro", "bending-definition", "textile-elastomer", "standard-model",
        "pressure-axis"])
def test_map_refuses_an_option_its_model_ignores(cli_tmp, capsys, argv, needles):
    out = cli_tmp / "o"
    _refused(capsys, ["map", *argv, "--out", str(out)], out, needles)


def test_an_option_the_model_takes_still_runs(cli_tmp, capsys):
    out = cli_tmp / "o"
    line = _ran(capsys, ["map", "custom", "--model", "tube", "--xparam", "Ri", "--x", "6", "7", "2",
                         "--alpha", "30", "-30", "--output", "lambda_z", *TINY, "--out", str(out)])
    assert line.startswith("RESULT: lambda_z from ") and "Ri 6..7 mm" in line, line
    with np.load(out / "map_tube_Ri_pressure.npz") as z:
        assert np.nanmax(z["lambda_z"]) > 1.0  # +-30 deg (near the hoop) extends under pressure


# ------------------------------------------------------------------ 4. "> 0" prints as (0, ...), not 4.9e-324
@pytest.mark.parametrize("model,name,values,interval", [
    ("tube", "Ri", [-1.0, 2.0], "(0, inf) mm"), ("tube", "wall", [0.0, 2.0], "(0, inf) mm"),
    ("textile", "width", [0.0, 3.0], "(0, inf) mm"), ("bending", "mu", [-5.0, 78.0], "(0, inf) kPa"),
    ("bending", "phi_bar", [10.0, 90.0], "(0, 90) deg"),
])
def test_sweep_map_prints_an_open_bound(model, name, values, interval):
    with pytest.raises(ValueError) as e:
        sweep_map(model, (name, values), ("pressure", [0.0, 1.0]))
    msg = str(e.value)
    assert f"allowed range {interval}" in msg and "e-324" not in msg and "89.99" not in msg, msg


def test_cli_negative_and_zero_ranges_print_open_bounds(cli_tmp, capsys):
    out = cli_tmp / "o"
    for lo, val in (("-1", "wall = -1 mm"), ("0", "wall = 0 mm")):
        line = _refused(capsys, ["map", "custom", "--model", "tube", "--xparam", "wall", "--x", lo, "3", "2",
                                 "--out", str(out)], out, ["--x", val, "(0, 1000] mm"])
        assert "e-324" not in line


def test_a_small_positive_wall_still_runs(cli_tmp, capsys):
    out = cli_tmp / "o"
    line = _ran(capsys, ["map", "custom", "--model", "tube", "--xparam", "wall", "--x", "0.5", "2", "2",
                         "--output", "ro", *TINY, "--out", str(out)])
    assert line.startswith("RESULT: ro from ") and "wall 0.5..2 mm" in line, line
    lo, hi = map(float, re.search(r"ro from (\S+) to (\S+) mm", line).groups())
    assert 6.35 < lo < hi  # ro > Ri = 6.35 mm


# ------------------------------------------------------------------ 5. tolerance --samples / --seed caps
@pytest.mark.parametrize("argv,needles", [
    (["--samples", "1000000000"], ["--samples", "1000000000", "[10, 1000000]"]),
    (["--samples", "9"], ["--samples", "got 9", "[10, 1000000]"]),
    (["--seed", str(2**63)], ["--seed", str(2**63), f"[0, {2**63})"]),
    (["--seed", "-1"], ["--seed", "got -1", f"[0, {2**63})"]),
], ids=["samples-huge", "samples-few", "seed-huge", "seed-negative"])
def test_tolerance_refuses_counts_past_the_design_file_caps(cli_tmp, capsys, argv, needles):
    out = cli_tmp / "o"
    _refused(capsys, ["tolerance", INDEX, "--out", str(out), *argv], out, needles)


def test_tolerance_caps_are_the_design_files():
    p = cli.build_parser()
    cap = int(TOLERANCES["samples"].hi)
    args = p.parse_args(["tolerance", INDEX, "--out", "o", "--samples", str(cap), "--seed", str(2**63 - 1)])
    assert args.samples == cap and args.seed == 2**63 - 1


def test_tolerance_with_few_samples_still_runs(cli_tmp, capsys):
    out = cli_tmp / "o"
    line = _ran(capsys, ["tolerance", INDEX, "--out", str(out), "--samples", "10", "--seed", "3",
                         "--no-plots", "--quiet"])
    assert re.search(r"; \d+ of 10 Monte Carlo samples feasible", line), line
    assert (out / "tolerance.json").is_file()


# ------------------------------------------------------------------ 6. design --starts / --max-iter caps
@pytest.mark.parametrize("argv,needles", [
    (["--starts", "5000"], ["--starts", "got 5000", "[1, 1000]"]),
    (["--starts", "0"], ["--starts", "got 0", "[1, 1000]"]),
    (["--max-iter", "10000000"], ["--max-iter", "got 10000000", "[1, 1000000]"]),
], ids=["starts-huge", "starts-zero", "max-iter-huge"])
def test_design_refuses_counts_past_the_design_file_caps(cli_tmp, capsys, argv, needles):
    out = cli_tmp / "o"
    _refused(capsys, ["design", INDEX, "--out", str(out), *argv], out, needles)


def test_design_caps_are_the_design_files():
    from softjax.actuator.designfile import OPTIMISER

    p = cli.build_parser()
    st, it = int(OPTIMISER["starts"].hi), int(OPTIMISER["max_iter"].hi)
    args = p.parse_args(["design", INDEX, "--out", "o", "--starts", str(st), "--max-iter", str(it)])
    assert (args.starts, args.max_iter) == (st, it)


# ------------------------------------------------------------------ 7. map sizes and swept-vs-fixed options
@pytest.mark.parametrize("argv,needles", [
    (["map", "extension", "--x", "5", "85", "1e7"], ["--x", "N = 1e+07", "[1, 10000]"]),
    (["map", "extension", "--y", "0", "80", "20000"], ["--y", "N = 20000", "[1, 10000]"]),
    (["map", "extension", "--x", "5", "85", "5000", "--y", "0", "80", "5000"],
     ["25,000,000 cells", "4,000,000"]),
    (["map", "custom", "--model", "tube", "--xparam", "Ri", "--x", "5", "7", "3", "--Ri", "5"],
     ["--Ri 5 fixes Ri", "x axis", "sweeps"]),
    (["map", "custom", "--model", "bending", "--xparam", "phi_bar", "--yparam", "Ro", "--x", "20", "40", "3",
      "--y", "8", "10", "3", "--Ro", "9"], ["--Ro 9 fixes Ro", "y axis"]),
    (["map", "textile", "--width", "20"], ["--width 20 fixes width", "textile map"]),
    (["map", "custom", "--model", "textile", "--xparam", "length", "--x", "50", "150", "3", "--length", "80"],
     ["--length 80 fixes length"]),
], ids=["x-n-huge", "y-n-huge", "cells-huge", "tube-Ri-twice", "bending-Ro-twice", "textile-width-twice",
        "textile-length-twice"])
def test_map_refuses_huge_grids_and_a_fixed_swept_parameter(cli_tmp, capsys, argv, needles):
    out = cli_tmp / "o"
    _refused(capsys, [*argv, "--out", str(out)], out, needles)


def test_map_alpha_option_still_sets_the_sign_pattern_of_a_swept_alpha():
    # --alpha with an alpha axis is the documented sign pattern, not a clash
    args = cli.build_parser().parse_args(["map", "extension", "--alpha", "30", "--x", "10", "20", "2"])
    map_cli._check_options(args, "extension", "tube", ("alpha", "pressure"))
