"""The source's objective (thesis 4.13 / A.36) on the real models: zero (to the targets' rounding) at the
published index-finger design that generated the targets, and exact derivatives through the implicit
tube solves (central finite differences)."""

from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from softjax.actuator import designfile
from softjax.actuator.problem import source_residuals
from softjax.actuator.segments import ElastomerModels

ROOT = Path(__file__).resolve().parents[1]


def test_source_objective_vanishes_at_the_published_design_with_exact_gradient():
    df = designfile.load(ROOT / "designs" / "index_finger.toml")
    pb = df.problem(ElastomerModels(df.actuator.materials), objective="source")
    segs = {s.name: s for s in df.actuator.segments}
    x = []
    for v in pb.variables:  # the published design at the generating pressures 20, 40, 60, 80 kPa
        s = segs[v.name[v.name.index("[") + 1 : -1]] if v.kind != "pressure" else None
        if v.kind == "alpha":
            x.append(np.deg2rad(s.published_alpha_deg))
        elif v.kind == "length":
            x.append(s.published_length_mm)
        else:
            x.append(pb.targets.pressures_kpa[v.config] / 1000.0)
    x = jnp.asarray(x)
    res = jax.jit(lambda y: source_residuals(pb, y))
    jac = jax.jit(jax.jacfwd(lambda y: source_residuals(pb, y)))
    r = np.asarray(res(x))
    # targets rounded to 0.01 mm / 0.01 deg: residuals of the rounding size (mm; sqrt(c2) MPa for bends)
    assert np.max(np.abs(r)) < 0.02, np.max(np.abs(r))
    assert np.sum(r * r) < 1e-3
    J = np.asarray(jac(x))
    h = 1e-6 * np.maximum(np.abs(np.asarray(x)), 1e-2)
    Jfd = np.stack(
        [
            (np.asarray(res(x.at[k].add(h[k]))) - np.asarray(res(x.at[k].add(-h[k])))) / (2 * h[k])
            for k in range(len(x))
        ],
        axis=1,
    )
    np.testing.assert_allclose(J, Jfd, rtol=1e-6, atol=1e-6 * np.max(np.abs(J)))
    g, gfd = 2.0 * J.T @ r, 2.0 * Jfd.T @ r
    np.testing.assert_allclose(g, gfd, rtol=1e-6, atol=1e-6 * np.linalg.norm(g))
