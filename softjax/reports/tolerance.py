"""The tolerance analysis and the robust comparison as JSON and English: recipe.json's ``tolerance``
block and tolerance.json's core (:func:`report`), recipe.json's ``robust_comparison``
(:func:`compare`), the sensitivity sentences (:func:`sentence`) and the one-line summary
(:func:`summary_line`). Built only from the typed results of :mod:`.analysis`, :mod:`.propagation`
and :mod:`.robust` (:func:`compare` runs :func:`~softjax.actuator.tolerance.robust.comparison`, then
writes it down): nothing here computes a propagation.

docs/physics.md section 5.8; the documents are described in docs/files.md.
"""

from __future__ import annotations

import math

import numpy as np

from softjax.actuator.tolerance.analysis import Analysis
from softjax.actuator.tolerance.propagation import (
    MonteCarlo,
    Spread,
    output_names,
    sensitivity,
    twist_left_out,
)
from softjax.actuator.tolerance.robust import RobustProblem, comparison
from softjax.actuator.tolerance.spec import Tolerances


def number(v) -> float | None:
    """``v`` as a float, None when not finite (JSON has no NaN)."""
    v = float(v)
    return v if np.isfinite(v) else None


def _mat(a) -> list:
    return [[number(v) for v in row] for row in np.asarray(a, float)]


def _fmt_sd(v: float, unit: str) -> str:
    if unit == "rel":
        return f"±{100.0 * v:.3g} %"
    if unit == "deg":
        return f"±{v:.3g}°"
    return f"±{v:.3g} {unit}"


def sentence(row: dict, contribution: dict, pressure_kpa: float) -> str:
    """'±1° on mcp's fibre angle moves the PIP bend angle by ±3.1° at 80 kPa' for a sensitivity row."""
    what = {"link": f"the {row['name']} link length", "bend": f"the {row['name']} bend angle",
            "twist": f"the {row['name']} twist angle"}[row["quantity"]]
    return (f"{_fmt_sd(contribution['sd'], contribution['sd_unit'])} on {contribution['label']} moves "
            f"{what} by {_fmt_sd(contribution['effect'], row['unit'])} at {pressure_kpa:.3g} kPa")


def report(an: Analysis, top: int = 3) -> dict:
    """recipe.json's ``tolerance`` block (and tolerance.json's core): JSON-ready, user units, no NaN.

    Returns
    -------
    dict
        ``tolerances`` (:meth:`Tolerances.as_dict`), ``components`` [{name, label, unit, mean, sd}],
        ``samples``, ``feasible_samples``, ``feasible_fraction`` (every state at every configuration
        ok), ``spread_note``, ``nominal_ok``, ``configurations`` [{pressure_kpa, outputs [{quantity, name,
        unit, nominal, sd_linearised, sd_monte_carlo, mean_monte_carlo, p16, p84, p2_5, p97_5,
        sd_ratio (MC / linearised)}], covariance_linearised (k x k)}], ``expected_sq_error`` (feasible
        samples' mean of sum r^2 of the links objective), ``rms_error``, ``sensitivity`` (rows of
        :func:`~softjax.actuator.tolerance.propagation.sensitivity` with their ``sentence``), ``timing_s``
        {linearised, monte_carlo, compile} (:class:`~softjax.actuator.tolerance.analysis.Timing`).
    """
    pb, lin, st, comps = an.problem, an.linear, an.stats, an.components
    P = an.pressures_kpa
    names = output_names(pb)
    cfgs = []
    for c in range(lin.nominal.shape[0]):
        outs = []
        for i, (q, nm, unit) in enumerate(names):
            if q == "twist" and twist_left_out(pb, lin, c, i):
                continue
            sl, sm = float(lin.sd[c, i]), float(st.sd[c, i])
            outs.append({"quantity": q, "name": nm, "unit": unit, "nominal": number(lin.nominal[c, i]),
                         "sd_linearised": number(sl), "sd_monte_carlo": number(sm),
                         "mean_monte_carlo": number(st.mean[c, i]),
                         "p16": number(st.p16[c, i]), "p84": number(st.p84[c, i]),
                         "p2_5": number(st.p2_5[c, i]), "p97_5": number(st.p97_5[c, i]),
                         "sd_ratio": number(sm / sl) if sl > 0 and np.isfinite(sm) else None})
        cfgs.append({"pressure_kpa": float(P[c]), "ok": bool(lin.ok[c]), "outputs": outs,
                     "covariance_linearised": _mat(lin.cov[c])})
    sens = []
    for r in sensitivity(pb, lin, comps, top):
        row = {**r._asdict(), "contributions": [c._asdict() for c in r.contributions]}
        for con in row["contributions"]:
            con["sentence"] = sentence(row, con, float(P[row["configuration"]]))
        row["pressure_kpa"] = float(P[row["configuration"]])
        sens.append(row)
    S = int(an.mc.feasible.size)
    return {
        "tolerances": an.tolerances.as_dict(),
        "components": [{"name": comps.names[j], "label": comps.labels[j], "unit": comps.units[j],
                        "mean": float(comps.mean[j]), "sd": float(comps.sd[j]),
                        "distribution": "uniform" if comps.uniform[j] else "normal"}
                       for j in range(len(comps.names))],
        "samples": S,
        "feasible_samples": int(st.n_feasible),
        "feasible_fraction": float(st.n_feasible / S) if S else None,
        "spread_note": "Monte Carlo statistics over the feasible samples only (every state at every "
                       "configuration ok: converged, stable, admissible, below the limit pressure); "
                       f"{S - st.n_feasible} of {S} samples were infeasible and left out",
        "nominal_ok": bool(np.all(lin.ok)),
        "band": "1 sigma: nominal ± sd_linearised; Monte Carlo p16..p84",
        "configurations": cfgs,
        "expected_sq_error": number(st.expected_sq_error),
        "rms_error": number(st.rms_error),
        "sensitivity": sens,
        "timing_s": {"linearised": an.timing.linearised, "monte_carlo": an.timing.monte_carlo,
                     "compile_linearised": an.timing.compile_linearised,
                     "compile_monte_carlo": an.timing.compile_monte_carlo},
    }


