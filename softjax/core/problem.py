"""The least-squares problem: the one protocol every design problem implements.

Every optimisation in softjax minimises a sum of squared residuals over bounded variables with
:func:`softjax.core.optim.least_squares` (batched Levenberg-Marquardt). A problem offers:

* ``variables``: its bounded variables (a tuple of :class:`softjax.core.transforms.Var`), so the
  optimiser works in the unconstrained coordinates ``u`` of :mod:`softjax.core.transforms`;
* ``residuals_of_x(x)``: the residual vector (m,) at the bounded design ``x`` (n,), pure JAX
  (differentiable: the optimiser's Jacobian is ``jax.jacfwd`` of it).

That is :class:`LeastSquaresProblem`. A problem whose compiled program should be shared by every
problem of the same shape (and kept on disk between processes) also separates its static structure
from its numbers, :class:`StructuredProblem`: ``structure()`` (hashable: layout, sizes, static
options), ``values()`` (a pytree of arrays: targets, weights, ...) and ``residuals_given(values, x)``,
pure in both. :class:`LeastSquaresObjective` turns either into the residuals and objective at ``u``.

Implemented by the actuator design (:class:`softjax.actuator.problem.Problem`), the robust design
(:class:`softjax.actuator.tolerance.RobustProblem`), the pipe crawler's segments
(:class:`softjax.crawler.segments.SegmentProblem`) and its gait (:class:`softjax.crawler.plan.GaitProblem`);
:class:`softjax.actuator.optimise.ResidualJacobian` compiles any of them.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import jax.numpy as jnp

from softjax.core.transforms import to_bounded

__all__ = ["LeastSquaresProblem", "StructuredProblem", "LeastSquaresObjective"]


@runtime_checkable
class LeastSquaresProblem(Protocol):
    """A least-squares problem in bounded variables (module docstring)."""

    variables: Any
    """The bounded variables, a tuple of :class:`softjax.core.transforms.Var` (n of them)."""

    def residuals_of_x(self, x):
        """Residual vector (m,) at the bounded design ``x`` (n,); pure JAX."""
        ...


@runtime_checkable
class StructuredProblem(LeastSquaresProblem, Protocol):
    """A :class:`LeastSquaresProblem` whose program depends only on its ``structure()``: its numbers
    are the argument ``values()`` of ``residuals_given`` (one compiled program per structure)."""

    def structure(self):
        """Hashable static description (equal structures share one compiled program)."""
        ...

    def values(self):
        """The problem's numbers, a pytree of arrays (the program's traced argument)."""
        ...

    def residuals_given(self, values, x):
        """``residuals_of_x(x)`` with the numbers ``values``; pure JAX in both."""
        ...


class LeastSquaresObjective:
    """The residuals and the objective sum r^2 of a :class:`LeastSquaresProblem` at unconstrained ``u``
    (through the bound transforms of :mod:`softjax.core.transforms`) or at the bounded design ``x``;
    a mixin for the classes that implement the protocol."""

    def residuals(self, u):
        """Residual vector (m,) of the objective at unconstrained ``u`` (n,). Pure JAX."""
        return self.residuals_of_x(to_bounded(self.variables, u))

    def value_of_x(self, x):
        """Objective sum r^2 at the bounded design ``x`` (n,). Pure JAX."""
        r = self.residuals_of_x(x)
        return jnp.sum(r * r)

    def value(self, u):
        """Objective sum r^2 at unconstrained ``u`` (n,). Pure JAX."""
        return self.value_of_x(to_bounded(self.variables, u))
