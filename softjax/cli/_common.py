"""Helpers shared by the commands: option types, up-front checks of paths, the output-set writer.

Every command validates its options and paths before any work (:func:`check_input_file`,
:func:`softjax.io.outputs.check_output_folder`), then builds its whole output set inside
``with softjax.io.outputs.OutputSet(args.out) as tmp:`` so that an interrupted or failed run leaves
the previous complete set, or nothing new.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

#: Test hook: seconds to pause after each file of an output set is written (only the interrupt
#: tests set it, to interrupt a run deterministically while it writes its outputs).
PAUSE_ENV = "SOFTJAX_TEST_PAUSE_WRITING_S"


def count(option: str, minimum: int = 1, maximum: int | None = None, maximum_inclusive: bool = True):
    """An argparse ``type`` for a count option: an integer ``>= minimum`` (and ``<= maximum``).

    Parameters
    ----------
    option : str
        The option's name as the user types it (``"--starts"``), for the message.
    minimum : int
        Smallest allowed value (1: a positive integer).
    maximum : int, optional
        Largest allowed value (None: no upper bound); pass the bound the design file applies to the
        same key (e.g. ``softjax.actuator.designfile.TOLERANCES["samples"].hi``), not a copy of it.
    maximum_inclusive : bool
        False: ``value < maximum`` (a bound such as ``2**63``).

    Returns
    -------
    callable
        ``text -> int``; raises :class:`argparse.ArgumentTypeError` (argparse then prints the usage
        and ``error: argument --starts: --starts must be a positive integer, got 0`` and exits 2).
    """
    if maximum is None:
        what = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
    else:
        maximum = int(maximum)
        what = f"an integer in [{minimum}, {maximum}{']' if maximum_inclusive else ')'}"

    def parse(text: str) -> int:
        try:
            value = int(text, 10)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"{option} must be {what}, got {text!r}") from None
        too_big = maximum is not None and (value > maximum if maximum_inclusive else value >= maximum)
        if value < minimum or too_big:
            raise argparse.ArgumentTypeError(f"{option} must be {what}, got {value}")
        return value

    parse.__name__ = "count"
    return parse


def check_input_file(path, option: str) -> Path:
    """Check, before any work, that ``path`` is a readable UTF-8 text file.

    Parameters
    ----------
    path : str or Path
        The file named on the command line.
    option : str
        What it is, for the message (e.g. ``"design file"``).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        Naming ``option`` and ``path``: missing, a directory, unreadable, or not UTF-8 text.
    """
    p = Path(path)
    if not p.exists():
        raise ValueError(f"{option} {p}: no such file")
    if p.is_dir():
        raise ValueError(f"{option} {p}: is a directory, not a file")
    if not p.is_file():
        raise ValueError(f"{option} {p}: not a regular file")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ValueError(f"{option} {p}: cannot be read ({exc.strerror or exc})") from None
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise ValueError(
            f"{option} {p}: not UTF-8 text (byte 0x{data[exc.start]:02x} at line {line}, column {column}); "
            "save it as UTF-8"
        ) from None
    return p


def check_out(path, owns=("*",)) -> Path:
    """Check ``--out`` before any work: a folder that can be (re)written as one output set.

    Parameters
    ----------
    path : str or Path
        The ``--out`` folder.
    owns : tuple of str
        :mod:`fnmatch` patterns of the file names the command writes there. The folder is replaced as
        a whole when the run completes, so an existing folder may hold only such files (the previous
        set); anything else (another file, a subfolder) is refused rather than deleted.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        Naming ``--out``: an existing file, an unwritable place
        (:func:`softjax.io.outputs.check_output_folder`), or a folder holding other things.
    """
    # on use: `softjax --help` imports every command module (start-up time)
    import fnmatch

    from softjax.io.outputs import check_output_folder

    if path is None or not str(path).strip():
        raise ValueError("--out must name a folder")
    p = check_output_folder(path)
    if p.is_dir():
        if p.resolve() in (Path.cwd().resolve(), *Path.cwd().resolve().parents):
            raise ValueError(f"--out {p} is the current folder or above it; name a new folder instead")
        other = sorted(q.name + ("/" if q.is_dir() else "") for q in p.iterdir()
                       if q.is_dir() or not any(fnmatch.fnmatchcase(q.name, pat) for pat in owns))
        if other:
            shown = ", ".join(other[:3]) + (", ..." if len(other) > 3 else "")
            raise ValueError(f"--out {p} holds files this command does not write ({shown}); the folder is "
                             "replaced as a whole, so choose a new folder or remove them")
    return p


def written(path) -> Path:
    """Note that one file of an output set is complete (and pause there under the test hook)."""
    pause = os.environ.get(PAUSE_ENV)
    if pause:
        print(f"writing outputs: {Path(path).name}", flush=True)
        time.sleep(float(pause))
    return Path(path)


def save_figures(figs, folder, dpi: int) -> list[Path]:
    """Save ``[(name, figure), ...]`` atomically into ``folder`` and close them; returns the paths."""
    # on use: `softjax --help` imports every command module (start-up time)
    import matplotlib.pyplot as plt

    from softjax.io.outputs import save_figure

    paths = []
    for name, fig in figs:
        try:
            paths.append(written(save_figure(fig, Path(folder) / name, dpi=dpi)))
        finally:
            plt.close(fig)
    return paths


def note(*parts, file=None) -> None:
    """Print a progress line (stdout unless ``file``), flushed so a caller sees it at once."""
    print(*parts, file=sys.stdout if file is None else file, flush=True)
