"""Outputs written as complete sets: every file atomic, every run's folder swapped in whole.

Two levels:

* :func:`atomic_write` (and the helpers built on it) writes one file through a temporary sibling and
  ``os.replace``, with ordinary permissions (``0666 & ~umask``, e.g. 0644), so a file is either
  complete or absent.
* :class:`OutputSet` builds a run's outputs in a hidden temporary sibling folder and, on success,
  swaps it in place of the target folder. An interrupted or failed run leaves the previous complete
  set (or nothing) and removes its temporary folder; the swap itself runs with Ctrl-C deferred.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import shutil
import signal
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

_LIVE: set[Path] = set()  # temporary folders of unfinished output sets (removed on interrupt)


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


def _mode() -> int:
    return 0o666 & ~_umask()


def atomic_write(path, write, mode: str = "w") -> Path:
    """Write ``path`` atomically: ``write(fh)`` fills a temporary sibling that then replaces ``path``.

    Parameters
    ----------
    path : str or Path
        Destination; its folder must exist or is created.
    write : callable
        ``write(fh)`` with ``fh`` opened in ``mode`` ("w" text, "wb" binary).
    mode : str
        File mode for the temporary file.

    Returns
    -------
    Path
        ``path``. If ``write`` raises, nothing is left at ``path`` (a previous file stays).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode) as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _mode())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return path


def write_text(path, text: str) -> Path:
    """Atomically write ``text`` (UTF-8) to ``path``."""
    return atomic_write(path, lambda fh: fh.write(text), "w")


