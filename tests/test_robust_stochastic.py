"""The stochastic robust design (softjax.actuator.tolerance.stochastic, ``robust_mode = "stochastic"``):
reproducible under its seed, at least as good on fresh samples as the fixed-sample (K = 64) design, its
design-file keys validated.

The start is the published index-finger design at its target pressures (as tests/test_tolerance.py's
robust fixture); the step count is small (the test's time is the compilation of the loop)."""

from __future__ import annotations

import dataclasses
import json

import jax
import numpy as np
import pytest

from softjax.actuator import designfile, tolerance
from softjax.actuator.optimise import evaluate_designs
from softjax.actuator.segments import ElastomerModels
from softjax.actuator.targets import published
from softjax.actuator.tolerance import stochastic
from softjax.core import units
from softjax.core.errors import DesignFileError
from softjax.core.transforms import to_bounded
from softjax.reports import tolerance as tolerance_report

INDEX = "designs/index_finger.toml"
STEPS, BATCH = 60, 16


@pytest.fixture(scope="module")
def index():
    df = designfile.load(INDEX)
    pb = df.problem(ElastomerModels(df.actuator.materials))
    a, L = published(pb.actuator)
    P = units.kpa_to_mpa(np.asarray(pb.targets.pressures_kpa, float))
    ev = jax.tree_util.tree_map(np.asarray, jax.jit(pb.evaluate_design)(units.deg_to_rad(a), L, P))
    x = [ev.alpha[v.segment] if v.kind == "alpha" else ev.l0[v.segment] if v.kind == "length"
         else ev.pressures[v.config] for v in pb.variables]
    u0 = pb.u_from_x(np.asarray(x), margin=1e-6)
    tol = dataclasses.replace(df.tolerances, robust_steps=STEPS, robust_batch=BATCH)
    return df, pb, tol, u0


@pytest.fixture(scope="module")
def timed_runs(index):
    """Two runs of the driver: (StochasticResult, Timing) each."""
    df, pb, tol, u0 = index
    return stochastic.timed_design(pb, u0, tol), stochastic.timed_design(pb, u0, tol)


@pytest.fixture(scope="module")
def runs(timed_runs):
    return tuple(r for r, _ in timed_runs)


def test_a_seed_gives_the_same_design_to_the_last_bit(index, runs, timed_runs):
    df, pb, tol, u0 = index
    a, b = runs
    assert a.loss.shape == (STEPS,) and a.grad.shape == (STEPS, u0.size)
    assert np.array_equal(a.opt.u, b.opt.u) and np.array_equal(a.u_last, b.u_last)
    assert np.array_equal(a.loss, b.loss) and a.expected_sq_error == b.expected_sq_error
    (_, ta), (_, tb) = timed_runs
    assert tb.compile == 0.0  # the second run reused the compiled loop
    assert all(t >= 0.0 for t in (*ta, *tb)) and ta.total >= ta.compile + ta.steps + ta.estimate
    # another seed draws other samples: another path
    c = stochastic.robust_design(pb, u0, tol, seed=tol.robust_seed + 1)
    assert not np.array_equal(c.loss, a.loss)
    # the design stays inside its bounds (the transforms), the schedule decays to its end value
    x = np.asarray(to_bounded(pb.variables, a.opt.u[0]))
    assert all(v.lo <= xi <= v.hi for xi, v in zip(x, pb.variables))
    np.testing.assert_allclose(a.learning_rate[[0, -1]], tol.robust_learning_rate * np.array(
        [1.0, stochastic.FINAL_RATE]), rtol=1e-12)
    assert np.all(np.isfinite(a.loss)) and a.opt.method == "adam" and a.opt.status[0] in (
        "converged", "iteration_limit")


def test_not_worse_on_fresh_samples_than_the_fixed_sample_design(index, runs):
    df, pb, tol, u0 = index
    st = runs[0]
    _, res_k, ev_k = tolerance.robust_design(pb, u0[None], tol, max_iter=60, mode="samples", K=64)
    comps = tolerance.components(tol, pb.actuator)
    D = tolerance.sample(comps, tol.samples, tol.seed)  # fresh: neither objective's samples

    def errors(ev):
        mc = tolerance.monte_carlo(pb, ev, D)
        assert np.all(mc.feasible)
        return np.sum(mc.residuals**2, axis=1)

    e_s, e_k = errors(st.evaluation), errors(ev_k)
    se_s = e_s.std(ddof=1) / np.sqrt(e_s.size)
    assert e_s.mean() <= e_k.mean() + se_s, (e_s.mean(), e_k.mean(), se_s)
    # its own independent estimate (other samples, jax.random) agrees with these within the errors
    assert abs(st.expected_sq_error - e_s.mean()) < 3.0 * np.hypot(st.standard_error, se_s)


