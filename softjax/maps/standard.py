"""Design-space maps of any model that implements the contract (:mod:`softjax.core.contract`).

Standard maps (user units: mm, kPa, degrees; fibre angle from the hoop direction)::

    extension_map(alpha_deg, pressure_kpa)  # lambda_z [-],  symmetric +-alpha tube (docs/physics.md §2)
    twist_map(alpha_deg, pressure_kpa)      # tau [deg/mm],  single-family tube (§2)
    bending_map(alpha_deg, pressure_kpa)    # kappa [deg/mm], +-alpha bending tube (§3)
    textile_map(width_mm, pressure_kpa)     # psi/L [deg/mm], textile actuator (§4)
    textile_twist_map(wale_deg, pressure_kpa)  # twist/L [deg/mm], textile, knits' wale at an angle (§4.7)

and :func:`sweep_map` for any pair of a model's ``SWEEPABLE`` parameters (or one of them and the
pressure), showing any of its ``OUTPUTS``. Nothing here knows a model's internals: a map asks
``model.SWEEPABLE[name].set`` for the parameters of a cell, ``model.ramp`` for its states and limit
point, and ``model.OUTPUTS[name].fn`` for what to show.

How a map is computed. When ``y`` is the pressure (the usual case) every ``x`` value is one call of
``model.ramp`` along the increasing pressures (warm-started, with the limit point computed in the same
jitted function), vmapped over ``x``, chunked and sharded (:func:`softjax.maps.sweeps.ramp_sweep`).
Otherwise (two design parameters at a fixed pressure) every cell is its own 8-step ramp from 0 to P
(:func:`softjax.maps.sweeps.grid_sweep`).

Masks (:func:`softjax.maps.sweeps.finalize`): a cell shows a value only when its state is ``ok``.
``beyond_limit``: the pressure exceeds the cell's limit pressure (the limit curve); ``inadmissible``:
below the limit, but the state is not physically admissible or lies outside the range the limit search
covered; ``not_converged``: any other state that is not ``ok`` (not converged or unstable). Masked
values are NaN.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np

from softjax import bending, textile, tube
from softjax.core import units
from softjax.core.validation import check_nonnegative, check_range
from softjax.maps import sweeps

__all__ = ["MODELS", "STANDARD_MAPS", "STANDARD_OUTPUT", "sweep_map", "extension_map", "twist_map",
           "bending_map", "textile_map", "textile_twist_map", "standard_map", "model_of", "describe",
           "with_timing", "GLOVE_WIDTH_MM"]

MODELS = {"tube": tube, "bending": bending, "textile": textile}
PRESSURE_LABEL, PRESSURE_UNIT = "pressure P", "kPa"
N_POINT_RAMP = 8  # pressure steps from 0 to P for a cell solved on its own


def model_of(model):
    """The model package for ``model`` (a name in :data:`MODELS` or the package itself)."""
    if isinstance(model, str):
        if model not in MODELS:
            raise ValueError(f"model = {model!r} must be one of {tuple(MODELS)}")
        return MODELS[model]
    if model in MODELS.values():
        return model
    raise ValueError(f"model = {model!r} is not a softjax model package ({tuple(MODELS)})")


def _name(m) -> str:
    return next(k for k, v in MODELS.items() if v is m)


def _outputs_of(m, states, keep):
    return {k: m.OUTPUTS[k].fn(states) for k in keep}


@dataclasses.dataclass(frozen=True)
class _RampFn:
    """x (user units), pressures (kPa), base params -> states along the ramp (hashable: jit cache)."""

    model: str
    x_name: str
    opts: object
    keep: tuple

    def __call__(self, x, ps_kpa, base):
        m = MODELS[self.model]
        params = m.SWEEPABLE[self.x_name].set(base, x)
        states, lp = m.ramp(params, units.kpa_to_mpa(ps_kpa), opts=self.opts)
        return {"outputs": _outputs_of(m, states, self.keep), "ok": states.ok,
                "admissible": states.admissible, "found": lp.found, "limit_kpa": units.mpa_to_kpa(lp.load)}


@dataclasses.dataclass(frozen=True)
class _PointFn:
    """(x, y) in user units (y may be the pressure) -> one state (the end of a short ramp) and its limit."""

    model: str
    x_name: str
    y_name: str
    opts: object
    keep: tuple

    def __call__(self, x, y, shared):
        m = MODELS[self.model]
        base, p_kpa = shared
        params = m.SWEEPABLE[self.x_name].set(base, x)
        if self.y_name == "pressure":
            p_kpa = y
        else:
            params = m.SWEEPABLE[self.y_name].set(params, y)
        ps = units.kpa_to_mpa(p_kpa) * jnp.arange(1, N_POINT_RAMP + 1) / N_POINT_RAMP
        states, lp = m.ramp(params, ps, opts=self.opts)
        last = jax.tree_util.tree_map(lambda v: v[-1], states)
        return {"outputs": _outputs_of(m, last, self.keep), "ok": last.ok, "admissible": last.admissible,
                "found": lp.found, "limit_kpa": units.mpa_to_kpa(lp.load)}


def _check_axis(m, name, values):
    if name != "pressure" and name not in m.SWEEPABLE:
        raise ValueError(f"parameter {name!r} is not a {_name(m)} map parameter; allowed: pressure, "
                         f"{', '.join(m.SWEEPABLE)}")
    v = np.atleast_1d(np.asarray(values, dtype=float))
    if v.ndim != 1 or v.size == 0:
        raise ValueError(f"{name} values must be a non-empty 1-D array, got shape {v.shape}")
    if name == "pressure":
        check_nonnegative(name, v, PRESSURE_UNIT)
    else:
        check_range(name, v, *_interval(m.SWEEPABLE[name]))
    return v


def _interval(sw):
    """(lo, hi, unit, lo_inclusive, hi_inclusive) of a Sweepable for :func:`check_range`, with an
    inclusive bound one float inside a round number written as the open bound it means: lo =
    ``math.ulp(0.0)`` is "> 0", printed "(0, ...", not "[4.94066e-324, ..."; hi =
    ``math.nextafter(90.0, 0.0)`` is "< 90", printed "..., 90)" (the same floats are allowed)."""
    lo, hi, lo_inc, hi_inc = sw.lo, sw.hi, True, True
    if lo == math.ulp(0.0):
        lo, lo_inc = 0.0, False
    if math.isfinite(hi) and float(f"{hi:g}") != hi and math.nextafter(float(f"{hi:g}"), -math.inf) == hi:
        hi, hi_inc = float(f"{hi:g}"), False
    return lo, hi, sw.unit, lo_inc, hi_inc


def _axis_text(m, name):
    """(label "name (unit)", unit) of an axis."""
    if name == "pressure":
        return f"{PRESSURE_LABEL} ({PRESSURE_UNIT})", PRESSURE_UNIT
    sw = m.SWEEPABLE[name]
    return f"{sw.label or name} ({sw.unit or '-'})", sw.unit or "-"


def describe(model, params, opts=None, swept=()) -> list:
    """Caption lines naming a map's fixed parameters (user units): the model's own ``describe``
    (material, geometry, fibres; the swept parameters named as such). Used by
    :func:`softjax.plots.plot_map`'s caption box."""
    return model_of(model).describe(params, opts=opts, swept=tuple(swept))


