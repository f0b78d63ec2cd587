"""The model contract implemented once (issue 25, goal 4): one signature, one meaning of ``ok``, one eager
path, one options checker, filled labels and captions, the same exports, in all three models.

Parametrised over tube, bending and textile (softjax/core/contract.py documents the contract).
"""

from __future__ import annotations

import ast
import importlib
import inspect
import math
import re
import textwrap
import warnings
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softjax import bending, maps, textile, tube
from softjax.core import contract
from softjax.core.continuation import LimitPoint


class Case(NamedTuple):
    model: object
    params: object
    pressures: tuple  # MPa: ordinary states, and one above the limit or the covered range


CASES = {
    # one 30 deg family: a limit point at 35.4 kPa (found); 50 kPa lies above it
    "tube": Case(tube, tube.make_params((30.0,)), (0.0, 0.01, 0.03, 0.05)),
    # no maximum on the covered range (found False); 1e6 kPa lies above the covered range's end
    "bending": Case(bending, bending.make_params(), (0.0, 0.02, 0.06, 1000.0)),
    # W = 20 mm balloons at 137 kPa (hoop pressure; found); 200 kPa lies above it
    "textile": Case(textile, textile.make_params(width=20.0), (0.0, 0.04, 0.1, 0.2)),
}
IDS = list(CASES)


@pytest.fixture(params=IDS)
def case(request):
    return CASES[request.param]


def _api(m):
    return importlib.import_module(m.__name__ + ".api")


# --------------------------------------------------------------------------------------------
# one signature
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("fn", list(contract.SIGNATURES))
def test_the_contract_functions_have_one_signature(case, fn):
    m = case.model
    params = list(inspect.signature(getattr(m, fn)).parameters.values())
    want = contract.SIGNATURES[fn]
    assert [p.name for p in params[:len(want)]] == [name for name, _ in want], fn
    for p, (name, kind) in zip(params, want):
        if kind == "positional":
            assert p.kind is p.POSITIONAL_OR_KEYWORD and p.default is p.empty, (fn, name)
        else:
            assert p.kind is p.KEYWORD_ONLY and p.default is not p.empty, (fn, name)
    # a model's own extras come after the contract's parameters, keyword-only with defaults
    for p in params[len(want):]:
        assert p.kind is p.KEYWORD_ONLY and p.default is not p.empty, (fn, p.name)
    named = {p.name: p.default for p in params}
    if fn == "solve":
        assert named["y0"] is None and named["limit"] is None
    if fn == "describe":
        assert named["opts"] is None and tuple(named["swept"]) == ()
    else:
        assert named["opts"] == m.Options()  # the defaults, in every model


def test_the_contract_part_is_identical_across_models():
    for fn, want in contract.SIGNATURES.items():
        heads = {name: [(p.name, p.kind) for p in list(inspect.signature(getattr(c.model, fn))
                                                      .parameters.values())[:len(want)]]
                 for name, c in CASES.items()}
        assert heads["tube"] == heads["bending"] == heads["textile"], fn


# --------------------------------------------------------------------------------------------
# one meaning of ok
# --------------------------------------------------------------------------------------------

_solves = {}


def _solve(m, params, p, limit=None):
    key = (m.__name__, limit is None)
    if key not in _solves:
        if limit is None:
            _solves[key] = jax.jit(lambda prm, pp: m.solve(prm, pp))
        else:
            _solves[key] = jax.jit(lambda prm, pp, lp: m.solve(prm, pp, limit=lp))
    args = (params, jnp.asarray(p, float)) + (() if limit is None else (limit,))
    return _solves[key](*args)


def _flags(st):
    return tuple(bool(getattr(st, f)) for f in ("converged", "stable", "admissible", "ok"))


def test_ok_is_the_documented_conjunction_with_a_limit(case):
    m = case.model
    lp = m.limit_pressure(case.params)
    seen = set()
    for p in case.pressures:
        st = _solve(m, case.params, p, lp)
        below = bool(contract.below_limit(lp, p))
        want = bool(contract.ok_flag(st.converged, st.stable, st.admissible, below))
        assert bool(st.ok) == want, (p, _flags(st), below)
        if not bool(lp.found) and p > float(lp.load):
            assert not bool(st.admissible)  # outside the range the search covered
        seen.add(bool(st.ok))
    assert seen == {True, False}  # the cases hold answers and a state past the limit


