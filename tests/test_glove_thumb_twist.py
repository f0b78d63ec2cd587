"""The glove's twisting thumb (softjax.glove.thumb, docs/physics.md section 6.5): implicit gradients, the
plain limit, the optimised twist against the plain thumb, the [thumb] keys' validation, and the figures
(thumb.png, overview.png) drawn from the design's chains."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax.core.errors import DesignFileError
from softjax.glove import design as gd
from softjax.glove import file as gf
from softjax.glove import thumb as th

ROOT = Path(__file__).resolve().parents[1]
GLOVE = ROOT / "designs" / "glove.toml"
D = np.pi / 180.0


@pytest.fixture(scope="module")
def setup():
    """The shipped glove's thumb targets and a thumb model at 12 mm and its operating pressure (one Newton
    ramp; the full width search is not needed for these checks)."""
    spec = gf.load(GLOVE)
    d = gd.designer_for(spec)
    op = d.point(12.0)
    return spec.thumb_targets, d, op, th.model_for(d.base, op)


def test_shipped_targets_are_the_thumb_files_closed_configuration(tmp_path):
    t = gf.load(GLOVE).thumb_targets
    assert t.joint_names == ("cmc", "mcp", "ip") and t.first_link == "first_joint"
    assert t.twists_deg == (-60.28, -60.28, -60.28) and t.bends_deg == (25.65, 51.29, 37.61)
    f = gf.load(_glove_with_thumb(tmp_path, 'targets = "thumb.toml"')).thumb_targets  # the target file's
    assert (f.links_mm, f.bends_deg, f.twists_deg, f.joint_names) == (t.links_mm, t.bends_deg, t.twists_deg,
                                                                      t.joint_names)
    assert "configuration 4 (last)" in f.source


def test_gradient_against_central_differences(setup):
    targets, d, _, model = setup
    tg = tuple(jnp.asarray(v, float) for v in (targets.links_mm, targets.bends_deg, targets.twists_deg))
    w = jnp.asarray(targets.weights, float)
    x = jnp.array([-12.0 * D, 5.0 * D, 8.0 * D, 18.0, 27.0, 22.0])
    f = jax.jit(lambda x: th.objective(x, tg, w, model, d.opts))
    g = np.asarray(jax.jit(jax.grad(lambda x: th.objective(x, tg, w, model, d.opts)))(x))
    for i, h in ((0, 1e-5), (4, 1e-5)):  # a wale angle (rad) and a length (mm)
        e = jnp.zeros(6).at[i].set(h)
        cd = (float(f(x + e)) - float(f(x - e))) / (2 * h)
        assert g[i] == pytest.approx(cd, rel=1e-5, abs=1e-6)
    assert abs(g[0]) > 1.0  # the wale angle matters (the twist error)


def test_zero_wale_is_the_plain_bending_thumb(setup):
    targets, d, op, model = setup
    L = th.plain_lengths(targets, op.omega_deg_per_mm)
    e = th.evaluate(np.zeros(3), L, targets, model, d.opts)
    assert np.all(e.twists_deg == 0.0) and np.all(e.twist_per_length_deg_per_mm == 0.0)
    np.testing.assert_allclose(e.bends_deg, op.omega_deg_per_mm * L, rtol=1e-10)
    np.testing.assert_allclose(e.bends_deg, targets.bends_deg, rtol=1e-10)  # lengths inside the range
    # a plane chain: every joint and the tip on the base bending plane (y = 0), as the plain arcs
    assert np.max(np.abs(e.joints_mm[:, 1])) < 1e-12 and abs(e.tip_mm[1]) < 1e-12
    # the first joint is the middle of an arc of length L1 turning psi1: its chord from the base
    p1 = np.deg2rad(e.bends_deg[0]) / 2
    assert np.linalg.norm(e.joints_mm[0]) == pytest.approx(L[0] / 2 * np.sinc(p1 / (2 * np.pi)), rel=1e-12)


@pytest.fixture(scope="module")
def twist(setup):
    """The twisting thumb designed at ``setup``'s operating point (one least squares for the module)."""
    targets, d, op, _ = setup
    return th.design_twist_thumb(targets, d.base, op, d.opts)


def test_optimised_thumb_twists_closer_than_the_plain_thumb(twist):
    r = twist
    tw, pl = r.twisting.errors, r.plain.errors
    assert pl.twist_deg == pytest.approx(60.28)
    assert tw.twist_deg < 0.7 * pl.twist_deg
    assert r.twisting.ok and np.all(np.abs(r.twisting.wale_deg) <= 30.0 + 1e-9)
    assert np.all((r.twisting.lengths_mm >= 10.0 - 1e-9) & (r.twisting.lengths_mm <= 30.0 + 1e-9))
    assert r.objective < np.sum(np.square(60.28) * 3)  # better than the plain thumb's twist alone


