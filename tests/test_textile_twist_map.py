"""The textile twist map (issue 28, goal 5): ``softjax map textile_twist``, the twist per unit reference
length twist/L over the knits' wale angle theta (both knits turned together, the sweepable ``wale``) x
pressure, at the glove's width (11.019 mm).

One coarse CLI map (5 x 5: theta -30..30 deg, 0..300 kPa) is run in this process; its NPZ is checked
for the symmetry of the model (docs/physics.md section 4.7: twist odd in theta, exactly 0 at theta = 0;
bend even), for the masks (cells that are not ok are NaN in every output, never data), against the
eager ``textile.state`` at one cell, and its RESULT line against the data. The same grid through
``softjax map custom --model textile --xparam wale`` and :func:`softjax.maps.textile_twist_map` gives
the same numbers. The refusals of the wale options cost no solve.
"""

from __future__ import annotations

import contextlib
import io
import json
import re

import numpy as np
import pytest

from softjax import cli, maps, textile
from softjax.cli import map as map_cli

NUM = r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?"
GRID = ["--x", "-30", "30", "5", "--y", "0", "300", "5"]
OUTPUTS = ("twist_per_L", "psi_per_L", "tau", "twist", "psi", "ri_over_Ri")


def _main(argv):
    """``softjax argv`` in this process -> (exit code, stdout lines, stderr lines)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = cli.main(argv)
    lines = lambda s: [ln for ln in s.getvalue().splitlines() if ln.strip()]  # noqa: E731
    return rc, lines(out), lines(err)


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    """The coarse standard map and the same grid as a custom map: (RESULT line, npz dict, meta) each."""
    import softjax.io.outputs as outputs

    root = tmp_path_factory.mktemp("twistmap")
    runs = {}
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(outputs, "install_interrupt_handler", lambda *a, **k: None)  # in-process
        mp.setenv("MPLBACKEND", "Agg")
        for key, argv, stem in (
                ("standard", ["map", "textile_twist", *GRID], "map_textile_twist"),
                ("custom", ["map", "custom", "--model", "textile", "--xparam", "wale", *GRID, "--width",
                            "11.019", "--output", "twist_per_L"], "map_textile_wale_pressure")):
            rc, out, _ = _main([*argv, "--out", str(root / key), "--quiet"])
            assert rc == 0, out[-5:]
            assert out[-1].startswith("RESULT: ") and sum(ln.startswith("RESULT:") for ln in out) == 1
            assert (root / key / f"{stem}.png").stat().st_size > 10_000
            with np.load(root / key / f"{stem}.npz") as z:
                data = {k: z[k] for k in z.files}
            runs[key] = (out[-1], data, json.loads(str(data["meta"])))
    return runs


def _mask(z):
    return z["beyond_limit"] | z["not_converged"] | z["inadmissible"]


def test_the_map_is_the_glove_width_wale_by_pressure(ran):
    _, z, meta = ran["standard"]
    assert meta["x_name"] == "wale" and meta["y_name"] == "pressure"
    assert meta["standard"] == "textile_twist" and meta["primary"] == "twist_per_L"
    assert meta["units"]["twist_per_L"] == "deg/mm" and meta["units"]["wale"] == "deg"
    assert "reference length" in meta["labels"]["twist_per_L"]  # the measure of psi_per_L, named
    assert any("W = 11.02 mm" in ln for ln in meta["caption"]), meta["caption"]
    assert any("wale angles θ swept" in ln for ln in meta["caption"])
    np.testing.assert_array_equal(z["wale"], np.linspace(-30.0, 30.0, 5))
    np.testing.assert_array_equal(z["pressure"], np.linspace(0.0, 300.0, 5))


def test_no_twist_with_the_wale_along_the_axis(ran):
    _, z, _ = ran["standard"]
    i0 = int(np.flatnonzero(z["wale"] == 0.0)[0])
    ok = ~_mask(z)[i0]
    assert ok.sum() >= 3  # 0..225 kPa; 300 kPa lies past the ballooning limit
    for name in ("twist_per_L", "tau", "twist"):
        assert np.all(z[name][i0][ok] == 0.0), (name, z[name][i0])
    assert np.all(z["psi_per_L"][i0][ok][1:] > 0.0)


def test_twist_is_odd_and_bend_even_in_the_wale_angle(ran):
    _, z, _ = ran["standard"]
    np.testing.assert_array_equal(z["wale"][::-1], -z["wale"])
    mask = _mask(z)
    np.testing.assert_array_equal(mask, mask[::-1])  # the mirror actuator has the same ok cells
    both = ~mask & ~mask[::-1]
    for name in ("twist_per_L", "tau", "twist"):
        np.testing.assert_allclose(z[name][both], -z[name][::-1][both], rtol=1e-9, atol=1e-12)
    for name in ("psi_per_L", "psi", "ri_over_Ri"):
        np.testing.assert_allclose(z[name][both], z[name][::-1][both], rtol=1e-9, atol=1e-12)
    # it twists: theta > 0 right-handed (physics.md 4.7), growing with the pressure at +15 deg
    tw = z["twist_per_L"]
    assert np.all(tw[3][~mask[3]][1:] > 0.0) and np.all(np.diff(tw[3][~mask[3]]) > 0.0)


def test_cells_that_are_not_ok_are_masked_never_data(ran):
    _, z, _ = ran["standard"]
    mask = _mask(z)
    assert z["beyond_limit"].any() and z["inadmissible"].any()  # both causes on this grid
    assert not (z["beyond_limit"] & z["inadmissible"]).any()
    # theta = 0 balloons (a limit point below 300 kPa); off the axis the path shows no maximum, and
    # 300 kPa at +-15 deg lies above its largest pressure: outside the searched range, not admissible
    i0 = int(np.flatnonzero(z["wale"] == 0.0)[0])
    assert np.isfinite(z["limit_curve"][i0]) and 200.0 < z["limit_curve"][i0] < 300.0
    assert z["beyond_limit"][i0, -1] and z["inadmissible"][1, -1] and z["inadmissible"][3, -1]
    for name in OUTPUTS:
        assert np.all(np.isnan(z[name][mask])), name
        assert np.all(np.isfinite(z[name][~mask])), name


def test_a_cell_agrees_with_the_eager_state(ran):
    _, z, _ = ran["standard"]
    params = textile.make_params(width=maps.GLOVE_WIDTH_MM, top_wale_angle=15.0, bottom_wale_angle=15.0)
    r = textile.state(params, 150.0)
    assert z["wale"][3] == 15.0 and z["pressure"][2] == 150.0 and not _mask(z)[3, 2]
    np.testing.assert_allclose(z["twist_per_L"][3, 2], r.twist_per_L_deg_per_mm, rtol=1e-8)
    np.testing.assert_allclose(z["psi_per_L"][3, 2], r.psi_per_L_deg_per_mm, rtol=1e-8)
    np.testing.assert_allclose(z["tau"][3, 2], r.tau_deg_per_mm, rtol=1e-8)


def test_result_line(ran):
    line, z, meta = ran["standard"]
    m = re.fullmatch(rf"RESULT: twist_per_L from ({NUM}) to ({NUM}) deg/mm over the (\d+) of (\d+) ok cells "
                     rf"\(wale -30\.\.30 deg x pressure 0\.\.300 kPa\); (\d+) cells masked \((.*)\)", line)
    assert m, line
    lo, hi, k, n, n_masked, why = m.groups()
    mask = _mask(z)
    vals = z["twist_per_L"][~mask]
    assert int(n) == 25 and int(k) == int((~mask).sum()) and int(n_masked) == int(mask.sum())
    for printed, value in ((lo, vals.min()), (hi, vals.max())):
        assert float(printed) == pytest.approx(float(value), rel=5e-4), (printed, value)
    assert float(lo) == -float(hi) and float(hi) > 0  # odd in theta: the range is symmetric
    past, inadm = int(z["beyond_limit"].sum()), int(z["inadmissible"].sum())
    assert why == f"{past} past the limit point, {inadm} not admissible"


def test_custom_wale_map_and_the_library_call_give_the_same_numbers(ran):
    line, z, meta = ran["custom"]
    _, zs, _ = ran["standard"]
    assert meta["x_name"] == "wale" and line.startswith("RESULT: twist_per_L from ")
    for name in (*OUTPUTS, "beyond_limit", "inadmissible", "not_converged"):
        np.testing.assert_array_equal(z[name], zs[name], err_msg=name)
    res = maps.textile_twist_map(np.linspace(-30.0, 30.0, 5), np.linspace(0.0, 300.0, 5), outputs=None,
                                 progress=False)
    assert res.meta["standard"] == "textile_twist" and res.meta["primary"] == "twist_per_L"
    for name in OUTPUTS:
        np.testing.assert_allclose(res.outputs[name], zs[name], rtol=1e-12, atol=1e-15, equal_nan=True)


# ---------------------------------------------------------------------------- the wale options: refusals
@pytest.mark.parametrize("argv, needles", [
    (["custom", "--model", "textile", "--xparam", "wale", "--x", "-100", "30", "3"],
     ["--x", "wale = -100 deg", "low end", "top_wale_angle", "[-90, 90]"]),
    (["custom", "--model", "textile", "--xparam", "top_wale", "--x", "0", "95", "3"],
     ["--x", "top_wale = 95 deg", "high end"]),
    (["textile_twist", "--wale", "10"], ["--wale 10 fixes wale", "--x"]),
    (["textile_twist", "--bottom-wale", "5"], ["--bottom-wale 5 fixes wale"]),
    (["custom", "--model", "textile", "--xparam", "top_wale", "--x", "0", "10", "2", "--top-wale", "3"],
     ["--top-wale 3 fixes top_wale"]),
    (["textile", "--wale", "10", "--top-wale", "5"], ["--wale 10 turns both knits", "--top-wale 5"]),
    (["extension", "--wale", "10"], ["--wale 10 does not apply", "textile model"]),
    (["textile_twist", "--xparam", "wale"], ["--xparam wale applies only to a custom map"]),
])
def test_wale_options_are_refused_before_any_work(tmp_path, argv, needles):
    out = tmp_path / "o"
    rc, _, err = _main(["map", *argv, "--out", str(out), "--quiet"])
    assert rc == 2, err
    assert len(err) == 1 and all(n in err[0] for n in needles), err
    assert not out.exists()


def test_the_options_tables_agree():
    """Every wale option is a textile option, every swept wale parameter names the options that fix it
    and the make_params keywords it sets; the standard map's axes are a sweepable and the pressure."""
    for dest in ("wale", "top_wale", "bottom_wale"):
        assert map_cli.MODEL_OPTIONS[dest] == ("textile",)
    for pname in ("wale", "top_wale", "bottom_wale"):
        assert pname in textile.SWEEPABLE
        dests = map_cli.SWEPT_OPTION[("textile", pname)]
        assert pname in dests and "wale" in dests and all(d in map_cli.MODEL_OPTIONS for d in dests)
    assert map_cli.MAKE_PARAMS_KEY[("textile", "wale")] == ("top_wale_angle", "bottom_wale_angle")
    xp, _, yp, _ = map_cli.DEFAULT_AXES["textile_twist"]
    assert (xp, yp) == ("wale", "pressure") and map_cli.MODEL_OF["textile_twist"] == "textile"
    assert maps.STANDARD_OUTPUT["textile_twist"] == "twist_per_L" and "twist_per_L" in textile.OUTPUTS
