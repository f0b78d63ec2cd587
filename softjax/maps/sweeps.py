"""Generic chunked, sharded sweeps of a single-state function over one or two parameters.

The building block is :func:`batch_map`: evaluate a pure, vmappable function of ONE element over a
flat batch (leading axis ``N``) in fixed-size chunks. Each chunk is a ``jax.jit(jax.vmap(fn))`` whose
batch axis is split over a 1-D device mesh (``jax.sharding.Mesh`` over ``jax.devices()``, axis name
``"batch"``, ``NamedSharding(mesh, PartitionSpec("batch"))``); the chunk length is a multiple of the
device count and the last chunk is padded with copies of the last element, so exactly one executable
is compiled per (function, chunk shape) and the memory in use is bounded by the chunk, whatever N.
Results come back as NumPy arrays, written into preallocated host buffers.

On top of it:

* :func:`grid_sweep` - ``point_fn(x_i, y_j, shared) -> pytree of scalars`` over the full grid
  (cold starts; any two parameters);
* :func:`ramp_sweep` - ``ramp_fn(x_i, ys, shared) -> pytree of (ny,)`` vmapped over ``x`` only: the
  model walks along ``ys`` (pressure) with warm starts inside (``lax.scan``), which is what makes
  pressure maps fast;
* :func:`line_sweep` - ``fn(x_i, shared)`` over a 1-D batch (used for limit curves);
* :func:`finalize` - turns raw outputs + flags + the limit curve into a :class:`SweepResult` whose
  masked cells hold NaN, never a number.

Determinism: a vmapped Newton ``while_loop`` freezes every element once it is done, so an element's
result does not depend on which other elements share its chunk or device: 1 and 4 devices agree to
rounding (tested at 1e-12).

Multi-host (clusters). Run the same script on every host and call, before any other JAX call::

    import jax
    jax.distributed.initialize()   # or (coordinator_address="host0:1234", num_processes=N, process_id=i)
    from softjax import maps
    res = maps.tube_extension_map(...)          # identical call on every process

``jax.devices()`` then lists the devices of all hosts; :func:`make_mesh` spans them. Every process
holds the same (small) host-side grid; each chunk is placed with ``jax.make_array_from_callback``
(each process fills only its addressable shards) and gathered back with
``jax.experimental.multihost_utils.process_allgather``, so every process ends with the full NumPy
result (write files from ``jax.process_index() == 0`` only).
"""

from __future__ import annotations

import contextlib
import dataclasses
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from softjax.core.cache import compilation_cache, memo, memoised

__all__ = [
    "Progress",
    "SweepResult",
    "auto_chunk",
    "batch_map",
    "enable_compilation_cache",
    "finalize",
    "grid_sweep",
    "line_sweep",
    "make_mesh",
    "ramp_sweep",
]

DEFAULT_CHUNK = 16384  # most states per chunk on an accelerator (ramps: chunk // ny ramps per chunk)
CPU_CHUNK = 1024  # most states per chunk on CPU (see auto_chunk)
MIN_CHUNKS = 8  # the automatic chunk splits a sweep into at least this many chunks (real progress)


def enable_compilation_cache(path: str | None = None) -> str | None:
    """Turn on JAX's persistent compilation cache in ``path`` (default ``$SOFTJAX_CACHE_DIR`` or
    ``~/.cache/softjax/jax``; it is already on after ``import softjax`` unless ``SOFTJAX_NO_CACHE=1``).
    Process-wide; see :func:`softjax.core.cache.compilation_cache`."""
    return compilation_cache(path or "default")


def make_mesh(devices=None) -> Mesh:
    """1-D mesh with axis ``"batch"`` over ``devices`` (default: all of ``jax.devices()``)."""
    devs = list(jax.devices() if devices is None else devices)
    return Mesh(np.array(devs), ("batch",))


# --------------------------------------------------------------------------------------------
# progress feedback
# --------------------------------------------------------------------------------------------


