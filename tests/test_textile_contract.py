"""The textile model implements the model contract (softjax.core.contract): status fields, ramp = solve
pointwise, states above P_crit flagged (batched) and raised (eager), admissibility, the traced-range rule,
the "hoop" ok choice (its maximum lies before the energy maximum), OUTPUTS/SWEEPABLE, and nothing outside
softjax/textile reaching into softjax.textile.model."""

import math
import pathlib
import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax import textile as tx
from softjax.core import contract
from softjax.core.errors import InadmissibleError, LimitPointError

P20 = tx.make_params(width=20.0)
solve_jit = jax.jit(tx.solve, static_argnames="opts")
ramp_jit = jax.jit(tx.ramp, static_argnames="opts")
PRESSURES = jnp.array([0.0, 0.04, 0.08, 0.12, 0.16])  # MPa; hoop P_crit(W = 20 mm) = 137.4 kPa


@pytest.fixture(scope="module")
def ramp20():
    return ramp_jit(P20, PRESSURES, opts=tx.Options())


def test_contract_names_and_status_fields():
    assert isinstance(tx, contract.Model)
    for name in ("Options", "Params", "State", "Result", "make_params", "validate_params", "solve", "ramp",
                 "limit_pressure", "state", "OUTPUTS", "SWEEPABLE", "solve_width", "volume_path"):
        assert name in tx.__all__, name
    assert tx.Params is tx.TextileParams and tx.State is tx.TextileState and tx.Result is tx.TextileResult
    for T in (tx.State, tx.Result):
        assert set(contract.STATUS_FIELDS) <= set(T._fields)
    assert "on_loaded_branch" not in tx.State._fields
    hash(tx.Options())  # static: usable as a jit static argument
    assert tx.Options().definition == "hoop" and tx.Options().v_path == (1.0, 8.0, 57)


def test_reference_state_at_zero_pressure_is_ok():
    s = solve_jit(P20, 0.0, opts=tx.Options())
    assert bool(s.ok) and bool(s.converged) and bool(s.stable) and bool(s.admissible)
    assert float(s.residual_norm) < 1e-10 and s.iterations.dtype == jnp.int32 and int(s.iterations) >= 0
    np.testing.assert_allclose(s.y, tx.REFERENCE, atol=1e-12)  # the straight, undeformed tube
    r = tx.state(P20, 0.0)
    assert r.ok and r.converged and r.stable and r.admissible and isinstance(r.iterations, int)
    assert r.pressure_kpa == 0.0 and r.limit_kpa == pytest.approx(137.368, abs=1e-3)
    np.testing.assert_allclose(r.volume_mm3, math.pi * (20.0 / math.pi) ** 2 * 110.0, rtol=1e-12)


def test_ramp_equals_solve_pointwise(ramp20):
    states, lp = ramp20
    assert bool(lp.found)
    for i, P in enumerate(np.asarray(PRESSURES)):
        s = solve_jit(P20, P, opts=tx.Options())
        for f in tx.State._fields:
            a, b = np.asarray(getattr(states, f)[i]), np.asarray(getattr(s, f))
            atol = 1e-12 if f == "residual_norm" else 1e-14  # residuals at round-off differ (vmap vs scalar)
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=atol, equal_nan=True, err_msg=f"{f} at {P} MPa")