def test_ok_without_a_limit_is_what_the_solve_knows(case):
    m = case.model
    lp = m.limit_pressure(case.params)
    for p in case.pressures:
        st, st_lim = _solve(m, case.params, p), _solve(m, case.params, p, lp)
        if m is textile:
            # the cold textile solve traces its volume path anyway: the same state as with its limit
            assert _flags(st) == _flags(st_lim), p
        else:
            # no limit search: below_limit is True, ok is the conjunction of the other three flags
            assert bool(st.ok) == bool(st.converged & st.stable & st.admissible), p
    # below the limit (and inside the covered range) the limit changes no flag
    p = case.pressures[1]
    assert _flags(_solve(m, case.params, p)) == _flags(_solve(m, case.params, p, lp)) == (True,) * 4


def test_ramp_states_are_solves_with_the_returned_limit(case):
    m = case.model
    ps = jnp.asarray(case.pressures, float)
    states, lp = m.ramp(case.params, ps)
    for i, p in enumerate(case.pressures):
        assert bool(states.ok[i]) == bool(_solve(m, case.params, p, lp).ok), p


def test_textile_warm_start_with_a_limit():
    # from y0 the caller vouches for the branch, but a given limit still holds: above P_crit not ok
    P20 = CASES["textile"].params
    lp = textile.limit_pressure(P20)
    states, _ = textile.ramp(P20, jnp.array([0.12]))
    y0 = jax.tree_util.tree_map(lambda v: v[0], states)
    near = textile.solve(P20, 0.125, y0=y0, limit=lp)
    assert bool(near.ok) and bool(textile.solve(P20, 0.125, y0=y0).ok)
    above = textile.solve(P20, float(lp.load) * 1.05, y0=y0, limit=lp)
    assert not bool(above.ok) and not bool(contract.below_limit(lp, float(lp.load) * 1.05))


def test_the_tube_p_limit_spelling_is_a_deprecated_alias():
    ONE = CASES["tube"].params
    lp = tube.limit_pressure(ONE)
    for p in (0.02, 0.05):
        with pytest.warns(DeprecationWarning, match=r"solve\(p_limit=\.\.\.\) is deprecated: pass limit="):
            old = tube.solve(ONE, p, p_limit=lp.load)
        bound = LimitPoint(jnp.asarray(True), jnp.nan, lp.load, jnp.full((4,), jnp.nan))
        new = tube.solve(ONE, p, limit=bound)
        assert _flags(old) == _flags(new)
        np.testing.assert_array_equal(np.asarray(old.lambda_z), np.asarray(new.lambda_z))
    assert bool(tube.solve(ONE, 0.02, limit=lp).ok) and not bool(tube.solve(ONE, 0.05, limit=lp).ok)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        tube.solve(ONE, 0.02, limit=lp)  # the new spelling warns nothing


# --------------------------------------------------------------------------------------------
# one eager path
# --------------------------------------------------------------------------------------------


def test_every_state_is_the_one_eager_path(case):
    m = case.model
    hooks = _api(m).EAGER
    assert isinstance(hooks, contract.EagerHooks)
    # the body of state is one call: contract.eager_state(EAGER, params, pressure_kpa, opts, ...)
    fn = ast.parse(textwrap.dedent(inspect.getsource(m.state))).body[0]
    body = [node for node in fn.body
            if not (isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant))]
    assert len(body) == 1 and isinstance(body[0], ast.Return) and isinstance(body[0].value, ast.Call)
    call = body[0].value
    assert call.func.id == "eager_state" and [a.id for a in call.args] == ["EAGER", "params", "pressure_kpa",
                                                                            "opts"]


@pytest.mark.parametrize("bad, message", [
    (-1.0, "pressure_kpa = -1 kPa is outside the allowed range [0, inf) kPa"),
    (float("nan"), "pressure_kpa = nan kPa is not finite; allowed range [0, inf) kPa"),
    (math.inf, "pressure_kpa = inf kPa is not finite; allowed range [0, inf) kPa"),
    ([10.0, 20.0], "pressure_kpa must be a single number (kPa), not a list or array; got [10.0, 20.0]"),
])
def test_a_bad_pressure_is_refused_alike_by_every_model(case, bad, message):
    with pytest.raises(ValueError) as info:
        case.model.state(case.params, bad)
    assert str(info.value) == message


# --------------------------------------------------------------------------------------------
# options defined the same way
# --------------------------------------------------------------------------------------------