def _summary(problem, ev, mc: MonteCarlo, st: Spread) -> dict:
    r0 = np.asarray(ev.residuals, float)
    names = output_names(problem)
    qs = ("link", "bend") + (("twist",) if problem.targets.twists_deg is not None else ())
    mean_sd = {q: number(np.nanmean(st.sd[:, [i for i, o in enumerate(names) if o[0] == q]])) for q in qs}
    has = st.sq_error.size > 0
    return {
        "nominal_sq_error": float(r0 @ r0),
        "nominal_max_abs_residual": float(np.max(np.abs(r0))),
        "expected_sq_error": number(st.expected_sq_error),
        "rms_error": number(st.rms_error),
        "sq_error_p50": number(np.percentile(st.sq_error, 50)) if has else None,
        "sq_error_p90": number(np.percentile(st.sq_error, 90)) if has else None,
        "mean_sd": mean_sd,
        "feasible_fraction": float(np.mean(mc.feasible)),
        "feasible_samples": int(np.sum(mc.feasible)),
    }


def compare(problem, nominal_ev, robust_ev, tol: Tolerances, samples: int | None = None,
            seed: int | None = None, robust: RobustProblem | None = None,
            details: dict | None = None) -> dict:
    """The nominal and the robust design under the same fresh Monte Carlo samples
    (:func:`~softjax.actuator.tolerance.robust.comparison`), as JSON. Eager.

    Parameters
    ----------
    problem : Problem
        The nominal problem.
    nominal_ev, robust_ev : Evaluation
        The two designs (internal units).
    tol : Tolerances
        The tolerances (``samples`` and ``seed``: the analysis samples, not the robust objective's).
    samples, seed : int, optional
        Override them.
    robust : RobustProblem, optional
        The robust problem (its K and seed are reported).
    details : dict, optional
        More about the robust optimisation, merged into ``robust_objective`` (the ``"stochastic"``
        mode's :func:`stochastic_details`: its settings, loss per step and the
        independent-sample estimate).

    Returns
    -------
    dict
        recipe.json's ``robust_comparison``: ``samples``, ``seed``, ``nominal`` / ``robust`` each with
        ``nominal_sq_error`` (sum r^2 at delta = 0, the links objective), ``expected_sq_error`` (mean
        sum r^2 over the feasible samples), ``rms_error``, ``sq_error_p50`` / ``p90``, ``mean_sd``
        (mean 1 sigma of the links mm, bends and twists deg), ``feasible_fraction``;
        ``price_nominal_sq_error`` (robust - nominal at delta = 0), ``expected_sq_error_ratio`` (robust /
        nominal), ``robust_objective`` {mode, samples K (``"stochastic"``: per step), seed, what, and
        the ``details``}.
    """
    cmp = comparison(problem, nominal_ev, robust_ev, tol, samples, seed)
    a = _summary(problem, nominal_ev, cmp.nominal, cmp.nominal_stats)
    b = _summary(problem, robust_ev, cmp.robust, cmp.robust_stats)
    ratio = (b["expected_sq_error"] / a["expected_sq_error"]
             if a["expected_sq_error"] and b["expected_sq_error"] is not None else None)
    return {
        "samples": cmp.samples, "seed": cmp.seed,
        "note": "the same fresh samples for both designs (not the robust objective's samples); errors "
                "are the links objective (weighted mm and deg); statistics over feasible samples only",
        "nominal": a, "robust": b,
        "price_nominal_sq_error": b["nominal_sq_error"] - a["nominal_sq_error"],
        "expected_sq_error_ratio": number(ratio) if ratio is not None else None,
        "robust_objective": None if robust is None else {**_robust_what(robust, tol), **(details or {})},
    }


