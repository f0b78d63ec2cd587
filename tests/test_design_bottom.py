"""Glove-mounted index finger: the bottom line follows the motion, same targets as the top-line design."""

from pathlib import Path

import jax.numpy as jnp
import numpy as np

from softjax.actuator import designfile
from softjax.actuator.optimise import levenberg_marquardt, residual_jacobian
from softjax.actuator.segments import ElastomerModels, Response
from softjax.core.transforms import to_bounded

ROOT = Path(__file__).resolve().parents[1]


def test_glove_mounted_index_finger_from_the_same_targets():
    top = designfile.load(ROOT / "designs" / "index_finger.toml")
    df = designfile.load(ROOT / "designs" / "index_finger_glove.toml")
    assert df.actuator.follow == "bottom"
    assert df.targets["default"].links_mm == top.targets["default"].links_mm
    models = ElastomerModels(df.actuator.materials)
    pb = df.problem(models)
    fun = residual_jacobian(pb)
    u0 = pb.u_from_x(pb.x0_source())
    U0 = u0[None]  # the source's initial guess
    res = levenberg_marquardt(pb, U0, max_iter=45, verbose=None, fun=fun)
    _, r = fun(jnp.asarray(res.u))
    b = int(np.argmin(res.value))
    rc = np.asarray(r)[b].reshape(pb.targets.n, -1)
    assert np.max(np.abs(rc[:, 4:])) < 0.5  # bend angles within 0.5 deg
    # links 1, 2, 4 within 1 mm; link 3 (PIP-DIP) is limited: its bending halves shorten on the bottom line
    assert np.max(np.abs(rc[:, [0, 1, 3]])) < 1.0
    assert np.max(np.abs(rc[:, 2])) < 5.0
    # on the bottom line the extending segments must lengthen, not shorten: angles below the magic angle
    x = np.asarray(to_bounded(pb.variables, jnp.asarray(res.u[b])))
    ext = [
        np.rad2deg(xv)
        for v, xv in zip(pb.variables, x)
        if v.kind == "alpha" and pb.actuator.kinds[v.segment] == "extending"
    ]
    assert max(ext) < 35.0
    # and the bottom line of a bent segment is shorter than l0 (docs/physics.md section 3)
    a = jnp.deg2rad(5.0)
    resp = Response(jnp.asarray(1.0), jnp.asarray(0.0), jnp.asarray(0.03), jnp.asarray(True))
    assert (
        float(models.line_length("bending", a, resp, 20.0, "bottom"))
        < 20.0
        < float(models.line_length("bending", a, resp, 20.0, "top"))
    )
