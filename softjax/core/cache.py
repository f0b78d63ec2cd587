"""JAX's persistent compilation cache, on by default (configured when :mod:`softjax` is imported).

The models' jitted solves take seconds to compile; JAX can keep the compiled executables on disk so
that a fresh process (a new Jupyter kernel, the next CLI run, a test worker) loads them instead of
compiling again. Importing softjax turns that cache on, in

* ``$SOFTJAX_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/softjax/jax``, else ``~/.cache/softjax/jax``;
* nothing at all if ``SOFTJAX_NO_CACHE=1`` (or ``true``/``yes``/``on``) is set, or if you configured
  a JAX cache yourself before importing softjax (``jax_compilation_cache_dir`` /
  ``JAX_COMPILATION_CACHE_DIR`` are left as you set them).

:func:`compilation_cache` changes it at run time (``compilation_cache(None)`` turns it off; the CLI's
``--no-cache`` does that). The cache holds only compiled code, keyed by the program and the JAX/XLA
version; deleting the folder is always safe. A folder that cannot be created is reported once
(``RuntimeWarning``) and the cache stays off.

The cache is bounded (:data:`MAX_BYTES`, least recently used entries evicted). That also makes JAX
read and write every entry under a file lock (``filelock``), so two processes (a notebook beside the
CLI) never read an entry half-written.

Long sessions: every executable XLA compiles for the CPU holds a few memory mappings of JIT code
until it is freed, and JAX keeps compiled programs for the life of the process. A process that
compiles tens of thousands of programs (eager-mode ``jax.grad`` through softjax's solver loops compiles
one per primitive; ``jax.jit`` the whole function instead) can exhaust Linux's limit on mappings
(``vm.max_map_count``, 65,530 by default), and the next compilation then crashes inside XLA with a
segmentation fault. :func:`memory_maps` counts them; ``jax.clear_caches()`` frees them (the next call
of each program compiles it again, or loads it from this cache).
"""

from __future__ import annotations

import os
import time
import warnings

import jax

MIN_COMPILE_SECONDS = 0.05  # cache every executable that took longer than this to compile
MAX_BYTES = 4 * 1024**3  # 4 GiB; a bound turns on JAX's file lock around every read and write
_TRUE = ("1", "true", "yes", "on")


def memory_maps() -> int | None:
    """Number of memory mappings of this process (Linux ``/proc/self/maps``; None elsewhere).

    Compare with ``/proc/sys/vm/max_map_count`` (65,530 by default): see the module docstring."""
    try:
        with open("/proc/self/maps", "rb") as f:
            return sum(1 for _ in f)
    except OSError:
        return None


def default_cache_dir() -> str:
    """The folder the cache uses when ``$SOFTJAX_CACHE_DIR`` is not set."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "softjax", "jax")


def compilation_cache(path: str | None = "default") -> str | None:
    """Turn the persistent compilation cache on in ``path`` (``"default"``: ``$SOFTJAX_CACHE_DIR`` or
    :func:`default_cache_dir`), or off with ``path=None``. Process-wide; returns the folder in use
    (None when off)."""
    if path is None:
        jax.config.update("jax_enable_compilation_cache", False)
        return None
    if path == "default":
        path = os.environ.get("SOFTJAX_CACHE_DIR") or default_cache_dir()
    path = os.path.abspath(os.path.expanduser(path))
    try:
        os.makedirs(path, exist_ok=True)
        if not os.access(path, os.W_OK):
            raise PermissionError(f"not writable: {path}")
    except OSError as exc:
        warnings.warn(f"softjax: compilation cache off ({exc}); set SOFTJAX_CACHE_DIR to a writable folder "
                      f"or SOFTJAX_NO_CACHE=1", RuntimeWarning, stacklevel=2)
        return None
    _adopt_unbounded_entries(path)
    jax.config.update("jax_enable_compilation_cache", True)
    jax.config.update("jax_compilation_cache_dir", path)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", MIN_COMPILE_SECONDS)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    jax.config.update("jax_compilation_cache_max_size", MAX_BYTES)
    return path


def _adopt_unbounded_entries(path: str) -> int:
    """Give every entry of the folder the access-time file a bounded cache needs; returns how many.

    A bounded JAX cache reads ``KEY-atime`` for every ``KEY-cache`` entry whenever it writes one (to
    choose what to evict). Entries written by an unbounded cache (softjax before the bound, or plain
    JAX) have none, and every later write then fails with ``FileNotFoundError`` (a warning per
    compiled program, and nothing new is cached). Each such entry is given the current time."""
    stamp = time.time_ns().to_bytes(8, "little")
    n = 0
    try:
        with os.scandir(path) as entries:
            names = {e.name for e in entries}
        for name in names:
            if name.endswith("-cache") and name[: -len("-cache")] + "-atime" not in names:
                with open(os.path.join(path, name[: -len("-cache")] + "-atime"), "wb") as f:
                    f.write(stamp)
                n += 1
    except OSError:  # a folder we cannot list or write: JAX reports its own errors
        pass
    return n


def configure_from_environment() -> str | None:
    """The import-time default (see the module docstring); returns the folder in use or None."""
    if os.environ.get("SOFTJAX_NO_CACHE", "").strip().lower() in _TRUE:
        jax.config.update("jax_enable_compilation_cache", False)
        return None
    if jax.config.jax_compilation_cache_dir:  # the user's own choice wins
        return jax.config.jax_compilation_cache_dir
    return compilation_cache("default")
