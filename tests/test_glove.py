"""Textile glove designer (docs/physics.md section 6): narrowest widths, operating points, section-6 lengths
at the designed bend, tips on the target, infeasible requirements, implicit derivatives of the width vs
central finite differences, the CLI. One design per module (textile solves compile slowly)."""

import dataclasses
import json
import math

import jax.numpy as jnp
import numpy as np
import pytest

from softjax import cli, glove
from softjax.glove import file as glove_file
from softjax.glove import layout as gl

FILE = "designs/glove.toml"
DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def spec():
    return glove_file.load(FILE)


@pytest.fixture(scope="module")
def designer(spec):
    return glove.designer_for(spec)


@pytest.fixture(scope="module")
def design(spec, designer):
    return glove.design_glove(spec, designer=designer)


def test_widths_pressures_and_bend(spec, design, designer):
    Lmax, P_lim = spec.max_bending_length_mm, spec.pressure_limit_kpa
    own = {f.name: f.own for f in design.fingers}
    for f in design.fingers:
        req = max(f.spec.joint_angles_deg) / Lmax
        assert f.required_omega_deg_per_mm == pytest.approx(req, rel=1e-15)
        o = f.own
        assert 10.0 <= o.width_mm <= 15.0 and o.converged and o.stable
        assert o.pressure_kpa <= P_lim + 1e-9
        assert o.pressure_kpa <= spec.balloon_margin * o.critical_pressure_kpa + 1e-9  # never ballooning
        assert o.omega_deg_per_mm >= req * (1 - 1e-9)
        if o.limited_by == "requirement":  # interior root: exactly the required bend at the limit
            assert o.width_mm > 10.0 and o.pressure_kpa == pytest.approx(P_lim, rel=1e-14)
            # to round-off: the Newton finish of the width runs (the pre-contract code stopped at the
            # bracketing iterate and missed the requirement by 1.5e-11 (index) and 7.8e-11 (ring))
            assert o.omega_deg_per_mm == pytest.approx(req, rel=1e-14)
            assert o.dW_domega > 0 and o.dW_dplimit < 0
        else:
            assert o.width_mm == 10.0 and o.omega_deg_per_mm > req
    # index and middle need 56 deg over 30 mm; the little finger is satisfied by the narrowest width
    assert own["index"].width_mm == pytest.approx(own["middle"].width_mm, rel=1e-12)
    assert own["little"].limited_by == "width_min" and own["ring"].limited_by == "requirement"
    assert 10.0 < own["ring"].width_mm < own["index"].width_mm < designer.kink()
    # shared width: the widest finger's, one bend per unit length for all
    assert design.shared_width_mm == max(o.width_mm for o in own.values())
    assert len({f.op.omega_deg_per_mm for f in design.fingers}) == 1
    # a narrower width cannot bend enough at the limit (it is the narrowest)
    W = own["index"].width_mm
    om, _ = designer.state(W - 1e-3, designer.p_limit)
    assert om / DEG < own["index"].omega_deg_per_mm


def test_kink_and_nonmonotone_maximum_bend(designer):
    Wk = designer.kink()
    assert designer.margin * designer.critical_mpa(Wk) == pytest.approx(designer.p_limit, rel=1e-10)
    om_max, W, P = designer.max_bend()
    assert W == Wk and P == pytest.approx(240.0, rel=1e-12)
    below = designer.state(Wk - 0.2, designer.operating_mpa(Wk - 0.2))[0] / DEG
    above = designer.state(Wk + 0.2, designer.operating_mpa(Wk + 0.2), designer.point(Wk).y)[0] / DEG
    assert below < om_max and above < om_max  # rises, then falls past the ballooning kink
    assert designer.operating_mpa(Wk + 0.2) < designer.p_limit