def sweep_map(model, x, y=None, *, params=None, opts=None, pressure_kpa: float | None = None, outputs=None,
              chunk_size: int | None = None, mesh=None, progress=None,
              warm_start: bool = True) -> sweeps.SweepResult:
    """Map ``model`` over one or two parameters.

    Parameters
    ----------
    model : str or module
        ``"tube"``, ``"bending"``, ``"textile"`` or the model package.
    x, y : tuple (name, values)
        Axis name (``"pressure"`` or a key of ``model.SWEEPABLE``) and its values (1-D, user units).
        ``y`` may be None for a 1-D sweep. If "pressure" is one of them it becomes the y axis.
    params : Params, optional
        Base parameters (``model.make_params()``, the thesis values, by default).
    opts : model.Options, optional
        Static configuration (tube mode, textile pressure definition, ...).
    pressure_kpa : float, optional
        Fixed pressure, kPa, when no axis is the pressure (the limit is then the contour
        ``critical == pressure_kpa``).
    outputs : sequence of str, optional
        Keys of ``model.OUTPUTS`` to keep (default all).
    chunk_size, mesh, progress
        Passed to :func:`softjax.maps.sweeps.batch_map` (chunk_size None: the model's
        ``MAP_CHUNK_STATES`` where it has one (the tube: 16384 states, a few tens of ms), else at
        least 8 chunks of at most 1024 states each on CPU, :func:`softjax.maps.sweeps.auto_chunk`;
        progress None: lines on stderr once the map has taken 2 s).
    warm_start : bool
        False solves every cell on its own (an independent check of the ramps).

    Returns
    -------
    SweepResult
        Outputs (nx, ny) in the units of ``model.OUTPUTS``, NaN wherever the state is not ``ok``;
        ``meta`` without timing (a caller that reports the seconds measures them around this call and
        adds them with :func:`with_timing`).
    """
    m = model_of(model)
    name = _name(m)
    params = m.make_params() if params is None else m.validate_params(params)
    opts = m.Options() if opts is None else opts
    if not isinstance(opts, m.Options):
        raise ValueError(f"opts must be a softjax.{name}.Options, got {type(opts).__name__}")
    hook = getattr(m, "map_options", None)  # a model's faster options that give the same states
    if hook is not None:
        opts = hook(params, opts, tuple(a for a in (x[0], None if y is None else y[0]) if a))
    keep = tuple(m.OUTPUTS) if outputs is None else tuple(outputs)
    for k in keep:
        if k not in m.OUTPUTS:
            raise ValueError(f"output {k!r} is not a {name} output; allowed: {', '.join(m.OUTPUTS)}")
    x_name, xv = x[0], _check_axis(m, *x)
    if y is None:
        if x_name == "pressure":
            y_name, yv = x_name, xv
            x_name = next(iter(m.SWEEPABLE))
            xv = np.array([float(m.SWEEPABLE[x_name].get(params))])
        else:
            y_name, yv = "pressure", None
    else:
        y_name, yv = y[0], _check_axis(m, *y)
        if x_name == y_name:
            raise ValueError(f"x and y are both {x_name!r}")
        if x_name == "pressure":
            x_name, xv, y_name, yv = y_name, yv, x_name, xv
    if yv is None or y_name != "pressure":
        if pressure_kpa is None:
            raise ValueError("pressure_kpa (kPa) is required when no axis is the pressure")
        check_nonnegative("pressure_kpa", pressure_kpa, "kPa")
    if yv is None:
        yv = np.array([float(pressure_kpa)])
    if chunk_size is None:  # a model that solves many states per second takes them in large chunks
        chunk_size = getattr(m, "MAP_CHUNK_STATES", None)
    kw = dict(chunk_size=chunk_size, mesh=mesh, progress=progress)
    ramp = y_name == "pressure" and yv.size > 1 and warm_start
    label = f"map {name} {x_name} x {y_name}"
    if ramp:
        if np.any(np.diff(yv) <= 0):
            raise ValueError("pressure values must be strictly increasing for a warm-started map")
        raw = sweeps.ramp_sweep(_RampFn(name, x_name, opts, keep), xv, yv, params, label=label, **kw)
        lim, critical = np.where(raw["found"], raw["limit_kpa"], np.nan), None
    else:
        fn = _PointFn(name, x_name, y_name, opts, keep)
        p_fixed = 0.0 if pressure_kpa is None else float(pressure_kpa)
        raw = sweeps.grid_sweep(fn, xv, yv, (params, jnp.asarray(p_fixed)), label=label, **kw)
        crit = np.where(raw["found"], raw["limit_kpa"], np.nan)
        lim, critical = (crit[:, 0], None) if y_name == "pressure" else (None, crit)
    meta = {"model": name, "opts": repr(opts), "pressure_kpa": pressure_kpa, "warm_start": ramp,
            "states": int(xv.size * yv.size),
            "devices": int(mesh.devices.size if mesh is not None else len(jax.devices())),
            "caption": describe(m, params, opts, swept=(x_name, y_name)),
            "grid": f"{xv.size} × {yv.size} = {xv.size * yv.size} cells"}
    labels = {k: f"{m.OUTPUTS[k].label} ({m.OUTPUTS[k].unit or '-'})" for k in keep}
    unit_map = {k: m.OUTPUTS[k].unit or "-" for k in keep}
    for ax in (x_name, y_name):
        labels[ax], unit_map[ax] = _axis_text(m, ax)
    return sweeps.finalize(x_name, y_name, xv, yv, dict(raw["outputs"]), raw["ok"],
                           admissible=raw["admissible"], limit_curve=lim, critical=critical,
                           y_is_load=y_name == "pressure", load_value=pressure_kpa, units=unit_map,
                           labels=labels, meta=meta)