BAD_OPTIONS = {
    "tube": [("mode", "bent", r"opts\.mode = 'bent' is not one of \('free'"),
             ("quad", (0, 0), r"opts\.quad = \(0, 0\) is outside the allowed range"),
             ("n_steps", 1, r"opts\.n_steps = 1 is outside the allowed range \[2, inf\) \(an integer\)"),
             ("ri_max_ratio", 0.5, r"opts\.ri_max_ratio = 0\.5 is outside the allowed range \(1, inf\)")],
    "bending": [("cap", "mirror", r"opts\.cap = 'mirror' is not one of \('absolute', 'signed'\)"),
                ("kappa_margin", 0.0, r"opts\.kappa_margin = 0\.0 is outside the allowed range \(0, 1\)"),
                ("n_limit", 2, r"opts\.n_limit = 2 is outside the allowed range \[3, inf\) \(an integer\)")],
    "textile": [("definition", "pv", r"opts\.definition = 'pv' is not one of \('hoop', 'energy'\)"),
                ("n_quad", 2.5,
                 r"opts\.n_quad = 2\.5 is outside the allowed range \[1, inf\) \(an integer\)"),
                ("v_path", (2.0, 1.0, 9), r"opts\.v_path = \(2\.0, 1\.0, 9\) is outside the allowed range"),
                ("twist", "yes", r"opts\.twist = 'yes' is not allowed: True or False")],
}


def test_options_are_checked_by_one_rule_table(case):
    m, name = case.model, case.model.__name__.split(".")[-1]
    api = _api(m)
    options_module = importlib.import_module(m.__name__ + ".options")
    assert m.Options is options_module.Options and api.OPTION_RULES is options_module.OPTION_RULES
    assert {r.field for r in api.OPTION_RULES} <= set(m.Options._fields)
    assert api.check_options(m.Options()) == m.Options() and api.check_options(None) == m.Options()
    for field, value, pattern in BAD_OPTIONS[name]:
        bad = m.Options()._replace(**{field: value})
        with pytest.raises(ValueError, match=pattern):
            m.state(case.params, 10.0, opts=bad)  # refused before any solve
        with pytest.raises(ValueError, match=pattern):
            m.limit_pressure(case.params, opts=bad)  # and by the jitted functions
    with pytest.raises(TypeError, match=rf"opts must be a softjax\.{name}\.Options, got dict"):
        m.state(case.params, 10.0, opts={})
    with pytest.raises(TypeError, match=r"opts\.solver = int is not a softjax\.core\.solver\.SolverOptions"):
        api.check_options(m.Options()._replace(solver=3))


def test_bending_options_stay_importable_from_the_model_module():
    model = importlib.import_module("softjax.bending.model")
    assert model.Options is bending.Options and model.check_options is _api(bending).check_options
    assert model.Quadrature is bending.Quadrature and model.OPTIONS == bending.Options()


# --------------------------------------------------------------------------------------------
# labels and captions from the models: no model names in maps
# --------------------------------------------------------------------------------------------

LABELS = {
    "tube": {"alpha": "fibre angle α from the hoop", "Ri": "inner radius Ri", "wall": "wall thickness",
             "mu": "elastomer shear modulus μ", "E": "fibre modulus E", "fibre_density": "fibre density"},
    "bending": {"alpha": "fibre angle α from the hoop", "Ri": "inner radius Ri", "Ro": "outer radius Ro",
                "mu": "effective modulus μ̄", "phi_bar": "neutral-axis angle φ̄", "E": "fibre modulus E"},
    "textile": {"width": "width W", "length": "length L", "thickness": "thickness T",
                "wale": "wale angle θ of both knits from the axis",
                "top_wale": "top knit's wale angle from the axis",
                "bottom_wale": "bottom knit's wale angle from the axis"},
}


def test_every_sweepable_has_its_axis_label(case):
    m, name = case.model, case.model.__name__.split(".")[-1]
    assert {k: sw.label for k, sw in m.SWEEPABLE.items()} == LABELS[name]
    for k, sw in m.SWEEPABLE.items():
        assert maps.standard._axis_text(m, k) == (f"{sw.label} ({sw.unit or '-'})", sw.unit or "-")


def test_maps_have_no_model_branches():
    src = inspect.getsource(maps.standard)
    assert "AXIS_NAMES" not in src
    assert not re.search(r"""(name|_name\(m\))\s*(==|in)\s*\(?["'](tube|bending|textile)""", src)