def test_segments_follow_section6_and_tips_land(spec, design):
    for f in design.fingers:
        om = f.op.omega_deg_per_mm
        lay = f.layout
        Lb, Ls = gl.section6_lengths(f.spec.link_lengths_mm, f.spec.joint_angles_deg, om)
        raw_b = [s.length_mm for s in lay.raw if s.kind == "bending"]
        raw_s = [s.length_mm for s in lay.raw if s.kind == "straight"]
        np.testing.assert_allclose(raw_b, np.array(f.spec.joint_angles_deg) / om, rtol=1e-14)
        np.testing.assert_allclose(raw_s, Ls, rtol=1e-14)
        # dropped: exactly the section-6 straights under the minimum; merged bending = sum, same angles
        assert {d.name for d in lay.dropped} == {s.name for s in lay.raw if s.kind == "straight"
                                                and s.length_mm < spec.min_straight_length_mm}
        for s in lay.segments:
            if s.kind == "bending":
                np.testing.assert_allclose(s.length_mm, s.bend_deg / om, rtol=1e-13)
                assert s.length_mm <= spec.max_bending_length_mm * len(s.joints) + 1e-9
            elif s.name not in lay.closure_mm:
                assert s.length_mm == next(r.length_mm for r in lay.raw if r.name == s.name)
        assert max(Lb) <= spec.max_bending_length_mm * (1 + 1e-9)
        assert lay.tip_error_mm < 1e-9
        np.testing.assert_allclose(gl.actuator_tip(lay.segments), lay.target_tip_mm, atol=1e-9)
    idx = next(f for f in design.fingers if f.name == "index")
    assert max(s.length_mm for s in idx.layout.raw if s.kind == "bending") == pytest.approx(30.0, rel=1e-9)
    t = design.thumb
    assert t.bend_deg == pytest.approx(t.op.omega_deg_per_mm * 50.0, rel=1e-14)


def test_width_derivatives_implicit_vs_finite_differences(design, designer):
    f = next(f for f in design.fingers if f.name == "index")
    req, P = f.required_omega_deg_per_mm * DEG, designer.p_limit
    guess = np.concatenate([[f.own.width_mm + 0.01], f.own.y])
    (W, ws), (g_om, g_p) = glove.width_and_gradient(req, P, designer.base, guess, designer.opts)
    assert bool(ws.state.ok) and float(W) == pytest.approx(f.own.width_mm, rel=1e-10)
    assert float(ws.W) == float(W) and float(ws.state.psi_per_L) == pytest.approx(req, rel=1e-10)

    def W_of(om, p):
        (w, s), _ = glove.width_and_gradient(om, p, designer.base, guess, designer.opts)
        assert bool(s.state.ok)
        return float(w)

    h_om, h_p = 1e-5 * req, 1e-5 * P
    fd_om = (W_of(req + h_om, P) - W_of(req - h_om, P)) / (2 * h_om)
    fd_p = (W_of(req, P + h_p) - W_of(req, P - h_p)) / (2 * h_p)
    np.testing.assert_allclose(float(g_om), fd_om, rtol=1e-6)
    np.testing.assert_allclose(float(g_p), fd_p, rtol=1e-6)
    # implicit function theorem with the textile's partials (central differences of omega(W, P))
    hw, hp = 1e-5, 1e-5 * P
    om = lambda w, p: designer.state(w, p, f.own.y)[0]
    dom_dW = (om(float(W) + hw, P) - om(float(W) - hw, P)) / (2 * hw)
    dom_dP = (om(float(W), P + hp) - om(float(W), P - hp)) / (2 * hp)
    np.testing.assert_allclose(float(g_om), 1.0 / dom_dW, rtol=1e-6)
    np.testing.assert_allclose(float(g_p), -dom_dP / dom_dW, rtol=1e-6)
    # what the design reports (user units: mm per deg/mm, mm per kPa)
    assert f.own.dW_domega == pytest.approx(float(g_om) * DEG, rel=1e-8)
    assert f.own.dW_dplimit == pytest.approx(float(g_p) / 1e3, rel=1e-8)


def test_unreachable_requirement_names_finger_joint_needed_and_achievable(spec, designer):
    f0 = dataclasses.replace(spec.fingers[0], max_bending_lengths_mm=(20.0,) * 3)  # 56/20 = 2.8 deg/mm
    bad = dataclasses.replace(spec, fingers=(f0,) + spec.fingers[1:])
    with pytest.raises(glove.GloveDesignError) as exc:
        glove.design_glove(bad, designer=designer)
    e = exc.value
    msg = str(e)
    om_max, Wk, Pk = designer.max_bend()
    assert e.finger == "index" and e.joint == "PIP"
    assert e.needed == pytest.approx(2.8) and e.achievable == pytest.approx(om_max)
    for part in ("'index'", "PIP", "56 deg", "20 mm", "2.8 deg/mm", f"{om_max:.4g} deg/mm", f"{Wk:.4g} mm",
                 "240 kPa", "ballooning"):
        assert part in msg, part
    assert isinstance(e, ValueError)


