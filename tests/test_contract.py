"""One contract, three models: the same functions, the same status fields, the same guarantees.

Parametrised over tube, bending and textile (see softjax/core/contract.py). Each case names a base
design, an ordinary pressure (an answer: ``ok``), a pressure beyond what the model can answer (above
the limit point or outside the admissible range: flagged in batched code, raised in the eager API),
the output and the parameter used for the gradient check.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import assert_grad_matches_fd

from softjax import bending, textile, tube
from softjax.core import contract, units
from softjax.core.errors import InadmissibleError, LimitPointError


class Case(NamedTuple):
    model: object
    params: object
    p_ok: float  # MPa
    p_bad: float  # MPa
    bad_errors: tuple
    output: str
    sweep: str


CASES = {
    # single 30 deg family: limit point at 35.4 kPa
    "tube": Case(tube, tube.make_params((30.0,)), 0.02, 0.05, (LimitPointError, InadmissibleError),
                 "lambda_z", "Ri"),
    # the strain-limited side reaches zero stretch at kappa_0 = 18.2 deg/mm; the covered (admissible)
    # range ends at P(kappa) for (1 - 1e-3) kappa_0, about 12 MPa: 1e6 kPa lies beyond it
    "bending": Case(bending, bending.make_params(), 0.03, 1000.0, (InadmissibleError, LimitPointError),
                    "kappa", "mu"),
    # W = 20 mm balloons at 137 kPa (hoop pressure)
    "textile": Case(textile, textile.make_params(width=20.0), 0.08, 0.2, (LimitPointError, InadmissibleError),
                    "psi_per_L", "width"),
}
IDS = list(CASES)


@pytest.fixture(params=IDS)
def case(request):
    return CASES[request.param]


_solve_jit = {}


def solve(case, params, p):
    m = case.model
    key = m.__name__
    if key not in _solve_jit:
        _solve_jit[key] = jax.jit(lambda prm, pp: m.solve(prm, pp))
    return _solve_jit[key](params, jnp.asarray(p, float))


def test_every_model_offers_the_contract(case):
    m = case.model
    assert isinstance(m, contract.Model)
    for name in contract.CONTRACT_NAMES:
        assert hasattr(m, name), f"{m.__name__} lacks {name}"
        assert name in m.__all__, f"{m.__name__}.__all__ lacks {name}"
    for f in contract.STATUS_FIELDS:
        assert f in m.State._fields, f"{m.__name__}.State lacks {f}"
        assert f in m.Result._fields, f"{m.__name__}.Result lacks {f}"
    assert hash(m.Options()) == hash(m.Options())  # static, hashable configuration
    for out in m.OUTPUTS.values():
        assert isinstance(out, contract.Output) and isinstance(out.unit, str) and out.label
    for sw in m.SWEEPABLE.values():
        assert isinstance(sw, contract.Sweepable) and sw.lo <= sw.hi and sw.label


def test_reference_state_at_zero_pressure(case):
    st = solve(case, case.params, 0.0)
    assert bool(st.ok) and bool(st.converged) and bool(st.admissible) and bool(st.stable)
    ref = {"tube": ("lambda_z", 1.0), "bending": ("kappa", 0.0), "textile": ("psi_per_L", 0.0)}
    name, value = ref[case.model.__name__.split(".")[-1]]
    np.testing.assert_allclose(float(getattr(st, name)), value, atol=1e-12)


def test_ordinary_state_is_ok_and_the_eager_api_agrees(case):
    st = solve(case, case.params, case.p_ok)
    assert bool(st.ok)
    res = case.model.state(case.params, float(units.mpa_to_kpa(case.p_ok)))
    assert res.ok is True and res.converged is True and res.admissible is True
    out = case.model.OUTPUTS[case.output]
    assert np.isfinite(float(out.fn(st)))


def test_implicit_gradient_matches_central_differences(case):
    m, out, sw = case.model, case.model.OUTPUTS[case.output], case.model.SWEEPABLE[case.sweep]
    v0 = float(sw.get(case.params))
    assert_grad_matches_fd(lambda v: out.fn(m.solve(sw.set(case.params, v), case.p_ok)), v0, rtol=1e-5)
    assert_grad_matches_fd(lambda p: out.fn(m.solve(case.params, p)), case.p_ok, rtol=1e-5)


def test_ramp_equals_solve_at_every_point(case):
    ps = jnp.linspace(0.0, case.p_ok, 4)
    states, _ = jax.jit(lambda prm, p: case.model.ramp(prm, p))(case.params, ps)
    out = case.model.OUTPUTS[case.output]
    assert np.all(np.asarray(states.ok))
    for i, p in enumerate(np.asarray(ps)):
        single = solve(case, case.params, p)
        np.testing.assert_allclose(float(out.fn(states)[i]), float(out.fn(single)), rtol=1e-9, atol=1e-12)
        for f in ("converged", "stable", "admissible", "ok"):
            assert bool(getattr(states, f)[i]) == bool(getattr(single, f)), f


def test_beyond_the_limit_is_flagged_in_batches_and_raised_eagerly(case):
    ps = jnp.array([case.p_ok, case.p_bad])
    states, lp = jax.jit(lambda prm, p: case.model.ramp(prm, p))(case.params, ps)
    ok = np.asarray(states.ok)
    assert ok[0] and not ok[1]
    assert not bool(solve(case, case.params, case.p_bad).ok)
    with pytest.raises(case.bad_errors) as info:
        case.model.state(case.params, float(units.mpa_to_kpa(case.p_bad)))
    assert "kPa" in str(info.value)
    lim = jax.jit(lambda prm: case.model.limit_pressure(prm))(case.params)
    if bool(lim.found):
        assert float(lim.load) < case.p_bad