def with_timing(res: sweeps.SweepResult, seconds: float) -> sweeps.SweepResult:
    """``res`` with the seconds its map took, measured by the caller around :func:`sweep_map` (or a
    standard map), in ``res.meta``: ``seconds`` and ``states_per_second`` (beside ``states``; the map
    command's summary line and its .npz ``meta``). Returns ``res`` (its ``meta`` replaced)."""
    meta, seconds = {}, float(seconds)
    for k, v in res.meta.items():
        if k in ("seconds", "states_per_second"):
            continue
        if k == "states":
            meta["seconds"] = seconds
        meta[k] = v
        if k == "states":
            meta["states_per_second"] = v / max(seconds, 1e-12)
    if "states" not in meta:
        meta["seconds"] = seconds
    res.meta = meta
    return res


def _tag(res, name):
    """Name the standard map in ``res.meta`` (its title and primary output in figures)."""
    res.meta["standard"], res.meta["primary"] = name, STANDARD_OUTPUT[name]
    return res


def _grid(lo, hi, n):
    return np.linspace(float(lo), float(hi), int(n))


def extension_map(alpha_deg=None, pressure_kpa=None, params=None, **kw) -> sweeps.SweepResult:
    """lambda_z [-] over fibre angle (deg, symmetric +-alpha) x pressure (kPa) (docs/physics.md §2).

    Defaults: alpha 5..85 deg (81), P 0..80 kPa (81); params ``tube.make_params((40, -40))``
    (Dragon Skin 10, Ri 6.35 mm, wall 2 mm, Kevlar). Other keywords go to :func:`sweep_map`.
    """
    a = _grid(5, 85, 81) if alpha_deg is None else alpha_deg
    p = _grid(0, 80, 81) if pressure_kpa is None else pressure_kpa
    params = tube.make_params((40.0, -40.0)) if params is None else params
    kw.setdefault("outputs", ["lambda_z", "tau", "ri", "ro"])
    return _tag(sweep_map("tube", ("alpha", a), ("pressure", p), params=params, **kw), "extension")


