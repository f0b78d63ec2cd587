"""The Pareto figure of a layout search (:mod:`softjax.actuator.layout.search`): objective against
segment count and fabrication cost; the table itself is :mod:`softjax.reports.layout`."""

from __future__ import annotations

import numpy as np

DPI = 120

PARETO_GID = "pareto"
"""``gid`` of the rings :func:`figure` draws around the Pareto-optimal candidates."""


def figure(result, title: str = ""):
    """The Pareto figure, not saved: objective (log scale) against segment count, every fitted
    candidate (colour: fabrication cost; hollow: screened only), every Pareto-optimal one (in
    objective, segments and cost: the CSV's ``pareto = yes`` rows) ringed in red, the chosen layout
    ringed and labelled.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt  # the backend is the caller's (the CLI selects Agg)

    fitted = [c for c in result.candidates if c.objective is not None]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    f = np.array([max(c.objective, 1e-12) for c in fitted])
    n = np.array([c.layout.n_segments for c in fitted], float)
    cost = np.array([c.cost for c in fitted], float)
    jitter = 0.08 * (cost - cost.mean()) / max(np.ptp(cost), 1.0)
    designed = np.array([c.stage == "designed" for c in fitted])
    sc = ax.scatter(n[designed] + jitter[designed], f[designed], c=cost[designed], cmap="viridis", s=36,
                    label="designed", vmin=cost.min(), vmax=cost.max())
    ax.scatter(n[~designed] + jitter[~designed], f[~designed], facecolors="none", edgecolors="0.5", s=24,
               label="screened only")
    # the Pareto set is over three criteria (objective, segments, cost): each member is ringed where it
    # is drawn, rather than joined by a curve in two of them (which would suggest objectives that
    # layouts with more segments do not reach)
    front = np.array([c.pareto for c in fitted])
    if front.any():
        ax.scatter(n[front] + jitter[front], f[front], s=90, facecolors="none", edgecolors="tab:red", lw=1.2,
                   gid=PARETO_GID, label=f"Pareto-optimal in (objective, segments, cost): {int(front.sum())}")
    top = result.best
    ax.scatter([top.layout.n_segments], [max(top.objective, 1e-12)], s=160, facecolors="none",
               edgecolors="tab:red", lw=2, label="chosen")
    ax.annotate(top.layout.code(), (top.layout.n_segments, max(top.objective, 1e-12)),
                textcoords="offset points", xytext=(-10, 10), ha="right", fontsize=8, color="tab:red")
    ax.set_yscale("log")
    ax.set_xlabel("segments")
    ax.set_ylabel("objective: sum of squared errors (mm, deg)")
    ax.set_xticks(sorted(set(n.astype(int))))
    fig.colorbar(sc, ax=ax, label="fabrication cost (distinct fibre angles + extra elastomers)")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or "layout search: error against complexity")
    fig.tight_layout()
    return fig
