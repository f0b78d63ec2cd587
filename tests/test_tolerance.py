"""Fabrication tolerances (softjax.actuator.tolerance, docs/physics.md section 5.8).

The designs are the published ones of the design files at their target pressures (no optimiser run),
so the fixtures compile the forward chain, its Jacobian and the batched Monte Carlo once per finger.
"""

from __future__ import annotations

import dataclasses
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax import cli
from softjax.actuator import designfile, tolerance
from softjax.actuator.optimise import residual_jacobian
from softjax.actuator.segments import ElastomerModels
from softjax.actuator.targets import published
from softjax.core import units
from softjax.core.errors import DesignFileError
from softjax.plots import recipe
from softjax.plots import tolerance as tolerance_plot
from softjax.reports import tolerance as tolerance_report

INDEX, THUMB = "designs/index_finger.toml", "designs/thumb.toml"
SMALL = 0.1  # x the file's tolerances: 0.1 deg, 0.1 mm, 0.5 %
LARGE = 3.0


def _published(path):
    df = designfile.load(path)
    pb = df.problem(ElastomerModels(df.actuator.materials))
    a, L = published(pb.actuator)
    P = units.kpa_to_mpa(np.asarray(pb.targets.pressures_kpa, float))
    ev = jax.tree_util.tree_map(np.asarray, jax.jit(pb.evaluate_design)(units.deg_to_rad(a), L, P))
    return df, pb, ev


@pytest.fixture(scope="module")
def index():
    df, pb, ev = _published(INDEX)
    return df, pb, ev, tolerance.analyse(pb, ev, df.tolerances.scaled(SMALL))


@pytest.fixture(scope="module")
def thumb():
    df, pb, ev = _published(THUMB)
    return df, pb, ev, tolerance.analyse(pb, ev, df.tolerances.scaled(SMALL))


def _ratio(an):
    lin, mc = an.linear.sd, an.stats.sd
    keep = lin > 1e-6
    return mc[keep] / lin[keep]


@pytest.mark.parametrize("which", ["index", "thumb"])
def test_linearised_and_monte_carlo_agree_for_small_tolerances(which, request):
    df, pb, ev, an = request.getfixturevalue(which)
    assert an.mc.deltas.shape[0] >= 1000 and an.stats.n_feasible == an.mc.deltas.shape[0]
    r = _ratio(an)
    assert r.size >= 4 * (len(pb.actuator.joints) + 2)
    assert np.all(np.abs(r - 1.0) < 0.10), (which, r.min(), r.max())
    # the Monte Carlo mean sits on the nominal for small tolerances (mean shift << sd)
    k = an.linear.sd > 1e-6
    assert np.all(np.abs(an.stats.mean - an.linear.nominal)[k] < 0.2 * an.linear.sd[k])


def test_large_tolerances_part_at_the_large_bends(index):
    df, pb, ev, _ = index
    an = tolerance.analyse(pb, ev, df.tolerances.scaled(LARGE))
    names = tolerance.output_names(pb)
    bends = [i for i, o in enumerate(names) if o[0] == "bend"]
    ratio = an.stats.sd[:, bends] / an.linear.sd[:, bends]
    # the bend angle is convex in the modulus and in the fibre angle: the scatter grows faster than
    # the linearisation says, most at the highest pressure
    assert ratio[-1].max() > 1.10
    assert ratio[-1].max() > ratio[0].max()


def test_nominal_numbers_unchanged_by_a_unit_modulus_scale(index):
    # delta = 0 (unit modulus factors, no winding) reproduces the design's own evaluation, which runs
    # the unchanged code path (no scale)
    df, pb, ev, an = index
    nl, nj = ev.links.shape[1], ev.bends.shape[1]
    np.testing.assert_allclose(an.linear.nominal[:, :nl], ev.links, rtol=1e-13, atol=0)
    np.testing.assert_allclose(an.linear.nominal[:, nl:nl + nj], np.degrees(ev.bends), rtol=1e-13, atol=0)