def _glove_with_thumb(tmp_path, thumb_lines):
    text = GLOVE.read_text()
    head, tail = text.split("[thumb]", 1)
    tail = tail[tail.index("[fingers.index]"):]
    p = tmp_path / "glove.toml"
    p.write_text(head + "[thumb]\n" + thumb_lines + "\n\n" + tail)
    (tmp_path / "thumb.toml").write_text((ROOT / "designs" / "thumb.toml").read_text())
    return p


@pytest.mark.parametrize("lines, key, words", [
    ('targets = "thumb.toml"\nwale_angle_range_deg = [-80.0, 30.0]', "thumb.wale_angle_range_deg",
     ["-80", "-60", "60"]),
    ('targets = "thumb.toml"\nbending_length_range_mm = [0.0, 30.0]', "thumb.bending_length_range_mm",
     ["0", "1000"]),
    ('targets = "thumb.toml"\ntwist_weight_per_deg = -1.0', "thumb.twist_weight_per_deg", ["-1", "1e+06"]),
    ('link_lengths_mm = [49.0, 41.8, 29.7]\nbend_angles_deg = [25.0, 200.0, 37.0]\n'
     'twist_angles_deg = [-60.0, -60.0, -60.0]', "thumb.bend_angles_deg", ["200", "180"]),
    ('link_lengths_mm = [49.0, 41.8, 29.7]\nbend_angles_deg = [25.0, 51.0, 37.0]\n'
     'twist_angles_deg = [-60.0, -400.0, -60.0]', "thumb.twist_angles_deg", ["-400", "360"]),
    ('targets = "nothere.toml"', "thumb.targets", ["nothere.toml"]),
    ('targets = "thumb.toml"\ntarget_set = "open"', "thumb.target_set", ["open"]),
    ('link_lengths_mm = [49.0, 41.8]\nbend_angles_deg = [25.0, 51.0, 37.0]\n'
     'twist_angles_deg = [-60.0, -60.0, -60.0]', "thumb.link_lengths_mm", ["2 links", "3"]),
    ('link_lengths_mm = [49.0, 41.8, 29.7]\nbend_angles_deg = [25.0, 51.0, 37.0]',
     "thumb.twist_angles_deg", ["missing"]),
    ('wale_angle_range_deg = [-30.0, 30.0]', "thumb.wale_angle_range_deg", ["twist targets"]),
    ('twist_targets = "thumb.toml"', "thumb.twist_targets", ["unknown"]),
])
def test_validation_names_key_value_range(tmp_path, lines, key, words):
    with pytest.raises(DesignFileError) as exc:
        gf.load(_glove_with_thumb(tmp_path, lines))
    msg = str(exc.value)
    assert key in msg, msg
    for w in words:
        assert w in msg, msg


def test_inline_targets_and_plain_thumb_unchanged(tmp_path):
    s = gf.load(_glove_with_thumb(tmp_path, 'link_lengths_mm = [49.0, 41.8, 29.7]\n'
                                            'bend_angles_deg = [25.0, 51.0, 37.0]\n'
                                            'twist_angles_deg = [-60.0, -60.0, -60.0]\n'
                                            'joint_names = ["a", "b", "c"]'))
    assert s.thumb_length_mm is None and s.thumb_targets.joint_names == ("a", "b", "c")
    s = gf.load(_glove_with_thumb(tmp_path, "bending_length_mm = 50.0"))
    assert s.thumb_length_mm == 50.0 and s.thumb_targets is None


def test_the_glove_chain_without_twist_is_the_design_chain():
    # two formulations of the same chain: the glove's SE(3) helix pieces at tau = 0 and the design
    # chain's arcs and straight pieces (with a twist of the frame on a straight piece = a zero-length
    # helix piece of pure twist)
    import numpy as np

    from softjax.actuator.chain import walk
    from softjax.glove.chain import compose

    kinds = ("straight", "bending", "straight", "bending", "straight", "bending")
    ell = np.array([12.0, 20.0, 8.0, 25.0, 5.0, 18.0])
    psi = np.radians([0.0, 35.0, 0.0, 60.0, 0.0, 45.0])
    theta = np.radians([0.0, 0.0, 20.0, 0.0, -10.0, 0.0])  # twists on straight pieces only
    pts, frames = walk(kinds, ell, psi, theta)
    # the glove chain: a straight piece then its twist as a zero-length piece
    g_ell, g_psi, g_tau = [], [], []
    for k, e, p_, t in zip(kinds, ell, psi, theta):
        g_ell.append(e), g_psi.append(p_), g_tau.append(0.0)
        if k != "bending":
            g_ell.append(0.0), g_psi.append(0.0), g_tau.append(t)
    pose = compose(np.array(g_ell), np.array(g_psi), np.array(g_tau))
    ends = [i + 1 for i, k in enumerate(kinds)]
    idx = np.cumsum([1 if k == "bending" else 2 for k in kinds])
    np.testing.assert_allclose(np.asarray(pose.points)[idx], np.asarray(pts)[ends], atol=1e-10)
    np.testing.assert_allclose(np.asarray(pose.frames)[idx], np.asarray(frames)[ends], atol=1e-12)


