"""Index-finger design through the real tube and bending models: exact gradients and recovery of the
published design from the source's initial guess (docs/physics.md section 5).

One compiled function (residuals + forward-mode Jacobian, batched over points) serves every check and
every optimiser method.
"""

from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from softjax.actuator import designfile
from softjax.actuator.optimise import METHODS, levenberg_marquardt, optimise, residual_jacobian
from softjax.actuator.segments import ElastomerModels
from softjax.core.transforms import random_starts, to_bounded

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def index():
    df = designfile.load(ROOT / "designs" / "index_finger.toml")
    pb = df.problem(ElastomerModels(df.actuator.materials))
    return df, pb, residual_jacobian(pb)


def test_gradient_implicit_vs_central_differences(index):
    _, pb, fun = index
    u = random_starts(pb.variables, 1, seed=7)[0]
    J, r = (np.asarray(a) for a in fun(jnp.asarray(np.stack([u, u]))))
    g = 2.0 * J[0].T @ r[0]  # d(sum r^2)/du through the implicit solves
    h = 1e-5
    fd = []
    for e in np.eye(len(u)):
        _, rr = fun(jnp.asarray(np.stack([u + h * e, u - h * e])))
        f = np.sum(np.asarray(rr) ** 2, axis=1)
        fd.append((f[0] - f[1]) / (2 * h))
    assert np.all(np.isfinite(g)) and np.all(np.abs(g) > 0)
    np.testing.assert_allclose(g, fd, rtol=1e-6)


def test_recovers_the_published_index_finger_from_the_source_guess(index):
    df, pb, fun = index
    u0 = pb.u_from_x(pb.x0_source())
    U0 = np.stack([u0, random_starts(pb.variables, 1, seed=1)[0]])
    res = levenberg_marquardt(pb, U0, max_iter=60, verbose=None, fun=fun)
    # start 0 converged by a stated criterion, and stopped within three iterations of the rounding
    # floor (the last iteration that changed its objective by more than 1e-12 relative)
    assert res.status[0] == "converged" and res.converged[0], res.message
    assert res.criterion[0] in ("relative_change", "gradient", "step")
    k = int(res.start_iterations[0])
    f = res.trace[: k + 1, 0]
    moved = np.flatnonzero(np.abs(np.diff(f)) > 1e-12 * f[1:])
    assert k - (moved[-1] + 1) <= 3, f
    np.testing.assert_array_equal(res.trace[k:, 0], res.value[0])  # nothing changes after the stop
    _, r = fun(jnp.asarray(res.u))
    r0 = np.asarray(r)[0].reshape(pb.targets.n, -1)  # start 0 = the source's guess; weights are 1/mm, 1/deg
    assert np.max(np.abs(r0[:, :4])) < 0.5  # link lengths, mm
    assert np.max(np.abs(r0[:, 4:])) < 0.5  # bend angles, deg
    x = np.asarray(to_bounded(pb.variables, jnp.asarray(res.u[0])))
    act = pb.actuator
    pub_a = {f"alpha[{s.name}]": s.published_alpha_deg for s in act.segments}
    pub_l = {f"length[{s.name}]": s.published_length_mm for s in act.segments}
    for v, xv in zip(pb.variables, x):
        if v.kind == "alpha":
            assert abs(np.rad2deg(xv) - pub_a[v.name]) < 0.5, v.name
        elif v.kind == "length":
            assert abs(xv - pub_l[v.name]) < 0.5, v.name
        else:
            assert abs(xv * 1000.0 - pb.targets.pressures_kpa[v.config]) < 0.5, v.name


def test_every_optimiser_method_reaches_the_same_optimum_and_reports_the_design_it_minimised(index):
    # every method a design file accepts, one start (the source's guess), on the one compiled Jacobian
    df, pb, fun = index
    assert tuple(METHODS) == ("lm", "lbfgsb")
    u0 = pb.u_from_x(pb.x0_source())[None]
    value, x = {}, {}
    for method, max_iter in (("lm", 60), ("lbfgsb", 400)):
        res = optimise(pb, u0, method, max_iter=max_iter, verbose=None, fun=fun)
        assert res.method == method and res.converged[0], res.message
        assert res.status == ("converged",) and res.message[0].startswith("converged (")
        assert res.criterion[0] in {"lm": ("relative_change", "gradient", "step"),
                                    "lbfgsb": ("projected_gradient",)}[method]
        assert res.start_iterations[0] < max_iter
        # the reported design (what run.design evaluates and writes to the recipe) is the one whose
        # objective the optimiser minimised: re-evaluate it
        _, r = fun(jnp.asarray(res.u))
        np.testing.assert_allclose(np.sum(np.asarray(r) ** 2, axis=1), res.value, rtol=1e-9)
        value[method] = float(res.value[0])
        x[method] = np.asarray(to_bounded(pb.variables, jnp.asarray(res.u[0])))
    np.testing.assert_allclose(value["lbfgsb"], value["lm"], rtol=1e-6)
    assert value["lm"] < 2e-4  # the targets' rounding (0.01 mm, 0.01 deg)
    # the same design (alpha rad, lengths mm, pressures MPa)
    np.testing.assert_allclose(x["lbfgsb"], x["lm"], rtol=1e-5, atol=1e-7)


def test_lbfgsb_at_its_iteration_limit_says_not_converged(index):
    _, pb, fun = index
    res = optimise(pb, pb.u_from_x(pb.x0_source())[None], "lbfgsb", max_iter=3, verbose=None, fun=fun)
    assert res.status == ("iteration_limit",) and not res.converged[0] and res.start_iterations[0] == 3
    assert res.grad_norm[0] > 1.0 and res.value[0] > 1.0  # far from the optimum (~1.4e-4)
    assert res.message[0].startswith("NOT CONVERGED (iteration limit 3 reached")
    assert res.relative_change[0] > 0.0  # it was still making progress
