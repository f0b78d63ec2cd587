"""The model contract: one shape that every model (tube, bending, textile) implements, once.

Maps, design, glove and the pipe crawler use a model only through this contract and the ``ok``
flag; nothing outside a model package imports that package's internals.

A model is a package (``softjax.tube``, ``softjax.bending``, ``softjax.textile``) exposing
:data:`CONTRACT_NAMES`::

    Options                                   static configuration: a hashable NamedTuple defined in
                                              <model>/options.py, checked by :func:`check_options`
                                              against the model's OPTION_RULES (TypeError / ValueError
                                              naming opts.<field>, its value and what is allowed)
    Params                                    immutable pytree of parameters, internal units
    make_params(**user_units) -> Params       eager, validated (mm, kPa, degrees)
    validate_params(params) -> Params         eager check of a (possibly hand-built) Params
    solve(params, pressure, *, y0=None, limit=None, opts=Options()) -> State
                                              jittable, vmappable, implicit derivatives; MPa;
                                              ``ok`` as defined below
    ramp(params, pressures, *, opts=Options()) -> (State, LimitPoint)
                                              ascending pressures (m,) MPa, warm-started;
                                              fields of State get a leading (m,); every state as
                                              ``solve(..., limit=<the returned LimitPoint>)``
    limit_pressure(params, *, opts=Options()) -> LimitPoint
                                              first pressure maximum on the loaded branch;
                                              found = False when the searched range shows none
                                              (then load is the largest pressure it covered)
    state(params, pressure_kpa, *, opts=Options()) -> Result
                                              eager, validated, user units, Python floats with
                                              unit-suffixed names; one implementation for every
                                              model (:func:`eager_state` with the model's
                                              :class:`EagerHooks`); raises (see :func:`raise_for`)
    describe(params, *, opts=None, swept=()) -> list[str]
                                              caption lines naming the fixed parameters in user
                                              units (a map's caption; the swept ones named as such)
    OUTPUTS: dict[str, Output]                user-unit outputs a map can show
    SWEEPABLE: dict[str, Sweepable]           parameters a sweep can vary (user units), each
                                              with its axis ``label``

The signatures above are :data:`SIGNATURES` (tested with :func:`inspect.signature`); a model may add
keyword-only parameters with defaults after them (the tube's ``constraint`` of the blocked modes, the
``n_ramp`` of its eager state). Optional hooks a map uses when a model has them: ``MAP_CHUNK_STATES``
(states per chunk of a map) and ``map_options(params, opts, swept) -> Options`` (faster options that
give the same states).

Every ``State`` (and every ``Result``) carries the same status fields, :data:`STATUS_FIELDS`:

* ``converged`` -- the root solve met its tolerance;
* ``residual_norm``, ``iterations`` -- of that solve;
* ``stable`` -- the equilibrium is stable under pressure control;
* ``admissible`` -- physically possible (every principal stretch positive through the section,
  nothing inside out) and inside the range the limit search covered;
* ``ok = ok_flag(converged, stable, admissible, below_limit)`` -- the only states that are answers.

``below_limit``, the same rule in every model's ``solve``:

* with ``limit`` (a :class:`~softjax.core.continuation.LimitPoint` of the same params and opts, from
  ``limit_pressure`` or ``ramp``): the state lies on the loaded branch at or before that limit point,
  :func:`below_limit` ``= ~limit.found | (pressure <= limit.load)``; where ``limit.found`` is False a
  pressure above ``limit.load`` (the largest pressure the search covered) is outside the searched
  range, so the state is not ``admissible`` (:func:`within_search`). Where a solve could land past the
  limit point at a pressure below it, the model tests its control variable too: the bending tube
  states the rule through its curvature (``stable`` and ``kappa <= limit.control``: on the rising
  branch before the first maximum, the same as ``pressure <= limit.load``), the textile also requires
  V/(pi Ri^2 L) at most ``limit.control``.
* without ``limit``: what the solve knows without a limit search of its own. The tube and the bending
  tube search none: ``below_limit`` is True (their ``stable`` already excludes a falling branch, and
  ``admissible`` the range each covers by itself: the tube's ``ri <= Options.ri_max_ratio Ri``, the
  bending tube's ``kappa <= (1 - Options.kappa_margin) kappa_0``). The textile's solve from ``y0``
  tests the sign of dP/dV at the state; without ``y0`` it must trace its volume path to find a start,
  so it knows that path's first maximum and uses it (the same state as with ``limit =
  limit_pressure(params, opts=opts)``).

Batched code flags; maps mask every cell that is not ``ok``; the eager ``state`` raises through
:func:`raise_for`, one error type per cause.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple, Protocol, runtime_checkable

import jax
import jax.numpy as jnp
import numpy as np

from softjax.core import units
from softjax.core.cache import Program
from softjax.core.errors import ConvergenceError, InadmissibleError, LimitPointError, UnstableError
from softjax.core.validation import check_number, check_range

STATUS_FIELDS = ("converged", "residual_norm", "iterations", "stable", "admissible", "ok")

CONTRACT_NAMES = ("Options", "Params", "State", "Result", "make_params", "validate_params", "solve", "ramp",
                  "limit_pressure", "state", "describe", "OUTPUTS", "SWEEPABLE")
"""The names every model package exports (its ``__all__`` holds these and a few documented extras)."""

_P, _K = "positional", "keyword"
SIGNATURES = {
    "solve": (("params", _P), ("pressure", _P), ("y0", _K), ("limit", _K), ("opts", _K)),
    "ramp": (("params", _P), ("pressures", _P), ("opts", _K)),
    "limit_pressure": (("params", _P), ("opts", _K)),
    "state": (("params", _P), ("pressure_kpa", _P), ("opts", _K)),
    "describe": (("params", _P), ("opts", _K), ("swept", _K)),
}
"""The contract's functions: their leading parameters, in order (``positional``: positional or keyword,
no default; ``keyword``: keyword-only with a default). A model may add keyword-only parameters with
defaults after them."""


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
    units, concrete params); label: axis text without the unit (e.g. ``"inner radius Ri"``; every
    model fills it: a map's axis reads ``"<label> (<unit>)"``).
    """

    unit: str
    lo: float
    hi: float
    set: Callable[[Any, Any], Any]
    get: Callable[[Any], Any]
    label: str = ""


