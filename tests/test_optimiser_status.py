"""An optimisation that did not succeed says so: the status of the one least-squares solver (converged
with the criterion that decided it, iteration_limit, stalled, infeasible), recipe.json's ``optimiser``
block, the ``RESULT`` line and the exit code of ``softjax design``; an identically zero objective is
refused before optimising."""

import contextlib
import io
import json
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

import softjax.cli
from softjax.actuator import designfile
from softjax.actuator.problem import PENALTY, Problem, Weights
from softjax.actuator.segments import ElastomerModels
from softjax.core.optim import CRITERIA, STATUSES, least_squares

ROOT = Path(__file__).resolve().parents[1]
FILE = ROOT / "designs" / "index_finger.toml"


def rosenbrock(x):
    return jnp.array([10.0 * (x[1] - x[0] ** 2), 1.0 - x[0]])


def floor_tail(values, rel=1e-12):
    """Iterations after the last one that changed the objective by more than ``rel`` relative."""
    v = np.asarray(values, float)
    moved = np.flatnonzero(np.abs(np.diff(v)) > rel * np.abs(v[1:]))
    return len(v) - 1 - (moved[-1] + 1 if moved.size else 0)


# ---- the solver's status, on small problems with known answers -----------------------------------


def test_iteration_limit_is_not_converged_and_says_so():
    res = least_squares(rosenbrock, [-1.2, 1.0], max_iter=3)
    assert res.status == ("iteration_limit",) and res.criterion == ("iteration_limit",)
    assert not res.converged[0] and res.stopped_by == ("max_iter",) and res.start_iterations[0] == 3
    assert res.grad_norm[0] > 1.0  # far from the minimum at (1, 1)
    assert res.message[0].startswith("NOT CONVERGED (iteration limit 3 reached; |grad| ")


def test_exact_fit_converges_on_the_objective_floor():
    res = least_squares(rosenbrock, [-1.2, 1.0])
    assert res.status == ("converged",) and res.criterion == ("objective_floor",) and res.converged[0]
    assert res.value[0] < 1e-14
    np.testing.assert_allclose(res.u[0], [1.0, 1.0], atol=1e-7)
    assert res.message[0].startswith("converged (objective ")


def test_nonzero_minimum_stops_on_relative_change_within_three_iterations_of_the_floor():
    # an inconsistent (overdetermined) system with a mild nonlinearity: the minimum is f* > 0, where
    # the objective stops changing at the rounding floor long before the gradient is exactly zero
    A = jnp.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    b = jnp.array([1.0, 2.0, 0.0])
    res = least_squares(lambda u: A @ u - b + 0.1 * jnp.sin(u).sum(), [[0.0, 0.0], [3.0, -1.0]])
    assert res.status == ("converged", "converged")
    assert set(res.criterion) <= {"relative_change", "gradient"}
    assert np.all(res.relative_change <= 1e-10)
    np.testing.assert_allclose(res.value[0], res.value[1], rtol=1e-12)  # the same minimum from both
    assert res.value[0] > 1.0 and np.all(res.grad_norm < 1e-5)
    for s in range(2):
        k = res.start_iterations[s]
        assert floor_tail(res.trace[: k + 1, s]) <= 3
    assert res.trace.shape == (res.iterations + 1, 2)


def test_a_model_that_predicts_a_decrease_that_never_comes_stalls():
    # the Jacobian claims f could fall to zero; every step is rejected and f never changes
    def jac(U, args):
        U = np.asarray(U)
        return np.ones((U.shape[0], 1, 1)), 1.0 + 1e-9 * np.exp(-U)

    res = least_squares(None, [[0.0]], jacobian=jac, ftol=0.0, xtol=0.0, patience=6)
    assert res.status == ("stalled",) and res.criterion == ("patience",) and not res.converged[0]
    assert res.start_iterations[0] == 6 and res.grad_norm[0] > 1.0
    assert res.message[0].startswith("NOT CONVERGED (stalled: no progress")


def test_penalised_configurations_make_the_outcome_infeasible():
    # an exact fit that converges, but whose residuals are declared to hold a penalised configuration
    A = jnp.array([[2.0, 0.0], [0.0, 3.0]])
    res = least_squares(lambda u: A @ u - 1.0, [[0.0, 0.0], [1.0, 1.0]],
                        infeasible=lambda r: np.array([1, 0]))
    assert res.stopped_by == ("f_abs", "f_abs")  # both met a convergence criterion ...
    assert res.status == ("infeasible", "converged")  # ... but the first is infeasible
    assert list(res.converged) == [False, True]
    assert res.message[0].startswith("INFEASIBLE (1 configuration(s) penalised")
    assert set(res.status) <= set(STATUSES) and set(res.criterion) <= set(CRITERIA.values())


@pytest.fixture(scope="module")
def index():
    df = designfile.load(FILE)
    return df, ElastomerModels(df.actuator.materials)