class Progress:
    """Progress feedback on stderr: what is happening (compiling, solving chunk k of n), elapsed time
    and, once a chunk has been solved, the time left.

    Silent for the first ``after_s`` seconds (a quick call prints nothing); after that a line when the
    chunk function is compiled, one when each chunk starts (``softjax <label>: solving chunk 3/8 (cells
    1297-1944 of 6561), 4.1 s elapsed, about 3 s left``; every chunk when there are at most
    ``every_chunk_upto`` of them, else lines at least ``min_gap_s`` apart, never skipping the first and
    the last), and, while one compilation or one chunk takes long, a line at least every ``every_s``
    seconds from a background thread (so no wait over ``every_s`` is silent).

    ``callback(done, total, elapsed_s)``, if given, is called after every chunk instead (no lines).
    Calling the object as ``progress(done, total)`` prints a one-line percentage (the older form).
    """

    def __init__(self, label: str = "sweep", after_s: float = 2.0, every_s: float = 5.0,
                 callback: Callable[[int, int, float], Any] | None = None, stream=None,
                 min_gap_s: float = 0.5, every_chunk_upto: int = 40):
        self.label, self.after_s, self.every_s, self.callback = label, after_s, every_s, callback
        self.stream, self.min_gap_s, self.every_chunk_upto = stream, min_gap_s, every_chunk_upto
        self.t0 = time.perf_counter()
        self._last = -np.inf
        self.printed = False
        self.lines: list[str] = []
        self._lock = threading.Lock()
        self._status = None  # text of the current phase, for the heartbeat
        self._phase_t0 = self.t0
        self._solve_s = 0.0  # seconds spent solving (compilation excluded), for the time left
        self._solved = 0  # states solved so far
        self._total = 0
        self._stop = None

    # -- output -----------------------------------------------------------------------------
    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def _emit(self, text: str, force: bool = False):
        el = self.elapsed()
        if el < self.after_s and not force:
            return
        with self._lock:
            self._last = el
            self.printed = True
            self.lines.append(text)
            stream = sys.stderr if self.stream is None else self.stream
            print(f"softjax {self.label}: {text}", file=stream, flush=True)

    def _left(self) -> str:
        if self._solved <= 0 or self._total <= self._solved:
            return ""
        left = self._solve_s / self._solved * (self._total - self._solved)
        left = max(left - (time.perf_counter() - self._phase_t0), 0.0)  # the current chunk's time so far
        return f", about {left:.0f} s left" if left >= 1.0 else ", under 1 s left"

    def _beat(self, stop: threading.Event):
        while not stop.wait(0.1):
            status = self._status
            if status is None:
                continue
            el = self.elapsed()
            if el >= self.after_s and el - self._last >= self.every_s:
                self._emit(f"{status()} ({el:.1f} s elapsed)")

    # -- the interface batch_map drives -------------------------------------------------------
    def start(self, total: int):
        """A sweep of ``total`` states begins: the heartbeat thread starts."""
        self._total, self._solved, self._solve_s = int(total), 0, 0.0
        if self.callback is None and self.every_s is not None and self._stop is None:
            self._stop = threading.Event()
            threading.Thread(target=self._beat, args=(self._stop,), daemon=True).start()

    def compiling(self, what: str):
        """``with progress.compiling("..."):`` around a compilation (a line, then heartbeats)."""
        return _Phase(self, lambda: "still compiling", f"compiling {what} ...",
                      lambda s: f"compiled in {s:.1f} s" if s >= 0.5 else None)

    def chunk(self, k: int, n_chunks: int, first: int, last: int, total: int):
        """``with progress.chunk(...)`` around solving chunk ``k`` (1-based) of states first..last
        (1-based, inclusive) of ``total``."""
        cells = f"cells {first}-{last} of {total}"
        self._phase_t0 = time.perf_counter()
        text = f"solving chunk {k}/{n_chunks} ({cells}), {self.elapsed():.1f} s elapsed{self._left()}"
        show = (k in (1, n_chunks) or n_chunks <= self.every_chunk_upto
                or self.elapsed() - self._last >= self.min_gap_s)
        return _Phase(self, lambda: f"still solving chunk {k}/{n_chunks} ({cells}){self._left()}",
                      text if show else None, None, solved=last - first + 1)

    def finish(self):
        """The sweep is over: a closing line (if anything was printed) and the heartbeat stops."""
        if self._stop is not None:
            self._stop.set()
            self._stop = None
        self._status = None
        if self.printed and self.callback is None:
            self._emit(f"done, {self._total} cells in {self.elapsed():.1f} s "
                       f"({self._solve_s:.1f} s solving)", force=True)

    def __call__(self, done: int, total: int):
        el = self.elapsed()
        if self.callback is not None:
            self.callback(done, total, el)
            return
        if el < self.after_s or (el - self._last < self.every_s and done < total):
            return
        left = el / max(done, 1) * (total - done)
        self._emit(f"{100.0 * done / total:5.1f} % ({done}/{total} states, {el:.1f} s elapsed, "
                   f"about {left:.0f} s left)")