POSITIVE = math.ulp(0.0)
"""The smallest positive float: a :class:`Sweepable`'s inclusive lower bound that means "> 0"."""


def field_access(name: str, to_internal: Callable | None = None, to_user: Callable | None = None):
    """``(set, get)`` of a :class:`Sweepable` for the params field ``name``.

    ``set(params, value)`` stores ``to_internal(value)`` (a user-unit value, possibly traced);
    ``get(params)`` returns ``to_user`` of the concrete field as a float. Both conversions default to
    the identity (a field already in user units)."""
    ti = (lambda v: v) if to_internal is None else to_internal
    tu = (lambda v: v) if to_user is None else to_user
    return (lambda p, v: p._replace(**{name: ti(jnp.asarray(v, float))}),
            lambda p: float(tu(np.asarray(getattr(p, name), float))))


def fibre_angle_access():
    """``(set, get)`` of a :class:`Sweepable` for the fibre angle ``params.alpha`` (rad, one per
    family) in degrees: ``set`` keeps the sign pattern of the base params (a +-40 deg base gives
    +-alpha, a single +40 deg family one family at +alpha); ``get`` returns |alpha| of the first
    family."""
    def set_(p, value_deg):
        signs = jnp.where(p.alpha < 0, -1.0, 1.0)
        return p._replace(alpha=signs * units.deg_to_rad(jnp.asarray(value_deg, float)))

    def get(p):
        return float(units.rad_to_deg(abs(float(np.asarray(p.alpha)[0]))))

    return set_, get


