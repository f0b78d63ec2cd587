"""Figure geometry of a tolerance analysis: the joints, tips and polylines of the feasible Monte Carlo
samples (:func:`sample_chains`), the bands that :func:`softjax.plots.recipe.figures` draws
around a design's configurations.

docs/physics.md section 5.8. Eager, mm.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from softjax.actuator.chain import arc_offset, measured_line, measured_pieces, walk
from softjax.actuator.tolerance.analysis import Analysis


def sample_chains(an: Analysis, n_points: int = 400, n_lines: int = 30) -> list[dict]:
    """The joints and tips of the feasible Monte Carlo samples, for the configuration figures (eager,
    mm).

    Each sample's measures (links, bends, twists) are drawn the way they are defined
    (:func:`softjax.actuator.chain.measured_pieces`) with the nominal design's bending-segment line
    lengths as arc lengths: the chain of the sample's measures, on the same scale as the design's line.

    Parameters
    ----------
    an : Analysis
        The analysis.
    n_points : int
        Feasible samples whose joints and tip are returned (the first ones; the samples are random).
    n_lines : int
        Sample polylines returned (the first ones).

    Returns
    -------
    list of dict
        Per configuration: ``points`` (s, n_joints + 1, 3) joints and tip, ``lines`` list of (m, 3).
    """
    act = an.problem.actuator
    nl = len(act.joints) + (1 if act.first_link == "base" else 0)
    nj = len(act.joints)
    Y = an.mc.outputs[an.mc.feasible][:n_points]
    out = []
    for c in range(an.mc.outputs.shape[1]):
        pieces = [measured_pieces(act, an.ell_mm[c], y[:nl], y[nl:nl + nj], y[nl + nj:nl + 2 * nj])
                  for y in Y[:, c]]
        if not pieces:
            out.append({"points": np.zeros((0, nj + 1, 3)), "lines": []})
            continue
        kinds, arcs = pieces[0][0], pieces[0][4]
        E, S_, T = (np.stack([p[k] for p in pieces]) for k in (1, 2, 3))

        def ends(e, s, t, kinds=kinds, arcs=arcs):
            pts, fr = walk(kinds, e, s, t)
            js = [pts[i] + fr[i] @ arc_offset(e[i] / 2.0, s[i] / 2.0) for i in arcs]
            return jnp.stack(js + [pts[-1]])

        pts = np.asarray(jax.jit(jax.vmap(ends))(jnp.asarray(E), jnp.asarray(S_), jnp.asarray(T)))
        lns = [measured_line(act, an.ell_mm[c], y[:nl], y[nl:nl + nj], y[nl + nj:nl + 2 * nj])[0]
               for y in Y[:n_lines, c]]
        out.append({"points": pts, "lines": lns})
    return out

