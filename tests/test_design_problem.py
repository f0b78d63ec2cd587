"""Objective assembly, projection of extending lengths, infeasibility handling (analytic mock model)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from _design_mock import MockModels

from softjax.actuator.chain import measures
from softjax.actuator.optimise import optimise
from softjax.actuator.problem import PENALTY, Problem, Targets
from softjax.actuator.segments import Actuator, SegmentSpec, lines, responses
from softjax.core.transforms import random_starts, to_bounded

S = SegmentSpec
M = MockModels()
THUMB = Actuator(
    (
        S("twisting", "t", 5, 10, None, None, 5, 25),
        S("bending", "b1", 5, 10, None, None, 5, 15),
        S("extending", "e1", 5, 20, None, None, 41, 20),
        S("bending", "b2", 5, 10, None, None, 8, 30),
        S("extending", "e2", 5, 8, None, None, 30, 8),
    ),
    first_link="first_joint",
)
P_GEN = np.array([0.01, 0.02, 0.03, 0.04])


def _targets(act, P=P_GEN):
    a = jnp.deg2rad(jnp.array([s.published_alpha_deg for s in act.segments]))
    l0 = jnp.array([s.published_length_mm for s in act.segments], float)
    L, B, T = [], [], []
    for p in P:
        m = measures(act, *lines(M, act, a, responses(M, act, a, p), l0))
        L.append(np.asarray(m.links))
        B.append(np.rad2deg(np.asarray(m.bends)))
        T.append(np.rad2deg(np.asarray(m.twists)))
    return Targets(tuple(map(tuple, L)), tuple(map(tuple, B)), tuple(map(tuple, T)))


def _x_published(pb):
    act = pb.actuator
    x = []
    for v in pb.variables:
        s = act.segments[v.segment] if v.segment >= 0 else None
        x.append(
            np.deg2rad(s.published_alpha_deg)
            if v.kind == "alpha"
            else s.published_length_mm
            if v.kind == "length"
            else P_GEN[v.config]
        )
    return jnp.asarray(x)


@pytest.fixture(scope="module")
def pb():
    return Problem(THUMB, _targets(THUMB), models=M)


def test_variables_and_zero_residual_at_the_generating_design(pb):
    names = [v.name for v in pb.variables]
    # lengths of extending segments are not variables; bending and twisting ones are
    assert "length[e1]" not in names and "length[b1]" in names and "length[t]" in names
    assert names[-4:] == [f"pressure[{i}]" for i in range(1, 5)]
    ev = pb.evaluate(_x_published(pb))
    np.testing.assert_allclose(ev.residuals, 0.0, atol=1e-8)
    # projected extending lengths recover the generating ones
    np.testing.assert_allclose(np.asarray(ev.l0)[[2, 4]], [20.0, 8.0], rtol=1e-9)
    assert ev.residuals.shape == (4 * (2 + 2 + 2),)


def test_source_objective_vanishes_at_the_generating_design():
    pb = Problem(THUMB, _targets(THUMB), models=M, objective="source")
    r = pb.residuals(jnp.asarray(pb.u_from_x(np.asarray(_x_published(pb)), margin=0.0)))
    np.testing.assert_allclose(r, 0.0, atol=1e-7)


def test_infeasible_configuration_gives_a_finite_penalty_not_nan(pb):
    # the mock twisting segment has no equilibrium above 0.05 + 0.2 cos^8(alpha) MPa: alpha = 50 deg at 80 kPa
    x = np.asarray(_x_published(pb)).copy()
    x[0] = np.deg2rad(49.0)
    x[-1] = 0.079
    assert not bool(M.respond("twisting", x[0], x[-1]).feasible)
    u = jnp.asarray(pb.u_from_x(x, margin=1e-3))
    r = pb.residuals(u)
    assert np.all(np.isfinite(r))
    n_c = len(r) // 4
    np.testing.assert_allclose(r[-n_c:], PENALTY * (1 + x[-1] / 0.08), rtol=1e-3)
    J = jax.jacfwd(pb.residuals)(u)
    assert np.all(np.isfinite(J))
    # the penalty pushes the offending pressure down
    assert np.all(J[-n_c:, -1] > 0)
    # the other configurations are untouched by the bad one except through the projection
    assert np.all(np.abs(r[:-n_c]) < PENALTY / 10)


def test_multistart_lm_recovers_the_mock_design(pb):
    u0 = pb.u_from_x(pb.x0_source())
    U0 = np.vstack([u0, random_starts(pb.variables, 3, seed=0)])
    res = optimise(pb, U0, "lm", max_iter=80, verbose=None)
    assert res.status[res.best] == "converged", res.message[res.best]
    ev = pb.evaluate(to_bounded(pb.variables, jnp.asarray(res.u[res.best])))
    # every target met to 1 micrometre / 0.001 degree (times its weight): the design question answered
    tol = pb.residual_tolerances()
    assert np.all(np.abs(np.asarray(ev.residuals)) <= tol * (1 + 1e-9))
    assert res.value[res.best] <= np.sum(tol**2) and res.value[res.best] < 1e-4 * res.history[0][1]
    assert res.history[-1][1] <= res.history[0][1]


def test_bad_problem_definitions():
    with pytest.raises(ValueError, match="link lengths must be"):
        Problem(THUMB, Targets(((1.0, 2.0, 3.0),), ((1.0, 2.0),)), models=M)
    with pytest.raises(ValueError, match="objective"):
        Problem(THUMB, _targets(THUMB), models=M, objective="fancy")
    bad = Actuator((S("extending", "e"), S("bending", "b")), first_link="first_joint")
    with pytest.raises(ValueError, match="lies in no link"):
        Problem(bad, Targets(((1.0,),), ((1.0,),)), models=M)
