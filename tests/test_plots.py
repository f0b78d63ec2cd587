"""Figures and files of maps (synthetic results: fast), and the ``softjax map`` CLI end to end."""

import numpy as np
import pytest

from softjax import plots
from softjax.cli import main
from softjax.maps import sweeps

plots.use_agg()


def synthetic(critical=False):
    x, y = np.linspace(5, 85, 9), np.linspace(0, 80, 11)
    X, Y = np.meshgrid(x, y, indexing="ij")
    tau = -Y * np.sin(np.deg2rad(X)) / 20
    lc = 80 - 0.6 * x
    has = np.ones(X.shape, bool)
    has[2, 1] = False
    res = sweeps.finalize("alpha", "pressure", x, y, {"tau": tau}, has, limit_curve=lc,
                          units={"tau": "°/mm", "alpha": "°", "pressure": "kPa"},
                          labels={"tau": "twist per unit length τ [°/mm]", "alpha": "fibre angle α [°]",
                                  "pressure": "pressure P [kPa]"},
                          meta={"model": "tube", "standard": "twist", "primary": "tau"})
    return res, tau, lc


def test_plot_map_draws_mask_limit_and_highlight(tmp_path):
    res, tau, lc = synthetic()
    assert res.beyond_limit.sum() > 0 and res.not_converged.sum() == 1
    fig = plots.plot_map(res, highlight=(30.0, 20.0, "chosen"))
    ax = fig.axes[0]
    assert ax.get_xlabel() == "fibre angle α (°)" and ax.get_ylabel() == "pressure P (kPa)"
    mesh = [c for c in ax.collections if c.get_gid() == "data"][0]
    assert mesh.colorbar.ax.get_ylabel() == "twist per unit length τ (°/mm)"  # colour bar with units
    labels = [t.get_text() for a in fig.axes if a.get_legend() for t in a.get_legend().get_texts()]
    assert any(t.startswith("limit pressure P") for t in labels) and "chosen" in labels
    assert any("past the limit point" in t for t in labels)
    assert any("no converged stable state" in t and "1 cells" in t for t in labels)
    gids = {c.get_gid() for c in ax.collections}
    assert {"mask:beyond_limit", "mask:not_converged"} <= gids  # masked cells: their own artists
    line = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"][0]
    np.testing.assert_allclose(line.get_ydata(), lc)
    written = plots.save_map(res, fig, tmp_path, "m")
    assert (tmp_path / "m.png").stat().st_size > 10_000
    back = plots.load_map(written["npz"])
    np.testing.assert_array_equal(back.outputs["tau"], res.outputs["tau"])
    np.testing.assert_array_equal(back.beyond_limit, res.beyond_limit)
    np.testing.assert_allclose(back.limit_curve, lc)
    assert back.meta["standard"] == "twist"


def test_csv_holds_every_cell(tmp_path):
    res, tau, _ = synthetic()
    written = plots.save_map(res, None, tmp_path, "m", data="csv")
    rows = np.genfromtxt(written["csv"], delimiter=",", names=True)
    assert rows.size == tau.size and "png" not in written
    np.testing.assert_allclose(rows["tau"], res.outputs["tau"].ravel(), equal_nan=True)
    np.testing.assert_array_equal(rows["beyond_limit"].astype(bool), res.beyond_limit.ravel())
    with pytest.raises(ValueError, match="npz"):
        plots.save_map(res, None, tmp_path, "m", data="xls")


def test_line_plot_and_bad_output():
    res, _, _ = synthetic()
    one = sweeps.finalize("alpha", "pressure", res.x[:1], res.y, {"tau": res.outputs["tau"][:1]},
                          np.ones((1, res.y.size), bool), limit_curve=res.limit_curve[:1])
    fig = plots.plot_map(one)
    assert fig.axes[0].get_xlabel().startswith("pressure")
    with pytest.raises(ValueError, match="available"):
        plots.plot_map(res, "kappa")


def test_cli_map_writes_png_and_data(tmp_path, capsys):
    out = tmp_path / "bend"
    rc = main(["map", "bending", "--x", "5", "45", "5", "--y", "0", "60", "4", "--out", str(out),
               "--data", "csv", "--highlight", "20", "30", "--quiet", "--no-cache"])
    assert rc == 0
    assert (out / "map_bending.png").stat().st_size > 10_000
    rows = np.genfromtxt(out / "map_bending.csv", delimiter=",", names=True)
    assert rows.size == 20 and np.all(np.isfinite(rows["kappa"]))
    assert "20 states" in capsys.readouterr().out
    assert main(["map", "bending", "--x", "5", "45", "2.5", "--quiet"]) == 2  # N must be an integer
    assert main(["map", "custom", "--model", "tube", "--quiet"]) == 2


def test_cli_help_explains_units(capsys):
    with pytest.raises(SystemExit):
        main(["map", "--help"])
    text = capsys.readouterr().out
    assert "kPa" in text and "from the hoop" in text and "deg/mm" in text