def test_states_above_the_limit_are_flagged_and_raised(ramp20):
    states, lp = ramp20
    above = np.asarray(PRESSURES) > float(lp.load)
    assert above.tolist() == [False, False, False, False, True]
    np.testing.assert_array_equal(np.asarray(states.ok), ~above)
    # below: the pressure asked is the hoop pressure of the state; above: the limit state, no answer
    np.testing.assert_allclose(states.p_hoop[~above], PRESSURES[~above], rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(states.y[-1], lp.y)
    assert np.all(np.diff(np.asarray(states.psi_per_L[:4])) > 0)  # bends more with pressure
    with pytest.raises(LimitPointError, match=r"no state above P_crit = 137\.4 kPa"):
        tx.state(P20, 160.0)


def test_admissibility_of_hand_made_states():
    good = jnp.array([0.05, 1.2, 1.1, 0.98, 0.3])
    assert bool(tx.admissible(good, P20))
    bad = {"k > 2": good.at[3].set(2.1), "k < 0": good.at[3].set(-0.1), "a < 0": good.at[1].set(-1.2),
           "b < 0": good.at[2].set(-1.1),
           # c a > 1: lam_z = b (1 - a c cos theta)/(1 + a c) < 0 on the bottom (theta ~ 0)
           "negative stretch": good.at[0].set(1.5), "nan": good.at[4].set(jnp.nan)}
    lam = tx.section_stretches(bad["negative stretch"][:4], P20)
    assert float(jnp.min(lam[:, 2])) < 0 < float(jnp.max(lam[:, 2]))
    for why, y in bad.items():
        assert not bool(tx.admissible(y, P20)), why
        s = tx.make_state(y, P20, True, 0.0, 3, True)
        assert not bool(s.admissible) and not bool(s.ok), why
    # outside the traced volume range
    v = float(tx.volume_ratio(good[:4]))
    assert bool(tx.admissible(good, P20, v_max=v + 1e-9))
    assert not bool(tx.admissible(good, P20, v_max=v - 1e-9))
    s = tx.make_state(good, P20, True, 0.0, 3, True)
    assert bool(s.admissible) and bool(s.ok) == bool(s.stable)
    assert not bool(tx.make_state(good, P20, True, 0.0, 3, True, covered=False).ok)


def test_hoop_maximum_lies_before_the_energy_maximum():
    # why ok reproduces the source's hoop "loaded branch": every hoop state below P_crit is stable
    lps = {d: tx.api._solve_full_jit(P20, jnp.asarray(0.0, float), opts=tx.Options(definition=d))[1]
           for d in ("hoop", "energy")}
    assert bool(lps["hoop"].found) and bool(lps["energy"].found)
    assert 4.1 < float(lps["hoop"].control) < float(lps["energy"].control) < 4.2
    assert float(lps["hoop"].load) < float(lps["energy"].load)


def test_beyond_the_traced_volume_path_is_not_admissible():
    # a path to V/(pi Ri^2 L) = 2 rises all the way (the maximum is at ~4.14): no limit found, and
    # pressures above the largest one on it (P_hoop(v = 2) = 112.1 kPa for W = 20 mm) are not admissible
    short = tx.Options(v_path=(1.0, 2.0, 9))
    s, lp = tx.api._solve_full_jit(P20, jnp.asarray(0.12, float), opts=short)
    assert not bool(lp.found) and float(lp.load) == pytest.approx(0.1121047, rel=1e-6)
    assert not bool(s.admissible) and not bool(s.ok)
    r = tx.state(P20, 100.0, opts=short)
    assert r.ok and r.limit_kpa is None
    with pytest.raises(InadmissibleError, match="largest pressure on the traced volume path"):
        tx.state(P20, 120.0, opts=short)


def test_outputs_and_sweepable(ramp20):
    states, _ = ramp20
    r = tx.state(P20, 80.0)
    s = jax.tree_util.tree_map(lambda x: x[2], states)  # 0.08 MPa
    assert float(tx.OUTPUTS["psi_per_L"].fn(s)) == pytest.approx(r.psi_per_L_deg_per_mm, rel=1e-12)
    assert float(tx.OUTPUTS["psi"].fn(s)) == pytest.approx(r.psi_deg, rel=1e-12)
    assert float(tx.OUTPUTS["ri_over_Ri"].fn(s)) == pytest.approx(r.ri_over_Ri, rel=1e-12)
    assert float(tx.OUTPUTS["p_hoop"].fn(s)) == pytest.approx(80.0, rel=1e-10)
    for out in tx.OUTPUTS.values():
        assert np.shape(out.fn(states)) == (PRESSURES.shape[0],)
    # the twist outputs (P20 has its wale along the axis: no twist, exactly)
    assert tx.OUTPUTS["twist_per_L"].unit == tx.OUTPUTS["psi_per_L"].unit == "deg/mm"
    assert "reference length" in tx.OUTPUTS["twist_per_L"].label  # the measure of psi/L, per mm of L
    for name, field in (("twist_per_L", "twist_per_L_deg_per_mm"), ("tau", "tau_deg_per_mm"),
                        ("twist", "twist_deg")):
        assert float(tx.OUTPUTS[name].fn(s)) == getattr(r, field) == 0.0
    assert set(tx.SWEEPABLE) == {"width", "length", "thickness", "wale", "top_wale", "bottom_wale"}
    for name, field in (("width", "W"), ("length", "L"), ("thickness", "T")):
        sw = tx.SWEEPABLE[name]
        p = sw.set(P20, 12.5)
        assert sw.unit == "mm" and float(getattr(p, field)) == 12.5 and sw.get(p) == 12.5
        assert sw.lo > 0 and sw.hi == math.inf
    traced = jax.jit(lambda w: tx.SWEEPABLE["width"].set(P20, w).W)(3.0)
    assert float(traced) == 3.0
    # the wale angles, degrees at the boundary: set as make_params sets them; "wale" turns both knits
    made = {"wale": tx.make_params(width=20.0, top_wale_angle=12.5, bottom_wale_angle=12.5),
            "top_wale": tx.make_params(width=20.0, top_wale_angle=12.5),
            "bottom_wale": tx.make_params(width=20.0, bottom_wale_angle=12.5)}
    for name, want in made.items():
        sw = tx.SWEEPABLE[name]
        p = sw.set(P20, 12.5)
        assert sw.unit == "deg" and (sw.lo, sw.hi) == (-90.0, 90.0) and sw.label
        for field in ("top_wale", "bottom_wale"):
            assert float(getattr(p, field)) == pytest.approx(float(getattr(want, field)), rel=1e-15, abs=0)
        assert sw.get(p) == pytest.approx(12.5, rel=1e-14)
        assert sw.get(P20) == 0.0
    traced = jax.jit(lambda v: tx.SWEEPABLE["wale"].set(P20, v).bottom_wale)(-30.0)
    assert float(traced) == pytest.approx(math.radians(-30.0), rel=1e-15)


def test_bad_options():
    for opts, name in ((tx.Options(definition="pv"), "definition"),
                       (tx.Options(v_path=(2.0, 1.0, 9)), "v_path"), (tx.Options(n_bisect=0), "n_bisect"),
                       (tx.Options(n_quad=2.5), "n_quad")):
        with pytest.raises(ValueError, match=name):
            tx.solve(P20, 0.01, opts=opts)
    with pytest.raises(TypeError, match="Options"):
        tx.limit_pressure(P20, opts={"definition": "hoop"})


def test_nothing_outside_the_package_imports_the_model_internals():
    root = pathlib.Path(tx.__file__).parents[1]
    pattern = re.compile(r"softjax\.textile\.model|from softjax\.textile import[^\n]*\bmodel\b")
    offenders = [str(p.relative_to(root)) for p in root.rglob("*.py")
                 if "textile" not in p.relative_to(root).parts[:1] and pattern.search(p.read_text())]
    assert offenders == []
