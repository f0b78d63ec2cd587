"""Command-line interface: ``softjax <command> ...``.

Commands (each lives in its own ``softjax/cli/<command>.py`` exposing ``add_arguments(parser)`` and
``run(args) -> int``; they are imported lazily so ``softjax --help`` is instant):

* ``demo``   - fibre-tube states along a pressure ramp, printed and plotted;
* ``design`` - design a multi-segment elastomer actuator from a design file (the main job);
* ``glove``  - design every finger's textile actuator of a glove;
* ``map``    - design-space heat maps;
* ``targets`` - design targets from a recorded hand motion;
* ``tolerance`` - fabrication tolerances of a design (scatter, feasible fraction, sensitivities);
* ``crawl``  - gait of a worm-like pipe crawler (anchors on the wall, slip, distance per cycle, figures).

Units on the command line and in every file written: mm, kPa, degrees.

Exit codes: 0 success; 1 finished, but the answer is no: an optimisation ended without converging, a
glove misses a requirement (the outputs are written and say why); 2 bad input
or an expected failure (one line on stderr: what, where, what to do; ``--debug`` shows the traceback);
130 interrupted by Ctrl-C (outputs are left as the previous complete set).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)

COMMANDS = {
    "demo": ("softjax.cli.demo", "fibre-reinforced tube states along a pressure ramp (prints, saves a plot)"),
    "design": ("softjax.cli.design", "design a multi-segment elastomer actuator from a TOML design file"),
    "glove": ("softjax.cli.glove", "design the textile actuator of every finger of a glove"),
    "map": ("softjax.cli.map", "design-space heat maps (angle/width x pressure, or any two parameters)"),
    "targets": ("softjax.cli.targets",
                "design targets from a recorded hand motion (CSV of sensor positions)"),
    "tolerance": ("softjax.cli.tolerance",
                  "fabrication tolerances of a design: scatter of its motion, feasible fraction, "
                  "sensitivities"),
    "crawl": ("softjax.cli.crawl",
              "gait of a worm-like pipe crawler: anchor grip, slip, distance per cycle, gait diagram, GIF"),
}


def _available():
    out = {}
    for name, (module, help_) in COMMANDS.items():
        if importlib.util.find_spec(module) is not None:
            out[name] = (module, help_)
    return out


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="softjax",
        description="Differentiable models and gradient-based design of pneumatic soft actuators. "
        "Units: lengths in mm, pressures and moduli in kPa, angles in degrees (fibre angles from the "
        "hoop direction).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_) in _available().items():
        p = sub.add_parser(name, help=help_, description=help_ + ". Units: mm, kPa, degrees.")
        mod = importlib.import_module(module)
        mod.add_arguments(p)
        p.add_argument("--no-cache", action="store_true",
                       help="do not use JAX's persistent compilation cache (~/.cache/softjax/jax, "
                       "or $SOFTJAX_CACHE_DIR); with it a second run skips most compilation")
        p.add_argument("--debug", action="store_true",
                       help="show the full traceback of an error instead of the one-line message")
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None, *, handle_interrupt: bool | None = None) -> int:
    """Run one command; returns its exit code (0 done, 1 finished but not converged, 2 refused).

    ``handle_interrupt`` (default: only when ``argv`` is None, i.e. the real command line) installs the
    process-wide Ctrl-C handler (:func:`softjax.io.outputs.install_interrupt_handler`); a caller
    inside a larger program (a test, a notebook) passes ``argv`` and keeps its own signal handling.
    """
    if handle_interrupt is None:
        handle_interrupt = argv is None
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    if handle_interrupt:
        # on use: `softjax --help` imports every command module (start-up time)
        from softjax.io.outputs import install_interrupt_handler

        install_interrupt_handler(f"softjax {args.command}: interrupted (Ctrl-C); outputs left as they were")
    if args.no_cache:
        # on use: `softjax --help` imports every command module (start-up time)
        from softjax.core.cache import compilation_cache

        compilation_cache(None)
    from softjax.core.errors import SoftjaxError

    try:
        return int(args._run(args) or 0)
    except (SoftjaxError, ValueError, OSError, UnicodeError) as exc:  # expected: one line, no traceback
        if args.debug:
            raise
        print(f"softjax {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 2


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    if isinstance(exc, OSError) and exc.filename and str(exc.filename) not in text:
        text = f"{text}: {exc.filename}"
    return text


if __name__ == "__main__":
    sys.exit(main())
