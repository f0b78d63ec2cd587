"""Worm-like pipe crawler (Connolly 2018 ch. 3): the published anchor, the anchoring mechanics (contact
pressure, holding force, blocked extender force, slip condition), the gait's force balance in its three
regimes, gradients of the distance per cycle against central differences, the gait design and the
`softjax crawl` outputs."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import jax
import numpy as np
import pytest

from softjax import tube
from softjax.core.errors import DesignFileError
from softjax.crawler import file as crawler_file
from softjax.crawler import gait as W
from softjax.crawler import plan as cp
from softjax.crawler.grip import segment_params

ROOT = Path(__file__).resolve().parents[1]
FILE = ROOT / "designs" / "pipe_crawler_published.toml"
C = crawler_file.load(FILE)
SETUP, ALPHA, P, GAIT = cp.setup_of(C)
MECH = cp.mechanics_program()  # the compiled program the CLI uses too
CYCLE = jax.jit(W.cycle, static_argnames="final")
L = np.asarray(SETUP.lengths)


@pytest.fixture(scope="module")
def m0():
    return jax.tree_util.tree_map(np.asarray, MECH(ALPHA, P, SETUP))


def test_published_anchor_diameter():
    r = cp.published_anchor(100.0)
    assert r.ok and abs(r.outer_diameter_rest_mm - 8.0) < 0.01
    # analytical free outer diameter at 100 kPa: 15.008 mm against the source's 14.5 mm (+3.5 %)
    assert r.outer_diameter_mm == pytest.approx(15.0083, abs=2e-3)
    assert 0.0 < r.difference_mm < 0.6 and r.outer_diameter_mm > C.pipe_diameter_mm
    # the differences are those of the diameters, and the diameter is the free state's
    assert r.source_outer_diameter_mm == cp.SOURCE_OD_MM == 14.5
    assert r.difference_mm == r.outer_diameter_mm - 14.5
    assert r.difference_percent == pytest.approx(100.0 * r.difference_mm / 14.5, rel=1e-12)
    p = tube.make_params(alpha_deg=(70.0, -70.0), Ri=3.0, wall=1.0, elastomer="Elastosil M4601",
                         fibre="Kevlar fibre")
    st = tube.solve(p, 0.1)
    assert r.outer_diameter_mm == pytest.approx(2.0 * float(st.ro), rel=1e-9)
    assert r.lambda_z == pytest.approx(float(st.lambda_z), rel=1e-9)


def test_contact_pressure_sticking(m0):
    """p_w = P - P_touch: zero at the touch pressure, slope 1 above it, no grip below it; the touch state
    is the free state at P_touch (two formulations agree)."""
    pt = float(m0.p_touch[0])
    free = tube.solve(segment_params(SETUP, ALPHA)[0], pt)
    assert float(free.ro) == pytest.approx(SETUP.R, rel=1e-9)
    assert float(free.lambda_z) == pytest.approx(float(m0.lam_touch[0]), rel=1e-9)
    pws = []
    for dp in (1e-6, 0.005, 0.01):
        m = MECH(ALPHA, P.at[0].set(pt + dp), SETUP)
        assert bool(m.touches[0])
        pws.append(float(m.p_wall[0]))
    np.testing.assert_allclose(pws, [1e-6, 0.005, 0.01], rtol=1e-7)
    assert float(m.lam_anchor[0]) == pytest.approx(float(m0.lam_touch[0]), rel=1e-12)  # length held
    below = MECH(ALPHA, P.at[0].set(0.9 * pt), SETUP)
    assert not bool(below.touches[0]) and float(below.f_hold[0]) == 0.0 and float(below.p_wall[0]) == 0.0
    assert float(below.ro_anchor[0]) < SETUP.R


def test_holding_and_blocked_force(m0):
    fh = SETUP.mu * m0.p_wall[0] * 2 * math.pi * SETUP.R * m0.lam_touch[0] * L[0] * SETUP.contact_fraction
    assert float(m0.f_hold[0]) == pytest.approx(float(fh), rel=1e-12)
    blk = tube.solve(segment_params(SETUP, ALPHA)[1], P[1], opts=tube.Options(mode="blocked_extension"),
                     constraint=1.0)
    assert float(m0.f_block) == pytest.approx(-float(blk.force), rel=1e-12) and float(m0.f_block) > 0
    assert float(m0.stroke) == pytest.approx((float(m0.lam_ext) - 1.0) * L[1], rel=1e-12)


@pytest.mark.parametrize("load", [0.0, 0.5, 1e6])
def test_zero_friction_never_advances(load):
    s = SETUP._replace(mu=0.0)
    m = MECH(ALPHA, P, s)
    cyc = CYCLE(m, s, load, final=False)
    assert abs(float(cyc.distance)) < 1e-12
    if load == 0.0:  # no external axial force at all: the centre of mass stays (every phase)
        Ls = np.asarray(cyc.lengths)
        com = np.asarray(cyc.x_rear) + (L * (np.cumsum(Ls, 1) - 0.5 * Ls)).sum(1) / L.sum()  # masses ~ L
        com0 = (L * (np.cumsum(L) - 0.5 * L)).sum() / L.sum()
        np.testing.assert_allclose(com, com0, atol=1e-12)


def test_ample_friction_distance(m0):
    d1, d3 = (1 - m0.lam_anchor) * L[[0, 2]]
    s, fb = float(m0.stroke), float(m0.f_block)
    assert min(m0.f_hold) > fb  # the published anchors hold the blocked push at friction 0.5
    for load in (1e-3, 0.5, 2.0):  # below the holding forces: free stroke less the front anchor's contraction
        cyc = CYCLE(m0, SETUP, load, final=False)
        assert float(cyc.distance) == pytest.approx(s * (1 - load / fb) - d3, rel=1e-12)
        assert np.abs(cyc.slip).max() == 0.0
        np.testing.assert_allclose(np.asarray(cyc.lengths[-1]), L, rtol=0, atol=1e-12)  # back at rest
    cyc = CYCLE(m0, SETUP, 0.0, final=False)  # no load at all: phases 0 and 5 keep the centre of mass
    expect = s - (L[0] * d1 / 2 + (L[2] / 2 + L[3]) * d3) / L.sum()
    assert float(cyc.distance) == pytest.approx(expect, rel=1e-12)
    assert cp.cycles_for(float(cyc.distance), 300.0, L.sum()) == math.ceil((300.0 - L.sum()) / expect)


def test_slip_exactly_at_blocked_force(m0):
    """Front blocked: the rear anchor slips in the power stroke iff F_hold < F_b, by s (1 - F_hold / F_b)."""
    fb, s = float(m0.f_block), float(m0.stroke)
    mu_star = fb / (float(m0.f_hold[0]) / SETUP.mu)
    info = {"slip_friction": mu_star}
    for f, slips in ((1 - 1e-4, True), (1 + 1e-4, False)):
        st = SETUP._replace(mu=mu_star * f)
        m = MECH(ALPHA, P, st)
        cyc = CYCLE(m, st, 1e6, final=False)
        slip = -float(cyc.slip[1, 0])  # phase 1 "extend", rear anchor (backwards)
        assert (slip > 0) == slips, (f, slip)
        assert slip == pytest.approx(max(0.0, s * (1 - float(m.f_hold[0]) / fb)), abs=1e-12)
        assert float(m.f_hold[0]) == pytest.approx(fb * f, rel=1e-12)
    assert info["slip_friction"] == pytest.approx(0.29896, abs=1e-4)
    # a finite front load: the weaker side gives way; the anchor slips when F_hold < load < F_b
    st = SETUP._replace(mu=0.2)
    m = MECH(ALPHA, P, st)
    assert float(m.f_hold[0]) < 4.0 < fb
    cyc = CYCLE(m, st, 4.0, final=False)
    assert float(cyc.slip[1, 0]) == pytest.approx(-s * (1 - float(m.f_hold[0]) / fb), rel=1e-12)


def test_gradients_vs_central_differences():
    """d(distance per cycle)/d(anchor angle, extender angle, extender pressure, rotator angle): the exact
    Jacobian of the gait design (forward mode through the implicit solves) against central differences of
    the same compiled residuals (r0 = 1 / d)."""
    from softjax.actuator.optimise import residual_jacobian

    gp = cp.gait_problem(C)
    fun = residual_jacobian(gp)
    x = gp.x0()
    J, r = fun.of_x(x[None])
    d = 1.0 / float(r[0, 0])
    g = -d * d * np.asarray(J[0, 0])
    ev = cp.evaluate(C)
    assert d == pytest.approx(ev.distance_per_cycle_mm, rel=1e-12)
    hold_per_mu = ev.anchors[0].holding_force_n / ev.friction
    assert ev.slip_friction == pytest.approx(ev.extender.blocked_force_n / hold_per_mu, rel=1e-12)
    fd = []
    for i, h in enumerate((1e-6, 1e-6, 1e-7, 1e-6)):  # rad, rad, MPa, rad
        e = np.zeros(4)
        e[i] = h
        dp = 1.0 / float(fun.of_x((x + e)[None])[1][0, 0])
        dm = 1.0 / float(fun.of_x((x - e)[None])[1][0, 0])
        fd.append((dp - dm) / (2 * h))
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-9)
    assert abs(g[0]) > 0.1 and abs(g[1]) > 1.0 and g[2] > 10.0  # mm/rad, mm/rad, mm/MPa
    assert g[3] == 0.0 and abs(fd[3]) < 1e-6  # the rotator is not part of the cycle


def test_gait_design_improves_and_holds():
    before = cp.evaluate(C)
    a, Pd, res, gp = cp.design_gait(C, max_iter=12)
    after = cp.evaluate(C, a, Pd)
    assert after.distance_per_cycle_mm > 1.5 * before.distance_per_cycle_mm
    assert after.grip_margin >= GAIT.min_grip_margin - 1e-3
    assert after.final_prong_twist_deg == pytest.approx(C.segments[3].twist_deg, abs=0.05)
    assert all(s.ok for s in after.segments)
    x = np.asarray(gp.x0())
    assert all(v.lo <= xi <= v.hi for v, xi in zip(gp.variables, x, strict=True))


def test_gait_evaluation_is_consistent(m0):
    """The typed evaluation: each derived number equals its recomputation from the mechanics and the
    file; the timeline advances by the distance per cycle."""
    ev = cp.evaluate(C)
    assert isinstance(ev, cp.GaitEvaluation)
    assert [s.name for s in ev.segments] == [s.name for s in C.segments]
    for s, seg in zip(ev.segments, C.segments, strict=True):
        assert s.alpha_deg == pytest.approx(seg.alpha_deg, rel=1e-12)
        assert s.pressure_kpa == pytest.approx(seg.pressure_kpa, rel=1e-12) and s.ok
    assert ev.worm_length_mm == pytest.approx(sum(s.length_mm for s in C.segments), rel=1e-15)
    assert ev.cycles_for_pipe == W.cycles_for(ev.distance_per_cycle_mm, ev.pipe_length_mm, ev.worm_length_mm)
    assert ev.extender.wall_gap_mm == pytest.approx(SETUP.R - ev.extender.ro_mm, abs=1e-12)
    assert ev.extender.blocked_force_n == float(m0.f_block)
    assert ev.rotator.prong_twist_deg == ev.final_prong_twist_deg
    assert ev.grip_margin == pytest.approx(min(a.holding_force_n for a in ev.anchors)
                                           / ev.extender.blocked_force_n - 1.0, rel=1e-12)
    for k, a in enumerate(ev.anchors):
        assert a.length_change_mm == pytest.approx((float(m0.lam_anchor[k]) - 1.0) * L[2 * k], rel=1e-12)
    pk = [s.pressure_kpa for s in ev.segments]
    tl = W.timeline(m0, SETUP, pk, GAIT.load_n, cycles=2, sub=2)
    assert isinstance(tl, W.Timeline) and tl.pressure_kpa.shape == (tl.t.size, 4)
    np.testing.assert_allclose(tl.x_front, tl.x_rear + tl.lengths.sum(axis=1), rtol=1e-15)
    n6 = len(W.PHASES)
    np.testing.assert_allclose(tl.ends_rear[n6:2 * n6] - tl.ends_rear[:n6], ev.distance_per_cycle_mm,
                               rtol=1e-12, atol=1e-12)


def _crawl(argv):
    from softjax.cli import crawl

    p = argparse.ArgumentParser()
    crawl.add_arguments(p)
    return crawl.run(p.parse_args(argv))


def test_cli_writes_the_set(tmp_path):
    out = tmp_path / "out"
    assert _crawl([str(FILE), "--out", str(out), "--quiet", "--cycles", "2"]) == 0
    assert sorted(q.name for q in out.iterdir()) == ["crawl.gif", "gait.json", "gait.png"]
    g = json.loads((out / "gait.json").read_text())
    assert g["schema"] == "softjax.crawl/1"
    assert g["gait"]["distance_per_cycle_mm"] > 0 and g["gait"]["cycles_for_pipe"] >= 1
    assert g["published_anchor"]["source_outer_diameter_mm"] == 14.5
    # gait.json is the typed evaluation and anchor check, written by softjax.reports.crawler
    from softjax.reports import crawler as report

    ev = cp.evaluate(C)
    doc = report.build_gait(C, str(FILE), g["softjax_version"], cp.published_anchor(), ev)
    assert json.loads(json.dumps(doc)) == g
    assert g["design"] == {s.name: {"alpha_deg": s.alpha_deg, "pressure_kpa": s.pressure_kpa}
                           for s in ev.segments}
    from PIL import Image

    with Image.open(out / "crawl.gif") as im:
        assert 10 <= im.n_frames <= 41


def test_cli_refuses_wrong_roles(tmp_path):
    text = FILE.read_text().replace('role = "rotator"', 'role = "extender"').replace(
        "twist_deg = -90.0", "")
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(DesignFileError, match="roles"):
        _crawl([str(f), "--out", str(tmp_path / "o"), "--quiet", "--no-plots"])


def test_gait_table_is_validated(tmp_path):
    text = FILE.read_text()
    bad = tmp_path / "bad.toml"
    for a, b, msg in (("friction = 0.5", "friction = -0.1", r"gait.friction"),
                      ("cycles = 3", "cycles = 0", r"gait.cycles"),
                      ('objective = "segments"', 'objective = "speed"', r"gait.objective"),
                      ("contact_fraction = 1.0", "contact_fraction = 1.5", r"gait.contact_fraction"),
                      ("load_n = 0.0", "load_n = 0.0\nspeed = 1.0", r"unknown key 'gait.speed'|speed")):
        bad.write_text(text.replace(a, b, 1))
        with pytest.raises(DesignFileError, match=msg):
            crawler_file.load(bad)
    assert crawler_file.load(ROOT / "designs" / "pipe_crawler.toml").gait is None  # the table is optional