@runtime_checkable
class Model(Protocol):
    """Structural type of a model package (see the module docstring)."""

    Options: type
    OUTPUTS: Mapping[str, Output]
    SWEEPABLE: Mapping[str, Sweepable]

    def make_params(self, *args, **kwargs): ...

    def validate_params(self, params): ...

    def solve(self, params, pressure, *, y0=None, limit=None, opts=None): ...

    def ramp(self, params, pressures, *, opts=None): ...

    def limit_pressure(self, params, *, opts=None): ...

    def state(self, params, pressure_kpa, *, opts=None): ...

    def describe(self, params, *, opts=None, swept=()): ...


def jit_with_options(fn: Callable, options_type: type, *, deprecated: Mapping[str, str] | None = None
                     ) -> Callable:
    """``fn`` jitted as a whole with its keyword ``opts`` static (one compiled program per options and
    shapes, reused for every new parameter value). Called with traced arguments (inside someone
    else's ``jit``, ``vmap`` or ``grad``) it runs ``fn`` itself, inlined into that trace: a nested
    jit there only adds tracing work under the outer transformations. ``opts``
    must be an ``options_type`` (default ``options_type()``): anything else is a TypeError naming the
    type, before JAX would try to hash it. Called eagerly, the program is a
    :class:`softjax.core.cache.Program`: traced once per softjax version, options and shapes, and
    kept on disk beside the compilation cache (a fresh process loads it instead of tracing ``fn``).

    ``deprecated`` maps an old keyword of ``fn`` to the advice of its replacement: a call passing it
    (not None) gets a :class:`DeprecationWarning` ``"<fn>(<keyword>=...) is deprecated: <advice>"``,
    at every call, before any tracing (``fn`` still accepts it)."""
    jitted = jax.jit(fn, static_argnames=("opts",))
    name = f"{fn.__module__}.{fn.__qualname__}"
    programs: dict = {}
    old = dict(deprecated or {})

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
        for key, advice in old.items():
            if kwargs.get(key) is not None:
                warnings.warn(f"{fn.__name__}({key}=...) is deprecated: {advice}", DeprecationWarning,
                              stacklevel=2)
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


# --------------------------------------------------------------------------------------------
# ok and the limit (jittable)
# --------------------------------------------------------------------------------------------


def ok_flag(converged, stable, admissible, below_limit):
    """``ok = converged & stable & admissible & below_limit`` (arrays broadcast; jittable)."""
    return (jnp.asarray(converged, bool) & jnp.asarray(stable, bool) & jnp.asarray(admissible, bool)
            & jnp.asarray(below_limit, bool))


def below_limit(limit, pressure):
    """The contract's ``below_limit`` of a state at ``pressure`` against ``limit`` (jittable).

    Parameters
    ----------
    limit : LimitPoint
        Of the same params and options (``found``, ``load`` in MPa).
    pressure : array_like
        The state's pressure, MPa (arrays broadcast).

    Returns
    -------
    jax.Array of bool
        ``~limit.found | (pressure <= limit.load)``: no maximum found, or at or below it.
    """
    return ~jnp.asarray(limit.found, bool) | (pressure <= limit.load)


def within_search(limit, pressure):
    """``limit.found | (pressure <= limit.load)``: ``pressure`` (MPa) lies inside the range the limit
    search covered (part of ``admissible``: with no maximum found, ``limit.load`` is the largest
    pressure the search reached, and nothing is known above it). Jittable."""
    return jnp.asarray(limit.found, bool) | (pressure <= limit.load)


# --------------------------------------------------------------------------------------------
# Options: one checker for every model
# --------------------------------------------------------------------------------------------


class OptionRule(NamedTuple):
    """One check of an ``Options`` field: ``test(value) -> bool``; ``allowed``: the message's end (see
    :func:`check_options`); ``error``: the exception type raised when the test fails."""

    field: str
    test: Callable[[Any], bool]
    allowed: str
    error: type = ValueError


