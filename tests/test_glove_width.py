"""The glove's width search when omega_max(W) = omega(W, P_op(W)) is not monotone (docs/physics.md section 6).

1. The search routines (:func:`softjax.glove.refine_maximum`, :func:`softjax.glove.first_crossing`) on
   synthetic non-monotone curves with states that are not ok, against dense sampling.
2. The real hoop curve of the source's requirement (designs/glove.toml, ``[requirement_sets.source]``:
   2.07 deg/mm at 240 kPa, margin 1): omega(W, 240 kPa) peaks BEFORE the kink and falls steeply to it, so
   the old search (root on [W_lo, W_k], maximum at W_k) declared the requirement infeasible ("the most any
   width gives is 2.049 deg/mm"); dense sampling of omega(W) confirms the first crossing and the maximum.
3. The source's rule for the maximum bending length (ceil(largest angle / omega), whole mm), the JSON curve
   and the figure, the CLI's --requirements option.
"""

import json
import math

import numpy as np
import pytest

from softjax import cli, glove
from softjax.glove import file as glove_file
from softjax.reports import glove as glove_report

FILE = "designs/glove.toml"
DEG = math.pi / 180.0
REQ = 2.07  # deg/mm, Connolly (2018) B.5


# ------------------------------------------------------------------------------------------------
# 1. synthetic curves through the same routines
# ------------------------------------------------------------------------------------------------


def _bump(w):
    """Rises, peaks at w = 2.3 (value 1.0), falls to 0.012 at w = 3 and rises again slowly past it (a corner
    at w = 3): not monotone."""
    return np.exp(-((w - 2.3) / 0.45) ** 2) + 0.05 * np.maximum(w - 3.0, 0.0)


def _dbump(w):
    return -2.0 * (w - 2.3) / 0.45 ** 2 * np.exp(-((w - 2.3) / 0.45) ** 2) + 0.05 * (w > 3.0)


def _curve(f, lo, hi, n):
    w = np.linspace(lo, hi, n)
    vals = [f(x) for x in w]
    return w, np.array([v for v, _ in vals]), np.array([ok for _, ok in vals])


def test_synthetic_nonmonotone_maximum_and_first_crossing():
    f = lambda w: (float(_bump(w)), True)  # noqa: E731
    w, v, ok = _curve(f, 1.0, 4.0, 13)  # coarse: spacing 0.25, the peak lies between samples
    W_max, v_max, pts = glove.refine_maximum(f, lambda x: float(_dbump(x)), w, v, ok)
    assert W_max == pytest.approx(2.3, abs=1e-8) and v_max == pytest.approx(1.0, abs=1e-14)
    dense = np.linspace(1.0, 4.0, 300_001)
    assert v_max >= _bump(dense).max() - 1e-14  # the true maximum: no denser sample is higher
    # a target between the value at the falling end and the peak: the old search (a root of f - target
    # on [lo, the end], the maximum assumed at the end) calls it infeasible; the first crossing is left of
    # the peak, the second (falling side) is not returned
    target = 0.8
    assert v[-1] < target < v_max
    W, kind = glove.first_crossing(f, list(zip(w, v, ok)) + [(W_max, v_max, True)], target)
    first = dense[np.argmax(_bump(dense) >= target)]
    assert kind == "root" and W == pytest.approx(first, abs=2e-5) and W < 2.3
    assert _bump(W) == pytest.approx(target, abs=1e-10)
    assert np.all(_bump(dense[dense < W - 1e-9]) < target)
    # already met at the lower end: the end; never met: None
    assert glove.first_crossing(f, list(zip(w, v, ok)), 1e-4) == (1.0, "end")  # f(1) = 2.4e-4
    assert glove.first_crossing(f, list(zip(w, v, ok)), 1.5) is None


