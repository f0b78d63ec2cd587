"""Thumb design with its twist through the real models, and a real limit point handled as infeasibility."""

from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from softjax.actuator import designfile
from softjax.actuator.optimise import levenberg_marquardt, residual_jacobian
from softjax.actuator.problem import PENALTY
from softjax.actuator.segments import ElastomerModels
from softjax.core.transforms import random_starts, to_bounded

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def thumb():
    df = designfile.load(ROOT / "designs" / "thumb.toml")
    pb = df.problem(ElastomerModels(df.actuator.materials))
    return df, pb, residual_jacobian(pb)


def test_recovers_the_published_thumb_with_its_twist(thumb):
    df, pb, fun = thumb
    u0 = pb.u_from_x(pb.x0_source())
    U0 = np.stack([u0, random_starts(pb.variables, 1, seed=1)[0]])
    res = levenberg_marquardt(pb, U0, max_iter=70, verbose=None, fun=fun)
    _, r = fun(jnp.asarray(res.u))
    r0 = np.asarray(r)[0].reshape(pb.targets.n, 3, 3)  # (config, [links, bends, twists], joint)
    assert np.max(np.abs(r0[:, 0])) < 0.5  # mm
    assert np.max(np.abs(r0[:, 1])) < 0.5  # deg
    assert np.max(np.abs(r0[:, 2])) < 0.5  # deg (twist)
    x = np.asarray(to_bounded(pb.variables, jnp.asarray(res.u[0])))
    names = [v.name for v in pb.variables]
    assert abs(np.rad2deg(x[names.index("alpha[twist]")]) - 5.0) < 0.5
    assert abs(x[names.index("length[twist]")] - 25.0) < 0.5
    # the twist makes the motion leave the x-z plane (out-of-plane opposition)
    assert abs(np.asarray(pb.targets.twists_deg)[-1, 0]) > 45.0


def test_limit_point_makes_a_configuration_infeasible_without_nan(thumb):
    # a one-family tube at 20 deg has its limit near 47 kPa (softjax.tube.limit_pressure): at 75 kPa the
    # twisting segment has no loaded-branch equilibrium
    _, pb, fun = thumb
    x = np.array(to_bounded(pb.variables, jnp.asarray(pb.u_from_x(pb.x0_source()))))
    names = [v.name for v in pb.variables]
    x[names.index("alpha[twist]")] = np.deg2rad(20.0)
    for i, p in enumerate((0.010, 0.020, 0.030, 0.075)):
        x[names.index(f"pressure[{i + 1}]")] = p
    u = pb.u_from_x(x, margin=1e-4)
    J, r = (np.asarray(a) for a in fun(jnp.asarray(np.stack([u, u]))))
    assert np.all(np.isfinite(r)) and np.all(np.isfinite(J))
    rc = r[0].reshape(4, -1)
    np.testing.assert_allclose(rc[3], PENALTY * (1.0 + 75.0 / 80.0), rtol=1e-3)  # infeasible: penalty
    assert np.all(np.abs(rc[:3]) < PENALTY / 5)  # the lower pressures stay feasible (real residuals)
    # the objective's gradient asks for a lower pressure in the infeasible configuration
    g = 2.0 * J[0].T @ r[0]
    assert g[names.index("pressure[4]")] > 0