def test_report_is_json_without_nan_and_names_its_sentences(index):
    df, pb, ev, an = index
    rep = tolerance_report.report(an)
    json.dumps(rep, allow_nan=False)
    assert rep["feasible_fraction"] == 1.0 and rep["samples"] >= 1000
    c = rep["configurations"][-1]
    assert c["pressure_kpa"] == pytest.approx(80.0)
    assert {o["quantity"] for o in c["outputs"]} == {"link", "bend"}  # no twist targets, no twist
    row = next(r for r in rep["sensitivity"] if r["name"] == "PIP" and r["configuration"] == 3)
    s = row["contributions"][0]["sentence"]
    assert s.startswith("±") and "moves the PIP bend angle by ±" in s and s.endswith("at 80 kPa")
    effects = [con["effect"] for con in row["contributions"]]
    assert effects == sorted(effects, reverse=True)


def test_infeasible_samples_are_counted_and_left_out(index):
    df, pb, ev, _ = index
    comps = tolerance.components(df.tolerances, pb.actuator)
    D = np.zeros((1000, len(comps.names)))
    D[:10, comps.names.index("elastomer_mu")] = -0.995  # a wall 200x softer: no answer at 80 kPa
    mc = tolerance.monte_carlo(pb, ev, D)
    st = tolerance.spread(mc)
    assert 0 < np.sum(~mc.feasible) <= 10 and st.n_feasible == int(np.sum(mc.feasible))
    assert np.all(np.isfinite(mc.outputs)) and np.allclose(st.sd, 0.0, atol=1e-9)
    np.testing.assert_allclose(mc.residuals[10:], np.broadcast_to(ev.residuals, mc.residuals[10:].shape),
                               rtol=1e-10, atol=1e-10)  # delta = 0: the design's own residuals


def test_bands_are_drawn_and_in_the_legend(index):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from softjax.actuator.run import simulation_of

    df, pb, ev, an = index
    bands = tolerance_plot.sample_chains(an, n_points=100, n_lines=5)
    assert bands[0]["points"].shape == (100, 4, 3)
    figs = dict(recipe.figures(pb, simulation_of(pb, ev), bands=bands))
    tol = {recipe.TOLERANCE_BAND, recipe.TOLERANCE_SAMPLES}
    try:
        views = (("configurations_2d.png", tol), ("configurations_3d.png", {recipe.TOLERANCE_SAMPLES}))
        for name, drawn in views:
            fig = figs[name]
            gids = {ln.get_gid() for ax in fig.axes for ln in ax.get_lines()}
            labels = {t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()}
            # what is drawn is in the legend, and the legend names nothing that is not drawn (no
            # ellipses in 3-D)
            assert gids & tol == drawn and labels & tol == drawn, name
    finally:
        for f in figs.values():
            plt.close(f)


@pytest.fixture(scope="module")
def robust(index):
    df, pb, ev, _ = index
    x = []
    for v in pb.variables:
        x.append(ev.alpha[v.segment] if v.kind == "alpha" else ev.l0[v.segment] if v.kind == "length"
                 else ev.pressures[v.config])
    u0 = pb.u_from_x(np.asarray(x), margin=1e-6)
    rp, res, ev_r = tolerance.robust_design(pb, u0[None], df.tolerances, max_iter=8, verbose=None)
    ev_n = jax.tree_util.tree_map(np.asarray, jax.jit(pb.evaluate)(jnp.asarray(
        [float(np.clip(xi, v.lo, v.hi)) for xi, v in zip(x, pb.variables)])))
    return rp, res, ev_r, ev_n, u0


def test_robust_design_lowers_the_monte_carlo_expected_error(index, robust):
    df, pb, ev, _ = index
    rp, res, ev_r, ev_n, _ = robust
    cmp = tolerance_report.compare(pb, ev_n, ev_r, df.tolerances, robust=rp)  # fresh samples (seed 0, not 1)
    json.dumps(cmp, allow_nan=False)
    a, b = cmp["nominal"], cmp["robust"]
    assert b["expected_sq_error"] < a["expected_sq_error"]
    assert b["nominal_sq_error"] > a["nominal_sq_error"]  # the price: a worse nominal fit
    assert a["feasible_fraction"] == b["feasible_fraction"] == 1.0


