"""The tube model's static configuration, :class:`Options`, and its check (the model contract's
:func:`softjax.core.contract.check_options` with :data:`OPTION_RULES`)."""

from __future__ import annotations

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
from softjax.tube.model import MODES, QUAD


class Options(NamedTuple):
    """Static configuration of the tube model (hashable: a static argument under ``jit``).

    Attributes
    ----------
    mode : str
        ``"free"``, ``"blocked_extension"`` (lambda_z held at ``constraint``) or ``"blocked_twist"``
        (tau held at ``constraint``), see :mod:`softjax.tube.api`.
    quad : tuple of int
        ``(n_wall, n_fibre)``, how the wall integrals are evaluated (docs/physics.md section 2.3).
        ``n_wall = 0`` (the default (0, 2)): the neo-Hookean matrix terms of both layers in closed
        form (exact for a matrix law linear in I1), the fibre terms by ``n_fibre`` Gauss-Legendre
        points on the fibre layer. ``n_wall > 0``: everything by Gauss-Legendre, ``n_wall`` points on
        the elastomer wall and ``n_fibre`` on the fibre layer (the reference formulation; the default
        agrees with (40, 8) to 1e-12, tested). Two integers, n_wall >= 0, n_fibre >= 1.
    solver : softjax.core.solver.SolverOptions
        Newton tolerance and iteration limits of every root solve.
    ri_max_ratio : float
        The limit search follows ``ri`` up to ``ri_max_ratio * Ri`` (> 1); states with a larger ``ri``
        are not admissible (outside the searched range).
    n_steps : int
        Samples of the limit-search path (>= 2).
    check_limit : bool
        :func:`softjax.tube.ramp` computes the limit point (default). With False no limit is
        searched: the returned LimitPoint is (False, nan, nan, nan) and states are not checked
        against a limit (a benchmark switch).
    """

    mode: str = "free"
    quad: tuple[int, int] = QUAD
    solver: SolverOptions = SolverOptions()
    ri_max_ratio: float = 4.0
    n_steps: int = 48
    check_limit: bool = True


def _quad_ok(q) -> bool:
    return isinstance(q, tuple) and len(q) == 2 and all(map(is_integer, q)) and q[0] >= 0 and q[1] >= 1


OPTION_RULES = (
    one_of("mode", MODES),
    OptionRule("quad", _quad_ok, "is outside the allowed range: a tuple of two integers (n_wall, n_fibre) "
               "with n_wall >= 0 (0: closed-form wall) and n_fibre >= 1"),
    is_instance("solver", SolverOptions, "softjax.core.solver.SolverOptions"),
    in_interval("ri_max_ratio", 1.0, lo_inclusive=False),
    in_interval("n_steps", 2, integer=True),
    is_bool("check_limit"),
)
"""The checks of :func:`check`, in order (each names ``opts.<field>``, its value and what is allowed)."""


def check(opts) -> Options:
    """``opts`` (None: the defaults) after :data:`OPTION_RULES`; TypeError / ValueError naming the field."""
    return check_options(opts, Options, OPTION_RULES)
