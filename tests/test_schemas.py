"""The JSON Schemas of softjax's output files (docs/schemas/*.json, draft 2020-12).

Each schema is itself valid, every ``$ref`` in it resolves, a document with a required key missing or
a value of the wrong type fails it, and every top-level property it lists is named in the file's
section of docs/files.md, which links the schema. The real outputs of the commands are validated in
tests/test_readme.py (the README's command block writes them; :func:`errors` and :func:`broken` are
shared with it); ``layouts.json``, which no README command writes, is built here from a small
hand-made search result by the function ``softjax design --search-layouts`` writes it with.
"""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import pytest
from jsonschema import Draft202012Validator
from referencing import Registry
from referencing.jsonschema import DRAFT202012

ROOT = Path(__file__).resolve().parents[1]
SCHEMA_DIR = ROOT / "docs" / "schemas"
FILES_DOC = ROOT / "docs" / "files.md"

# schema file -> (the documents' "schema" key, the heading of their section in docs/files.md)
DOCUMENTS = {
    "recipe.json": ("softjax.recipe/1", "## `recipe.json`\n"),
    "pipe_crawler_recipe.json": ("softjax.pipe_crawler/1", "## `recipe.json` of a pipe crawler\n"),
    "layouts.json": ("softjax.layouts/1", "## `layouts.csv` and `layouts.json`\n"),
    "gait.json": ("softjax.crawl/1", "## `gait.json`\n"),
    "tolerance.json": ("softjax.tolerance/1", "## `tolerance.json`\n"),
    "glove.json": ("softjax.glove-result/1", "## `glove.json`\n"),
    "targets.json": ("softjax.motion-targets/1", "## `targets.toml` and `targets.json`\n"),
}
SCHEMAS = {p.name: json.loads(p.read_text(encoding="utf-8")) for p in sorted(SCHEMA_DIR.glob("*.json"))}
# the schemas refer to each other by file name ("tolerance.json#/$defs/analysis"), as they lie side by side
REGISTRY = Registry().with_resources((n, DRAFT202012.create_resource(s)) for n, s in SCHEMAS.items())
BY_NAME = {name: f for f, (name, _) in DOCUMENTS.items()}


def validator(schema_file: str) -> Draft202012Validator:
    return Draft202012Validator(SCHEMAS[schema_file], registry=REGISTRY)


def errors(doc: dict, schema_file: str | None = None) -> list[str]:
    """Every way ``doc`` fails its schema (the one its ``schema`` key names, unless given), one line
    each with the key path; [] when it is valid."""
    schema_file = schema_file or BY_NAME[doc["schema"]]
    return [f"{'/'.join(map(str, e.absolute_path)) or '(top level)'}: {e.message}"
            for e in sorted(validator(schema_file).iter_errors(doc), key=lambda e: list(e.absolute_path))]


def broken(doc: dict, schema_file: str) -> dict[str, dict]:
    """Copies of a valid ``doc`` that must fail: a required top-level key removed, the first number
    below the top level replaced by a string, a key the schema does not know added."""
    out = {}
    missing = copy.deepcopy(doc)
    del missing[SCHEMAS[schema_file]["required"][-1]]
    out["missing required key"] = missing

    def first_number(obj, depth=0):
        items = obj.items() if isinstance(obj, dict) else enumerate(obj) if isinstance(obj, list) else ()
        for k, v in items:
            if isinstance(v, float) and depth > 0:
                return obj, k
            hit = first_number(v, depth + 1)
            if hit:
                return hit
        return None

    wrong = copy.deepcopy(doc)
    parent, key = first_number(wrong)
    parent[key] = "not a number"
    out["wrong type"] = wrong
    out["unknown key"] = {**copy.deepcopy(doc), "unknown_key": 1}
    return out