def test_synthetic_states_not_ok_are_never_maximum_nor_feasible():
    # rises monotonically, but states above w = 2.71 are not ok (e.g. unstable): the maximum is the ok
    # boundary, not the larger not-ok values; a target only reached by not-ok states is infeasible
    edge = 2.71
    f = lambda w: (float(np.tanh(w)), bool(w <= edge))  # noqa: E731
    w, v, ok = _curve(f, 1.0, 4.0, 13)
    W_max, v_max, _ = glove.refine_maximum(f, lambda x: 1.0 / np.cosh(x) ** 2, w, v, ok)
    assert W_max <= edge and W_max == pytest.approx(edge, abs=1e-8)
    assert v_max == pytest.approx(np.tanh(edge), abs=1e-8)
    assert glove.first_crossing(f, list(zip(w, v, ok)), float(np.tanh(3.5))) is None
    # a peak in the ok part and a higher one in a not-ok region: the ok peak
    g = lambda w: (float(_bump(w) + 2.0 * (w > 3.4)), bool(w <= 3.4))  # noqa: E731
    w, v, ok = _curve(g, 1.0, 4.0, 13)
    W_max, v_max, _ = glove.refine_maximum(g, lambda x: float(_dbump(x)), w, v, ok)
    assert W_max == pytest.approx(2.3, abs=1e-8) and v_max == pytest.approx(1.0, abs=1e-14)
    # not ok below a boundary: the first ok width that reaches the target, never a not-ok one
    h = lambda w: (float(np.tanh(w)), bool(w >= 1.93))  # noqa: E731
    w, v, ok = _curve(h, 1.0, 4.0, 13)
    W, kind = glove.first_crossing(h, list(zip(w, v, ok)), 0.5)
    assert kind == "boundary" and h(W)[1] and W == pytest.approx(1.93, abs=1e-8)
    with pytest.raises(ValueError, match="no sample is ok"):
        glove.refine_maximum(h, None, w, v, np.zeros(13, bool))


# ------------------------------------------------------------------------------------------------
# 2. the real hoop curve, the source's requirement
# ------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def spec():
    return glove_file.load(FILE, requirements="source")


@pytest.fixture(scope="module")
def designer(spec):
    return glove.designer_for(spec)


@pytest.fixture(scope="module")
def design(spec, designer):
    return glove.design_glove(spec, designer=designer)


@pytest.fixture(scope="module")
def dense(designer):
    """omega(W, P_op(W)) on 0.02 mm steps over [10, 10.9] mm and 0.005 mm steps over [10.9, 11.4] mm (past
    the kink at 11.35 mm), warm-started: (W, omega deg/mm, ok)."""
    W = np.round(np.r_[np.arange(10.0, 10.9, 0.02), np.arange(10.9, 11.4 + 1e-9, 0.005)], 10)
    out = [designer.at(x) for x in W]
    return W, np.array([o[0] for o in out]) / DEG, np.array([o[3] for o in out])


def test_source_requirement_is_met_at_the_first_crossing(spec, design, designer, dense):
    assert spec.bend_per_length_deg_per_mm == REQ and spec.pressure_limit_kpa == 240.0
    assert spec.balloon_margin == 1.0 and spec.bending_length_rule == "source"
    W_star = design.shared_width_mm
    for f in design.fingers:  # one requirement for every finger: one width, exactly 2.07 deg/mm at 240 kPa
        o = f.own
        assert o.width_mm == W_star and o.limited_by == "requirement"
        assert o.omega_deg_per_mm == pytest.approx(REQ, rel=1e-13) and o.pressure_kpa == 240.0
        assert o.stable and o.converged and o.dW_domega > 0 and o.dW_dplimit < 0
    assert 11.0 < W_star < 11.05
    W, om, ok = dense
    # first crossing: every ok width narrower than W* bends less (the samples rise through W*)
    assert np.all(ok[W < W_star]) and np.all(om[W < W_star] < REQ)
    i = np.searchsorted(W, W_star)
    assert om[i - 1] < REQ <= om[i]
    # a width 1 um narrower falls short, at the limit pressure
    assert designer.state(W_star - 1e-3, designer.p_limit)[0] / DEG < REQ


def test_true_maximum_lies_before_the_kink_and_dense_sampling_confirms_it(design, designer, dense):
    om_max, W_max, P_max = design.max_bend
    Wk = design.kink_mm
    W, om, ok = dense
    assert np.any(~ok) and np.all(~ok[W > Wk])  # past the kink (P_op = P_crit): no ok state
    best = om[ok].max()
    # the returned maximum is the true one: above every dense ok sample, by less than the curvature allows
    assert best <= om_max + 1e-12 and om_max - best < 2e-5
    assert abs(W_max - W[ok][np.argmax(om[ok])]) <= 0.005
    assert W_max < Wk - 0.05 and P_max == 240.0  # peaks BEFORE the kink, at the pressure limit
    assert designer.slope(W_max) == pytest.approx(0.0, abs=1e-7)  # a stationary point of omega(W)
    assert designer.point(W_max).stable  # an ok state
    # the old search's maximum: omega at the kink, 0.085 deg/mm lower and not even an ok state there
    om_k, s_k, _, ok_k = designer.at(Wk)
    assert not ok_k and om_k / DEG < om_max - 0.05
    assert 2.04 < om_k / DEG < REQ  # the "2.049 deg/mm" of the old message: short of the requirement
    # the ok boundary found on the way lies between the last ok and the first not-ok dense sample
    c = [s for s in design.curve if s.ok]
    edge = max(s.width_mm for s in c)
    assert W[ok].max() <= edge + 1e-9 and edge < W[~ok].min()


