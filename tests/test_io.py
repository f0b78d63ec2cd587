"""Result files are complete or absent."""

import json
import re

import pytest

from softjax.io import jsonio as _io


def test_write_json_roundtrip_and_creates_folder(tmp_path):
    p = _io.write_json({"x": [1.5, 2.0], "unit": "mm"}, tmp_path / "a" / "r.json")
    assert json.loads(p.read_text()) == {"x": [1.5, 2.0], "unit": "mm"}


def test_failed_serialisation_leaves_nothing_and_keeps_old_file(tmp_path):
    p = _io.write_json({"v": 1}, tmp_path / "r.json")
    with pytest.raises(TypeError):
        _io.write_json({"v": object()}, p)
    assert json.loads(p.read_text()) == {"v": 1}  # the previous complete file is untouched
    assert sorted(f.name for f in tmp_path.iterdir()) == ["r.json"]  # no temporary left behind


@pytest.mark.parametrize("bad, key", [
    ({"configurations": [{"pressure_kpa": 20.0}, {"pressure_kpa": float("nan")}]},
     "configurations[1].pressure_kpa"),
    ({"solver": {"history": [[1, 2.0, float("inf")]]}}, "solver.history[0][2]"),
    ([1.0, -float("inf")], "[1]"),
])
def test_nan_and_inf_are_refused_naming_the_key_and_nothing_is_written(tmp_path, bad, key):
    p = _io.write_json({"v": 1}, tmp_path / "r.json")
    with pytest.raises(ValueError, match=re.escape(f"key '{key}'")) as exc:
        _io.write_json(bad, p)
    assert "NaN or infinity" in str(exc.value) and str(p) in str(exc.value)
    assert json.loads(p.read_text()) == {"v": 1}
    with pytest.raises(ValueError):
        _io.write_json(bad, tmp_path / "new" / "r.json")
    assert sorted(f.name for f in tmp_path.iterdir()) == ["r.json"]  # no folder, no temporary file


def test_written_file_is_standard_json(tmp_path):
    p = _io.write_json({"a": [0.1, 1e300, -0.0], "b": None, "c": True}, tmp_path / "r.json")
    assert "NaN" not in p.read_text() and "Infinity" not in p.read_text()
    assert json.loads(p.read_text(), parse_constant=lambda c: pytest.fail(c)) == {"a": [0.1, 1e300, -0.0],
                                                                                  "b": None, "c": True}


def test_bounded_cache_adopts_entries_of_an_unbounded_one(tmp_path):
    """A cache folder filled without the bound (no KEY-atime files) stays writable once softjax bounds it:
    every entry gets its access-time file, and JAX's LRU cache can then evict and write."""
    lru = pytest.importorskip("jax._src.lru_cache")
    from softjax.core import cache

    (tmp_path / "old-cache").write_bytes(b"x" * 100)  # an entry written by an unbounded cache
    assert cache._adopt_unbounded_entries(str(tmp_path)) == 1
    assert (tmp_path / "old-atime").exists()
    assert cache._adopt_unbounded_entries(str(tmp_path)) == 0  # idempotent
    c = lru.LRUCache(str(tmp_path), max_size=150)
    c.put("new", b"y" * 100)  # evicts the old entry by its access time; raised FileNotFoundError before
    assert c.get("new") == b"y" * 100 and c.get("old") is None
