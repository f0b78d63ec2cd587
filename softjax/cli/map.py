"""``softjax map``: design-space heat maps written as PNG + data (NPZ or CSV).

``--out`` is a folder (default ``out/map_<name>``) holding ``map_<name>.png`` and ``map_<name>.npz``
(or ``.csv``); it is written as one complete set (:class:`softjax.io.outputs.OutputSet`): an
interrupted run leaves the previous set or nothing new, and nothing is written outside ``--out``.
The last line printed (also with ``--quiet``), ``RESULT: ...``, gives the range of the plotted output
over the ok cells, the axes and how many cells are masked and why.

Examples::

    softjax map extension                                   # -> out/map_extension/map_extension.png, .npz
    softjax map twist --x 5 85 61 --y 0 60 61 --out twist    # -> twist/map_twist.png, .npz
    softjax map bending --mu 78 --highlight 5 40             # alpha 2..32 deg x 0..80 kPa by default
    softjax map textile --x 10 30 41 --y 0 300 61 --data csv
    softjax map textile_twist                               # twist/L over wale angle x P, W 11.019 mm
    softjax map custom --model textile --xparam wale --x -30 30 13 --y 0 240 25 --output twist_per_L
    softjax map custom --model tube --xparam Ri --x 4 10 31 --yparam pressure --y 0 60 41 \\
        --alpha 30 -30 --output ro
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from softjax.cli._common import check_out, count, note, written

UNITS_HELP = """units: lengths mm, pressures and moduli kPa (fibre modulus E in MPa), angles degrees;
fibre angle alpha is measured from the hoop (circumferential) direction: 0 = hoop, 90 = axial.
Textile wale angles (--wale, --top-wale, --bottom-wale; swept as wale, top_wale, bottom_wale) are
degrees from the actuator axis, in [-90, 90]; wale turns both knits together.
Outputs: lambda_z [-] axial stretch, tau [deg/mm] twist per unit deformed length, kappa [deg/mm]
bend per unit length, psi_per_L [deg/mm] textile bend per unit (reference) length, twist_per_L
[deg/mm] textile twist per unit reference length (as psi_per_L), twist [deg] textile end-section
turn, ri/ro [mm] radii, ri_over_Ri [-]. Only cells whose state is ok are coloured; the others are
drawn as their own hatched grey category, named in the legend with their count, never in the colour
scale: white, hatched ///: no equilibrium past the limit point (dashed line: the limit pressure);
light grey dotted: no converged stable state; dark grey cross-hatched: not physically admissible or
outside the range the limit search covered. The caption box lists the parameters (material,
geometry, fibres, grid).

Default ranges: extension and twist alpha 5..85 deg x 0..80 kPa (81 x 81); bending alpha 2..32 deg
x 0..80 kPa (61 x 81): a +-alpha bending tube bends where its fibres are near the hoop direction (at
80 kPa kappa is 3.4 deg/mm at 2-5 deg, 1.1 at 20 deg, 0.43 at 30 deg, 0.19 at 40 deg and 0.1 at
50 deg), so the older 5..85 deg range spent two thirds of the map on near-zero values; textile width
10..30 mm x 0..300 kPa (41 x 61); textile_twist wale angle -30..30 deg x 0..300 kPa (31 x 61) at
the glove's width W = 11.019 mm (designs/glove.toml, the source's requirement set).

