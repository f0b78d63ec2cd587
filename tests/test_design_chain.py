"""3-D chain and joint measures from synthetic per-segment states (no physics model needed)."""

import jax
import jax.numpy as jnp
import numpy as np

from softjax.actuator.chain import forward, link_matrix, measures, polyline, skeleton, twist_matrix, walk
from softjax.actuator.segments import Actuator, SegmentSpec

S = SegmentSpec
INDEX = Actuator(
    (
        S("extending", "e1"),
        S("bending", "b1"),
        S("extending", "e2"),
        S("bending", "b2"),
        S("bending", "b3"),
        S("extending", "e3"),
    )
)
THUMB = Actuator(
    (
        S("twisting", "t"),
        S("bending", "b1"),
        S("extending", "e1"),
        S("bending", "b2"),
        S("extending", "e2"),
        S("bending", "b3"),
        S("extending", "e3"),
    ),
    first_link="first_joint",
)


def test_published_link_lengths_at_rest():
    # docs/physics.md section 5: index links 81, 47, 21.5, 22.5 mm; thumb 42.5, 34, 28 mm from joint 1
    ell = jnp.array([70.0, 22, 22, 28, 15, 15])
    np.testing.assert_allclose(link_matrix(INDEX) @ ell, [81, 47, 21.5, 22.5])
    ell = jnp.array([25.0, 15, 20, 30, 8, 22, 17])
    np.testing.assert_allclose(link_matrix(THUMB) @ ell, [42.5, 34, 28])
    # every segment's line is counted once in total (base layout)
    np.testing.assert_allclose(link_matrix(INDEX).sum(0), 1.0)


