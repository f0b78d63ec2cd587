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

import hashlib
import importlib
import os
import time
import warnings

import jax
from jax import export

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


# --------------------------------------------------------------------------------------------
# compiled programs: one in-process table, and traced programs kept on disk
# --------------------------------------------------------------------------------------------

_MEMO: dict = {}
_MEMO_ORDER: list = []
MEMO_MAX = 64
"""Entries :func:`memo` keeps (least recently used dropped): each holds compiled programs."""


def memo(key, build):
    """``build()`` once per hashable ``key``, then the same value: the one in-process table of
    softjax's compiled programs (jitted functions built for a static configuration: a design
    problem's structure, a crawler segment, ...). Unhashable keys are not cached (``build()`` each
    time). Keeps :data:`MEMO_MAX` entries, least recently used dropped."""
    try:
        hash(key)
    except TypeError:
        return build()
    if key in _MEMO:
        _MEMO_ORDER.remove(key)
        _MEMO_ORDER.append(key)
        return _MEMO[key]
    value = _MEMO[key] = build()
    _MEMO_ORDER.append(key)
    while len(_MEMO_ORDER) > MEMO_MAX:
        _MEMO.pop(_MEMO_ORDER.pop(0), None)
    return value


def memoised(key) -> bool:
    """Whether :func:`memo` holds ``key`` (False for an unhashable key)."""
    try:
        return key in _MEMO
    except TypeError:
        return False


PROGRAMS_SUBDIR = "softjax-programs"
PROGRAMS_MAX = 256  # traced programs kept on disk (oldest dropped)
_SOURCE_HASH: list = []


def source_hash() -> str:
    """SHA-256 of every ``.py`` file of the installed softjax package (names and contents): a traced
    program on disk is only reused by the code that traced it. Computed once per process (~10 ms)."""

    if not _SOURCE_HASH:
        root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        h = hashlib.sha256()
        for base, dirs, files in sorted(os.walk(root)):
            dirs.sort()
            for name in sorted(files):
                if name.endswith(".py"):
                    path = os.path.join(base, name)
                    h.update(os.path.relpath(path, root).encode())
                    with open(path, "rb") as f:
                        h.update(f.read())
        _SOURCE_HASH.append(h.hexdigest())
    return _SOURCE_HASH[0]