class _Phase:
    """One phase of a :class:`Progress` (compiling, or solving one chunk): a line when it starts
    (``begin``), heartbeats while it lasts, an optional line when it ends (``end(seconds)``)."""

    def __init__(self, prog, status, begin, end, solved=0):
        self.prog, self.status, self.begin, self.end, self.solved = prog, status, begin, end, solved

    def __enter__(self):
        self.t = self.prog._phase_t0 = time.perf_counter()
        if self.prog.callback is None:
            if self.begin:
                self.prog._emit(self.begin)
            self.prog._status = self.status
        return self

    def __exit__(self, exc_type, *_):
        self.prog._status = None
        dt = time.perf_counter() - self.t
        if exc_type is not None:
            return False
        if self.solved:
            self.prog._solve_s += dt
            self.prog._solved += self.solved
            if self.prog.callback is not None:
                self.prog.callback(self.prog._solved, self.prog._total, self.prog.elapsed())
        elif self.end is not None and self.prog.callback is None:
            text = self.end(dt)
            if text:
                self.prog._emit(text)
        return False


def _make_progress(progress, label) -> Progress | None:
    if progress is False:
        return None
    if progress is None or progress is True:
        return Progress(label, after_s=0.0 if progress is True else 2.0)
    if isinstance(progress, Progress):
        return progress
    if callable(progress):
        return Progress(label, callback=progress)
    raise ValueError(f"progress must be None, True, False, a Progress or a callable, got {progress!r}")


# --------------------------------------------------------------------------------------------
# the chunked, sharded primitive
# --------------------------------------------------------------------------------------------

def _compiled(fn, mesh: Mesh):
    """The jitted, sharded chunk function of ``fn`` on ``mesh``, built once per (fn, devices) in the one
    table of compiled programs (:func:`softjax.core.cache.memo`)."""

    def build():
        batch = NamedSharding(mesh, PartitionSpec("batch"))
        repl = NamedSharding(mesh, PartitionSpec())
        return jax.jit(jax.vmap(fn, in_axes=(0, None)), in_shardings=(batch, repl), out_shardings=batch)

    return memo(("maps.sweeps.chunk_function", fn, tuple(d.id for d in mesh.devices.flat)), build)


def _put(host: np.ndarray, sharding: NamedSharding):
    if jax.process_count() == 1:
        return jax.device_put(host, sharding)
    return jax.make_array_from_callback(host.shape, sharding, lambda idx: host[idx])


def _get(arr) -> np.ndarray:
    if jax.process_count() == 1 or arr.is_fully_addressable:
        return np.asarray(arr)
    from jax.experimental import multihost_utils  # on use: only a multi-process run needs it

    return np.asarray(multihost_utils.process_allgather(arr, tiled=True))