def is_integer(n) -> bool:
    """``n`` is an integer (Python or NumPy), not a boolean."""
    return not isinstance(n, (bool, np.bool_)) and isinstance(n, (int, np.integer))


def one_of(field: str, choices) -> OptionRule:
    """``opts.<field>`` must be one of ``choices``: ``"opts.mode = 'bent' is not one of ('free', ...)"``."""
    choices = tuple(choices)
    return OptionRule(field, lambda v: isinstance(v, str) and v in choices, f"is not one of {choices}")


def in_interval(field: str, lo: float, hi: float = math.inf, *, integer: bool = False,
                lo_inclusive: bool = True, hi_inclusive: bool = True) -> OptionRule:
    """``opts.<field>`` must be a number (an integer with ``integer``) in the interval:
    ``"opts.n_limit = 2 is outside the allowed range [3, inf) (an integer)"``."""
    left = "[" if lo_inclusive and math.isfinite(lo) else "("
    right = "]" if hi_inclusive and math.isfinite(hi) else ")"
    text = f"is outside the allowed range {left}{lo:g}, {hi:g}{right}" + (" (an integer)" if integer else "")

    def test(v):
        if integer and not is_integer(v):
            return False
        if isinstance(v, (bool, np.bool_, str)) or not isinstance(v, (int, float, np.integer, np.floating)):
            return False
        x = float(v)
        return ((x >= lo if lo_inclusive else x > lo) and (x <= hi if hi_inclusive else x < hi))

    return OptionRule(field, test, text)


def is_bool(field: str) -> OptionRule:
    """``opts.<field>`` must be True or False."""
    return OptionRule(field, lambda v: isinstance(v, (bool, np.bool_)), "is not allowed: True or False")


def is_instance(field: str, cls: type, name: str) -> OptionRule:
    """``opts.<field>`` must be a ``cls`` (``name``, e.g. ``"softjax.core.solver.SolverOptions"``);
    a TypeError otherwise."""
    return OptionRule(field, lambda v: isinstance(v, cls), f"is not a {name}", TypeError)


def check_options(opts, options_type: type, rules, *, default=None):
    """Check a model's ``Options`` (eager; its fields are static Python values even under ``jit``).

    Parameters
    ----------
    opts : object
        The options passed; None gives ``default`` (or ``options_type()``).
    options_type : type
        The model's ``Options`` NamedTuple.
    rules : sequence of OptionRule
        The model's ``OPTION_RULES`` (:func:`one_of`, :func:`in_interval`, :func:`is_bool`,
        :func:`is_instance` or a hand-made :class:`OptionRule`), checked in order.
    default : options_type, optional
        What None stands for.

    Returns
    -------
    options_type
        ``opts`` unchanged.

    Raises
    ------
    TypeError
        ``opts`` is not an ``options_type`` ("opts must be a softjax.tube.Options, got dict"), or a
        field fails an :func:`is_instance` rule.
    ValueError
        Naming the field, its value and what is allowed: ``"opts.<field> = <value> <allowed>"``.
    """
    if opts is None:
        return options_type() if default is None else default
    if not isinstance(opts, options_type):
        package = options_type.__module__.rsplit(".", 1)[0]
        raise TypeError(f"opts must be a {package}.Options, got {type(opts).__name__}")
    for rule in rules:
        value = getattr(opts, rule.field)
        if not rule.test(value):
            shown = type(value).__name__ if rule.error is TypeError else repr(value)
            raise rule.error(f"opts.{rule.field} = {shown} {rule.allowed}")
    return opts


# --------------------------------------------------------------------------------------------
# the eager state: one path for every model
# --------------------------------------------------------------------------------------------