def _robust_what(rp: RobustProblem, tol: Tolerances) -> dict:
    if rp.mode == "stochastic":
        return {"mode": "stochastic", "samples": rp.K, "seed": int(tol.robust_seed),
                "what": "expected links objective over the tolerance distribution, minimised by Adam "
                        "(optax) on K fresh samples per step (samples: K per step; seed: of the random key)"}
    if rp.mode == "samples":
        return {"mode": "samples", "samples": rp.K, "seed": int(tol.robust_seed),
                "what": "mean over K common-random-number samples of the links objective (residuals / "
                        "sqrt(K))"}
    return {"mode": "linearised", "samples": None, "seed": None,
            "what": "links objective at the mean perturbation + variance of the linearised residuals, "
                    "sum_ij (dr_i/ddelta_j sd_j)^2"}


def summary_line(block: dict) -> str:
    """One line of a :func:`report`: feasible fraction, the largest 1 sigma of links and angles, and the
    largest single contribution in the sensitivity table, as a sentence."""
    sds = {"mm": 0.0, "deg": 0.0}
    for c in block["configurations"]:
        for o in c["outputs"]:
            if o["sd_linearised"] is not None:
                sds[o["unit"]] = max(sds[o["unit"]], o["sd_linearised"])
    cons = [(con["effect"], con["sentence"]) for row in block["sensitivity"] if row["unit"] == "deg"
            for con in row["contributions"]]
    best = max(cons, default=(0.0, "no angle sensitivity"))
    return (f"tolerances: feasible fraction {block['feasible_fraction']:.3f} of {block['samples']} samples; "
            f"largest 1 sigma: link {sds['mm']:.3g} mm, angle {sds['deg']:.3g} deg; largest: {best[1]}")


def stochastic_details(res, timing=None) -> dict:
    """JSON-ready details of a stochastic design
    (:class:`softjax.actuator.tolerance.stochastic.StochasticResult`) for recipe.json's
    ``robust_comparison.robust_objective`` (:func:`compare`'s ``details``).

    Parameters
    ----------
    res : StochasticResult
        The design (numbers only).
    timing : softjax.actuator.tolerance.stochastic.Timing, optional
        The seconds its driver measured (:func:`~softjax.actuator.tolerance.stochastic.timed_design`);
        None: no ``timing_s``.

    Returns
    -------
    dict
        ``optimiser`` (what ran), ``batch``, ``steps``, ``learning_rate``, ``schedule``, ``final_rate``
        (of the initial step size at the last step), ``clip_norm``, ``average_from_step`` (the design is
        the mean of the iterates from this step on), ``loss_per_step`` (batch mean of sum r^2, weighted
        mm^2 / deg^2), ``reference_loss``, ``independent_estimate`` {samples, feasible_samples,
        expected_sq_error, standard_error, key}, and with ``timing`` ``timing_s`` {compile, steps,
        estimate}.
    """
    def num(v):
        v = float(v)
        return v if math.isfinite(v) else None

    out = {
        "optimiser": "optax: zero_nans, clip_by_global_norm (gradient / reference loss), adam with the "
                     "schedule; Polyak-Ruppert tail average of the iterates",
        **{k: getattr(res.settings, k) for k in ("batch", "steps", "learning_rate", "schedule", "final_rate",
                                                  "clip_norm", "average_from_step")},
        "loss_per_step": [num(v) for v in res.loss],
        "reference_loss": num(res.reference_loss),
        "independent_estimate": {
            "samples": int(res.eval_samples), "feasible_samples": int(res.eval_feasible),
            "expected_sq_error": num(res.expected_sq_error), "standard_error": num(res.standard_error),
            "key": "jax.random.split(jax.random.PRNGKey(seed), 3)[2] (the steps use [1])",
        },
    }
    if timing is not None:
        out["timing_s"] = {"compile": float(timing.compile), "steps": float(timing.steps),
                           "estimate": float(timing.estimate)}
    return out
