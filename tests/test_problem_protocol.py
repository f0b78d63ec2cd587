"""One least-squares protocol (softjax.core.problem): every design problem implements it, the compiled
residual-Jacobian refuses an object that does not, and the shared objective mixin is the sum of squares
of the residuals at the bounded point."""

from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from softjax.actuator.optimise import ResidualJacobian
from softjax.actuator.problem import Problem
from softjax.actuator.tolerance import RobustProblem
from softjax.core.problem import LeastSquaresObjective, LeastSquaresProblem, StructuredProblem
from softjax.core.transforms import Var, to_bounded, to_unconstrained
from softjax.crawler.plan import GaitProblem
from softjax.crawler.segments import SegmentProblem

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("cls", [Problem, RobustProblem, GaitProblem, SegmentProblem])
def test_every_design_problem_uses_the_one_objective(cls):
    assert issubclass(cls, LeastSquaresObjective)
    assert callable(cls.residuals_of_x)


def test_robust_problem_is_structured():
    for name in ("structure", "values", "residuals_given"):
        assert callable(getattr(RobustProblem, name))


class _Quadratic(LeastSquaresObjective):
    """r(x) = (x0 - 1, 2 (x1 + 0.5)) on the box [0, 3] x [-2, 2]."""

    variables = (Var("a", "length", 0.0, 3.0), Var("b", "length", -2.0, 2.0))

    def residuals_of_x(self, x):
        return jnp.stack([x[0] - 1.0, 2.0 * (x[1] + 0.5)])


def test_the_protocol_and_the_objective_mixin():
    pb = _Quadratic()
    assert isinstance(pb, LeastSquaresProblem) and not isinstance(pb, StructuredProblem)
    x = jnp.array([2.0, 0.25])
    u = to_unconstrained(pb.variables, x)
    np.testing.assert_allclose(to_bounded(pb.variables, u), x, rtol=1e-14)
    r = np.asarray(pb.residuals(u))
    np.testing.assert_allclose(r, [1.0, 1.5], rtol=1e-13)
    assert float(pb.value(u)) == pytest.approx(1.0 + 2.25, rel=1e-13)
    assert float(pb.value_of_x(x)) == pytest.approx(float(pb.value(u)), rel=1e-13)
    J, r2 = ResidualJacobian(pb)(np.asarray(u)[None])
    np.testing.assert_allclose(r2[0], r, rtol=1e-13)
    # dr/du = dr/dx * dx/du: central differences in u
    h = 1e-6
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        fd = (np.asarray(pb.residuals(u + e)) - np.asarray(pb.residuals(u - e))) / (2 * h)
        np.testing.assert_allclose(J[0][:, j], fd, rtol=1e-7, atol=1e-10)


def test_a_non_problem_is_refused_by_name():
    class NotAProblem:
        variables = ()

    with pytest.raises(TypeError, match="NotAProblem is not a least-squares problem"):
        ResidualJacobian(NotAProblem())
