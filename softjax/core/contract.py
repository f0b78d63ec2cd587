"""The model contract: one shape that every model (tube, bending, textile) implements.

Maps, design, glove and the pipe crawler use a model only through this contract and the ``ok``
flag; nothing outside a model package imports that package's internals.

A model is a package (``softjax.tube``, ``softjax.bending``, ``softjax.textile``) exposing::

    Options                                   static configuration (hashable NamedTuple)
    Params                                    immutable pytree of parameters, internal units
    make_params(**user_units) -> Params       eager, validated (mm, kPa, degrees)
    validate_params(params) -> Params         eager check of a (possibly hand-built) Params
    solve(params, pressure, *, y0=None, opts=Options()) -> State
                                              jittable, vmappable, implicit derivatives; MPa
    ramp(params, pressures, *, opts=Options()) -> (State, LimitPoint)
                                              ascending pressures (m,) MPa, warm-started;
                                              fields of State get a leading (m,)
    limit_pressure(params, *, opts=Options()) -> LimitPoint
                                              first pressure maximum on the loaded branch;
                                              found = False when the searched range shows none
    state(params, pressure_kpa, *, opts=Options()) -> Result
                                              eager, validated, user units, Python floats with
                                              unit-suffixed names; raises (see :func:`raise_for`)
    OUTPUTS: dict[str, Output]                user-unit outputs a map can show
    SWEEPABLE: dict[str, Sweepable]           parameters a sweep can vary (user units)

Every ``State`` (and every ``Result``) carries the same status fields, :data:`STATUS_FIELDS`:

* ``converged`` -- the root solve met its tolerance;
* ``residual_norm``, ``iterations`` -- of that solve;
* ``stable`` -- the equilibrium is stable under pressure control;
* ``admissible`` -- physically possible (every principal stretch positive through the section,
  nothing inside out) and inside the range the limit search covered;
* ``ok`` -- all of the above and below the limit point: the only states that are answers.

Batched code flags; maps mask every cell that is not ``ok``; the eager ``state`` raises through
:func:`raise_for`, one error type per cause.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple, Protocol, runtime_checkable

import jax
import jax.numpy as jnp

from softjax.core.cache import Program
from softjax.core.errors import ConvergenceError, InadmissibleError, LimitPointError, UnstableError

STATUS_FIELDS = ("converged", "residual_norm", "iterations", "stable", "admissible", "ok")


class Output(NamedTuple):
    """A user-unit quantity a map can show.

    label: axis / colour-bar text without the unit (e.g. ``"axial stretch lambda_z"``); unit: the
    unit string (``""`` for dimensionless); fn: ``State -> array`` in that unit (jittable).
    """

    label: str
    unit: str
    fn: Callable[[Any], Any]


class Sweepable(NamedTuple):
    """A parameter a sweep can vary, in user units.

    unit: its unit; lo, hi: allowed range (inclusive); set: ``(params, value) -> params`` with
    ``value`` in user units (jittable: values may be traced); get: ``params -> value`` (user
    units, concrete params); label: axis text without the unit (e.g. ``"inner radius Ri"``).
    """

    unit: str
    lo: float
    hi: float
    set: Callable[[Any, Any], Any]
    get: Callable[[Any], Any]
    label: str = ""


@runtime_checkable
class Model(Protocol):
    """Structural type of a model package (see the module docstring)."""

    Options: type
    OUTPUTS: Mapping[str, Output]
    SWEEPABLE: Mapping[str, Sweepable]

    def make_params(self, *args, **kwargs): ...

    def validate_params(self, params): ...

    def solve(self, params, pressure, *, y0=None, opts=None): ...

    def ramp(self, params, pressures, *, opts=None): ...

    def limit_pressure(self, params, *, opts=None): ...

    def state(self, params, pressure_kpa, *, opts=None): ...


def jit_with_options(fn: Callable, options_type: type) -> Callable:
    """``fn`` jitted as a whole with its keyword ``opts`` static (one compiled program per options and
    shapes, reused for every new parameter value). Called with traced arguments (inside someone
    else's ``jit``, ``vmap`` or ``grad``) it runs ``fn`` itself, inlined into that trace: a nested
    jit there only adds tracing work under the outer transformations. ``opts``
    must be an ``options_type`` (default ``options_type()``): anything else is a TypeError naming the
    type, before JAX would try to hash it. Called eagerly, the program is a
    :class:`softjax.core.cache.Program`: traced once per softjax version, options and shapes, and
    kept on disk beside the compilation cache (a fresh process loads it instead of tracing ``fn``)."""
    jitted = jax.jit(fn, static_argnames=("opts",))
    name = f"{fn.__module__}.{fn.__qualname__}"
    programs: dict = {}

    def program(opts):
        # the eager program of one options value: traced once per softjax version and kept on disk
        # (softjax.core.cache.Program), so a fresh process neither traces nor compiles it again
        prog = programs.get(opts)
        if prog is None:
            run = lambda args, kwargs: fn(*args, opts=opts, **kwargs)
            prog = programs[opts] = Program(run, ("contract", name, opts), fn.__name__)
        return prog

    @functools.wraps(fn)
    def call(*args, opts=None, **kwargs):
        opts = options_type() if opts is None else opts
        if not isinstance(opts, options_type):
            raise TypeError(f"opts must be a {options_type.__module__.rsplit('.', 1)[0]}.Options, got "
                            f"{type(opts).__name__}")
        if any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves((args, kwargs))):
            return fn(*args, opts=opts, **kwargs)  # inside someone's trace: inline, no nested jit
        return program(opts)(args, kwargs)

    call.jitted = jitted  # the jax.jit object (lower, trace, cache inspection)
    call.lower = jitted.lower
    # compiled executables of the eager programs (one per options and shapes) and of the jit object
    call._cache_size = lambda: jitted._cache_size() + sum(p.cache_size() for p in programs.values())
    return call


def ok_flag(converged, stable, admissible, below_limit):
    """``ok = converged & stable & admissible & below_limit`` (arrays broadcast; jittable)."""
    return (jnp.asarray(converged, bool) & jnp.asarray(stable, bool) & jnp.asarray(admissible, bool)
            & jnp.asarray(below_limit, bool))


def raise_for(state, *, what: str, pressure_kpa: float, limit_kpa: float | None = None,
              inadmissible_reason: str = "", range_note: str = "") -> None:
    """Raise the one error that explains why an eager ``state`` is not ``ok`` (no-op when it is).

    Checks in order: above the limit point (:class:`LimitPointError`), not converged
    (:class:`ConvergenceError`), not admissible (:class:`InadmissibleError`), unstable
    (:class:`UnstableError`), then any remaining ``ok = False`` as above the limit.

    Parameters
    ----------
    state : NamedTuple
        A single (unbatched) state with the :data:`STATUS_FIELDS`.
    what : str
        What was solved, for the message (e.g. ``"tube (mode 'free')"``).
    pressure_kpa : float
        The requested pressure, kPa.
    limit_kpa : float or None
        The limit pressure when one was found, kPa.
    inadmissible_reason, range_note : str
        Model-specific detail appended to the inadmissible and not-converged messages.
    """
    if bool(state.ok):
        return
    p = float(pressure_kpa)
    if limit_kpa is not None and p > float(limit_kpa):
        raise LimitPointError(
            f"no equilibrium above P_max = {float(limit_kpa):.4g} kPa on the loaded branch of the {what} "
            f"(asked {p:g} kPa)", limit=float(limit_kpa))
    if not bool(state.converged):
        raise ConvergenceError(
            f"{what}: the solve did not converge at P = {p:g} kPa (residual {float(state.residual_norm):.3g} "
            f"after {int(state.iterations)} iterations){range_note}")
    if not bool(state.admissible):
        raise InadmissibleError(
            f"{what}: the equilibrium at P = {p:g} kPa is not physically admissible"
            f"{': ' + inadmissible_reason if inadmissible_reason else ''}")
    if not bool(state.stable):
        raise UnstableError(f"{what}: the equilibrium at P = {p:g} kPa is unstable under pressure control")
    raise LimitPointError(f"{what}: the state at P = {p:g} kPa lies past a limit point "
                          f"(no equilibrium on the loaded branch)", limit=limit_kpa)