def _refs(obj):
    if isinstance(obj, dict):
        if "$ref" in obj:
            yield obj["$ref"]
        for v in obj.values():
            yield from _refs(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _refs(v)


# ------------------------------------------------------------------------------------------- the schemas
def test_one_schema_per_output_document():
    assert sorted(SCHEMAS) == sorted(DOCUMENTS)


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_schema_is_valid_draft_2020_12_and_closed(name):
    s = SCHEMAS[name]
    assert s["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    Draft202012Validator.check_schema(s)
    assert s["type"] == "object" and s["required"] and s["title"] and s["description"]
    # closed at the top: a key the command does not write is an error
    assert s.get("additionalProperties") is False or s.get("unevaluatedProperties") is False
    assert s["properties"]["schema"]["const"] == DOCUMENTS[name][0]


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_every_ref_resolves(name):
    resolver = REGISTRY.resolver(base_uri=name)
    refs = set(_refs(SCHEMAS[name]))
    for ref in refs:
        resolver.lookup(ref)  # raises on an unknown file or pointer
    assert name != "recipe.json" or "tolerance.json#/$defs/analysis" in refs


UNITS = {"_mm": r"\bmm\b", "_kpa": r"\bkPa\b", "_deg": r"\bdeg", "_s": r"\bs\b|second"}


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_every_property_has_a_type_and_a_description_with_its_unit(name):
    """A key whose name ends in a unit (_mm, _kpa, _deg, _s) says that unit in its description."""
    def walk(s, where):
        for key, sub in s.get("properties", {}).items():
            path = f"{where}.{key}"
            desc = sub.get("description", "")
            assert desc, f"{name}: {path} has no description"
            assert {"type", "const", "enum", "$ref", "anyOf"} & set(sub), f"{name}: {path} has no type"
            for suffix, unit in UNITS.items():
                if key.endswith(suffix) and key != "schema":
                    assert re.search(unit, desc), f"{name}: {path}: no unit ({suffix}) in {desc!r}"
            walk(sub, path)
        for key in ("items", "additionalProperties"):
            if isinstance(s.get(key), dict):
                walk(s[key], f"{where}.{key}")
        for key, sub in s.get("$defs", {}).items():
            walk(sub, f"$defs/{key}")

    walk(SCHEMAS[name], "$")


# --------------------------------------------------------------------------------- the validation bites
def _layouts_document():
    """layouts.json of a small hand-made search (one designed, one pruned candidate), built by the
    function the command writes it with."""
    import numpy as np

    from softjax import __version__
    from softjax.actuator.layout.grammar import Grammar, Layout
    from softjax.actuator.layout.search import Candidate, SearchResult
    from softjax.core.transforms import Var
    from softjax.reports import layout as layout_report

    ds = "Dragon Skin 10"
    designed = Candidate(Layout(((0, 1), (0, 1), (0, 0), (0, 1)), (ds, ds, ds)), 0.0, stage="designed",
                         objective=1.5e-4, status="converged", message="converged",
                         x=np.array([0.7, 22.0]), variables=(Var("alpha[ext1]", "alpha", 0.0, 1.5),
                                                             Var("length[mcp]", "length", 8.0, 30.0)),
                         cost=2, rank=1, pareto=True)
    pruned = Candidate(Layout(((0, 0), (0, 1), (0, 1), (0, 1)), (ds, ds, ds)), 1.5e4,
                       bound_reason="link 1 holds no tube segment", prune_reason="lower bound above the best")
    result = SearchResult([designed, pruned], Grammar(3), n_structures=2,
                          timings={"bounds_s": 0.01, "total_s": 1.0}, n_residuals=28)
    return layout_report.build(result, "designs/index_finger.toml", "default", __version__)


def test_layouts_json_of_a_search_is_valid(tmp_path):
    from softjax.reports import layout as layout_report

    rec = _layouts_document()
    path = layout_report.write_json(rec, tmp_path / "layouts.json")
    doc = json.loads(path.read_text())
    assert errors(doc) == []
    assert doc["table"][1]["rank"] is None and doc["table"][1]["objective"] is None


def test_a_broken_document_fails_its_schema():
    doc = json.loads(json.dumps(_layouts_document()))
    for what, bad in broken(doc, "layouts.json").items():
        assert errors(bad), f"a document with a {what} passed"
    bad = copy.deepcopy(doc)
    del bad["chosen"]["stage"]  # a required key, one level down
    bad["candidates"] = "2"  # an integer as a string
    bad["table"][0]["stage"] = "finished"  # not one of the stages
    found = "\n".join(errors(bad))
    for needle in ("chosen: 'stage' is a required property", "candidates: '2' is not of type 'integer'",
                   "table/0/stage: 'finished' is not one of"):
        assert needle in found, found


def test_a_shared_block_is_closed_where_it_is_used():
    """recipe.json's tolerance block is tolerance.json's $defs/analysis (open there), closed by
    unevaluatedProperties in both documents (additionalProperties does not see through a $ref)."""
    tol = SCHEMAS["tolerance.json"]
    assert tol["$ref"] == "#/$defs/analysis" and tol["unevaluatedProperties"] is False
    assert "additionalProperties" not in tol["$defs"]["analysis"]
    block = SCHEMAS["recipe.json"]["properties"]["tolerance"]
    assert block["$ref"] == "tolerance.json#/$defs/analysis" and block["unevaluatedProperties"] is False


# ------------------------------------------------------------------------ in step with docs/files.md
def _section(heading: str) -> str:
    text = FILES_DOC.read_text(encoding="utf-8")
    a = text.index(heading)
    b = text.find("\n## ", a + len(heading))
    return text[a:] if b < 0 else text[a:b]


def _named(section: str) -> set[str]:
    """Every identifier inside the section's inline code spans (`name`, `{a, b, c}`)."""
    prose = re.sub(r"```.*?```", "", section, flags=re.S)
    spans = re.findall(r"`([^`]+)`", prose)
    return {w for span in spans for w in re.findall(r"[A-Za-z_][A-Za-z0-9_]*", span)}


@pytest.mark.parametrize("name", sorted(DOCUMENTS))
def test_files_md_names_every_top_level_property_and_links_the_schema(name):
    s = SCHEMAS[name]
    props = set(s["properties"])
    if "$ref" in s:  # tolerance.json: the fields of the block it shares with recipe.json
        props |= set(REGISTRY.resolver(base_uri=name).lookup(s["$ref"]).contents["properties"])
    heading = DOCUMENTS[name][1]
    section = _section(heading)
    missing = sorted(props - _named(section))
    assert not missing, f"docs/files.md, section {heading.strip()}: {missing} not named"
    assert f"(schemas/{name})" in section, f"docs/files.md, section {heading.strip()}: no link to its schema"
    assert f"`{DOCUMENTS[name][0]}`" in section
    assert f"(schemas/{name})" in _section("## JSON Schemas\n")
