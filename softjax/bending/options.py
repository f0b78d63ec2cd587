"""The bending model's static configuration: :class:`Options` (with its :class:`Quadrature` and the
cap-moment choices :data:`CAPS`) and its check (the model contract's
:func:`softjax.core.contract.check_options` with :data:`OPTION_RULES`).

:mod:`softjax.bending.model` re-exports every name here (``softjax.bending.model.Options`` stays the
same class)."""

from __future__ import annotations

from typing import NamedTuple

from softjax.core.contract import OptionRule, in_interval, is_bool, is_instance, is_integer, one_of
from softjax.core.contract import check_options as _check_options
from softjax.core.solver import SolverOptions

CAPS = ("absolute", "signed")
"""Cap-moment lever arm: the source's ``|Ri cos(phi_bar) - Ri cos(phi)|`` or the signed (true) one."""


class Quadrature(NamedTuple):
    """Static quadrature orders: Gauss-Legendre points in rho (elastomer ``n_rho``, fibre layer
    ``n_layer``) and per phi panel (``n_phi``, two panels)."""

    n_rho: int = 6
    n_layer: int = 2
    n_phi: int = 12


QUAD = Quadrature()


class Options(NamedTuple):
    """Static configuration of the bending model (hashable: a static argument under ``jit``).

    Attributes
    ----------
    quad : Quadrature
        Gauss-Legendre orders of the material moment.
    solver : softjax.core.solver.SolverOptions
        Newton tolerance and iteration limits of the root solve.
    cap : str
        ``"absolute"`` (the source's ``|.|`` lever arm, default) or ``"signed"`` (the true moment of a
        uniform pressure on the end cap, about 0.8 % smaller at ``phi_bar = 35 deg``).
    kappa_margin : float
        The limit search covers ``kappa in [0, (1 - kappa_margin) kappa_0]``; states with a larger
        curvature are not admissible (the smallest stretch is then below ``kappa_margin``).
    n_limit : int
        Samples of ``P(kappa)`` in the limit search (equally spaced in ``-log(1 - kappa / kappa_0)``).
    n_bisect : int
        Largest number of refinement trips for a found pressure maximum (regula falsi on dP/dkappa,
        :func:`softjax.core.continuation.first_maximum`).
    check_limit : bool
        :func:`softjax.bending.ramp` computes the limit point (default) and checks every state against
        it; with False the returned LimitPoint is ``(False, nan, nan, nan)`` and states are not checked
        against a pressure maximum (admissibility is still checked). A benchmark switch.
    """

    quad: Quadrature = QUAD
    solver: SolverOptions = SolverOptions()
    cap: str = "absolute"
    kappa_margin: float = 1e-3
    n_limit: int = 48
    n_bisect: int = 40
    check_limit: bool = True


OPTIONS = Options()


def _quad_ok(q) -> bool:
    return isinstance(q, Quadrature) and all(is_integer(n) and n >= 1 for n in q)


OPTION_RULES = (
    OptionRule("quad", _quad_ok, "is outside the allowed range: a Quadrature of integers >= 1"),
    is_instance("solver", SolverOptions, "softjax.core.solver.SolverOptions"),
    one_of("cap", CAPS),
    in_interval("kappa_margin", 0.0, 1.0, lo_inclusive=False, hi_inclusive=False),
    in_interval("n_limit", 3, integer=True),
    in_interval("n_bisect", 0, integer=True),
    is_bool("check_limit"),
)
"""The checks of :func:`check_options`, in order (each names ``opts.<field>``, its value and what is
allowed)."""


def check_options(opts) -> Options:
    """``opts`` (None: the defaults, :data:`OPTIONS`) after :data:`OPTION_RULES`.

    Raises ``TypeError`` for a non-:class:`Options` and ``ValueError`` naming ``opts.<field>``, its
    value and what is allowed.
    """
    return _check_options(opts, Options, OPTION_RULES, default=OPTIONS)