class EagerCall(NamedTuple):
    """What the hooks of :func:`eager_state` see: the checked ``params`` and ``opts``; ``ctx``, what the
    model's ``prepare`` hook returned (None without one); ``pressure_kpa`` (float, as asked) and
    ``pressure`` (MPa, float); the single ``state`` solved there and its ``limit`` (LimitPoint, MPa);
    ``limit_kpa``: ``limit.load`` in kPa when ``limit.found``, else None."""

    params: Any
    opts: Any
    ctx: Any
    pressure_kpa: float
    pressure: float
    state: Any
    limit: Any
    limit_kpa: float | None


def _nothing(call: EagerCall) -> str:
    return ""


@dataclasses.dataclass(frozen=True)
class EagerHooks:
    """The parts of a model's eager ``state`` that really differ (:func:`eager_state` does the rest).

    Attributes
    ----------
    check_options : callable
        ``opts -> opts`` (the model's :func:`check_options` call).
    validate_params : callable
        ``params -> params`` (the model's ``validate_params``).
    solve : callable
        ``(params, pressure_mpa, opts, ctx) -> (state, limit)``: the single state at the pressure
        (float, MPa) and its limit point, by one jitted program with the limit search.
    what : callable
        ``EagerCall -> str``: what was solved, for the messages (e.g. ``"bending tube"``).
    result : callable
        ``EagerCall -> Result``: the user-unit result of an ``ok`` state.
    prepare : callable, optional
        ``(params, opts, **extra) -> ctx``: checks of the model's extra keywords (the tube's
        ``constraint``, ``n_ramp``) and of the combination, before any solve; ``ctx`` is passed on.
    refuse : callable, optional
        ``EagerCall -> None``: raises a model-specific error for a state that is not ``ok`` before
        :func:`raise_for` (above the range the model covers, the textile's ballooning message, the
        tube's held constraint); returns to let :func:`raise_for` explain it.
    inadmissible_reason, range_note : callable, optional
        ``EagerCall -> str``: the detail :func:`raise_for` appends to the inadmissible and the
        not-converged messages (``inadmissible_reason`` is asked only for a state that is not
        admissible).
    """

    check_options: Callable
    validate_params: Callable
    solve: Callable
    what: Callable
    result: Callable
    prepare: Callable | None = None
    refuse: Callable | None = None
    inadmissible_reason: Callable = _nothing
    range_note: Callable = _nothing


def check_pressure_kpa(pressure_kpa, name: str = "pressure_kpa") -> float:
    """The eager API's one pressure check: one finite number >= 0 (kPa).

    Raises
    ------
    ValueError
        ``"pressure_kpa = -1 kPa is outside the allowed range [0, inf) kPa"``, ``"pressure_kpa = nan
        kPa is not finite; allowed range [0, inf) kPa"``, ``"pressure_kpa must be a single number
        (kPa), not a list or array; got [10, 20]"``.
    """
    check_range(name, pressure_kpa, 0.0, math.inf, "kPa")
    check_number(name, pressure_kpa, "kPa")
    return float(pressure_kpa)


def eager_state(hooks: EagerHooks, params, pressure_kpa, opts=None, **extra):
    """A model's eager ``state``: the shared steps in one order for every model.

    1. ``opts`` checked (``hooks.check_options``), ``params`` validated (``hooks.validate_params``);
    2. the pressure checked (:func:`check_pressure_kpa`), then the model's extra keywords
       (``hooks.prepare``);
    3. kPa -> MPa (:func:`softjax.core.units.kpa_to_mpa`), the state and its limit point solved
       (``hooks.solve``, one jitted program);
    4. a state that is not ``ok`` raised (:func:`raise_not_ok`), else the user-unit result
       (``hooks.result``).

    Parameters
    ----------
    hooks : EagerHooks
        The model's hooks.
    params : Params
        The model's parameters (internal units).
    pressure_kpa : float
        Pressure, kPa (>= 0; one number).
    opts : Options, optional
        The model's options (None: the defaults).
    **extra
        The model's extra keywords, passed to ``hooks.prepare``.

    Returns
    -------
    Result
        As ``hooks.result``; always ``ok``.

    Raises
    ------
    ValueError, TypeError
        Bad input (naming the argument, its value and the allowed range).
    LimitPointError, ConvergenceError, InadmissibleError, UnstableError
        A state that is not ``ok`` (:func:`raise_not_ok`).
    """
    opts = hooks.check_options(opts)
    hooks.validate_params(params)
    p_kpa = check_pressure_kpa(pressure_kpa)
    ctx = hooks.prepare(params, opts, **extra) if hooks.prepare is not None else None
    if hooks.prepare is None and extra:
        raise TypeError(f"state() got unexpected keyword arguments {sorted(extra)}")
    P = float(units.kpa_to_mpa(p_kpa))
    st, lp = hooks.solve(params, P, opts, ctx)
    limit_kpa = float(units.mpa_to_kpa(lp.load)) if bool(lp.found) else None
    call = EagerCall(params, opts, ctx, p_kpa, P, st, lp, limit_kpa)
    raise_not_ok(hooks, call)
    return hooks.result(call)