def test_source_rule_max_bending_lengths_and_layout(spec, design):
    # L_max = ceil(largest angle / omega at the pressure limit): 56 / 2.07 = 27.05 -> 28 mm (glove-wide);
    # per joint over the fingers: MCP 56 -> 28, PIP 56 -> 28, DIP 44 / 2.07 = 21.26 -> 22 mm
    assert design.bending_length_rule == "source"
    assert design.max_bending_length_mm == 28.0
    assert design.joint_max_lengths_mm == {"MCP": 28.0, "PIP": 28.0, "DIP": 22.0}
    L, per = glove.source_max_lengths(spec.fingers, 2.0)  # exact quotients are not rounded up: 56/2 = 28
    assert L == 28.0 and per == {"MCP": 28.0, "PIP": 28.0, "DIP": 22.0}
    longest = {}
    for f in design.fingers:
        assert f.max_bending_lengths_mm == (28.0, 28.0, 22.0)
        raw = [s for s in f.layout.raw if s.kind == "bending"]
        for s, lm, a, n in zip(raw, f.max_bending_lengths_mm, f.spec.joint_angles_deg, f.spec.joint_names):
            assert s.length_mm == pytest.approx(a / REQ, rel=1e-12) and s.length_mm <= lm
            longest[n] = max(longest.get(n, 0.0), s.length_mm)
        assert f.layout.tip_error_mm < 1e-9
    # rounded UP to whole mm: the longest segment over each joint is within 1 mm below its maximum
    for n, L in longest.items():
        assert design.joint_max_lengths_mm[n] - 1.0 < L <= design.joint_max_lengths_mm[n]


def test_glove_json_curve_figure_and_cli(tmp_path, spec, design):
    r = glove_report.build(design)
    c = r["width_curve"]
    assert r["requirement_set"] == "source" and "B.5" in r["requirement_provenance"]
    assert r["requirements"]["bend_per_length_deg_per_mm"] == REQ
    assert r["requirements"]["max_bending_length_mm"] == 28.0
    assert len(c["width_mm"]) == len(design.curve) >= spec.width_samples
    for om, ok, P in zip(c["bend_per_length_deg_per_mm"], c["ok"], c["operating_pressure_kpa"]):
        assert (om is None) == (not ok) and math.isfinite(P) and P <= 240.0  # not-ok: null, never NaN
    assert max(x for x in c["bend_per_length_deg_per_mm"] if x is not None) == r["max_achievable"][
        "bend_per_length_deg_per_mm"]
    assert r["kink_width_mm"] == design.kink_mm
    assert [j["max_bending_length_mm"] for j in r["fingers"][0]["joints"]] == [28.0, 28.0, 22.0]
    json.dumps(r, allow_nan=False)  # strict JSON
    # the figure: units on the axes, not-ok samples masked (not drawn as data)
    from softjax.plots import glove as glove_plot
    from softjax.plots import use_agg

    use_agg()
    fig = glove_plot.plot_width_curve(design)
    ax, axp = fig.axes[:2]
    assert ax.get_xlabel() == "width W (mm)" and "°/mm" in ax.get_ylabel() and "kPa" in axp.get_ylabel()
    line = ax.get_lines()[0]
    y = np.ma.masked_invalid(np.ma.asarray(line.get_ydata()))
    assert int(np.ma.count_masked(y)) == sum(not s.ok for s in design.curve)
    labels = " ".join(t.get_text() for t in ax.get_legend().get_texts())
    for part in ("required 2.07", "chosen W = ", "kink W = ", "maximum 2.13", "no ok state"):
        assert part in labels, part
    import matplotlib.pyplot as plt

    plt.close(fig)
    # the CLI selects the set (as --targets NAME for elastomer files); an unknown set is a file error
    out = tmp_path / "src"
    assert cli.main(["glove", FILE, "--requirements", "source", "--no-plots", "--out", str(out)]) == 0
    data = json.loads((out / "glove.json").read_text())
    assert data["shared_width_mm"] == design.shared_width_mm and data["requirement_set"] == "source"
    assert cli.main(["glove", FILE, "--targets", "nosuch", "--no-plots", "--out", str(tmp_path / "x")]) == 2