def _line(ax, gid):
    (ln,) = [ln for ln in ax.get_lines() if ln.get_gid() == gid]
    return np.column_stack([ln.get_xdata(), ln.get_ydata()]).astype(float)


def _target_reference(tt):
    """The target chain computed independently: the elastomer designs' measured line (softjax.actuator.chain,
    another walker) of the thumb targets with the plain thumb's bending lengths."""
    from softjax.actuator.chain import measured_line
    from softjax.actuator.segments import Actuator, SegmentSpec

    t, n = tt.targets, len(tt.targets.bends_deg)
    segs = [s for j in t.joint_names for s in (SegmentSpec("bending", j), SegmentSpec("extending", "s"))]
    act = Actuator(tuple(segs), first_link=t.first_link)
    ell = np.zeros(2 * n)
    ell[0::2] = tt.plain.lengths_mm
    return measured_line(act, ell, t.links_mm, t.bends_deg, t.twists_deg)


def _rot_x(deg):
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def test_thumb_figure_draws_the_twisting_thumb_against_its_target(twist, tmp_path):
    import matplotlib.image as mpimg

    from softjax.cli import glove as cli_glove
    from softjax.cli._common import save_figures
    from softjax.glove.design import ThumbDesign
    from softjax.plots import use_agg

    use_agg()
    tt = twist
    plain = ThumbDesign(50.0, tt.op.omega_deg_per_mm * 50.0, tt.op)
    [(name, fig)] = cli_glove.thumb_figure(SimpleNamespace(thumb=plain, twist_thumb=tt))
    side, end = fig.axes[:2]
    assert name == "thumb.png" and "x-z" in side.get_title() and "y-z" in end.get_title()
    assert side.get_xlabel().startswith("x") and end.get_xlabel().startswith("y")
    assert side.get_ylabel().startswith("z") and end.get_ylabel().startswith("z")
    assert side.get_aspect() == 1.0 and end.get_aspect() == 1.0
    line, joints = _target_reference(tt)
    tip = line[-1]
    # the target is the plain thumb (links and bends exact) turned about the base axis by the twist the
    # targets put before the first joint (every joint's twist -60.28 deg: none between the joints)
    np.testing.assert_allclose(tip, _rot_x(tt.targets.twists_deg[0]) @ tt.plain.tip_mm, atol=1e-9)
    assert abs(tip[1]) > 0.5 * np.linalg.norm(tip[1:])  # well out of the base bending plane
    for ax, h in ((side, 0), (end, 1)):  # side view (x, z), end view (y, z)
        np.testing.assert_allclose(_line(ax, "target tip")[0], tip[[h, 2]], atol=1e-9)
        np.testing.assert_allclose(_line(ax, "target joints"), joints[:, [h, 2]], atol=1e-9)
        np.testing.assert_allclose(_line(ax, "target")[-1], tip[[h, 2]], atol=1e-9)
        for who, e in (("twisting", tt.twisting), ("plain", tt.plain)):
            np.testing.assert_allclose(_line(ax, f"{who} tip")[0], e.tip_mm[[h, 2]], atol=1e-9)
            np.testing.assert_allclose(_line(ax, who)[-1], e.tip_mm[[h, 2]], atol=1e-9)
            np.testing.assert_allclose(_line(ax, f"{who} joints"), e.joints_mm[:, [h, 2]], atol=1e-9)
    assert np.max(np.abs(_line(end, "plain")[:, 0])) < 1e-9  # the plain thumb stays in x-z
    # the twisting thumb leaves x-z towards the target and ends closer to the target tip
    assert np.sign(tt.twisting.tip_mm[1]) == np.sign(tip[1])
    assert np.linalg.norm(tt.twisting.tip_mm - tip) < 0.5 * np.linalg.norm(tt.plain.tip_mm - tip)
    title = fig._suptitle.get_text()
    a, b = tt.twisting.errors, tt.plain.errors
    assert f"twist {a.twist_deg:.1f}° | {b.twist_deg:.1f}°" in title
    assert f"bend {a.bend_deg:.1f}° | {b.bend_deg:.1f}°" in title and "mm" in title
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert f"twisting thumb's tip ({np.linalg.norm(tt.twisting.tip_mm - tip):.1f} mm from the target tip)" \
        in legend
    [path] = save_figures([(name, fig)], tmp_path, cli_glove.DPI)  # as the CLI writes it
    w, h = fig.get_size_inches() * cli_glove.DPI
    assert path.name == "thumb.png" and mpimg.imread(path).shape[:2] == (round(h), round(w))


