"""Sizes of the compiled kernels: XLA flops per state per evaluation and jaxpr equation counts.

Prints, for the tube (the map kernel) and for whatever else is cheap to build:

* one residual + Jacobian evaluation of the free tube (what every Newton trip evaluates) and one
  stability check (``is_stable``), as XLA's cost analysis counts them per state (a batch of states
  under ``vmap``, divided by the batch), and the jaxpr equation count of one state (nested jaxprs
  counted);
* a map chunk (``jit(vmap(tube.ramp))`` over 181 fibre angles x 81 pressures with the limit point),
  one eager ``tube.state`` program and the design program of the main job (``designs/index_finger.toml``,
  4 starts): jaxpr equations (nested), time to trace + lower, time to compile (a real compilation: the
  persistent cache is off here).

    python benchmarks/kernels.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common  # noqa: E402,F401  (sets SOFTJAX_NO_CACHE before softjax is imported)
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from softjax import tube  # noqa: E402


def count_eqns(jaxpr) -> int:
    """Equations of a jaxpr, those of every nested jaxpr (loops, conditionals, custom rules) included."""
    n = 0
    for e in jaxpr.eqns:
        n += 1
        for p in e.params.values():
            for sub in p if isinstance(p, (list, tuple)) else (p,):
                inner = getattr(sub, "jaxpr", sub)
                if hasattr(inner, "eqns"):
                    n += count_eqns(inner)
    return n


def program_size(name, fn, args):
    """Print the jaxpr equations of ``fn(*args)`` and its trace + lower and compile times."""
    eq = count_eqns(jax.make_jaxpr(fn)(*args).jaxpr)
    t0 = time.perf_counter()
    lowered = jax.jit(fn).lower(*args)
    t1 = time.perf_counter()
    lowered.compile()
    t2 = time.perf_counter()
    print(f"  {name:34s} {eq:6d} jaxpr equations; trace + lower {t1 - t0:.2f} s, compile {t2 - t1:.2f} s")


def main():
    params = tube.make_params((40.0, -40.0), elastomer="Smooth-Sil 950")
    from softjax.tube import model

    res = model.residual_function("free", "pressure")

    def rj(a, y):
        p = params._replace(alpha=jnp.stack([a, -a]))
        fixed = model.scaled(1.0, p.Ri, 0.0, 0.04, p)
        f = lambda yy: res(yy, (p, fixed))
        return jax.jacfwd(lambda yy: (f(yy), f(yy)), has_aux=True)(y)

    def stab(a, y):
        p = params._replace(alpha=jnp.stack([a, -a]))
        return model.is_stable(jnp.concatenate([y, jnp.array([0.04 / p.mu])]), p, "free")

    n = 4096
    alphas = jnp.deg2rad(jnp.linspace(0.0, 90.0, n))
    ys = jnp.tile(jnp.array([1.05, 1.1, 1e-3]), (n, 1))
    print(f"softjax kernel sizes: {_common.machine_line()}")
    for name, fn in (("tube residual + Jacobian", rj), ("tube is_stable", stab)):
        c = jax.jit(jax.vmap(fn)).lower(alphas, ys).compile()
        flops = c.cost_analysis().get("flops", float("nan")) / n
        eq = count_eqns(jax.make_jaxpr(fn)(alphas[0], ys[0]).jaxpr)
        print(f"  {name:28s} {flops:8.0f} flops/state   {eq:6d} jaxpr equations (one state)")

    ps = jnp.linspace(0.0, 80.0, 81) * 1e-3
    angles = jnp.deg2rad(jnp.linspace(0.0, 90.0, 181))

    def chunk(a):
        return tube.ramp(params._replace(alpha=jnp.stack([a, -a])), ps)

    p1 = tube.make_params((30.0,), elastomer="Dragon Skin 10")

    def eager_state(prm):
        return tube.ramp(prm, jnp.linspace(0.0, 0.02, 9)[1:])

    for name, fn, args in (("map chunk 181 x 81 (ramp + limit)", jax.vmap(chunk), (angles,)),
                           ("eager tube.state program", eager_state, (p1,))):
        program_size(name, fn, args)

    # the design program of the main job (index finger, 4 starts): residuals, Jacobian and evaluation
    import numpy as np

    from softjax.actuator.designfile import load
    from softjax.actuator.optimise import DesignProgram
    from softjax.actuator.segments import ElastomerModels

    df = load(Path(__file__).resolve().parents[1] / "designs" / "index_finger.toml")
    pb = df.problem(ElastomerModels(df.actuator.materials), "default", None, None)
    fn = DesignProgram(pb).program.fn
    X = np.tile(np.asarray(pb.x0_source()), (4, 1))
    args = (X, np.zeros((4, len(pb.actuator.kinds))), np.asarray(False), np.asarray(False), pb.values())
    program_size("design program (index finger, 4 starts)", fn, args)


if __name__ == "__main__":
    main()