def test_cli_writes_json_and_pngs(tmp_path, design):
    out = tmp_path / "out"
    assert cli.main(["glove", FILE, "--out", str(out)]) == 0
    data = json.loads((out / "glove.json").read_text())
    assert data["schema"] == "softjax.glove-result/1" and data["shared_width_mm"] == design.shared_width_mm
    for fj, f in zip(data["fingers"], design.fingers):
        assert fj["name"] == f.name and fj["width_mm"] == f.op.width_mm
        assert fj["operating_pressure_kpa"] == f.op.pressure_kpa
        assert [s["length_mm"] for s in fj["segments"]] == [s.length_mm for s in f.layout.segments]
        assert {s["type"] for s in fj["segments"]} == {"straight", "bending"}
        assert [d["name"] for d in fj["dropped"]] == [d.name for d in f.layout.dropped]
        assert fj["tip_error_mm"] < 1e-9
    assert data["thumb"]["segments"][0]["length_mm"] == 50.0
    # the sampled omega(W, P_op(W)): every sample of this file (margin 0.95) is ok; the maximum is at the kink
    c = data["width_curve"]
    assert c["width_mm"] == sorted(c["width_mm"]) and all(c["ok"])
    assert None not in c["bend_per_length_deg_per_mm"]
    assert data["kink_width_mm"] in c["width_mm"]
    assert max(c["bend_per_length_deg_per_mm"]) == data["max_achievable"]["bend_per_length_deg_per_mm"]
    assert data["requirement_set"] == "default" and data["requirements"]["bending_length_rule"] == "fixed"
    assert all(j["max_bending_length_mm"] == 30.0 for fj in data["fingers"] for j in fj["joints"])
    for name in ("index", "middle", "ring", "little", "thumb", "width_curve", "overview"):
        png = (out / f"{name}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    assert cli.main(["glove", str(tmp_path / "missing.toml"), "--out", str(out)]) == 2


def test_bend_per_length_matches_the_textile_state(designer):
    _, s = designer.state(10.3, designer.p_limit)
    assert float(glove.bend_per_length(10.3, s.y)) == pytest.approx(float(s.psi_per_L), rel=1e-14)
    assert float(jnp.abs(s.residual_norm)) < 1e-10


def test_per_finger_widths_option(spec, design, designer):
    per = glove.design_glove(spec, shared_width=False, designer=designer)
    assert per.shared_width_mm is None
    for a, b in zip(per.fingers, design.fingers):
        assert a.op.width_mm == b.own.width_mm and a.layout.tip_error_mm < 1e-9
    little = next(f for f in per.fingers if f.name == "little")
    assert little.op.width_mm == 10.0 and little.op.omega_deg_per_mm > little.required_omega_deg_per_mm
    assert per.thumb.op.width_mm == 10.0


def test_figures_name_every_number_with_its_unit(design):
    import re

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from softjax.plots import glove as gp

    fig = gp.plot_finger(design.fingers[0])
    ax = fig.axes[0]
    texts = [t.get_text() for t in ax.texts] + [c.txt._text.get_text() for c in ax.artists
                                                 if hasattr(c, "txt")]
    caption = "\n".join(texts)
    assert re.search(r"width W = \d+\.\d+ mm", caption) and re.search(r"P_crit = \d+ kPa", caption)
    assert not re.search(r"\bW \d", caption) and not re.search(r"P_crit \d", caption)
    if design.fingers[0].layout.closure_mm:
        assert "tip closure (length added so the tip lands on the target tip)" in caption
    assert {"MCP", "PIP", "DIP"} <= {t.split()[0] for t in texts if t}
    assert ax.get_xlabel() == "x (mm)" and ax.get_ylabel() == "y (mm)"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    drawn = [ln.get_label() for ln in ax.get_lines() if not ln.get_label().startswith("_")]
    assert set(drawn) <= set(labels) and any("base" in lab for lab in labels)
    fig2 = gp.plot_width_curve(design)
    for a in fig2.axes:
        assert a.get_xlabel() == "width W (mm)" and a.get_ylabel().endswith(("(°/mm)", "(kPa)"))
    plt.close(fig)
    plt.close(fig2)


def test_progress_lines_cover_the_waits_and_change_nothing(spec, design):
    lines = []
    again = glove.design_glove(spec, progress=lines.append)
    assert [f.op.width_mm for f in again.fingers] == [f.op.width_mm for f in design.fingers]
    assert any("compiling the textile solves" in ln for ln in lines)
    assert any("sampling omega(W, P_op(W))" in ln and "widths" in ln for ln in lines)
    names = {ln.split()[1].rstrip(":") for ln in lines if "narrowest width for" in ln}
    assert names == {f.name for f in spec.fingers}