def auto_chunk(n: int, weight: int = 1, mesh: Mesh | None = None) -> int:
    """Elements per chunk when ``chunk_size`` is None: at most :data:`CPU_CHUNK` states on CPU
    (:data:`DEFAULT_CHUNK` on an accelerator), and small enough for at least :data:`MIN_CHUNKS`
    chunks, so that progress is reported while the map is solved (then rounded up to a multiple of the
    device count by :func:`batch_map`).

    Why small chunks on CPU: a vmapped Newton ``while_loop`` runs until its slowest element is done,
    so a chunk of 8 ramps solves the 81 x 81 extension map in about 2 s where one chunk of all 81 ramps
    takes about 17 s (2 CPU cores); the results do not depend on the chunking."""
    mesh = make_mesh() if mesh is None else mesh
    platform = next(iter(mesh.devices.flat)).platform
    cap_states = CPU_CHUNK if platform == "cpu" else DEFAULT_CHUNK
    cap = max(1, cap_states // max(int(weight), 1))
    return max(1, min(cap, -(-int(n) // MIN_CHUNKS)))


def batch_map(fn: Callable, batch, shared=None, *, chunk_size: int | None = None, mesh: Mesh | None = None,
              progress=None, label: str = "sweep", weight: int = 1):
    """``fn(element, shared)`` for every element of ``batch`` -> NumPy pytree with leading axis N.

    batch: pytree of arrays with a common leading axis N (host data; float64); shared: pytree
    passed unbatched (replicated on every device); fn: pure and vmappable, returning a pytree of
    arrays; chunk_size: elements per chunk (rounded up to a multiple of the device count; capped at
    N rounded up; None: :func:`auto_chunk`); mesh: from :func:`make_mesh` (default: all devices);
    progress: None (auto: stderr once the sweep has taken 2 s), True (always), False (silent), a
    :class:`Progress` or ``callback(done, total, s)``; weight: states per element, for progress
    counts and the automatic chunk (a ramp over ny pressures has weight ny).

    Pass a module-level ``fn`` (not a fresh lambda) to reuse the compiled chunk across calls.
    """
    mesh = make_mesh() if mesh is None else mesh
    nd = mesh.devices.size
    leaves, treedef = jax.tree_util.tree_flatten(batch)
    leaves = [np.asarray(v) for v in leaves]
    n = leaves[0].shape[0]
    if any(v.shape[0] != n for v in leaves):
        raise ValueError("batch: every leaf needs the same leading length")
    if n == 0:
        raise ValueError("batch: empty")
    c = auto_chunk(n, weight, mesh) if chunk_size is None else int(chunk_size)
    c = max(1, min(c, n))
    c = -(-c // nd) * nd
    f = _compiled(fn, mesh)
    bsh = NamedSharding(mesh, PartitionSpec("batch"))
    shared_dev = jax.device_put(shared, NamedSharding(mesh, PartitionSpec())) if shared is not None else None
    prog = _make_progress(progress, label)
    n_chunks = -(-n // c)
    out_host = None
    out_tree = None
    if prog is not None:
        prog.start(n * weight)
    try:
        for k, start in enumerate(range(0, n, c)):
            stop = min(start + c, n)
            idx = np.arange(start, start + c)
            idx = np.minimum(idx, n - 1)  # pad with copies of the last element (valid input)
            chunk = jax.tree_util.tree_unflatten(treedef, [_put(v[idx], bsh) for v in leaves])
            if k == 0 and prog is not None:
                # (fn, devices, chunk avals) compiled (or loaded) in this process: the memo table
                key = ("maps.sweeps.compiled_chunk", fn, tuple(d.id for d in mesh.devices.flat),
                       tuple((v.shape[1:], str(v.dtype)) for v in leaves), c)
                if not memoised(key):
                    what = f"the chunk function ({c * weight} states per chunk, {n_chunks} chunks)"
                    with prog.compiling(what):
                        # fills f's cache (the call below reuses it); the table keeps only the mark
                        memo(key, lambda ch=chunk: f.lower(ch, shared_dev).compile() is not None)
            phase = prog.chunk(k + 1, n_chunks, start * weight + 1, stop * weight, n * weight) \
                if prog is not None else contextlib.nullcontext()
            with phase:
                res = f(chunk, shared_dev)
                res_leaves, out_tree_ = jax.tree_util.tree_flatten(res)
                res_np = [_get(r) for r in res_leaves]
            if out_host is None:
                out_tree = out_tree_
                out_host = [np.empty((n,) + r.shape[1:], r.dtype) for r in res_np]
            for h, r in zip(out_host, res_np):
                h[start:stop] = r[: stop - start]
    finally:
        if prog is not None:
            prog.finish()
    return jax.tree_util.tree_unflatten(out_tree, out_host)


# --------------------------------------------------------------------------------------------
# grids
# --------------------------------------------------------------------------------------------


def _as_grid_axis(name, v):
    v = np.atleast_1d(np.asarray(v, dtype=float))
    if v.ndim != 1 or v.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array of grid values, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def grid_sweep(point_fn: Callable, x, y, shared=None, **kw) -> Any:
    """``point_fn(x_i, y_j, shared) -> pytree of scalars`` on the grid x (nx,) x y (ny,).

    Each state is solved on its own (no warm start across cells); returns ``point_fn``'s output
    pytree (the same structure: a dict, a NamedTuple, ...) with NumPy leaves of shape (nx, ny, ...)
    (``out[k][i, j]`` at ``x[i], y[j]`` for a dict). Keyword arguments go to :func:`batch_map`.
    The raw outputs become a :class:`SweepResult` (masks, NaN) through :func:`finalize`.
    """
    x, y = _as_grid_axis("x", x), _as_grid_axis("y", y)
    X, Y = np.meshgrid(x, y, indexing="ij")
    out = batch_map(_GridPoint(point_fn), (X.ravel(), Y.ravel()), shared, **kw)
    return jax.tree_util.tree_map(lambda v: np.asarray(v).reshape(x.size, y.size, *np.shape(v)[1:]), out)


class _GridPoint:
    """Hashable adapter (x, y), shared -> point_fn(x, y, shared); equal for equal point_fn (jit cache)."""

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, xy, shared):
        return self.fn(xy[0], xy[1], shared)

    def __hash__(self):
        return hash((_GridPoint, self.fn))

    def __eq__(self, other):
        return isinstance(other, _GridPoint) and other.fn == self.fn


class _Ramp:
    def __init__(self, fn):
        self.fn = fn

    def __call__(self, x, shared):
        ys, sh = shared
        return self.fn(x, ys, sh)

    def __hash__(self):
        return hash((_Ramp, self.fn))

    def __eq__(self, other):
        return isinstance(other, _Ramp) and other.fn == self.fn


def ramp_sweep(ramp_fn: Callable, x, y, shared=None, *, chunk_size: int | None = None, **kw) -> Any:
    """``ramp_fn(x_i, ys, shared) -> pytree of (ny,) arrays`` vmapped over x (nx,): warm-started along
    ``y``.

    ``chunk_size`` counts states: a chunk holds ``max(1, chunk_size // ny)`` ramps (None:
    :func:`auto_chunk`, at least :data:`MIN_CHUNKS` chunks). Returns ``ramp_fn``'s output pytree
    (the same structure) with NumPy leaves of leading shape (nx, ...): (nx, ny) for per-pressure
    outputs, (nx,) for per-ramp scalars (e.g. a limit pressure).
    """
    x, y = _as_grid_axis("x", x), _as_grid_axis("y", y)
    per = None if chunk_size is None else max(1, int(chunk_size) // y.size)
    return batch_map(_Ramp(ramp_fn), x, (jnp.asarray(y), shared), chunk_size=per, weight=y.size, **kw)


def line_sweep(fn: Callable, x, shared=None, **kw):
    """``fn(x_i, shared)`` over x (nx,) -> NumPy pytree with leading (nx,)."""
    return batch_map(fn, _as_grid_axis("x", x), shared, **kw)


# --------------------------------------------------------------------------------------------
# result
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass
class SweepResult:
    """A map: outputs over x (nx,) x y (ny,), in user units, with masks and the limit curve.

    outputs[name]: (nx, ny) float array, NaN wherever ``mask`` is True;
    not_converged: (nx, ny) bool, below the limit but not ``ok`` for another reason than
    admissibility (the solve failed, or the state is unstable): no trustworthy state;
    beyond_limit: (nx, ny) bool, past the limit point (no equilibrium on the loaded branch);
    inadmissible: (nx, ny) bool, below the limit, converged, but not physically admissible (a stretch
    through zero, inside out) or outside the range the limit search covered;
    limit_curve: (nx,) critical value of y (e.g. pressure, kPa) per x, NaN where no limit lies
    below the largest sampled y (the loaded branch continues past the range) - or None;
    critical: (nx, ny) critical pressure per cell when neither axis is the pressure (the limit
    "curve" is then the contour critical == pressure), else None;
    units / labels: per output and axis; meta: model, fixed parameters, device count (and the seconds
    where the caller measured and added them, :func:`softjax.maps.standard.with_timing`).
    """

    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    outputs: dict
    not_converged: np.ndarray
    beyond_limit: np.ndarray
    limit_curve: np.ndarray | None = None
    critical: np.ndarray | None = None
    inadmissible: np.ndarray | None = None
    units: dict = dataclasses.field(default_factory=dict)
    labels: dict = dataclasses.field(default_factory=dict)
    meta: dict = dataclasses.field(default_factory=dict)

    @property
    def mask(self) -> np.ndarray:
        """(nx, ny) True where a cell holds no answer (any reason)."""
        m = self.not_converged | self.beyond_limit
        return m if self.inadmissible is None else m | self.inadmissible

    @property
    def shape(self):
        return (self.x.size, self.y.size)

    def to_npz_dict(self) -> dict:
        d = {self.x_name: self.x, self.y_name: self.y, "not_converged": self.not_converged,
             "beyond_limit": self.beyond_limit}
        if self.inadmissible is not None:
            d["inadmissible"] = self.inadmissible
        d.update({k: v for k, v in self.outputs.items()})
        if self.limit_curve is not None:
            d["limit_curve"] = self.limit_curve
        if self.critical is not None:
            d["critical"] = self.critical
        return d


def finalize(x_name, y_name, x, y, outputs: dict, has_state, *, admissible=None, limit_curve=None,
             critical=None, y_is_load=True, load_value=None, units=None, labels=None,
             meta=None) -> SweepResult:
    """Masks + NaNs: the single place where raw sweep outputs become a :class:`SweepResult`.

    has_state: (nx, ny) bool from the solver (the state is ``ok``); admissible: (nx, ny) bool, the
    state is physically admissible (None: not reported); limit_curve:
    (nx,) critical y per x (NaN = none in range) used when ``y_is_load``: a cell with
    ``y > limit_curve`` is beyond the limit; critical: (nx, ny) critical load per cell, used with the
    scalar ``load_value`` when the load is fixed: a cell with ``load_value > critical`` is beyond.
    Every masked cell's outputs are set to NaN.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    shape = (x.size, y.size)
    has_state = np.broadcast_to(np.asarray(has_state, bool), shape)
    beyond = np.zeros(shape, bool)
    if limit_curve is not None and y_is_load:
        lc = np.asarray(limit_curve, float)
        beyond = np.where(np.isfinite(lc)[:, None], y[None, :] > lc[:, None], False)
    if critical is not None and load_value is not None:
        cr = np.asarray(critical, float)
        beyond = beyond | (np.isfinite(cr) & (float(load_value) > cr))
    inadm = np.zeros(shape, bool)
    if admissible is not None:
        inadm = ~np.broadcast_to(np.asarray(admissible, bool), shape) & ~beyond
    not_conv = ~has_state & ~beyond & ~inadm
    mask = beyond | not_conv | inadm
    outs = {}
    for k, v in outputs.items():
        v = np.array(np.broadcast_to(v, shape), dtype=float)
        v[mask] = np.nan
        outs[k] = v
    return SweepResult(x_name, y_name, x, y, outs, not_conv, beyond,
                       None if limit_curve is None else np.asarray(limit_curve, float),
                       None if critical is None else np.asarray(critical, float),
                       inadm if admissible is not None else None,
                       dict(units or {}), dict(labels or {}), dict(meta or {}))
