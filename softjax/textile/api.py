"""The textile actuator's model contract (:mod:`softjax.core.contract`) and its eager user-unit API (mm,
kPa, degrees): :func:`state` and :func:`critical_pressure_kpa`, which validate and raise.

:func:`state` is the contract's one eager path, :func:`softjax.core.contract.eager_state`, with the
hooks :data:`EAGER`; the volume path, P_crit and the state come from one jitted call per
:class:`Options` (``_solve_full_jit``). Every name of the contract is importable from here; each lives
in the module of its concept:

* :mod:`softjax.textile.model` -- the physics (energy, volume, the two pressures, the residuals);
* :mod:`softjax.textile.options` -- the static configuration, :class:`Options`;
* :mod:`softjax.textile.params` -- :func:`make_params`, :func:`validate_params`;
* :mod:`softjax.textile.equilibrium` -- :func:`volume_path`, :func:`limit_pressure` (the ballooning
  pressure), :func:`solve`, :func:`ramp`, in internal units and jittable (the status fields and the
  "hoop" choice are described there);
* :mod:`softjax.textile.width` -- :func:`solve_width`, :class:`WidthState` (the glove's design
  equation);
* :mod:`softjax.textile.sweep` -- what maps show and sweep, :data:`OUTPUTS`, :data:`SWEEPABLE`,
  :func:`map_options`, :func:`describe`.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.core import units
from softjax.core.contract import EagerCall, EagerHooks, eager_state
from softjax.core.errors import ConvergenceError, InadmissibleError, LimitPointError
from softjax.textile.equilibrium import (
    REFERENCE,
    limit_pressure,
    ramp,
    solve,
    solve_full,
    v_max,
    volume_path,
)
from softjax.textile.model import (
    DEFINITIONS,
    N_QUAD,
    TextileParams,
    TextileState,
    admissible,
    bend_per_length,
    energy,
    hoop_pressure,
    hoop_stress,
    make_state,
    pressure_residual,
    pressures,
    radii,
    scales,
    section_stretches,
    shear,
    stability,
    stiff_direction,
    stretches,
    unknowns,
    untwisted_layout,
    untwisted_unknowns,
    volume,
    volume_ratio,
    volume_residual,
)
from softjax.textile.options import N_BISECT, OPTION_RULES, V_PATH, Options
from softjax.textile.options import check as check_options
from softjax.textile.params import make_params, validate_params
from softjax.textile.sweep import OUTPUTS, SWEEPABLE, describe, map_options
from softjax.textile.width import WidthState, solve_width

__all__ = [
    # the model contract
    "Options", "Params", "State", "Result", "make_params", "validate_params", "solve", "ramp",
    "limit_pressure", "state", "describe", "OUTPUTS", "SWEEPABLE", "map_options", "EAGER", "OPTION_RULES",
    "check_options",
    # textile-specific API
    "TextileParams", "TextileState", "TextileResult", "WidthState", "volume_path", "solve_width",
    "critical_pressure_kpa", "bend_per_length", "REFERENCE", "V_PATH", "N_BISECT", "N_QUAD", "DEFINITIONS",
    # the physics (internal units, jittable)
    "energy", "volume", "volume_ratio", "hoop_pressure", "hoop_stress", "pressures", "stretches",
    "section_stretches", "shear", "stiff_direction", "unknowns", "untwisted_unknowns", "untwisted_layout",
    "stability", "admissible", "make_state",
    "volume_residual", "pressure_residual", "radii", "scales",
]


Params = TextileParams
State = TextileState


class TextileResult(NamedTuple):
    """One state in user units (Python floats / bools), from :func:`state`.

    rho_mm (inf when straight), ri_mm, l_t_mm (outer line), k, psi_deg (bend angle),
    psi_per_L_deg_per_mm, tau_deg_per_mm (twist per unit deformed centre-line length, right-handed
    positive, as the tube's), twist_deg (turn of the far end section about the centre line),
    twist_per_L_deg_per_mm (twist_deg per mm of reference length), ri_over_Ri, volume_mm3, p_hoop_kpa,
    p_energy_kpa (the two pressures of the state), pressure_kpa (the pressure asked), limit_kpa (P_crit
    of the definition used, kPa; None when the traced path shows no maximum) and the status fields
    (always converged, stable, admissible and ok: a state that is not ok raises).
    """

    rho_mm: float
    ri_mm: float
    l_t_mm: float
    k: float
    psi_deg: float
    psi_per_L_deg_per_mm: float
    tau_deg_per_mm: float
    twist_deg: float
    twist_per_L_deg_per_mm: float
    ri_over_Ri: float
    volume_mm3: float
    p_hoop_kpa: float
    p_energy_kpa: float
    pressure_kpa: float
    limit_kpa: float | None
    converged: bool
    residual_norm: float
    iterations: int
    stable: bool
    admissible: bool
    ok: bool


Result = TextileResult


_solve_full_jit = jax.jit(solve_full, static_argnames="opts")  # one compile per Options


def critical_pressure_kpa(params: TextileParams, definition: str | None = None, *,
                          opts: Options = Options()) -> float:
    """Ballooning pressure P_crit (kPa) of ``params`` (eager; see :func:`limit_pressure`).

    Parameters
    ----------
    params : TextileParams
        From :func:`make_params` (checked by :func:`validate_params`).
    definition : str, optional
        "hoop" or "energy"; overrides ``opts.definition``.
    opts : Options
        Static configuration.

    Returns
    -------
    float
        P_crit, kPa.

    Raises
    ------
    ConvergenceError
        The traced volume path (``opts.v_path``) shows no maximum.
    ValueError
        ``opts.twist`` is False and the layout twists (see :class:`Options`).
    """
    if definition is not None:
        opts = opts._replace(definition=definition)
    opts = check_options(opts)
    _refuse_twisting(validate_params(params), opts)
    _, lp = _solve_full_jit(params, jnp.asarray(0.0, dtype=float), opts=opts)
    if not bool(lp.found):
        raise ConvergenceError(f"no pressure maximum on the volume path up to V/(pi Ri^2 L) = "
                               f"{opts.v_path[1]:g} (largest pressure {float(units.mpa_to_kpa(lp.load)):.4g} "
                               f"kPa); extend Options.v_path")
    return float(units.mpa_to_kpa(lp.load))


def _refuse_twisting(params, opts: Options):
    """Eager: a ValueError naming ``Options.twist`` for the untwisted system on a layout that twists."""
    if opts.twist or bool(untwisted_layout(params)):
        return
    deg = lambda x: float(units.rad_to_deg(np.asarray(x, float)))  # noqa: E731
    raise ValueError(
        f"opts.twist = False solves without the twist, but this layout twists (a knit's stiff direction "
        f"is off the axes: top wale {deg(params.top_wale):g} deg, stiff {deg(params.top_alpha):g} deg; "
        f"bottom wale {deg(params.bottom_wale):g} deg, stiff {deg(params.bottom_alpha):g} deg); use "
        f"Options(twist=True)")


def _eager_solve(params, P, opts, ctx):
    return _solve_full_jit(params, P, opts=opts)


def _what(call: EagerCall) -> str:
    return f"textile actuator ({call.opts.definition} pressure, W = {float(call.params.W):g} mm)"


def _refuse(call: EagerCall) -> None:
    """Above P_crit: the ballooning message; above the traced path (no maximum on it): not admissible,
    whatever the Newton solve did."""
    p_kpa, limit_kpa, lp = call.pressure_kpa, call.limit_kpa, call.limit
    if limit_kpa is not None and p_kpa > limit_kpa:
        raise LimitPointError(f"no state above P_crit = {limit_kpa:.1f} kPa ({call.opts.definition} "
                              f"pressure, W = {float(call.params.W):g} mm): the actuator balloons",
                              limit=limit_kpa)
    if limit_kpa is None and call.pressure > float(lp.load):
        raise InadmissibleError(f"{_what(call)}: the equilibrium at P = {p_kpa:g} kPa is not physically "
                                f"admissible: {_inadmissible_reason(call)}")


def _inadmissible_reason(call: EagerCall) -> str:
    s, lp, P_mpa, opts = call.state, call.limit, call.pressure, call.opts
    if not bool(lp.found) and P_mpa > float(lp.load):
        p_max = float(units.mpa_to_kpa(lp.load))
        return (f"no pressure maximum was found, but the pressure exceeds the largest pressure on the traced "
                f"volume path (V/(pi Ri^2 L) up to {opts.v_path[1]:g}, {p_max:.4g} kPa); "
                f"extend Options.v_path")
    if float(s.v_ratio) > v_max(opts):
        return (f"V/(pi Ri^2 L) = {float(s.v_ratio):.4g} lies beyond the traced volume path (up to "
                f"{opts.v_path[1]:g})")
    k = float(s.k)
    if not 0.0 < k < 2.0:
        return f"the bottom's share of the circumference k = {k:.4g} is outside (0, 2)"
    return "a principal stretch (or ri, l_t) is not positive somewhere in the section"


def _result(call: EagerCall) -> TextileResult:
    s = call.state
    deg = lambda x: float(units.rad_to_deg(x))  # noqa: E731
    return TextileResult(float(s.rho), float(s.ri), float(s.l_t), float(s.k), deg(s.psi), deg(s.psi_per_L),
                         deg(s.tau), deg(s.twist), deg(s.twist_per_L), float(s.ri_over_Ri), float(s.volume),
                         float(units.mpa_to_kpa(s.p_hoop)),
                         float(units.mpa_to_kpa(s.p_energy)), call.pressure_kpa, call.limit_kpa,
                         bool(s.converged), float(s.residual_norm), int(s.iterations), bool(s.stable),
                         bool(s.admissible), bool(s.ok))


EAGER = EagerHooks(check_options=check_options, validate_params=validate_params, solve=_eager_solve,
                   what=_what, result=_result, prepare=lambda params, opts: _refuse_twisting(params, opts),
                   refuse=_refuse, inadmissible_reason=_inadmissible_reason)
"""The textile's hooks of the one eager path (:func:`softjax.core.contract.eager_state`)."""


def state(params: TextileParams, pressure_kpa, *, opts: Options = Options()) -> TextileResult:
    """Pressure-controlled state at ``pressure_kpa`` on the loaded branch, user units (eager).

    The volume path, P_crit and the state come from one jitted call per :class:`Options`.

    Parameters
    ----------
    params : TextileParams
        From :func:`make_params` (checked by :func:`validate_params`).
    pressure_kpa : float
        Inner pressure, kPa (>= 0), in the sense of ``opts.definition``; one number, not a list or
        array (the jittable :func:`ramp` takes many, in MPa).
    opts : Options
        Static configuration (definition etc.).

    Returns
    -------
    TextileResult
        User units; ``ok`` is True.

    Raises
    ------
    LimitPointError
        Above the ballooning pressure: "no state above P_crit = ... kPa" (``.limit`` = P_crit, kPa).
    ConvergenceError
        The solve failed.
    InadmissibleError
        The state is not physically possible, lies beyond the traced volume path, or (when the path
        shows no maximum) the pressure exceeds the largest pressure on it.
    UnstableError
        The state is unstable under pressure control.
    ValueError
        Bad input (naming the argument, its value and the allowed range), e.g. "pressure_kpa must be a
        single number (kPa), not a list or array; got [10, 20]"; ``opts.twist`` False for a layout that
        twists (see :class:`Options`).
    TypeError
        ``opts`` is not an :class:`Options`.
    """
    return eager_state(EAGER, params, pressure_kpa, opts)