def raise_not_ok(hooks: EagerHooks, call: EagerCall) -> None:
    """Raise the one error that explains why ``call.state`` is not ``ok`` (no-op when it is): the
    model's ``refuse`` hook first, then :func:`raise_for` with its ``what``, ``inadmissible_reason``
    and ``range_note``. The eager functions of a model that solve many states (the bending tube's
    ``curvature``) call it for the first state that is not ``ok``."""
    st = call.state
    if bool(st.ok):
        return
    if hooks.refuse is not None:
        hooks.refuse(call)
    reason = "" if bool(st.admissible) else hooks.inadmissible_reason(call)
    raise_for(st, what=hooks.what(call), pressure_kpa=call.pressure_kpa, limit_kpa=call.limit_kpa,
              inadmissible_reason=reason, range_note=hooks.range_note(call))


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


# --------------------------------------------------------------------------------------------
# captions (each model's describe)
# --------------------------------------------------------------------------------------------


def caption_number(v, digits: int = 4) -> str:
    """``v`` for a caption: ``digits`` significant figures (``"6.35"``)."""
    return f"{float(v):.{digits}g}"


def caption_value(param: str, text: str, swept=()) -> str:
    """``text`` (``"Ri = 6.35 mm"``), or ``"Ri swept"`` when ``param`` is one of the ``swept`` axes."""
    return text.split(" =")[0] + " swept" if param in set(swept) else text


def material_name(library: Mapping, law: str, params):
    """Name of the material of ``library`` (name -> :class:`softjax.materials.laws.Material`) with the
    law ``law`` whose parameters equal ``params`` (relative 1e-9), or None (a custom material)."""
    try:
        want = [float(v) for v in params]
    except TypeError:
        return None
    for mat in library.values():
        if mat.law == law and np.allclose([float(v) for v in mat.params], want, rtol=1e-9, atol=0):
            return mat.name
    return None


def fibre_caption(params, library: Mapping, swept=()) -> str:
    """The fibre line of a fibre-reinforced tube's caption (``params`` with ``E`` MPa, ``r_f`` mm and
    ``alpha`` (n_fam,) rad): ``"fibres: Kevlar fibre (E = 31 GPa), 2 families at +40° / -40°"``, the
    angles written as their sign pattern (``±α``) when ``alpha`` is swept."""
    fib = material_name(library, "linear fibre", (params.E, params.r_f)) or "custom fibre"
    a = np.degrees(np.asarray(params.alpha, float))
    if "alpha" in set(swept):
        pattern = "±α" if a.size == 2 and a[0] * a[1] < 0 else ("+α" if a.size == 1 else "α per family")
    else:
        pattern = " / ".join(f"{v:+.3g}°" for v in a)
    fam = "1 family" if a.size == 1 else f"{a.size} families"
    return f"fibres: {fib} (E = {caption_number(float(params.E) / 1e3)} GPa), {fam} at {pattern}"