def test_thumb_figure_without_twist_is_the_plain_arc(twist):
    import matplotlib.pyplot as plt

    from softjax.cli import glove as cli_glove
    from softjax.glove.design import ThumbDesign
    from softjax.plots import use_agg

    use_agg()
    op = twist.op
    plain = ThumbDesign(50.0, op.omega_deg_per_mm * 50.0, op)
    assert cli_glove.thumb_figure(SimpleNamespace(thumb=None, twist_thumb=None)) == []
    [(_, fig)] = cli_glove.thumb_figure(SimpleNamespace(thumb=plain, twist_thumb=None))
    assert len(fig.axes) == 1
    (arc,) = [ln for ln in fig.axes[0].get_lines() if ln.get_label() == "bending segment (arc)"]
    psi = np.radians(plain.bend_deg)  # a circular arc of length L turning psi ends at the chord
    np.testing.assert_allclose([arc.get_xdata()[-1], arc.get_ydata()[-1]],
                               [50.0 * np.sin(psi) / psi, -50.0 * (1 - np.cos(psi)) / psi], atol=1e-6)
    plt.close(fig)


def test_overview_side_view_has_the_thumbs_target_band(twist):
    import matplotlib.pyplot as plt

    from softjax.glove.design import ThumbDesign
    from softjax.plots import glove as gp
    from softjax.plots import use_agg

    use_agg()
    tt = twist
    base = dict(fingers=(), shared_width_mm=tt.op.width_mm, spec=SimpleNamespace(name="thumb only"))
    fig = gp.plot_overview(SimpleNamespace(thumb=None, twist_thumb=tt, **base))
    side = fig.axes[1]
    band, thumb = _line(side, "thumb target"), _line(side, "thumb actuator")
    line, _ = _target_reference(tt)
    np.testing.assert_allclose(band[-1], line[-1, [0, 2]], atol=1e-9)  # the same side projection (x, z)
    np.testing.assert_allclose(thumb[-1], tt.twisting.tip_mm[[0, 2]], atol=1e-9)
    (ln,) = [ln for ln in side.get_lines() if ln.get_gid() == "thumb target"]
    assert ln.get_alpha() < 0.5 and ln.get_linewidth() > 2 * 2.5  # a pale band under the 2.5 pt line
    plt.close(fig)
    plain = ThumbDesign(50.0, tt.op.omega_deg_per_mm * 50.0, tt.op)
    fig = gp.plot_overview(SimpleNamespace(thumb=plain, twist_thumb=None, **base))
    assert not [ln for ln in fig.axes[1].get_lines() if ln.get_gid() == "thumb target"]  # no plain target
    plt.close(fig)


def test_the_thumb_always_solves_with_the_twist(setup):
    """The glove's fingers use the untwisted textile system (their knits lie on the axes); the thumb's
    knits lie at angles, so its rates are the twisting solve's whatever options the caller passes: the
    same numbers with twist=False, every state ok, and a twist that flips with the wale angle."""
    _, d, _, model = setup
    assert d.opts.twist is False  # the fingers' fast system
    wale = jnp.array([10.0 * D, -10.0 * D])
    om, tr, ok = (np.asarray(a) for a in jax.jit(lambda w: th.rates(w, model, d.opts))(wale))
    om2, tr2, ok2 = (np.asarray(a) for a in jax.jit(
        lambda w: th.rates(w, model, d.opts._replace(twist=True)))(wale))
    assert ok.all() and ok2.all()
    np.testing.assert_array_equal(om, om2)
    np.testing.assert_array_equal(tr, tr2)
    assert abs(tr[0]) > 0 and tr[0] == pytest.approx(-tr[1], rel=1e-9)  # theta -> -theta flips the twist
    assert om[0] == pytest.approx(om[1], rel=1e-9)  # and keeps the bend
