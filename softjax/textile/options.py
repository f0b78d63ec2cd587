"""The textile model's static configuration, :class:`Options`, and its check (the model contract's
:func:`softjax.core.contract.check_options` with :data:`OPTION_RULES`)."""

from __future__ import annotations

import math
from typing import NamedTuple

from softjax.core.contract import (
    OptionRule,
    check_options,
    in_interval,
    is_bool,
    is_instance,
    is_integer,
    one_of,
)
from softjax.core.solver import SolverOptions
from softjax.textile.model import DEFINITIONS, N_QUAD

V_PATH = (1.0, 8.0, 57)  # default volume path: linspace(1, 8, 57) in V/(pi Ri^2 L)
N_BISECT = 32


class Options(NamedTuple):
    """Static configuration of the textile model (hashable: a static argument under ``jit``).

    Attributes
    ----------
    definition : str
        Pressure definition, ``"hoop"`` (B.25/5.4, the source's) or ``"energy"`` (dU/dV, the
        work-conjugate pressure), docs/physics.md section 4.
    v_path : tuple (float, float, int)
        The traced volume path, ``linspace(*v_path)`` in V/(pi Ri^2 L) (start 1 = the reference).
        The limit search covers it; states beyond its end are not admissible.
    solver : softjax.core.solver.SolverOptions
        Newton tolerance and iteration limits of every root solve.
    n_bisect : int
        Largest number of refinement trips for the pressure maximum on the path (regula falsi on
        dP/dv, :func:`softjax.core.continuation.first_maximum`).
    n_quad : int
        Gauss-Legendre points per textile half.
    twist : bool
        Solve for the twist (default True): the unknowns (c, a, b, k, t, lam_hat), right for every
        layout. False: the untwisted system, t held at 0 and the twist equation dropped (5 unknowns,
        no shear terms; about a third less work per state). It gives the same states, to round-off,
        where the twist is 0 by symmetry: both knits' stiff directions on the axes with their wales
        on the axes (0 or +-90 deg; :func:`softjax.textile.untwisted_layout`), e.g. the standard textile
        map and the glove's fingers. For a layout that couples stretch and shear (a wale at an
        angle) its answer would be wrong, so such states are flagged ``admissible = ok = False``,
        :func:`limit_pressure` reports ``found = False`` with ``load`` NaN, and the eager
        :func:`state` / :func:`critical_pressure_kpa` raise a ``ValueError`` naming ``Options.twist``.
        The states' ``y`` is (6,) either way (t = 0 inserted).
    """

    definition: str = "hoop"
    v_path: tuple = V_PATH
    solver: SolverOptions = SolverOptions()
    n_bisect: int = N_BISECT
    n_quad: int = N_QUAD
    twist: bool = True


def _v_path_ok(vp) -> bool:
    return (isinstance(vp, tuple) and len(vp) == 3 and is_integer(vp[2]) and vp[2] >= 2
            and 0.0 < float(vp[0]) < float(vp[1]) < math.inf)


OPTION_RULES = (
    one_of("definition", DEFINITIONS),
    OptionRule("v_path", _v_path_ok, "is outside the allowed range: (start, stop, n) with 0 < start < stop "
               "and an integer n >= 2 (V/(pi Ri^2 L); start 1 is the reference)"),
    in_interval("n_bisect", 1, integer=True),
    in_interval("n_quad", 1, integer=True),
    is_bool("twist"),
    is_instance("solver", SolverOptions, "softjax.core.solver.SolverOptions"),
)
"""The checks of :func:`check`, in order (each names ``opts.<field>``, its value and what is allowed)."""


def check(opts) -> Options:
    """``opts`` (None: the defaults) after :data:`OPTION_RULES`; TypeError / ValueError naming the field."""
    return check_options(opts, Options, OPTION_RULES)