def test_robust_objective_gradient_matches_central_differences(robust):
    rp, res, ev_r, ev_n, u0 = robust
    fun = residual_jacobian(rp)  # the robust optimiser's compiled program (same problem)
    u = np.asarray(res.u[res.best])
    J, r = (np.asarray(a)[0] for a in fun(u[None]))
    g = 2.0 * J.T @ r

    def f(w):
        rr = np.asarray(fun(w[None])[1])[0]
        return float(rr @ rr)

    h = 1e-5
    fd = np.array([(f(u + h * e) - f(u - h * e)) / (2 * h) for e in np.eye(u.size)])
    np.testing.assert_allclose(g, fd, rtol=1e-4, atol=1e-5 * np.max(np.abs(g)))


def test_tolerance_command_writes_json(tmp_path, index):
    out = tmp_path / "tol"
    assert cli.main(["tolerance", INDEX, "--out", str(out), "--no-plots", "--quiet", "--no-cache"]) == 0
    d = json.loads((out / "tolerance.json").read_text(encoding="utf-8"))
    assert d["schema"] == "softjax.tolerance/1" and d["samples"] == 1000 and d["feasible_fraction"] == 1.0
    assert len(d["configurations"]) == 4 and d["sensitivity"]


def _write(tmp_path, text):
    base = open(INDEX, encoding="utf-8").read()
    i = base.index("[tolerances]")
    j = base.index("[objective]")
    p = tmp_path / "f.toml"
    p.write_text(base[:i] + text + "\n" + base[j:], encoding="utf-8")
    return p


def test_tolerances_table_parses_lists_and_bounds(tmp_path):
    t = designfile.load(_write(tmp_path, "[tolerances]\nalpha_bound_deg = [1, 2, 1, 2, 1, 2]\n"
                                          "winding_mean_mm = 0.5\nbending_mu_sd_rel = 0.1\n")).tolerances
    assert t.alpha_deg == (1.0, 2.0, 1.0, 2.0, 1.0, 2.0) and t.distribution("alpha") == "uniform"
    assert t.bending_mu_rel == 0.1 and t.length_mm == 1.0 and t.winding_mean_mm == 0.5
    c = tolerance.components(t, designfile.load(INDEX).actuator)
    assert c.sd[1] == pytest.approx(2.0 / np.sqrt(3.0))
    assert designfile.load(_write(tmp_path, "")).tolerances is None


@pytest.mark.parametrize("text, words", [
    ("alpha_sd_deg = 1\nalpha_bound_deg = 1", ["alpha_sd_deg", "alpha_bound_deg", "both"]),
    ("length_sd_mm = [1, 2]", ["length_sd_mm", "2 entries", "(6)"]),
    ("alpha_sd_deg = 45", ["alpha_sd_deg", "45", "[0, 10]"]),
    ("length_sd_cm = 1", ["length_sd_cm", "wrong unit"]),
    ("spread = 1", ["unknown key", "tolerances.spread"]),
    ("bending_mu_sd_rel = [0.1]", ["bending_mu_sd_rel", "a number"]),
    ("robust_mode = 'worst'", ["robust_mode", "linearised"]),
])
def test_bad_tolerances_are_refused_with_file_key_and_value(tmp_path, text, words):
    p = _write(tmp_path, "[tolerances]\n" + text)
    with pytest.raises(DesignFileError) as e:
        designfile.load(p)
    msg = str(e.value)
    assert str(p) in msg and all(w in msg for w in words), msg


def test_scaled_and_as_dict():
    t = tolerance.Tolerances().scaled(2.0)
    assert t.alpha_deg == 2.0 and t.winding_mean_mm == 0.0
    d = dataclasses.replace(t, samples=10).as_dict()
    json.dumps(d, allow_nan=False)
    assert d["samples"] == 10
