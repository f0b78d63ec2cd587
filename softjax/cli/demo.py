"""``softjax demo``: fibre-reinforced tube states along a pressure ramp, printed and plotted.

Example::

    softjax demo --alpha 40 -40 --elastomer "Dragon Skin 10" --pmax 60 --out out/demo

Prints lambda_z, ri, ro/Ro and twist per pressure step (flagging every state that is not ``ok``: past
the limit point, not admissible, unstable or not converged) and writes ``tube_demo.png`` (stretch and
twist vs pressure) into ``--out``. The last line, ``RESULT: ...``, gives the state at the highest
pressure step that is ok (lambda_z, ri mm, ro/Ro, twist deg/mm), the limit pressure (kPa) and how many
steps are ok.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from softjax.cli._common import check_out, count, note, save_figures
from softjax.core import defaults


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--alpha", type=float, nargs="+", default=[40.0, -40.0],
                   help="fibre angle of each family, degrees from the hoop direction (default: 40 -40)")
    p.add_argument("--elastomer", default="Dragon Skin 10", help="elastomer name from the material library")
    p.add_argument("--Ri", type=float, default=defaults.RI_MM,
                   help=f"inner radius, mm (default {defaults.RI_MM:g})")
    p.add_argument("--wall", type=float, default=defaults.WALL_MM,
                   help=f"elastomer wall thickness, mm (default {defaults.WALL_MM:g})")
    p.add_argument("--pmax", type=float, default=60.0, help="largest pressure of the ramp, kPa (default 60)")
    p.add_argument("--steps", type=count("--steps", minimum=2), default=13,
                   help="number of pressure steps, an integer >= 2 (default 13)")
    p.add_argument("--out", default="out/demo",
                   help="output folder for tube_demo.png (default out/demo; replaced as a whole)")


def _why(states, i, p, limit) -> str:
    """Why state i (at p kPa) is not ok, for the table."""
    if limit is not None and p > limit:
        return "no equilibrium (past the limit point)"
    if not bool(states.converged[i]):
        return "no equilibrium (not converged)"
    if not bool(states.admissible[i]):
        return "rejected (not admissible: a stretch through zero or beyond the searched range)"
    if not bool(states.stable[i]):
        return "rejected (unstable)"
    return "rejected"


def _props(kind):
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.plots import style

    return {k: v for k, v in style.MASKS[kind].items() if k != "label"}


def _figure(p_kpa, lam, tau, ok, limit, args, angles):
    """Stretch and twist against pressure over the whole requested range 0..--pmax: the region past
    the limit pressure (no equilibrium on the loaded branch) is a shaded, labelled band up to --pmax
    with the limit marked; other states that are not ok are hatched grey spans."""
    # on use: `softjax --help` imports every command module (start-up time)
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from softjax.plots import style

    with style.context():
        fig, axs = plt.subplots(1, 2, figsize=style.SIZES["wide"], layout="constrained")
        series = [(axs[0], lam, style.label(r"axial stretch $\lambda_z$", None), style.CYCLE[0]),
                  (axs[1], tau, style.label(r"twist per unit length $\tau$", "°/mm"), style.CYCLE[1])]
        beyond = limit is not None and limit < args.pmax
        other = ~ok & ~(p_kpa > limit) if limit is not None else ~ok
        step = 0.5 * (p_kpa[1] - p_kpa[0])
        handles = []
        for a, y, ylabel, color in series:
            branch = ylabel.split(" (")[0] + ", loaded branch (states that are ok)"
            a.plot(p_kpa, y, "o-", color=color, ms=4)
            handles.append(Line2D([], [], color=color, marker="o", ms=4, label=branch))
            if limit is not None:
                a.axvline(limit, color="k", ls="--", lw=1.2)
            if beyond:
                a.axvspan(limit, args.pmax, lw=0, zorder=0, **_props("beyond_limit"))
                a.text(0.5 * (limit + args.pmax), 0.5, "no equilibrium\n(past the limit point)",
                       transform=a.get_xaxis_transform(), ha="center", va="center", fontsize=8.5,
                       bbox=dict(boxstyle="round,pad=0.3", facecolor="white", edgecolor="0.6"))
            for pk in p_kpa[other]:
                a.axvspan(pk - step, pk + step, lw=0, zorder=0, **_props("not_converged"))
            a.set_xlim(0.0, args.pmax)
            a.set(xlabel=style.label("pressure P", "kPa"), ylabel=ylabel)
        if limit is not None:
            handles.append(Line2D([], [], color="k", ls="--", lw=1.2,
                                  label=f"limit pressure {style.fmt(limit, 'kPa')}"))
        if beyond:
            handles.append(Patch(**_props("beyond_limit"), label="no equilibrium past the limit, "
                                 f"{style.fmt(limit, 'kPa')} to {style.fmt(args.pmax, 'kPa')}"))
        if other.any():
            handles.append(Patch(**_props("not_converged"),
                                 label="no converged stable, admissible state at this step"))
        fig.legend(handles=handles, loc="outside lower center", ncols=2)
        fig.suptitle(f"Tube demo: {args.elastomer}, Ri = {style.fmt(args.Ri, 'mm')}, "
                     f"wall {style.fmt(args.wall, 'mm')}, fibres at {angles}°, "
                     f"0 to {style.fmt(args.pmax, 'kPa')} in {len(p_kpa)} steps")
    return fig


def run(args) -> int:
    """Run the demo (parsed ``args`` from :func:`add_arguments`); returns the exit code 0 (the last line
    printed is the ``RESULT:`` line)."""
    out = check_out(args.out, ("tube_demo.png",))
    # on use: `softjax --help` imports every command module (start-up time)
    import jax.numpy as jnp
    import matplotlib

    matplotlib.use("Agg")

    # on use: `softjax --help` imports every command module (start-up time)
    from softjax import tube
    from softjax.core import units
    from softjax.core.validation import check_positive

    check_positive("--pmax", args.pmax, "kPa")
    if args.steps < 2:  # the argparse type checks this; library callers of run() too
        raise ValueError(f"--steps must be an integer >= 2, got {args.steps}")
    params = tube.make_params(alpha_deg=tuple(args.alpha), Ri=args.Ri, wall=args.wall,
                              elastomer=args.elastomer)
    p_kpa = np.linspace(0.0, args.pmax, args.steps)
    states, lp = tube.ramp(params, units.kpa_to_mpa(jnp.asarray(p_kpa)))  # jitted as a whole (contract)
    limit = float(units.mpa_to_kpa(lp.load)) if bool(lp.found) else None
    ok = np.asarray(states.ok)
    angles = " ".join(f"{a:+g}" for a in args.alpha)
    print(f"tube: {args.elastomer}, Ri = {args.Ri:g} mm, wall = {args.wall:g} mm, fibres at {angles} deg")
    searched = float(units.mpa_to_kpa(lp.load))
    print("limit pressure: " + (f"P_max = {limit:.4g} kPa" if limit is not None
                                else f"none below {searched:.4g} kPa (searched path)"))
    print(f"{'P [kPa]':>9} {'lambda_z':>9} {'ri [mm]':>9} {'ro/Ro':>7} {'tau [deg/mm]':>13}  state")
    Ro = float(tube.reference_radii(params)[2])
    for i, p in enumerate(p_kpa):
        if ok[i]:
            print(f"{p:9.2f} {float(states.lambda_z[i]):9.4f} {float(states.ri[i]):9.4f} "
                  f"{float(states.ro[i]) / Ro:7.4f} {float(units.rad_to_deg(states.tau[i])):13.5f}  ok")
        else:
            print(f"{p:9.2f} {'-':>9} {'-':>9} {'-':>7} {'-':>13}  {_why(states, i, p, limit)}")
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.fe import validity

    p_ok = p_kpa[ok]
    _, warning = validity(params, units.kpa_to_mpa(float(p_ok.max())) if p_ok.size else None)
    if warning:  # outside the region checked against finite elements (docs/physics.md section 2.8)
        print(f"note: {warning}")

    lam = np.where(ok, np.asarray(states.lambda_z), np.nan)
    tau = np.where(ok, np.asarray(units.rad_to_deg(states.tau)), np.nan)
    fig = _figure(p_kpa, lam, tau, ok, limit, args, angles)
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.io.outputs import OutputSet

    with OutputSet(out) as tmp:
        save_figures([("tube_demo.png", fig)], tmp, 150)
    note(f"wrote {os.path.join(out, 'tube_demo.png')}")
    note(_result(p_kpa, ok, states, Ro, limit, searched))
    return 0


def _result(p_kpa, ok, states, Ro, limit, searched) -> str:
    """The one ``RESULT:`` line: the state at the highest ok pressure step (the table's numbers, at the
    table's precision), the limit pressure and how many steps are ok."""
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.core import units

    lim = (f"limit pressure {limit:.4g} kPa" if limit is not None
           else f"no limit pressure below {searched:.4g} kPa")
    n_ok, n = int(ok.sum()), int(ok.size)
    if not n_ok:
        return (f"RESULT: no state ok from {p_kpa[0]:.2f} to {p_kpa[-1]:.2f} kPa; {lim}; "
                f"0 of {n} states ok")
    i = int(np.flatnonzero(ok)[-1])
    return (f"RESULT: at {p_kpa[i]:.2f} kPa (highest ok step) lambda_z {float(states.lambda_z[i]):.4f}, "
            f"ri {float(states.ri[i]):.4f} mm, ro/Ro {float(states.ro[i]) / Ro:.4f}, "
            f"twist {float(units.rad_to_deg(states.tau[i])):.5f} deg/mm; {lim}; {n_ok} of {n} states ok")