def test_straight_chain_is_a_line_and_chords_equal_links():
    ell = jnp.array([70.0, 22, 22, 28, 15, 15])
    z = jnp.zeros(6)
    pose = forward(INDEX, ell, z, z)
    np.testing.assert_allclose(pose.points[-1], [172.0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(pose.chords, measures(INDEX, ell, z, z).links, atol=1e-12)


def test_single_arc_geometry():
    # one bending segment of line length L and angle psi: end at (L sin psi/psi, 0, -L (1-cos psi)/psi)
    act = Actuator((S("bending", "b"),))
    L, psi = 30.0, 1.1
    pose = forward(act, jnp.array([L]), jnp.array([psi]), jnp.array([0.0]))
    R = L / psi
    np.testing.assert_allclose(pose.points[-1], [R * np.sin(psi), 0.0, -R * (1 - np.cos(psi))], atol=1e-12)
    # joint at the middle of the arc, at distance R from the centre
    np.testing.assert_allclose(np.linalg.norm(pose.joints[0] - np.array([0, 0, -R])), R, rtol=1e-12)
    # tangent turned by psi
    t_end = pose.frames[-1][:, 0]
    np.testing.assert_allclose(np.arccos(t_end @ np.array([1.0, 0, 0])), psi, rtol=1e-12)


def test_bend_angle_is_angle_between_tangents_and_frames_orthonormal():
    rng = np.random.default_rng(0)
    ell = jnp.asarray(rng.uniform(5, 40, 7))
    psi = jnp.asarray(np.where([k == "bending" for k in THUMB.kinds], rng.uniform(0.1, 1.5, 7), 0.0))
    th = jnp.asarray(np.where([k == "bending" for k in THUMB.kinds], 0.0, rng.uniform(-1, 1, 7)))
    pose = forward(THUMB, ell, psi, th)
    for i in THUMB.joints:
        c = pose.frames[i][:, 0] @ pose.frames[i + 1][:, 0]
        np.testing.assert_allclose(np.arccos(np.clip(c, -1, 1)), psi[i], atol=1e-10)
    for R in pose.frames:
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    m = measures(THUMB, ell, psi, th)
    np.testing.assert_allclose(m.twists, [th[0], th[0] + th[2], th[0] + th[2] + th[4]])
    np.testing.assert_allclose(twist_matrix(THUMB)[0], [1, 0, 0, 0, 0, 0, 0])


def test_twist_turns_the_bending_plane_out_of_plane():
    # without twist the chain stays in the x-z plane; a twist before the joint moves it to +-y
    act = Actuator((S("twisting", "t"), S("bending", "b"), S("extending", "e")), first_link="first_joint")
    ell, psi = jnp.array([20.0, 20.0, 20.0]), jnp.array([0.0, 1.0, 0.0])
    flat = forward(act, ell, psi, jnp.zeros(3))
    np.testing.assert_allclose(flat.points[:, 1], 0.0, atol=1e-12)
    q = forward(act, ell, psi, jnp.array([np.pi / 2, 0.0, 0.0]))
    # a quarter turn about +x takes the bending direction -z to +y
    assert q.points[-1][1] > 10.0 and abs(q.points[-1][2]) < 1e-10
    # the arc length along the line is unchanged by the twist
    np.testing.assert_allclose(
        np.linalg.norm(q.points[-1] - q.points[1]), np.linalg.norm(flat.points[-1] - flat.points[1])
    )


def test_polyline_matches_forward_and_psi_zero_is_smooth():
    ell = jnp.array([70.0, 22, 22, 28, 15, 15])
    psi = jnp.array([0, 0.8, 0, 1.2, 0.6, 0])
    pts = polyline(INDEX, ell, psi, jnp.zeros(6), n_arc=8)
    np.testing.assert_allclose(pts[-1], forward(INDEX, ell, psi, jnp.zeros(6)).points[-1], atol=1e-10)
    # d(end point)/d psi at psi = 0 is finite (sinc form) and equals (0, 0, -L/2)
    act = Actuator((S("bending", "b"),))
    g = jax.jacfwd(lambda p: forward(act, jnp.array([10.0]), p, jnp.zeros(1)).points[-1])(jnp.zeros(1))
    np.testing.assert_allclose(g[:, 0], [0, 0, -5.0], atol=1e-12)


def test_skeleton_is_a_walk_of_links_turned_at_the_joints():
    # straight: joints at the cumulative link lengths along +x
    pts = skeleton([10.0, 20.0, 5.0], [0.0, 0.0], [0.0, 0.0], "base")
    np.testing.assert_allclose(pts, [[0, 0, 0], [10, 0, 0], [30, 0, 0], [35, 0, 0]], atol=1e-12)
    # a 90 deg bend at joint 1 sends the next link towards -z; a 90 deg twist before it towards +y
    pts = skeleton([10.0, 20.0], [90.0], [0.0], "base")
    np.testing.assert_allclose(pts[-1], [10.0, 0.0, -20.0], atol=1e-12)
    pts = skeleton([10.0, 20.0], [90.0], [90.0], "base")
    np.testing.assert_allclose(pts[-1], [10.0, 20.0, 0.0], atol=1e-12)
    # links keep their lengths whatever the angles; first_joint starts at the origin (joint 1)
    rng = np.random.default_rng(4)
    L, B, T = rng.uniform(5, 30, 3), rng.uniform(0, 90, 3), np.cumsum(rng.uniform(-30, 30, 3))
    pts = skeleton(L, B, T, "first_joint")
    assert pts.shape == (4, 3)
    np.testing.assert_allclose(pts[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(np.diff(pts, axis=0), axis=1), L, rtol=1e-12)
    # the angle between consecutive links is the bend at the joint between them
    d = np.diff(pts, axis=0)
    cos = np.sum(d[:-1] * d[1:], axis=1) / (L[:-1] * L[1:])
    np.testing.assert_allclose(np.degrees(np.arccos(cos)), B[1:], rtol=1e-10)


def test_forward_polyline_and_skeleton_share_the_one_walker():
    ell = jnp.array([25.0, 15, 20, 30, 8, 22, 17])
    psi = jnp.array([0, 0.7, 0, 1.1, 0, 0.5, 0])
    th = jnp.array([0.4, 0, -0.2, 0, 0.3, 0, 0.1])
    pose = forward(THUMB, ell, psi, th)
    pts, frames = walk(THUMB.kinds, ell, psi, th)
    np.testing.assert_array_equal(pose.points, pts)
    np.testing.assert_array_equal(pose.frames, frames)
    # the polyline's segment boundaries are the walk's points
    line = polyline(THUMB, ell, psi, th, n_arc=4)
    idx = np.cumsum([0] + [4 if k == "bending" else 1 for k in THUMB.kinds])
    np.testing.assert_allclose(line[idx], pts, atol=1e-10)
    # the stick figure of the chain's own measures ends where a straight-link walk of them ends
    m = measures(THUMB, ell, psi, th)
    sk = skeleton(np.asarray(m.links), np.degrees(np.asarray(m.bends)), np.degrees(np.asarray(m.twists)),
                  THUMB.first_link)
    assert sk.shape == (len(THUMB.joints) + 1, 3)
    np.testing.assert_allclose(np.linalg.norm(np.diff(sk, axis=0), axis=1), m.links, rtol=1e-12)