def twist_map(alpha_deg=None, pressure_kpa=None, params=None, **kw) -> sweeps.SweepResult:
    """tau [deg/mm] over fibre angle (deg, one family at +alpha) x pressure (kPa) (§2).

    Single-family tubes have limit points: the masked region lies above the limit curve. Defaults as
    :func:`extension_map`, params ``tube.make_params((40,))``.
    """
    a = _grid(5, 85, 81) if alpha_deg is None else alpha_deg
    p = _grid(0, 80, 81) if pressure_kpa is None else pressure_kpa
    params = tube.make_params((40.0,)) if params is None else params
    kw.setdefault("outputs", ["tau", "lambda_z", "ri", "ro"])
    return _tag(sweep_map("tube", ("alpha", a), ("pressure", p), params=params, **kw), "twist")


def bending_map(alpha_deg=None, pressure_kpa=None, params=None, **kw) -> sweeps.SweepResult:
    """kappa [deg/mm] over fibre angle (deg, +-alpha) x pressure (kPa) (§3).

    Defaults: alpha 5..85 deg (81), P 0..80 kPa (81); params ``bending.make_params()`` (mu_bar 78 kPa).
    The response lives at small angles (at 80 kPa kappa is 3.4 deg/mm at 5 deg, 1.1 at 20, 0.43 at
    30 and 0.1 at 50 deg), so ``softjax map bending`` uses alpha 2..32 deg (61) instead; these
    function defaults stay as they are because the golden map data (``tests/data``) are computed on
    them. Pass ``alpha_deg=np.linspace(2, 32, 61)`` for the CLI's map.
    """
    a = _grid(5, 85, 81) if alpha_deg is None else alpha_deg
    p = _grid(0, 80, 81) if pressure_kpa is None else pressure_kpa
    params = bending.make_params() if params is None else params
    return _tag(sweep_map("bending", ("alpha", a), ("pressure", p), params=params, **kw), "bending")