class Program:
    """``fn`` compiled once per argument shapes, and traced once per softjax version: the traced
    program is kept on disk beside the compilation cache.

    Calling a ``jax.jit`` function in a fresh process traces it again (Python runs every model
    function; for the design program that is seconds), even when the compilation cache then finds
    the executable. A ``Program`` exports the traced program (:mod:`jax.export`, StableHLO) the first
    time, into ``<compilation cache>/softjax-programs/``, keyed by ``key`` (the static configuration,
    e.g. a design problem's structure), the argument shapes, the versions of JAX and jaxlib, the
    backend and :func:`source_hash`. A later process loads it (milliseconds) and calls it through
    ``jax.jit`` (the executable comes from the compilation cache). The values of the arguments are
    never part of the key: one program serves every value of the same shapes.

    Nothing is written or read when the compilation cache is off (``SOFTJAX_NO_CACHE=1``,
    ``compilation_cache(None)``, ``--no-cache``) or when ``repr(key)`` is not stable across processes
    (it names an object address): then ``fn`` is simply jitted. A file that cannot be read (another
    version, a partial write) is traced again and replaced. Derivatives are those ``fn`` computes
    (differentiate inside ``fn``; the loaded program itself is not differentiated again).

    Parameters
    ----------
    fn : callable
        A JAX function of array pytrees (jittable); its outputs are pytrees of arrays.
    key : hashable
        The static configuration ``fn`` closes over (part of the disk key through ``repr``).
    name : str
        A label (file names, messages).
    """

    def __init__(self, fn, key, name: str = "program"):
        self.fn, self.key, self.name = fn, key, name
        self._jit = jax.jit(fn)
        self._by_shape: dict = {}
        self.loaded = self.exported = 0  # programs loaded from / written to disk (diagnostics)
        self.not_kept = 0  # shapes traced but not kept on disk (JAX could not export them, or no folder)
        self.reason = ""  # why the last of those was not kept

    @staticmethod
    def _signature(args):
        leaves, tree = jax.tree_util.tree_flatten(args)
        return tree, tuple((getattr(a, "shape", ()), getattr(a, "dtype", type(a))) for a in leaves)

    def _path(self, sig):
        folder = jax.config.jax_compilation_cache_dir if jax.config.jax_enable_compilation_cache else None
        text = repr(self.key)
        if not folder or " at 0x" in text:
            return None
        import jaxlib  # on use: only for a persistent program's key

        shapes = repr([(tuple(a), str(b)) for a, b in sig[1]])
        ident = "|".join([self.name, text, str(sig[0]), shapes, jax.__version__, jaxlib.__version__,
                          jax.default_backend(), str(jax.config.jax_enable_x64), source_hash()])
        return os.path.join(folder, PROGRAMS_SUBDIR,
                            f"{self.name}-{hashlib.sha256(ident.encode()).hexdigest()[:40]}.exported")

    def _build(self, args, sig):
        path = self._path(sig)
        if path is None:
            return self._jit
        try:
            with open(path, "rb") as f:
                names, data = f.readline().decode().split(), bytearray(f.read())
            for name in names:  # the NamedTuples of its inputs and outputs, registered before reading
                _register_namedtuple(_import_class(name))
            exp = export.deserialize(data)
            same_tree = exp.in_tree == jax.tree_util.tree_structure((tuple(args), {}))
            same_shapes = tuple(a.shape for a in exp.in_avals) == tuple(tuple(s) for s, _ in sig[1])
            if same_tree and same_shapes:
                self.loaded += 1
                return jax.jit(exp.call)
        except Exception:  # absent, partial, or from another version: trace again
            pass
        try:
            exp = export.export(self._jit)(*args)
        except Exception as e:  # a program JAX cannot export: jit it as it is (counted, with the reason)
            self.not_kept += 1
            self.reason = f"not exportable: {type(e).__name__}: {e}"[:300]
            return self._jit
        try:
            names = sorted(_namedtuples(exp.in_tree) | _namedtuples(exp.out_tree))
            for name in names:
                _register_namedtuple(_import_class(name))
            data = exp.serialize()  # jax.export's own format (flatbuffers), no pickle
            os.makedirs(os.path.dirname(path), exist_ok=True)
            tmp = f"{path}.{os.getpid()}.tmp"
            with open(tmp, "wb") as f:
                f.write((" ".join(names) + "\n").encode())
                f.write(data)
            os.replace(tmp, path)
            self.exported += 1
            _prune(os.path.dirname(path))
        except Exception as e:  # a read-only or full folder: the program still runs (counted)
            self.not_kept += 1
            self.reason = f"not written: {type(e).__name__}: {e}"[:300]
        return jax.jit(exp.call)

    def compiled(self, *args):
        """This program compiled ahead of time for the shapes of ``args`` (from disk where kept, as a
        call would): a ``jax.stages.Compiled`` to call with arguments of those shapes."""
        sig = self._signature(args)
        f = self._by_shape.get(sig)
        if f is None:
            f = self._by_shape[sig] = self._build(args, sig)
        return f.lower(*args).compile()

    def cache_size(self) -> int:
        """Compiled executables behind this program (every shape, traced or loaded)."""
        return sum(f._cache_size() for f in {id(f): f for f in self._by_shape.values()}.values())

    def __call__(self, *args):
        sig = self._signature(args)
        f = self._by_shape.get(sig)
        if f is None:
            f = self._by_shape[sig] = self._build(args, sig)
        if f is self._jit:
            return f(*args)
        try:
            return f(*args)
        except Exception:  # a loaded program that does not take these arguments: trace it after all
            f = self._by_shape[sig] = self._jit
            return f(*args)


_REGISTERED: set = set()


def _namedtuples(tree) -> set:
    """``module:qualname`` of every NamedTuple class in a pytree structure."""
    found = set()
    data = tree.node_data()
    if data is not None:
        cls = data[0]
        if isinstance(cls, type) and issubclass(cls, tuple) and hasattr(cls, "_fields"):
            found.add(f"{cls.__module__}:{cls.__qualname__}")
    for child in tree.children():
        found |= _namedtuples(child)
    return found


def _import_class(name: str):
    module, qualname = name.split(":")
    obj = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def _register_namedtuple(cls) -> None:
    """Make a NamedTuple serialisable by :mod:`jax.export` (once per process), named by its module and
    qualified name so that a later process finds the same class."""

    if cls in _REGISTERED:
        return
    try:
        export.register_namedtuple_serialization(cls, serialized_name=f"{cls.__module__}:{cls.__qualname__}")
    except ValueError:  # registered already (by another caller)
        pass
    _REGISTERED.add(cls)


def _prune(folder: str, keep: int = PROGRAMS_MAX) -> None:
    """Drop the oldest traced programs of ``folder`` beyond ``keep``."""
    try:
        entries = sorted((e.stat().st_mtime, e.path) for e in os.scandir(folder)
                         if e.name.endswith(".exported"))
        for _, path in entries[: max(0, len(entries) - keep)]:
            os.remove(path)
    except OSError:
        pass