DESCRIBE = [
    (tube, tube.make_params((40.0, -40.0)), tube.Options(), ("alpha", "pressure"),
     ["elastomer: Dragon Skin 10, neo-Hookean μ = 85 kPa", "geometry: Ri = 6.35 mm, wall = 2 mm",
      "fibres: Kevlar fibre (E = 31.07 GPa), 2 families at ±α"]),
    (tube, tube.make_params((40.0,)), tube.Options(mode="blocked_twist"), ("Ri", "mu"),
     ["elastomer: μ swept", "geometry: Ri swept, wall = 2 mm",
      "fibres: Kevlar fibre (E = 31.07 GPa), 1 family at +40°", "mode: blocked_twist"]),
    (tube, tube.make_params((30.0, -30.0, 60.0), mu_kpa=50.0, E_mpa=1000.0), None, ("wall", "pressure"),
     ["elastomer: custom elastomer, neo-Hookean μ = 50 kPa", "geometry: Ri = 6.35 mm, wall swept",
      "fibres: custom fibre (E = 1 GPa), 3 families at +30° / -30° / +60°"]),
    (bending, bending.make_params(), bending.Options(), ("alpha", "pressure"),
     ["elastomer (effective): μ̄ = 78 kPa; neutral axis φ̄ = 35°",
      "geometry: Ri = 6.35 mm, Ro = 8.35 mm, wall = 2 mm",
      "fibres: Kevlar fibre (E = 31.07 GPa), 2 families at ±α"]),
    (bending, bending.make_params(mu_limited_kpa=60.0), None, ("Ri", "Ro"),
     ["elastomer (effective): μ̄ = 60 / 78 kPa (strain-limited / extensible); neutral axis φ̄ = 35°",
      "geometry: Ri swept, Ro swept, wall = 2 mm",
      "fibres: Kevlar fibre (E = 31.07 GPa), 2 families at +5° / -5°"]),
    (textile, textile.make_params(), textile.Options(), ("width", "pressure"),
     ["textiles: top Raschel knit 24710 + TPU film, bottom Tricot knit 26210 + TPU film",
      "geometry: W swept, L = 110 mm, T = 0.6 mm", "pressure definition: hoop (as the source)"]),
    (textile, textile.make_params(top_wale_angle=10.0), textile.Options(definition="energy"), ("length",),
     ["textiles: top Raschel knit 24710 + TPU film, bottom Tricot knit 26210 + TPU film",
      "geometry: W = 20 mm, L swept, T = 0.6 mm", "knits' wale from the axis: top = 10°, bottom = 0°",
      "pressure definition: energy, P = dU/dV"]),
    (textile, textile.make_params(), None, ("top_wale", "thickness"),
     ["textiles: top Raschel knit 24710 + TPU film, bottom Tricot knit 26210 + TPU film",
      "geometry: W = 20 mm, L = 110 mm, T swept", "knits' wale from the axis: top swept, bottom = 0°"]),
]


@pytest.mark.parametrize("m, params, opts, swept, want", DESCRIBE,
                         ids=[f"{d[0].__name__.split('.')[-1]}-{'-'.join(d[3])}" for d in DESCRIBE])
def test_describe_gives_the_caption_lines(m, params, opts, swept, want):
    # the texts of the former per-model branches of maps.describe, unchanged (figures and JSON)
    assert m.describe(params, opts=opts, swept=swept) == want
    assert maps.describe(m, params, opts, swept=swept) == want


def test_describe_without_options_or_axes(case):
    lines = case.model.describe(case.params)
    assert lines and all(isinstance(s, str) and s and "swept" not in s for s in lines)


# --------------------------------------------------------------------------------------------
# exports: the contract and a few documented extras
# --------------------------------------------------------------------------------------------

EXTRAS = {
    "tube": {"touch_state", "TouchState", "reference_radii", "MODES", "MAP_CHUNK_STATES"},
    "bending": {"curvature", "bend_angle_deg", "bend_segment", "pressure_for_bend_kpa", "solve_batch",
                "fit_modulus", "BendFit"},
    "textile": {"map_options", "volume_path", "solve_width", "WidthState", "critical_pressure_kpa", "fit_hgo",
                "HGOFit", "SheetData"},
}


def test_packages_export_the_contract_and_documented_extras(case):
    m, name = case.model, case.model.__name__.split(".")[-1]
    assert isinstance(m, contract.Model)
    assert len(m.__all__) == len(set(m.__all__))
    assert set(m.__all__) == set(contract.CONTRACT_NAMES) | EXTRAS[name]
    for n in m.__all__:
        assert hasattr(m, n), n
    for n in EXTRAS[name]:
        assert n in m.__doc__, f"{m.__name__}'s docstring does not document {n}"
    # the names that left __all__ stay importable from the package
    for n in {"tube": ("TubeParams", "TubeState", "TubeResult", "QUAD"),
              "bending": ("BendingParams", "Quadrature", "max_curvature", "pressure_of_curvature", "mu_bar"),
              "textile": ("TextileParams", "untwisted_layout", "bend_per_length", "N_QUAD", "REFERENCE",
                          "make_state", "volume_ratio")}[name]:
        assert hasattr(m, n), n
