"""1-D search on a sampled curve for the glove's width search: the refined maximum over the ok states
(:func:`refine_maximum`) and the first width reaching a target (:func:`first_crossing`).

Pure: any smooth-enough ``f(W) -> (value, ok)``, in the caller's units; no monotonicity is assumed.
"""

from __future__ import annotations

import numpy as np

from softjax.core.roots import bracketed_root

__all__ = ["refine_maximum", "first_crossing"]

_WIDTH_XTOL = 1e-8  # mm: bracket width of the width roots (crossing, d omega/dW = 0, ok boundary)
_N_BOUNDARY = 60  # most bisection steps locating the boundary of the ok states


def _ok_boundary(f, good, bad, xtol=_WIDTH_XTOL):
    """Bisection between an ok width ``good`` and a not-ok width ``bad``: (W, value), the ok end of the
    final bracket (|W - boundary| <= xtol). ``f(W) -> (value, ok)``."""
    vg = f(good)[0]
    for _ in range(_N_BOUNDARY):
        if abs(bad - good) <= xtol:
            break
        mid = 0.5 * (good + bad)
        v, ok = f(mid)
        if ok:
            good, vg = mid, v
        else:
            bad = mid
    return good, vg


def refine_maximum(f, slope, widths, values, ok, xtol=_WIDTH_XTOL):
    """The largest value of a sampled curve over its ok states, refined between the samples.

    Makes no monotonicity assumption: around the best ok sample W_i the curve is followed uphill
    (the sign of ``slope`` at W_i) to the next sample, or to the boundary of the ok states when that
    sample is not ok (bisection), and the stationary point between is the root of ``slope``
    (:func:`softjax.core.roots.bracketed_root`) when the slope changes sign there (a corner, as the
    kink, is found as the jump of the slope). The largest of W_i, that end and that root is returned.

    Parameters
    ----------
    f : callable
        ``W -> (value, ok)``; only ok values count.
    slope : callable
        ``W -> d value/dW`` at an ok W (e.g. an implicit derivative).
    widths, values, ok : array_like, shape (n,)
        The samples, widths ascending (``values`` of not-ok samples are ignored).
    xtol : float
        Bracket width of the roots (units of W).

    Returns
    -------
    (W_max, value_max, points)
        The maximum, where it is, and the ok points (W, value) evaluated on the way.

    Raises
    ------
    ValueError
        No sample is ok.
    """
    w, v = np.asarray(widths, float), np.asarray(values, float)
    ok = np.asarray(ok, bool)
    if not ok.any():
        raise ValueError("refine_maximum: no sample is ok")
    i = int(np.argmax(np.where(ok, v, -np.inf)))
    best = [(float(w[i]), float(v[i]))]
    g_i = float(slope(w[i]))
    j = i + 1 if g_i > 0 else i - 1
    if g_i == 0.0 or not 0 <= j < len(w):
        return best[0][0], best[0][1], best  # stationary, or uphill runs out of the range at a sample
    if ok[j]:
        e, ve = float(w[j]), float(v[j])
    else:
        e, ve = _ok_boundary(f, float(w[i]), float(w[j]), xtol)
    if e != w[i]:
        best.append((e, ve))
        g_e = float(slope(e))
        if (g_e < 0.0) if g_i > 0 else (g_e > 0.0):
            a, b = sorted((float(w[i]), e))
            r = bracketed_root(slope, a, b, xtol=xtol)
            vr, ok_r = f(r)
            if ok_r:
                best.append((float(r), float(vr)))
    W, val = max(best, key=lambda p: p[1])
    return W, val, best


def first_crossing(f, points, target, xtol=_WIDTH_XTOL):
    """The narrowest ok width where the curve reaches ``target``: the first end, or the first crossing.

    Parameters
    ----------
    f : callable
        ``W -> (value, ok)``.
    points : sequence of (W, value, ok)
        Samples of the curve, widths ascending (e.g. the sampled curve with the refined maximum added).
    target : float
        The value to reach.
    xtol : float
        Bracket width of the root (units of W).

    Returns
    -------
    (W, kind) or None
        ``kind`` "end" (the first point is ok and already reaches ``target``), "root" (a bracketed root
        of value - target between consecutive ok points, :func:`softjax.core.roots.bracketed_root`) or
        "boundary" (the first ok width after states that are not ok already reaches ``target``).
        None when no ok point reaches ``target``.
    """
    pts = sorted(points, key=lambda p: p[0])
    if pts[0][2] and pts[0][1] >= target:
        return float(pts[0][0]), "end"
    for (a, va, oka), (b, vb, okb) in zip(pts, pts[1:]):
        if not (okb and vb >= target):
            continue
        if not oka:  # states that are not ok before b: the ok boundary, then the crossing after it
            a, va = _ok_boundary(f, b, a, xtol)
            if va >= target:
                return float(a), "boundary"
        return float(bracketed_root(lambda W: f(W)[0] - target, a, b, xtol=xtol)), "root"
    return None