def test_robust_comparison_carries_the_stochastic_result(index, timed_runs):
    df, pb, tol, u0 = index
    st, timing = timed_runs[0]
    x0 = np.asarray(to_bounded(pb.variables, u0))
    ev0 = jax.tree_util.tree_map(lambda a: a[0], evaluate_designs(pb, x0[None]))  # the start
    cmp = tolerance_report.compare(pb, ev0, st.evaluation, tol, robust=st.problem,
                                   details=tolerance_report.stochastic_details(st, timing))
    json.dumps(cmp, allow_nan=False)
    ro = cmp["robust_objective"]
    assert ro["mode"] == "stochastic" and ro["samples"] == BATCH and ro["seed"] == tol.robust_seed
    assert ro["steps"] == STEPS and len(ro["loss_per_step"]) == STEPS and ro["schedule"] == "cosine"
    est = ro["independent_estimate"]
    assert est["samples"] == tol.samples and est["standard_error"] > 0
    assert {"nominal", "robust", "price_nominal_sq_error", "expected_sq_error_ratio"} <= set(cmp)
    # the seconds are the driver's, passed to the report beside the numerical result (which has none)
    assert ro["timing_s"] == {"compile": timing.compile, "steps": timing.steps, "estimate": timing.estimate}
    assert "timing_s" not in tolerance_report.stochastic_details(st)
    assert not {"compile_s", "run_s", "eval_s", "wall_s"} & set(stochastic.StochasticResult._fields)
    assert "wall_s" not in type(st.opt)._fields


def test_typed_settings_values_and_record_agree(index, runs):
    """The typed settings are what ran: the report carries them, the recorded step sizes are the
    schedule's, the loop's numbers (LoopValues) hold the start and the keys of the seed."""
    df, pb, tol, u0 = index
    st = runs[0]
    s = st.settings
    assert isinstance(s, stochastic.StochasticSettings)
    assert (s.batch, s.steps, s.seed, s.learning_rate) == (BATCH, STEPS, tol.robust_seed,
                                                           tol.robust_learning_rate)
    assert s.average_from_step == STEPS - max(1, round(stochastic.AVERAGE_TAIL * STEPS))
    rep = tolerance_report.stochastic_details(st)
    for k in ("batch", "steps", "learning_rate", "schedule", "final_rate", "clip_norm", "average_from_step"):
        assert rep[k] == getattr(s, k), k
    assert rep["loss_per_step"] == st.loss.tolist()
    sched = stochastic.schedule(s.schedule, s.learning_rate, s.steps)
    np.testing.assert_allclose(st.learning_rate, [float(sched(t)) for t in range(STEPS)], rtol=1e-12)
    v = stochastic.values_of(st.problem, tol, u0, s.seed, s.learning_rate)
    assert isinstance(v, stochastic.LoopValues)
    k = stochastic.keys(s.seed)
    np.testing.assert_array_equal(v.key_reference, k[0])
    np.testing.assert_array_equal(v.key_steps, k[1])
    np.testing.assert_array_equal(v.u0, u0)
    comps = tolerance.components(tol, pb.actuator)
    np.testing.assert_array_equal(v.mean, comps.mean)
    np.testing.assert_array_equal(v.uniform > 0.5, np.asarray(comps.uniform, bool))


def _write(tmp_path, text):
    base = open(INDEX, encoding="utf-8").read()
    i, j = base.index("[tolerances]"), base.index("[objective]")
    p = tmp_path / "f.toml"
    p.write_text(base[:i] + "[tolerances]\n" + text + "\n" + base[j:], encoding="utf-8")
    return p


def test_stochastic_keys_are_read(tmp_path):
    df = designfile.load(_write(tmp_path, "robust_mode = 'stochastic'\nrobust_batch = 8\nrobust_steps = 20\n"
                                          "robust_learning_rate = 0.05\nrobust_schedule = 'exponential'"))
    t = df.tolerances
    assert df.robust_mode == "stochastic"
    assert (t.robust_batch, t.robust_steps, t.robust_learning_rate, t.robust_schedule) == (
        8, 20, 0.05, "exponential")
    d = t.as_dict()
    assert d["robust_batch"] == 8 and d["robust_schedule"] == "exponential"
    t = designfile.load(_write(tmp_path, "robust_mode = 'stochastic'")).tolerances  # the defaults
    assert (t.robust_batch, t.robust_steps, t.robust_schedule) == (32, 300, "cosine")


@pytest.mark.parametrize("text, words", [
    ("robust_steps = 0", ["robust_steps", "= 0", "[1, 100000]"]),
    ("robust_steps = 1000000", ["robust_steps", "1000000", "[1, 100000]"]),
    ("robust_steps = 2.5", ["robust_steps", "2.5"]),
    ("robust_batch = 0", ["robust_batch", "= 0", "[1, 10000]"]),
    ("robust_learning_rate = 0", ["robust_learning_rate", "= 0", "(0, 1]"]),
    ("robust_learning_rate = 3", ["robust_learning_rate", "3", "(0, 1]"]),
    ("robust_schedule = 'linear'", ["robust_schedule", "'linear'", "cosine", "exponential", "constant"]),
    ("robust_mode = 'adam'", ["robust_mode", "'adam'", "stochastic"]),
])
def test_bad_stochastic_keys_are_refused_with_key_value_and_range(tmp_path, text, words):
    p = _write(tmp_path, text)
    with pytest.raises(DesignFileError) as e:
        designfile.load(p)
    msg = str(e.value)
    assert str(p) in msg and all(w in msg for w in words), msg
