"""TOML input files (design, glove and pipe-crawler files): reading and the checks every key gets.

One validator for every file kind, so that a bad value reads the same wherever it is written. Every
error is a :class:`softjax.core.errors.DesignFileError` whose message names the file, the key
(``segments[2].alpha_deg``, ``targets.link_lengths_mm[1][0]``) and the value:

* bytes that are not UTF-8, a path that is a directory or cannot be read, and TOML syntax errors
  (with line and column) name the file; a missing file is a ``FileNotFoundError`` naming it;
* unknown keys are refused, a known key written with another unit (``length_cm``) is reported as a
  wrong unit, required keys must be present;
* numbers: booleans and text are not numbers, a list is not a number and a number is not a list,
  matrices are rectangular, every number is finite, every number lies in its physical range (the
  checks are written ``not (lo <= v <= hi)``, which refuses NaN);
* ``schema`` must be one of the versions the loader supports.

Python 3.11+ parses with the standard library's ``tomllib``; Python 3.10 with ``tomli`` (the same
parser, a conditional dependency in pyproject.toml).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import NamedTuple

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser, packaged as tomli
    import tomli as tomllib

from softjax.core.errors import DesignFileError

__all__ = [
    "UNIT_TOKENS",
    "Key",
    "tomllib",
    "read_toml",
    "check_keys",
    "check_schema",
    "check_in_range",
    "check_type",
]

UNIT_TOKENS = {
    "m",
    "cm",
    "mm",
    "um",
    "in",
    "inch",
    "pa",
    "kpa",
    "mpa",
    "bar",
    "psi",
    "rad",
    "deg",
    "degree",
    "degrees",
    "n",
    "gpa",
}
"""Unit suffixes recognised in key names (``length_cm``): a known key with another unit is a wrong unit."""

TYPES = ("num", "int", "str", "bool", "pair", "list", "matrix", "table", "array", "strlist")


class Key(NamedTuple):
    """The specification of one key of a table.

    ``type``: ``"num"`` (a finite number), ``"int"``, ``"str"``, ``"bool"``, ``"pair"`` ([lo, hi],
    lo < hi), ``"list"`` (numbers), ``"matrix"`` (a non-empty rectangular list of lists of numbers),
    ``"table"``, ``"array"`` (an array of tables ``[[...]]``), ``"strlist"`` (strings). ``required``:
    must be present. ``lo``, ``hi``, ``unit``, ``lo_inc``, ``hi_inc``: the allowed range of every
    number the key holds (``num``, ``int``, ``pair``, ``list``, ``matrix``), in the key's unit. A
    plain tuple ``(type, required)`` is accepted wherever a Key is.
    """

    type: str
    required: bool = False
    lo: float = -math.inf
    hi: float = math.inf
    unit: str = ""
    lo_inc: bool = True
    hi_inc: bool = True


def read_toml(path, what: str = "design file") -> dict:
    """Read and parse a TOML file.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    what : str
        What the file is, for the messages (``"design file"``, ``"glove file"``).

    Returns
    -------
    dict
        The parsed tables.

    Raises
    ------
    FileNotFoundError
        ``path`` does not exist (the message names it).
    DesignFileError
        ``path`` is a directory or cannot be read, its bytes are not UTF-8, or it is not valid TOML
        (with line and column); the message names the file.
    """
    p = Path(path)
    if p.is_dir():
        raise DesignFileError(f"{p}: is a directory, not a {what} (give the path of a .toml file)")
    if not p.exists():
        raise FileNotFoundError(f"{what} {p} not found")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise DesignFileError(f"{p}: cannot read the {what}: {exc.strerror or exc}") from exc
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise DesignFileError(
            f"{p}: not a UTF-8 text file: byte 0x{data[exc.start]:02x} at line {line}, column {col} "
            f"(byte offset {exc.start}) is not UTF-8; save the {what} as UTF-8"
        ) from exc
    if text.startswith("\ufeff"):  # a byte-order mark some editors write: not TOML, but harmless
        text = text[1:]
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        where = ""
        lineno, colno = getattr(exc, "lineno", None), getattr(exc, "colno", None)
        if lineno is not None and "line" not in str(exc):
            where = f" at line {lineno}, column {colno}"
        raise DesignFileError(f"{p}: not valid TOML{where}: {exc}") from exc


def _split_unit(key: str):
    if "_" not in key:
        return key, None
    base, unit = key.rsplit("_", 1)
    return base, unit.lower()


def check_keys(path, where: str, table, spec: dict):
    """Check one table: unknown keys, wrong units, missing required keys, value types and ranges.

    Parameters
    ----------
    path : str
        The file, for the messages.
    where : str
        The table's key (``"materials"``, ``"segments[2]"``; ``""`` for the top level).
    table : dict
        The parsed table.
    spec : dict[str, Key or tuple]
        Allowed keys and their :class:`Key` specification.

    Raises
    ------
    DesignFileError
        Naming the file, ``where.key`` and the value.
    """
    if not isinstance(table, dict):
        raise DesignFileError(f"{path}: '{where}' must be a table, got {_describe(table)}")
    pre = f"{where}." if where else ""
    for key in table:
        if key in spec:
            continue
        base, unit = _split_unit(key)
        for known in spec:
            kb, ku = _split_unit(known)
            if base == kb and unit in UNIT_TOKENS and ku in UNIT_TOKENS:
                raise DesignFileError(
                    f"{path}: key '{pre}{key}' has the wrong unit '{unit}': design files "
                    f"use {ku} (write '{known}')"
                )
        raise DesignFileError(f"{path}: unknown key '{pre}{key}'; allowed keys: {', '.join(spec)}")
    for key, entry in spec.items():
        k = Key(*entry)
        if key not in table:
            if k.required:
                raise DesignFileError(f"{path}: missing key '{pre}{key}'")
            continue
        check_type(path, pre + key, table[key], k)


def check_schema(path, d: dict, supported: tuple, required: bool = False):
    """Refuse a ``schema`` string that is not one of ``supported``.

    Parameters
    ----------
    path : str
        The file, for the messages.
    d : dict
        The parsed top-level table.
    supported : tuple of str
        The schema versions the loader reads (e.g. ``("softjax.actuator/1",)``).
    required : bool
        Whether a file without ``schema`` is refused.

    Raises
    ------
    DesignFileError
        Naming the file, the key ``schema``, the value and the supported versions.
    """
    if "schema" not in d:
        if required:
            raise DesignFileError(f"{path}: missing key 'schema' (supported: {', '.join(supported)})")
        return
    s = d["schema"]
    if not isinstance(s, str) or s not in supported:
        raise DesignFileError(
            f"{path}: key 'schema' = {_describe(s, bare=True)} is not a supported version; "
            f"supported: {', '.join(repr(x) for x in supported)}"
        )


def _show(v) -> str:
    if isinstance(v, float):
        return format(v, ".12g")
    return repr(v)


def _describe(v, bare: bool = False) -> str:
    """How a TOML value reads in a message (booleans as TOML writes them)."""
    if isinstance(v, bool):
        return ("" if bare else "the boolean ") + ("true" if v else "false")
    if isinstance(v, str):
        return ("" if bare else "the text ") + repr(v)
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list):
        return ("" if bare else "the list ") + _show_list(v)
    if isinstance(v, (int, float)):
        return _show(v)
    return f"{type(v).__name__} {v!s}"


def _show_list(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_show_list(x) for x in v) + "]"
    return _describe(v, bare=True)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _interval(lo, hi, lo_inc, hi_inc) -> str:
    left = "[" if lo_inc and math.isfinite(lo) else "("
    right = "]" if hi_inc and math.isfinite(hi) else ")"
    return f"{left}{lo:g}, {hi:g}{right}"


def _number(path, key, v, k: Key, integer: bool = False):
    """One number: type, finiteness, range."""
    u = f" {k.unit}" if k.unit else ""
    want = "an integer" if integer else "a finite number"
    if isinstance(v, list):
        raise DesignFileError(f"{path}: key '{key}' must be {want}{u}, not a list; got {_describe(v)}")
    if integer:
        if isinstance(v, bool) or not isinstance(v, int):
            raise DesignFileError(f"{path}: key '{key}' must be {want}, got {_describe(v)}")
    elif not _is_number(v) or not math.isfinite(v):
        raise DesignFileError(f"{path}: key '{key}' must be {want}{u}, got {_describe(v)}")
    check_in_range(path, key, v, k.lo, k.hi, k.unit, k.lo_inc, k.hi_inc)


def check_in_range(path, key: str, v, lo=-math.inf, hi=math.inf, unit: str = "", lo_inc=True, hi_inc=True):
    """Refuse a number, or any entry of a (nested) list of numbers, outside an interval (NaN-safe).

    Parameters
    ----------
    path : str
        The file, for the messages.
    key : str
        The key (entries of a list are named ``key[i]``, of a matrix ``key[i][j]``).
    v : float or list
        The value(s), already type-checked, in ``unit``.
    lo, hi : float
        The interval's ends; ``lo_inc``, ``hi_inc``: whether they belong to it.
    unit : str
        The unit, for the message.

    Raises
    ------
    DesignFileError
        ``"<file>: key '<key>' = <v> <unit> is outside the allowed range [lo, hi] <unit>"``.
    """
    if isinstance(v, (list, tuple)):
        for i, x in enumerate(v):
            check_in_range(path, f"{key}[{i}]", x, lo, hi, unit, lo_inc, hi_inc)
        return
    x = float(v)
    ok = (lo <= x if lo_inc else lo < x) and (x <= hi if hi_inc else x < hi)
    if not ok:  # also every NaN
        u = f" {unit}" if unit else ""
        raise DesignFileError(
            f"{path}: key '{key}' = {_show(v)}{u} is outside the allowed range "
            f"{_interval(lo, hi, lo_inc, hi_inc)}{u}"
        )


def check_type(path, key: str, v, spec):
    """Check one value against its :class:`Key` (type, shape, finiteness, range).

    Parameters
    ----------
    path : str
        The file, for the messages.
    key : str
        The full key (``"bounds.alpha_deg"``).
    v : object
        The parsed value.
    spec : Key or tuple
        Its specification.

    Raises
    ------
    DesignFileError
        Naming the file, the key (with the index of a bad entry) and the value.
    """
    k = Key(*spec)
    typ = k.type
    if typ not in TYPES:
        raise ValueError(f"unknown key type {typ!r}")
    u = f" {k.unit}" if k.unit else ""
    if typ in ("num", "int"):
        _number(path, key, v, k, integer=typ == "int")
    elif typ == "str":
        if not isinstance(v, str):
            raise DesignFileError(f"{path}: key '{key}' must be a string, got {_describe(v)}")
    elif typ == "bool":
        if not isinstance(v, bool):
            raise DesignFileError(f"{path}: key '{key}' must be true or false, got {_describe(v)}")
    elif typ == "table":
        if not isinstance(v, dict):
            raise DesignFileError(f"{path}: key '{key}' must be a table, got {_describe(v)}")
    elif typ == "array":
        if not (isinstance(v, list) and v and all(isinstance(x, dict) for x in v)):
            raise DesignFileError(
                f"{path}: key '{key}' must be an array of tables ([[...]]), got {_describe(v)}"
            )
    elif typ == "strlist":
        if not (isinstance(v, list) and all(isinstance(x, str) for x in v)):
            raise DesignFileError(f"{path}: key '{key}' must be a list of strings, got {_describe(v)}")
    elif typ == "pair":
        if not (isinstance(v, list) and len(v) == 2):
            raise DesignFileError(
                f"{path}: key '{key}' must be a pair [lo, hi] of finite numbers with lo < hi{u}, "
                f"got {_describe(v)}"
            )
        for i, x in enumerate(v):
            _number(path, f"{key}[{i}]", x, k)
        if not v[0] < v[1]:
            raise DesignFileError(
                f"{path}: key '{key}' = {_show_list(v)}{u} must be a pair [lo, hi] of finite numbers "
                "with lo < hi"
            )
    elif typ == "list":
        if not isinstance(v, list):
            raise DesignFileError(f"{path}: key '{key}' must be a list of numbers{u}, got {_describe(v)}")
        for i, x in enumerate(v):
            _number(path, f"{key}[{i}]", x, k)
    elif typ == "matrix":
        if not (isinstance(v, list) and v and all(isinstance(row, list) for row in v)):
            raise DesignFileError(
                f"{path}: key '{key}' must be a list of equally long lists of numbers (one per "
                f"configuration){u}, got {_describe(v)}"
            )
        lengths = [len(row) for row in v]
        if len(set(lengths)) != 1 or lengths[0] == 0:
            raise DesignFileError(
                f"{path}: key '{key}' must be a list of equally long, non-empty lists of numbers (one "
                f"per configuration), got rows of lengths {', '.join(map(str, lengths))}"
            )
        for i, row in enumerate(v):
            for j, x in enumerate(row):
                _number(path, f"{key}[{i}][{j}]", x, k)