Progress (stderr, unless --quiet): a line when the chunk function compiles, one per chunk ("solving
chunk k/n (cells a-b of N), elapsed, about s left") and, during a long compile or chunk, a line at
least every 5 s."""

DEFAULT_AXES = {  # standard map -> (x param, x range, y param, y range)
    "extension": ("alpha", (5.0, 85.0, 81), "pressure", (0.0, 80.0, 81)),
    "twist": ("alpha", (5.0, 85.0, 81), "pressure", (0.0, 80.0, 81)),
    "bending": ("alpha", (2.0, 32.0, 61), "pressure", (0.0, 80.0, 81)),  # where the tube bends
    "textile": ("width", (10.0, 30.0, 41), "pressure", (0.0, 300.0, 61)),
    "textile_twist": ("wale", (-30.0, 30.0, 31), "pressure", (0.0, 300.0, 61)),  # the knit cut at an angle
}
MODEL_OF = {"extension": "tube", "twist": "tube", "bending": "bending", "textile": "textile",
            "textile_twist": "textile"}
MODEL_OPTIONS = {  # option (argparse dest) -> the models that take it (any other model refuses it)
    "alpha": ("tube", "bending"), "elastomer": ("tube",), "mu": ("tube", "bending"),
    "Ri": ("tube", "bending"), "wall": ("tube",), "Ro": ("bending",), "width": ("textile",),
    "length": ("textile",), "thickness": ("textile",), "top": ("textile",), "bottom": ("textile",),
    "definition": ("textile",), "wale": ("textile",), "top_wale": ("textile",), "bottom_wale": ("textile",),
}
MAKE_PARAMS_KEY = {  # (model, swept parameter) -> its keyword of the model's make_params (same units)
    ("tube", "alpha"): "alpha_deg", ("tube", "Ri"): "Ri", ("tube", "wall"): "wall", ("tube", "mu"): "mu_kpa",
    ("tube", "E"): "E_mpa", ("tube", "fibre_density"): "fibre_density",
    ("bending", "alpha"): "alpha_deg", ("bending", "Ri"): "Ri", ("bending", "Ro"): "Ro",
    ("bending", "mu"): "mu_kpa", ("bending", "phi_bar"): "phi_bar_deg", ("bending", "E"): "E_mpa",
    ("textile", "width"): "width", ("textile", "length"): "length", ("textile", "thickness"): "thickness",
    # wale: both knits turned together, so both make_params keywords take the swept value
    ("textile", "wale"): ("top_wale_angle", "bottom_wale_angle"), ("textile", "top_wale"): "top_wale_angle",
    ("textile", "bottom_wale"): "bottom_wale_angle",
}


SWEPT_OPTION = {  # (model, swept parameter) -> the option that would fix the same parameter (refused
    # together); not alpha: a swept alpha keeps the sign pattern of --alpha, which is that option's use
    ("tube", "Ri"): "Ri", ("tube", "wall"): "wall", ("tube", "mu"): "mu",
    ("bending", "Ri"): "Ri", ("bending", "Ro"): "Ro", ("bending", "mu"): "mu",
    ("textile", "width"): "width", ("textile", "length"): "length", ("textile", "thickness"): "thickness",
    # a tuple: every option that fixes (part of) the swept parameter
    ("textile", "wale"): ("wale", "top_wale", "bottom_wale"), ("textile", "top_wale"): ("wale", "top_wale"),
    ("textile", "bottom_wale"): ("wale", "bottom_wale"),
}


def _flag(dest) -> str:
    """The option string of an argparse dest (``top_wale`` -> ``--top-wale``)."""
    return "--" + dest.replace("_", "-")


def _make_kw(key, v) -> dict:
    """make_params keywords of one swept value: ``key`` is one keyword or a tuple of them (all take v)."""
    return {k: v for k in ((key,) if isinstance(key, str) else key)}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = UNITS_HELP + "\n\n" + (__doc__.split("Examples::", 1)[1] if __doc__ else "")
    p.add_argument("map", choices=["extension", "twist", "bending", "textile", "textile_twist", "custom"],
                   help="extension: lambda_z, symmetric +-alpha tube; twist: tau, single-family tube; "
                   "bending: kappa, bending tube; textile: psi/L over width; textile_twist: twist/L over "
                   "the knits' wale angle; custom: any --xparam/--yparam")
    p.add_argument("--x", nargs=3, type=float, metavar=("LO", "HI", "N"),
                   help="x axis: LO HI number of points (alpha deg / width mm / wale deg / the custom "
                   "xparam's unit)")
    p.add_argument("--y", nargs=3, type=float, metavar=("LO", "HI", "N"),
                   help="y axis: LO HI N (pressure in kPa for the standard maps)")
    p.add_argument("--model", choices=["tube", "bending", "textile"], help="model of a custom map")
    p.add_argument("--xparam", help="custom map x parameter (tube: alpha Ri wall mu E fibre_density "
                   "pressure; bending: alpha Ri Ro mu phi_bar E pressure; textile: width length thickness "
                   "wale top_wale bottom_wale pressure)")
    p.add_argument("--yparam", default="pressure", help="custom map y parameter (default pressure)")
    p.add_argument("--output", help="output to plot (default: the map's own; see units below)")
    p.add_argument("--pressure", type=float, help="fixed pressure, kPa, when no axis is the pressure")
    g = p.add_argument_group("materials and geometry (defaults: the thesis actuators; each option is "
                             "refused by a model that does not take it)")
    g.add_argument("--alpha", nargs="+", type=float,
                   help="fibre angles, deg from hoop, one per family (tube and bending maps; default 40 -40, "
                   "twist 40, bending 5 -5); the swept alpha keeps this sign pattern")
    g.add_argument("--elastomer", help="tube elastomer (library name; default Dragon Skin 10)")
    g.add_argument("--mu", type=float, help="elastomer shear modulus, kPa (tube: overrides --elastomer; "
                   "bending: effective mu_bar, default 78)")
    g.add_argument("--Ri", type=float, help="inner radius, mm (default 6.35)")
    g.add_argument("--wall", type=float, help="tube wall thickness, mm (default 2)")
    g.add_argument("--Ro", type=float, help="bending tube outer radius, mm (default 8.35)")
    g.add_argument("--width", type=float, help="textile width, mm (default 20; textile_twist 11.019, the "
                   "glove's)")
    g.add_argument("--length", type=float, help="textile length, mm (default 110)")
    g.add_argument("--thickness", type=float, help="textile thickness, mm (default 0.6)")
    g.add_argument("--top", help="textile top (high-stretch) material name (default top)")
    g.add_argument("--bottom", help="textile bottom (low-stretch) material name (default bottom)")
    g.add_argument("--wale", type=float, help="textile: both knits' wale angle, deg from the axis in "
                   "[-90, 90] (default 0: wale along the axis)")
    g.add_argument("--top-wale", dest="top_wale", type=float,
                   help="textile: the top knit's wale angle, deg from the axis (default 0)")
    g.add_argument("--bottom-wale", dest="bottom_wale", type=float,
                   help="textile: the bottom knit's wale angle, deg from the axis (default 0)")
    g.add_argument("--definition", choices=["hoop", "energy"],
                   help="textile pressure definition (default hoop, as the source)")
    o = p.add_argument_group("output files and execution")
    o.add_argument("--out", help="output folder (default: out/map_<name>) for map_<name>.png + the data; "
                   "replaced as a whole when the map is complete")
    o.add_argument("--data", choices=["npz", "csv", "none"], default="npz", help="data file format")
    o.add_argument("--highlight", nargs=2, type=float, metavar=("X", "Y"), help="mark a design (axis units)")
    o.add_argument("--title", help="figure title")
    o.add_argument("--chunk", type=count("--chunk"), default=None,
                   help="states per chunk, a positive integer (bounds memory; default: automatic, at "
                   "least 8 chunks so that progress is real, at most 1024 states on CPU and 16384 on "
                   "a GPU)")
    o.add_argument("--quiet", action="store_true",
                   help="no progress messages (by default: compiling, each chunk, elapsed and time left)")


def _axis(spec, default, option):
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.core.defaults import MAX_AXIS_POINTS

    lo, hi, n = spec if spec is not None else default
    if not float(n).is_integer() or n < 1:
        raise ValueError(f"{option}: number of points N = {n:g} must be a positive integer")
    if n > MAX_AXIS_POINTS:
        raise ValueError(f"{option}: number of points N = {n:g} is outside the allowed range "
                         f"[1, {MAX_AXIS_POINTS}]")
    import numpy as np  # on use: `softjax --help` loads this module (start-up time)

    return np.linspace(lo, hi, int(n))


def _param_kw(model, args, map_name):
    """(the model's make_params, its keywords) for the map's base parameters."""
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax import bending, textile, tube

    if model == "tube":
        alpha = args.alpha or ((40.0,) if map_name == "twist" else (40.0, -40.0))
        kw = {"alpha_deg": tuple(alpha), "elastomer": args.elastomer or "Dragon Skin 10", "mu_kpa": args.mu}
        kw.update({k: getattr(args, k) for k in ("Ri", "wall") if getattr(args, k) is not None})
        return tube.make_params, kw
    if model == "bending":
        kw = {"alpha_deg": tuple(args.alpha) if args.alpha else (5.0, -5.0)}
        if args.mu is not None:
            kw["mu_kpa"] = args.mu
        kw.update({k: getattr(args, k) for k in ("Ri", "Ro") if getattr(args, k) is not None})
        return bending.make_params, kw
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.maps import GLOVE_WIDTH_MM

    kw = {k: getattr(args, k) for k in ("width", "length", "thickness") if getattr(args, k) is not None}
    if map_name == "textile_twist":
        kw.setdefault("width", GLOVE_WIDTH_MM)  # the glove's width (designs/glove.toml, source set)
    for side in ("top", "bottom"):  # --wale turns both knits; --top-wale / --bottom-wale one each
        angle = getattr(args, f"{side}_wale") if getattr(args, f"{side}_wale") is not None else args.wale
        if angle is not None:
            kw[f"{side}_wale_angle"] = angle
    return textile.make_params, dict(kw, top=args.top or "top", bottom=args.bottom or "bottom")


def _params(model, args, map_name):
    make, kw = _param_kw(model, args, map_name)
    return make(**kw)


def _check_options(args, name, model, axes) -> None:
    """Refuse, before any work, an option the map would ignore: one its model does not take, --model /
    --xparam of a standard map, --pressure when an axis is the pressure."""
    what = f"the {model} model" if name == "custom" else f"the {name} map ({model} model)"
    for dest, models in MODEL_OPTIONS.items():
        v = getattr(args, dest)
        if v is not None and model not in models:
            shown = " ".join(f"{x:g}" for x in v) if isinstance(v, list) else \
                (f"{v:g}" if isinstance(v, float) else str(v))
            raise ValueError(f"{_flag(dest)} {shown} does not apply to {what}; it is an option of the "
                             f"{' and '.join(models)} model{'s' if len(models) > 1 else ''} only")
    if name != "custom":
        for opt in ("model", "xparam"):
            if getattr(args, opt) is not None:
                raise ValueError(f"--{opt} {getattr(args, opt)} applies only to a custom map (softjax map "
                                 f"custom), not to the {name} map")
    if args.wale is not None:
        for dest in ("top_wale", "bottom_wale"):
            if getattr(args, dest) is not None:
                raise ValueError(f"--wale {args.wale:g} turns both knits and {_flag(dest)} "
                                 f"{getattr(args, dest):g} one of them; give --wale, or --top-wale and "
                                 f"--bottom-wale")
    for opt, pname in zip(("--x", "--y"), axes):
        dests = SWEPT_OPTION.get((model, pname), ())
        for dest in (dests,) if isinstance(dests, str) else dests:
            v = getattr(args, dest)
            if v is not None:
                raise ValueError(f"{_flag(dest)} {v:g} fixes {pname}, which the {opt[2]} axis of {what} "
                                 f"sweeps ({opt} LO HI N); give one or the other")
    if args.pressure is not None and "pressure" in axes:
        raise ValueError(f"--pressure {args.pressure:g} kPa applies only when no axis is the pressure; here "
                         f"the {'x' if axes[0] == 'pressure' else 'y'} axis is the pressure")


def _check_ends(model, args, name, params, axes) -> None:
    """Build the model's params at both ends of each swept range (and at the corners of a grid of two
    parameters) through the model's own make_params, so that a range the model refuses is an error
    naming --x / --y, the parameter and the value, not a map of masked cells."""
    # on use: `softjax --help` imports every command module (start-up time)
    import itertools
    import math

    from softjax.actuator.designfile import MATERIALS
    from softjax.core.validation import check_range
    from softjax.maps import model_of

    make, base = _param_kw(model, args, name)
    if model == "bending" and "Ro" not in base:
        base["Ro"] = float(params.Ro)  # the sweep keeps the base Ro (Ri + wall) while it varies Ri
    ends = []  # (option, parameter, make_params keyword, unit, (lo, hi) or (value,))
    for opt, (pname, values) in zip(("--x", "--y"), axes):
        key = MAKE_PARAMS_KEY.get((model, pname))
        if values is None or pname == "pressure":
            continue
        if key is None:
            allowed = ", ".join(["pressure"] + [k for (mo, k) in MAKE_PARAMS_KEY if mo == model])
            raise ValueError(f"--{opt[2]}param {pname}: not a {model} map parameter; allowed: {allowed}")
        lo, hi = float(min(values)), float(max(values))
        unit = model_of(model).SWEEPABLE[pname].unit.strip("-")
        if (model, pname) == ("tube", "fibre_density"):  # the design files' cap, one constant
            cap = MATERIALS["fibre_density"]
            try:
                check_range("fibre_density", [lo, hi], cap.lo, cap.hi, cap.unit, cap.lo_inc, cap.hi_inc)
            except ValueError as exc:
                raise ValueError(f"{opt}: {exc} (the range a design file allows)") from None
        ends.append((opt, pname, key, unit, (lo, hi) if lo != hi else (lo,)))

    def value(key, v):
        if key == "alpha_deg":  # the swept alpha keeps the sign pattern of the base angles
            return tuple(math.copysign(v, a) for a in base["alpha_deg"])
        return v

    def text(pname, unit, v):
        return f"{pname} = {v:g}" + (f" {unit}" if unit else "")

    combos = [((e, v),) for e in ends for v in e[4]]
    if len(ends) == 2:
        combos += [tuple(zip(ends, c)) for c in itertools.product(ends[0][4], ends[1][4])]
    for combo in combos:
        try:
            kw = {}
            for e, v in combo:
                kw.update(_make_kw(e[2], value(e[2], v)))
            make(**dict(base, **kw))
        except ValueError as exc:
            opts = " and ".join(e[0] for e, _ in combo)
            at = " with ".join(text(e[1], e[3], v) for e, v in combo)
            (e, v), = combo if len(combo) == 1 else ((None, None),)
            where = "a corner of the grid" if e is None else "the swept value" if len(e[4]) == 1 else \
                f"the {'low' if v == e[4][0] else 'high'} end of {opts}"
            raise ValueError(f"{opts}: {at} ({where}) is not a valid {model} design: {exc}") from None


def _stem(args) -> str:
    if args.map != "custom":
        return f"map_{args.map}"
    return "map_" + "_".join(v for v in (args.model, args.xparam, args.yparam) if v)


def run(args) -> int:
    """Compute and write the map (parsed ``args`` from :func:`add_arguments`); returns 0 (the last line
    printed is the ``RESULT:`` line)."""
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.io.outputs import OutputSet

    name = args.map
    if name == "custom":
        if not args.model or not args.xparam:
            raise ValueError("a custom map needs --model and --xparam (and --x LO HI N)")
        if args.x is None:
            raise ValueError("a custom map needs --x LO HI N")
    stem = _stem(args)
    out = check_out(args.out if args.out is not None else os.path.join("out", stem),
                    (f"{stem}.png", f"{stem}.npz", f"{stem}.csv"))
    if name == "custom":
        model, xp, yp = args.model, args.xparam, args.yparam
        xv = _axis(args.x, None, "--x")
        yv = _axis(args.y, (0.0, 60.0, 41), "--y") if yp else None
    else:
        model = MODEL_OF[name]
        xp, xd, yp, yd = DEFAULT_AXES[name]
        xv, yv = _axis(args.x, xd, "--x"), _axis(args.y, yd, "--y")
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.core.defaults import MAX_MAP_STATES

    if xv.size * (1 if yv is None else yv.size) > MAX_MAP_STATES:
        raise ValueError(f"--x N = {xv.size} times --y N = {yv.size} is {xv.size * yv.size:,} cells, more "
                         f"than the {MAX_MAP_STATES:,} a map allows: lower N or split the map")
    _check_options(args, name, model, (xp, yp or "pressure"))
    params = _params(model, args, name)
    _check_ends(model, args, name, params, ((xp, xv), (yp, yv)))
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax import maps, plots

    plots.use_agg()
    from softjax.maps import sweeps  # on use, as above

    n_states = xv.size * (yv.size if yv is not None else 1)
    progress = False
    if not args.quiet:
        note(f"softjax map {name}: {model} model, {xp} x {yp or 'pressure'}, {n_states} cells",
             file=sys.stderr)
        progress = sweeps.Progress(f"map {name}", after_s=0.0, every_s=5.0)
    kw = dict(params=params, chunk_size=args.chunk, progress=progress)
    if model == "textile":
        # on use: `softjax --help` imports every command module (start-up time)
        from softjax import textile

        kw["opts"] = textile.Options(definition=args.definition or "hoop")
    t0 = time.perf_counter()  # the map's seconds, measured here (the summary line and the .npz meta)
    res = maps.sweep_map(model, (xp, xv), (yp, yv) if yp else None, pressure_kpa=args.pressure, **kw)
    res = maps.with_timing(res, time.perf_counter() - t0)
    if name != "custom":
        res.meta["standard"], res.meta["primary"] = name, maps.STANDARD_OUTPUT[name]
    elif args.output is None:
        res.meta["primary"] = next(iter(res.outputs))
    if not args.quiet:
        note(f"softjax map {name}: drawing the figure and writing {out}", file=sys.stderr)
    fig = plots.plot_map(res, args.output, highlight=tuple(args.highlight) if args.highlight else None,
                         title=args.title)
    # on use: `softjax --help` imports every command module (start-up time)
    import matplotlib.pyplot as plt

    try:
        with OutputSet(out) as tmp:
            files = plots.save_map(res, fig, tmp, stem, data=args.data, on_written=written)
    finally:
        plt.close(fig)
    m = res.meta
    note(f"softjax map {name}: {m['states']} states in {m['seconds']:.1f} s "
         f"({m['states_per_second']:.0f} states/s on {m['devices']} device(s)); "
         f"{int(res.beyond_limit.sum())} cells past the limit point, "
         f"{int(0 if res.inadmissible is None else res.inadmissible.sum())} not admissible, "
         f"{int(res.not_converged.sum())} not converged")
    for kind, path in files.items():
        note(f"  wrote {kind}: {os.path.abspath(out / os.path.basename(path))}")
    note(_result(res, args.output))
    return 0


def _span(name, values, unit) -> str:
    """``alpha 0..90 deg`` (or ``pressure 40 kPa`` for a single value) of an axis."""
    # on use: `softjax --help` imports every command module (start-up time)
    import numpy as np

    v = np.asarray(values, float).ravel()
    u = "" if unit in (None, "", "-") else f" {unit}"
    rng = f"{v.min():g}" if v.size == 1 or v.min() == v.max() else f"{v.min():g}..{v.max():g}"
    return f"{name} {rng}{u}" if u else f"{name} {rng} (dimensionless)"


def _result(res, output) -> str:
    """The one ``RESULT:`` line: the range of the plotted output over the ok cells (those coloured in
    the figure; 4 significant digits), the axes, and how many cells are masked and why."""
    # on use: `softjax --help` imports every command module (start-up time)
    import numpy as np

    name = output or res.meta.get("primary") or next(iter(res.outputs))
    data = np.asarray(res.outputs[name], float)
    ok = ~np.asarray(res.mask, bool)
    vals = data[ok & np.isfinite(data)]
    n, k = int(data.size), int(ok.sum())
    unit = res.units.get(name, "")
    u = " (dimensionless)" if unit in (None, "", "-") else f" {unit}"
    axes = _span(res.x_name, res.x, res.units.get(res.x_name)) + " x " \
        + _span(res.y_name, res.y, res.units.get(res.y_name))
    why = [(int(np.asarray(m).sum()), what) for m, what in
           ((res.beyond_limit, "past the limit point"), (res.inadmissible, "not admissible"),
            (res.not_converged, "not converged")) if m is not None]
    why = ", ".join(f"{c} {what}" for c, what in why if c)
    masked = f"{n - k} cells masked ({why})" if n - k else "no cell masked"
    if not vals.size:
        return f"RESULT: {name}: no ok cell among the {n} ({axes}); {masked}"
    return (f"RESULT: {name} from {vals.min():.4g} to {vals.max():.4g}{u} over the {k} of {n} ok cells "
            f"({axes}); {masked}")


if __name__ == "__main__":  # pragma: no cover
    ap = argparse.ArgumentParser(prog="softjax map")
    add_arguments(ap)
    sys.exit(run(ap.parse_args()))
