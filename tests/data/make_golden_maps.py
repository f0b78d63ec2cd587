"""Write ``golden_maps_v1.npz``: the standard maps and a few gradients, from the code before issue 13.

Run once (``python tests/data/make_golden_maps.py``) on the commit before the speed work; the file is
what ``tests/test_golden_maps.py`` compares the faster solvers against (1e-10 relative on every ok
cell, masks identical). Kept so the numbers can be regenerated and the inputs are visible.
"""

from __future__ import annotations

import pathlib

import jax
import jax.numpy as jnp
import numpy as np

import softjax  # noqa: F401  (float64)
from softjax import bending, maps, textile, tube
from softjax.core import units

HERE = pathlib.Path(__file__).parent

# name -> (standard map, keyword arguments, outputs kept in the file)
MAPS = {
    "extension": ("extension", {}, ("lambda_z", "ri")),
    "twist": ("twist", {}, ("tau", "lambda_z")),
    "bending": ("bending", {}, ("kappa",)),
    "textile": ("textile", {}, ("psi_per_L",)),
    "extension_ss950": ("extension", dict(alpha_deg=np.linspace(0.0, 90.0, 181),
                                          pressure_kpa=np.linspace(0.0, 80.0, 81)), ("lambda_z",)),
}

# gradient cases: model, base params, x name, x value (user units), pressure (kPa), output
GRADS = [
    ("tube", "pm40", "alpha", 40.0, 20.0, "lambda_z"),
    ("tube", "pm40", "alpha", 55.0, 30.0, "ri"),
    ("tube", "s40", "alpha", 40.0, 15.0, "tau"),
    ("tube", "s40", "alpha", 25.0, 10.0, "lambda_z"),
    ("bending", "default", "alpha", 5.0, 50.0, "kappa"),
    ("bending", "default", "alpha", 30.0, 40.0, "kappa"),
    ("textile", "default", "width", 20.0, 100.0, "psi_per_L"),
    ("textile", "default", "width", 14.0, 60.0, "psi_per_L"),
]

MODELS = {"tube": tube, "bending": bending, "textile": textile}


def base(model, name):
    if model == "tube":
        return tube.make_params((40.0, -40.0) if name == "pm40" else (40.0,))
    return MODELS[model].make_params()


def point(model, params, x_name, x, p_kpa, out, n=8):
    """Output and limit pressure (kPa) at (x, P) from an n-step ramp (as a map cell)."""
    m = MODELS[model]
    prm = m.SWEEPABLE[x_name].set(params, x)
    ps = units.kpa_to_mpa(p_kpa) * jnp.arange(1, n + 1) / n
    states, lp = m.ramp(prm, ps, opts=m.Options())
    last = jax.tree_util.tree_map(lambda v: v[-1], states)
    return m.OUTPUTS[out].fn(last), units.mpa_to_kpa(lp.load)


def main():
    data = {}
    for key, (std, kw, keep) in MAPS.items():
        kw = dict(kw)
        if key == "extension_ss950":
            kw["params"] = tube.make_params((40.0, -40.0), elastomer="Smooth-Sil 950")
        res = maps.standard_map(std, **kw)
        data[f"{key}/x"], data[f"{key}/y"] = res.x, res.y
        data[f"{key}/mask"] = np.asarray(res.mask)
        data[f"{key}/limit"] = np.asarray(res.limit_curve, float)
        for k in keep:
            data[f"{key}/{k}"] = np.asarray(res.outputs[k], float)
        print(key, res.x.size, res.y.size, int(np.sum(~res.mask)), "ok cells")
    for i, (model, bname, xn, xv, pk, out) in enumerate(GRADS):
        prm = base(model, bname)
        def value(x, p, model=model, prm=prm, xn=xn, out=out):
            return point(model, prm, xn, x, p, out)

        f = jax.jit(lambda x, p: value(x, p)[0])
        g = jax.jit(jax.grad(lambda x, p: value(x, p)[0], argnums=(0, 1)))
        gl = jax.jit(jax.grad(lambda x: value(x, 0.0)[1]))
        val = float(f(xv, pk))
        gx, gp = (float(v) for v in g(xv, pk))
        data[f"grad{i}"] = np.array([val, gx, gp, float(gl(xv))])
        print(model, xn, xv, pk, out, data[f"grad{i}"])
    np.savez_compressed(HERE / "golden_maps_v1.npz", **data)


if __name__ == "__main__":
    main()