def test_the_design_problem_counts_its_penalised_configurations(index):
    df, models = index
    pb = df.problem(models)
    N, m = pb.targets.n, len(pb.variables)
    per = (np.shape(pb.targets.links_mm)[1] + np.shape(pb.targets.bends_deg)[1])
    r = np.full((3, N, per), 0.3)
    r[1, 0] = PENALTY * (1.0 + 0.25)  # configuration 1 infeasible at a quarter of P_hi
    r[2] = PENALTY * (1.0 + np.linspace(0.2, 1.0, N))[:, None]  # all infeasible
    r[0, 1, 0] = 2.0 * PENALTY  # a large feasible residual is not a penalty
    np.testing.assert_array_equal(pb.infeasible_configurations(r.reshape(3, -1)), [0, 1, N])
    assert m > N  # the problem has design variables besides the pressures


# ---- an identically zero objective is refused -------------------------------------------------------


def test_zero_weights_are_refused_naming_the_weights(index):
    df, models = index
    t = df.targets["default"]
    assert t.twists_deg is None  # the index finger matches no twist: its weight does not count
    for w in (Weights(0.0, 0.0, 0.0), Weights(0.0, 0.0, 5.0)):
        with pytest.raises(ValueError, match=r"weights\.link_mm .*weights\.bend_deg .*all zero"):
            Problem(df.actuator, t, df.bounds, w, "links", models)
    with pytest.raises(ValueError, match=r"weights\.bend_deg .* = -1.0: must be finite and >= 0"):
        Problem(df.actuator, t, df.bounds, Weights(1.0, -1.0, 1.0), "links", models)
    pb = Problem(df.actuator, t, df.bounds, Weights(0.0, 1e-3, 0.0), "links", models)  # one weight suffices
    assert pb.weights.bend_deg == 1e-3


def test_cli_refuses_zero_weights_before_optimising(tmp_path):
    text = FILE.read_text()
    for k in ("link_weight_per_mm", "bend_weight_per_deg", "twist_weight_per_deg"):
        assert f"{k} = 1.0" in text
        text = text.replace(f"{k} = 1.0", f"{k} = 0.0")
    bad = tmp_path / "zero.toml"
    bad.write_text(text)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = softjax.cli.main(["design", str(bad), "--out", str(tmp_path / "out"), "--no-cache"])
    assert rc == 2
    msg = err.getvalue()
    assert "link_weight_per_mm" in msg and "bend_weight_per_deg" in msg and "zero" in msg
    assert not (tmp_path / "out" / "recipe.json").exists()


# ---- the command: recipe.json, the RESULT line, the exit code ---------------------------------------


def _design(out, *extra):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = softjax.cli.main(["design", str(FILE), "--out", str(out), "--starts", "1", "--no-plots",
                               "--no-cache", *extra])
    return rc, json.loads((out / "recipe.json").read_text()), buf.getvalue().strip().splitlines()


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("designs")
    return {"limit": _design(tmp / "limit", "--max-iter", "3"), "default": _design(tmp / "default")}


def test_a_run_that_cannot_meet_its_targets_says_so_and_exits_1(runs):
    rc, rec, lines = runs["limit"]
    opt = rec["optimiser"]
    assert rc == 1
    assert opt["status"] == "iteration_limit" and opt["criterion"] == "iteration_limit"
    assert opt["iterations"] == 3 and opt["method"] == "lm"
    assert opt["objective"] == rec["objective"]["value"] > 1.0  # far from the targets (rounding: 1e-4)
    assert opt["grad_norm"] > 1.0 and rec["solver"]["converged"] is False
    assert rec["verdict"]["targets_met"] is False
    assert lines[-1].startswith("RESULT: targets NOT met (link ")
    assert lines[-1].endswith(f"; optimiser: {opt['message']}")
    assert opt["message"].startswith("NOT CONVERGED (iteration limit 3 reached; |grad| ")


def test_a_converging_run_says_converged_and_exits_0(runs):
    rc, rec, lines = runs["default"]
    opt = rec["optimiser"]
    assert rc == 0
    assert opt["status"] == "converged" and opt["criterion"] in ("relative_change", "gradient", "step")
    assert opt["objective"] < 2e-4  # the targets' rounding (0.01 mm, 0.01 deg)
    assert opt["iterations"] < 100 and rec["solver"]["converged"] is True
    if opt["criterion"] == "relative_change":
        assert opt["relative_change"] <= 1e-10
    assert lines[-1].startswith("RESULT: targets met (every error within 0.5 mm / 1 deg; largest: ")
    assert lines[-1].endswith(f"; optimiser: {opt['message']}") and opt["message"].startswith("converged (")
    assert f"after {opt['iterations']} iterations" in lines[-1]