def textile_map(width_mm=None, pressure_kpa=None, params=None, definition="hoop", **kw) -> sweeps.SweepResult:
    """psi/L [deg/mm] over width W (mm) x pressure (kPa), ballooning region masked (§4).

    Defaults: W 10..30 mm (41), P 0..300 kPa (61); params ``textile.make_params()`` (top/bottom
    textiles, L 110 mm, T 0.6 mm); definition "hoop" (source) or "energy" (or pass ``opts``).
    """
    w = _grid(10, 30, 41) if width_mm is None else width_mm
    p = _grid(0, 300, 61) if pressure_kpa is None else pressure_kpa
    params = textile.make_params() if params is None else params
    kw.setdefault("opts", textile.Options(definition=definition))
    return _tag(sweep_map("textile", ("width", w), ("pressure", p), params=params, **kw), "textile")


GLOVE_WIDTH_MM = 11.019
"""The shipped glove's width, mm: ``softjax glove designs/glove.toml --requirements source`` (the source's
requirement, 2.07 deg/mm at 240 kPa, Connolly 2018 B.5) gives W = 11.019 mm for every finger
(docs/files.md, the glove file; docs/physics.md section 4.7 computes the source's 10 deg twist case there)."""


def textile_twist_map(wale_deg=None, pressure_kpa=None, params=None, definition="hoop",
                      **kw) -> sweeps.SweepResult:
    """twist/L [deg/mm] over the wale angle of both knits (deg from the axis) x pressure (kPa) (§4.7).

    The knits turned together by theta (``make_params(top_wale_angle=theta, bottom_wale_angle=theta)``,
    the sweepable ``wale``): the actuator twists as it bends, twist/L (per mm of reference length, as
    psi/L) odd in theta, psi/L even; at theta = 0 the twist is exactly 0. Cells past the ballooning
    limit, or above the largest pressure on the traced volume path where the path shows no maximum
    (larger angles stiffen the section), are masked.

    Defaults: theta -30..30 deg (31), P 0..300 kPa (61, as :func:`textile_map`); params
    ``textile.make_params(width=GLOVE_WIDTH_MM)`` (the glove's 11.019 mm, top/bottom textiles, L 110 mm:
    the per-length outputs do not depend on L; T 0.6 mm); definition "hoop" or "energy" (or ``opts``).
    Other keywords go to :func:`sweep_map` (default outputs twist_per_L, psi_per_L, tau, twist, psi,
    ri_over_Ri).
    """
    a = _grid(-30, 30, 31) if wale_deg is None else wale_deg
    p = _grid(0, 300, 61) if pressure_kpa is None else pressure_kpa
    params = textile.make_params(width=GLOVE_WIDTH_MM) if params is None else params
    kw.setdefault("opts", textile.Options(definition=definition))
    kw.setdefault("outputs", ["twist_per_L", "psi_per_L", "tau", "twist", "psi", "ri_over_Ri"])
    return _tag(sweep_map("textile", ("wale", a), ("pressure", p), params=params, **kw), "textile_twist")


STANDARD_MAPS = {"extension": extension_map, "twist": twist_map, "bending": bending_map,
                 "textile": textile_map, "textile_twist": textile_twist_map}
STANDARD_OUTPUT = {"extension": "lambda_z", "twist": "tau", "bending": "kappa", "textile": "psi_per_L",
                   "textile_twist": "twist_per_L"}


def standard_map(name: str, *args, **kw) -> sweeps.SweepResult:
    """One of ``STANDARD_MAPS`` by name ("extension", "twist", "bending", "textile", "textile_twist")."""
    if name not in STANDARD_MAPS:
        raise ValueError(f"map = {name!r} must be one of {tuple(STANDARD_MAPS)}")
    res = STANDARD_MAPS[name](*args, **kw)
    res.meta["standard"] = name
    res.meta["primary"] = STANDARD_OUTPUT[name]
    return res