def save_figure(fig, path, **kw) -> Path:
    """Atomically save a matplotlib figure (format from the suffix of ``path``)."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    return atomic_write(path, lambda fh: fig.savefig(fh, format=fmt, **kw), "wb")


def save_npz(path, **arrays) -> Path:
    """Atomically write a compressed NumPy archive."""

    return atomic_write(path, lambda fh: np.savez_compressed(fh, **arrays), "wb")


_STATE = {"critical": 0, "pending": False, "stop": None, "stopping": False, "done": False}
# One lock orders the stop decision against the end of a critical section and the end of the process,
# so that a Ctrl-C is never lost between "pending" and its check, and a process that has begun to stop
# never exits with the code of the run instead of 130. Re-entrant: the main thread's Python-level
# SIGINT handler may run while that thread holds it.
_LOCK = threading.RLock()


class _DeferSigint:
    """Context manager: Ctrl-C during the block is held and acted on when it ends.

    Works with both interrupt mechanisms: Python's KeyboardInterrupt (library use; main thread) and
    the command line's prompt-stop handler (:func:`install_interrupt_handler`).
    """

    def __enter__(self):
        self.old = None
        with _LOCK:
            _STATE["critical"] += 1
        if threading.current_thread() is threading.main_thread() and _STATE["stop"] is None:
            self.old = signal.getsignal(signal.SIGINT)
            signal.signal(signal.SIGINT, lambda signum, frame: _STATE.__setitem__("pending", True))
        return self

    def __exit__(self, *exc):
        with _LOCK:
            _STATE["critical"] -= 1
            fire = _STATE["pending"] and _STATE["critical"] == 0
            if fire:
                _STATE["pending"] = False
        if self.old is not None:
            signal.signal(signal.SIGINT, self.old)
        if fire:
            if _STATE["stop"] is not None:
                _STATE["stop"]()
            raise KeyboardInterrupt
        return False


def install_interrupt_handler(message: str = "softjax: interrupted (Ctrl-C)", code: int = 130) -> None:
    """Make Ctrl-C stop the process promptly: remove unfinished output sets, print ``message``, exit.

    Python only runs signal handlers between bytecodes of the main thread, so a long XLA compilation
    would delay a plain KeyboardInterrupt (and JAX may swallow one raised inside its callbacks).
    Here SIGINT is blocked in the main thread (and every thread it starts later) and received by a
    dedicated thread with ``sigwait``; a Python-level handler covers threads that existed before.
    During an output-set swap the stop waits until the swap is complete. For the command line only.
    """
    if threading.current_thread() is not threading.main_thread():
        return
    if _STATE["stop"] is not None:  # once per process: a second call would only start more threads
        return

    def stop():
        with _LOCK:
            if _STATE["critical"]:  # acted on when the critical section ends (_DeferSigint.__exit__)
                _STATE["pending"] = True
                return
            if _STATE["stopping"] or _STATE["done"]:  # already stopping, or the run is over (its code stands)
                return
            _STATE["stopping"] = True
        remove_unfinished()
        try:
            os.write(2, (message + "\n").encode())
        finally:
            os._exit(code)

    def at_exit():
        # the run has returned: either a stop has begun (wait here until it exits with ``code``), or no
        # later Ctrl-C may print "interrupted" over a finished run and its exit code
        with _LOCK:
            _STATE["done"] = True
            stopping = _STATE["stopping"]
        while stopping:
            time.sleep(1.0)

    _STATE["stop"] = stop
    atexit.register(at_exit)
    signal.signal(signal.SIGINT, lambda signum, frame: stop())
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})

        def wait():
            while True:
                signal.sigwait({signal.SIGINT})
                stop()

        threading.Thread(target=wait, daemon=True, name="softjax-sigint").start()

        # A thread started before this call (jax starts some at import) does not block SIGINT; the
        # kernel may deliver the signal there, where Python only notes it for the main thread (busy in
        # a sleep or a long C call). Python's C handler also writes the signal number to the wakeup
        # fd, whichever thread it ran in: a watcher thread reading it stops the process at once.
        r, w = os.pipe()
        os.set_blocking(w, False)
        signal.set_wakeup_fd(w, warn_on_full_buffer=False)

        def watch():
            while True:
                if signal.SIGINT in os.read(r, 64):
                    stop()

        threading.Thread(target=watch, daemon=True, name="softjax-sigint-wakeup").start()


class OutputSet:
    """Build a folder of outputs as one set; swap it in when complete.

    Use as a context manager::

        with OutputSet("out/index_finger") as tmp:
            write_json(recipe, tmp / "recipe.json")
            save_figure(fig, tmp / "errors.png")
        # here out/index_finger holds exactly the new set

    On an exception (Ctrl-C included) the temporary folder is removed and the target is untouched.
    The target must not be an existing file; an existing folder is replaced as a whole (its previous
    contents are the previous set).
    """

    def __init__(self, target):
        self.target = Path(target)
        self.tmp: Path | None = None

    def __enter__(self) -> Path:
        check_output_folder(self.target)
        self.target.parent.mkdir(parents=True, exist_ok=True)
        prefix = f".{self.target.name}."
        self.tmp = Path(tempfile.mkdtemp(dir=self.target.parent, prefix=prefix, suffix=".tmp"))
        os.chmod(self.tmp, 0o777 & ~_umask())
        _LIVE.add(self.tmp)
        return self.tmp

    def __exit__(self, exc_type, exc, tb):
        tmp, self.tmp = self.tmp, None
        try:
            if exc_type is not None:
                shutil.rmtree(tmp, ignore_errors=True)
                return False
            with _DeferSigint():
                old = None
                if self.target.exists():
                    old = self.target.with_name(f".{self.target.name}.old-{os.getpid()}")
                    os.replace(self.target, old)
                os.replace(tmp, self.target)
                if old is not None:
                    shutil.rmtree(old, ignore_errors=True)
            return False
        finally:
            _LIVE.discard(tmp)


def check_output_folder(path) -> Path:
    """Check, before any work, that ``path`` can be (re)created as an output folder.

    Raises
    ------
    ValueError
        If ``path`` is an existing file, or its nearest existing ancestor is not a writable folder.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"--out {path} is an existing file; give a folder (it is created if needed)")
    parent = path.parent if str(path.parent) else Path(".")
    probe = parent
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise ValueError(f"--out {path}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ValueError(f"--out {path}: cannot write in {probe} (permission denied); choose another folder")
    return path


def remove_unfinished() -> None:
    """Remove the temporary folders of output sets still being built (called on Ctrl-C)."""
    for p in list(_LIVE):
        shutil.rmtree(p, ignore_errors=True)
        _LIVE.discard(p)