def test_the_lm_stops_within_three_iterations_of_the_rounding_floor(runs):
    _, rec, lines = runs["default"]
    hist = rec["solver"]["history"]  # (iteration, objective, |grad|) of the one start
    f = [h[1] for h in hist]
    assert [h[0] for h in hist] == list(range(1, len(hist) + 1))
    assert len(hist) == rec["optimiser"]["iterations"]
    assert floor_tail(f) <= 3
    # the log prints an iteration only when something changed (or as a heartbeat): fewer lines than
    # iterations, every line with its elapsed time, the compile phase announced and timed
    prog = [ln for ln in lines if ln.strip().startswith("iter ")]
    assert len(prog) < len(hist) and all(ln.rstrip().endswith(" s") for ln in prog)
    assert any("compiling the design program" in ln for ln in lines)
    assert any(ln.strip().startswith("compiled and evaluated in ") for ln in lines)


# ---- the log: a legend once, lines on changes, a heartbeat on waits -----------------------------------


def test_the_lm_log_explains_its_columns_and_prints_changes_only():
    lines = []
    res = least_squares(rosenbrock, [[-1.2, 1.0], [2.0, 2.0]], verbose=lines.append)
    for text in ("sum of squared residuals", "accepted k/n = ", "active k = starts still iterating"):
        assert sum(text in ln for ln in lines) == 1  # the legend of the columns, once
    prog = [ln for ln in lines if ln.strip().startswith("iter ")]
    assert prog and len(prog) < len(res.history)  # not every iteration
    assert all(" s" in ln and "/100" in ln for ln in prog)  # elapsed time, iteration of the limit
    assert sum("stopped:" in ln for ln in lines) == 2  # each start's outcome once


def test_heartbeat_reports_a_long_wait_and_is_silent_when_quiet():
    import time

    from softjax.core.optim import Heartbeat

    lines = []
    with Heartbeat(lines.append, "compiling the program", "compiled in {s:.1f} s", every=0.05,
                   short="compiling"):
        time.sleep(0.3)
    assert lines[0] == "  compiling the program ..." and lines[-1].startswith("  compiled in 0.")
    assert any(ln.strip().startswith("... compiling, ") for ln in lines[1:-1])
    with Heartbeat(None, "x", "y", every=0.01) as hb:
        time.sleep(0.05)
    assert hb.elapsed >= 0.05


# ---- a design that meets every target has converged ------------------------------------------------


def test_residual_tolerance_stops_as_converged_when_every_residual_is_within_it():
    res = least_squares(rosenbrock, [-1.2, 1.0], r_abs=1e-6)
    r = np.asarray(rosenbrock(jnp.asarray(res.u[0])))
    assert res.status == ("converged",) and res.criterion == ("residual_tolerance",)
    assert res.stopped_by == ("r_abs",) and np.all(np.abs(r) <= 1e-6)
    assert res.message[0].startswith("converged (every residual within its tolerance, largest |r|/tolerance ")
    ratio = float(res.message[0].split("tolerance ")[-1].split(")")[0])
    np.testing.assert_allclose(ratio, np.max(np.abs(r)) / 1e-6, atol=0.005)
    # already within it at the start: no iteration at all
    at = least_squares(rosenbrock, [1.0, 1.0], r_abs=1e-6)
    assert at.stopped_by == ("r_abs",) and at.start_iterations[0] == 0 and at.iterations == 0


def test_targets_a_design_can_reach_are_met_and_reported_converged(index):
    """Targets generated from a design of the same layout (the glove's use: the index finger's own
    simulated motion) are met to 1 micrometre and 0.001 degree; the run is converged by that test,
    not left to the optimiser's arithmetic (iteration limit at |grad| ~ 1e-6)."""
    from softjax.actuator.optimise import evaluate_designs, optimise
    from softjax.actuator.problem import TARGET_DEG, TARGET_MM, Targets
    from softjax.core.transforms import to_bounded

    df, models = index
    pb = df.problem(models)
    x_true = np.asarray(pb.x0_source())  # the published design: its own motion is reachable
    ev = evaluate_designs(pb, x_true[None])
    t = Targets(tuple(map(tuple, ev.links[0])), tuple(map(tuple, np.rad2deg(ev.bends[0]))), name="own")
    reach = Problem(pb.actuator, t, pb.bounds, pb.weights, "links", models)
    assert reach.residual_tolerances().shape == (t.n * (np.shape(t.links_mm)[1] + np.shape(t.bends_deg)[1]),)
    x_start = np.asarray(to_bounded(reach.variables, reach.u_from_x(x_true) + 0.05))  # a nearby start
    res = optimise(reach, reach.u_from_x(x_start)[None], "lm", max_iter=100, verbose=None)
    assert res.status == ("converged",) and res.criterion == ("residual_tolerance",), res.message
    got = evaluate_designs(reach, np.asarray(to_bounded(reach.variables, jnp.asarray(res.u[0])))[None])
    assert np.max(np.abs(got.links[0] - ev.links[0])) <= TARGET_MM * 1.000001
    assert np.max(np.abs(np.rad2deg(got.bends[0] - ev.bends[0]))) <= TARGET_DEG * 1.000001
