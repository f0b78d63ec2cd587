"""``softjax targets RECORDING.csv --finger index --configurations 4 --out DIR``: design targets from a
recorded hand motion (:mod:`softjax.motion`, docs/physics.md section 5).

Writes, as one complete set:

* DIR/targets.toml: the ``[target_sets.NAME]`` table (links mm, bends deg, thumb twist deg, provenance),
  to paste into a design file;
* DIR/targets.json: the same numbers with the selection (times, arc lengths), the smoothing and the
  recording's SHA-256 (schema ``softjax.motion-targets/1``);
* DIR/targets.png: raw and smoothed measures against time, selected configurations marked;
* with ``--design FILE``: DIR/<FILE's name>, that design file with the table appended, checked by the
  design-file loader, ready for ``softjax design DIR/<name> --targets NAME``.

The last line printed, ``RESULT: ...``, gives the number of configurations, the range of their bends
(deg) and links (mm) (and twists, deg, for the thumb) and the files the target set went to.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from softjax.cli._common import check_input_file, check_out, count, note, save_figures, written

DPI = 130


def _vector(option):
    def parse(text):
        try:
            v = [float(x) for x in text.split(",")]
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} must be three numbers x,y,z, got {text!r}") from None
        if len(v) != 3 or not all(abs(x) < float("inf") for x in v) or not any(v):
            raise argparse.ArgumentTypeError(f"{option} must be three finite numbers x,y,z, not all 0, "
                                             f"got {text!r}")
        return tuple(v)

    return parse


def _number(option):
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option} must be a number, got {text!r}") from None
        if not -100.0 <= v <= 100.0:
            raise argparse.ArgumentTypeError(f"{option} must be in [-100, 100] mm, got {text}")
        return v

    return parse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.motion.measures import DEFAULT_ORDER, DEFAULT_WINDOW
    from softjax.motion.recording import DIGITS

    parser.add_argument("recording", help="motion recording (CSV: time_s,sensor,x_mm,y_mm,z_mm), e.g. "
                        "designs/index_finger_recording.csv")
    parser.add_argument("--finger", choices=list(DIGITS), default="index",
                        help="which digit (default index); 'thumb' also measures the twist")
    parser.add_argument("--sensors", default=None,
                        help="sensor names base to tip, comma-separated (default: wrist,mcp,pip,dip,tip "
                        "for a "
                        "finger, wrist,mcp,ip,tip for the thumb)")
    parser.add_argument("--configurations", type=count("--configurations"), default=4,
                        help="number of target configurations, equally spaced along the closing motion "
                        "(default 4)")
    parser.add_argument("--window", type=count("--window", 3), default=DEFAULT_WINDOW,
                        help=f"Savitzky-Golay window, samples, odd (default {DEFAULT_WINDOW})")
    parser.add_argument("--order", type=count("--order", 0), default=DEFAULT_ORDER,
                        help=f"Savitzky-Golay polynomial order (default {DEFAULT_ORDER})")
    parser.add_argument("--line-offset-mm", type=_number("--line-offset-mm"), default=0.0,
                        help="signed offset of the actuator's following line from the joints, mm, "
                        "positive on "
                        "the outside of the bends (default 0: the sensors lie on that line)")
    parser.add_argument("--base-axis", type=_vector("--base-axis"), default=(1.0, 0.0, 0.0),
                        help="thumb: the base axis in the recording's frame (default 1,0,0)")
    parser.add_argument("--zero-twist-normal", type=_vector("--zero-twist-normal"), default=(0.0, 1.0, 0.0),
                        help="thumb: normal of the untwisted bending plane (default 0,1,0)")
    parser.add_argument("--drop-outliers", action="store_true",
                        help="drop the samples of tracker glitches (a bad coordinate, a link off its length, "
                        "a link turning faster than a finger can) instead of refusing the recording; each "
                        "is printed and listed in the provenance")
    parser.add_argument("--name", default="recording", help="target-set name (default 'recording')")
    parser.add_argument("--design", default=None,
                        help="design file to append the target set to (written to DIR under its own name)")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--no-plots", action="store_true", help="skip targets.png")


def run(args) -> int:
    """Extract the targets and write DIR; returns 0."""
    # on use: `softjax --help` imports every command module (start-up time)
    import re

    from softjax.motion.targets_file import NAME_PATTERN

    if not re.fullmatch(NAME_PATTERN, args.name):
        raise ValueError(f"--name '{args.name}' must match {NAME_PATTERN} (letters, digits, _ and -)")
    design_name = Path(args.design).name if args.design else None
    owns = ("targets.toml", "targets.json", "targets.png") + ((design_name,) if design_name else ())
    out = check_out(args.out, owns)
    check_input_file(args.recording, "recording")
    if args.design:
        check_input_file(args.design, "--design")
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.motion import DIGITS, digit_kind, read_csv, targets_from_recording
    from softjax.motion import targets_file as tf

    t0 = time.perf_counter()
    thumb = digit_kind(args.finger) == "thumb"
    sensors = tuple(s.strip() for s in args.sensors.split(",")) if args.sensors else DIGITS[args.finger]
    rec = read_csv(args.recording, sensors, drop_outliers=args.drop_outliers)
    ignored = f" (ignored: {', '.join(rec.ignored)})" if rec.ignored else ""
    note(f"softjax targets: {args.recording}: {len(rec.time_s)} samples {rec.time_s[0]:g}-"
         f"{rec.time_s[-1]:g} s, sensors {', '.join(rec.sensors)}{ignored}")
    if args.drop_outliers:
        note(f"  {len(rec.dropped)} outlier sample(s) dropped" + (":" if rec.dropped else ""))
        for o in rec.dropped:
            note(f"    time_s = {o.time_s:g} (sensor {' / '.join(o.sensors)}): {o.reason}")
    mt = targets_from_recording(rec, args.configurations, "first_joint" if thumb else "base", thumb,
                                args.window, args.order, args.line_offset_mm, args.base_axis,
                                args.zero_twist_normal)
    table = tf.target_table(mt, args.name, args.finger)
    for k in range(len(mt.time_s)):
        tw = f", twist {mt.twists_deg[k, 0]:.2f}" if thumb else ""
        note(f"  configuration {k + 1} at {mt.time_s[k]:.3f} s: links "
             f"{', '.join(f'{v:.2f}' for v in mt.links_mm[k])} mm; bends "
             f"{', '.join(f'{v:.2f}' for v in mt.bends_deg[k])} deg{tw}")
    merged = tf.with_target_set(args.design, table, args.name) if args.design else None
    figs = []
    if not args.no_plots:
        # on use: `softjax --help` imports every command module (start-up time)
        from softjax.plots import use_agg
        from softjax.plots.motion import plot_targets

        use_agg()
        figs = [("targets.png", plot_targets(mt, f"{args.finger}: targets from {Path(args.recording).name}"))]
    # on use: `softjax --help` imports every command module (start-up time)
    from softjax.io import jsonio
    from softjax.io.outputs import OutputSet, write_text
    from softjax.reports import targets as targets_report

    with OutputSet(out) as tmp:
        names = [written(write_text(tmp / "targets.toml", table)).name,
                 written(jsonio.write_json(targets_report.build(mt), tmp / "targets.json")).name]
        if merged is not None:
            names.append(written(write_text(tmp / design_name, merged)).name)
        names += [p.name for p in save_figures(figs, tmp, DPI)]
    note(f"wrote {', '.join(names)} to {out} ({time.perf_counter() - t0:.1f} s)")
    if merged is not None:
        note(f"next: softjax design {out / design_name} --targets {args.name} --out DIR")
    note(_result(mt, args, design_name))
    return 0


def _result(mt, args, design_name) -> str:
    """The one ``RESULT:`` line: how many configurations for which digit, the range of their bends (deg),
    links (mm) and (thumb) twists (deg), at the precision of targets.toml, and where they were written."""
    # on use: `softjax --help` imports every command module (start-up time)
    import numpy as np

    def span(a):
        a = np.asarray(a, float)
        return f"{a.min():.2f}..{a.max():.2f}"

    n = len(mt.time_s)
    tw = "" if mt.twists_deg is None else f", twists {span(mt.twists_deg)} deg"
    also = f", appended to {design_name}" if design_name else ""
    return (f"RESULT: {n} configuration{'s' if n != 1 else ''} for the {args.finger} "
            f"({mt.time_s[0]:.3f}-{mt.time_s[-1]:.3f} s): bends {span(mt.bends_deg)} deg, links "
            f"{span(mt.links_mm)} mm{tw}; written as [target_sets.{args.name}] to targets.toml{also}")
