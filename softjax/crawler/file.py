"""The pipe-crawler file (TOML, ``kind = "pipe_crawler"``): the pipe, materials, optimiser settings, the
segments with their roles and operating pressures, and the optional ``[gait]`` table, read and checked
(:func:`load`; every error names the file, the key and the value and its allowed range). The segments'
design is :mod:`softjax.crawler.segments`, the gait :mod:`softjax.crawler.plan`.
"""

from __future__ import annotations

from dataclasses import dataclass

from softjax.actuator.designfile import check_keys, read_toml
from softjax.core import defaults
from softjax.core.errors import DesignFileError
from softjax.io.toml import check_in_range, check_schema
from softjax.materials import get_material

KIND = "pipe_crawler"
ROLES = ("anchor", "extender", "rotator")


@dataclass(frozen=True)
class CrawlerSegment:
    """One crawler segment (user units: kPa, mm, deg)."""

    name: str
    role: str
    pressure_kpa: float
    length_mm: float
    alpha_deg: float
    alpha_bounds_deg: tuple[float, float]
    wall_bounds_mm: tuple[float, float] | None = None
    twist_deg: float | None = None
    contact_pressure_kpa: float | None = None


@dataclass(frozen=True)
class Gait:
    """The ``[gait]`` table of a crawler file (:mod:`softjax.crawler.gait`; user units).

    friction: anchor-wall Coulomb coefficient (-); load_n: resistance of the front end, N;
    pipe_length_mm: the pipe to traverse, mm; cycles: cycles drawn and animated; contact_fraction:
    share of an anchor's deformed length on the wall; min_grip_margin: the gait design's requirement
    F_hold / F_blocked - 1 >= it; objective: "segments" (each segment on its own, ``softjax design``)
    or "gait" (``softjax crawl`` optimises the gait from the file's values).
    """

    friction: float = 0.5
    load_n: float = 0.0
    pipe_length_mm: float = 300.0
    cycles: int = 3
    contact_fraction: float = 1.0
    min_grip_margin: float = 0.2
    objective: str = "segments"


@dataclass(frozen=True)
class Crawler:
    path: str
    name: str
    description: str
    pipe_diameter_mm: float
    clearance_mm: float
    Ri_mm: float
    wall_mm: float
    elastomer: str
    fibre: str
    segments: tuple[CrawlerSegment, ...]
    max_iter: int = 60
    starts: int = 3
    seed: int = 0
    gait: Gait | None = None


TOP = {
    "kind": ("str", True),
    "schema": ("str", False),
    "name": ("str", True),
    "description": ("str", False),
    "pipe_diameter_mm": ("num", True),
    "clearance_mm": ("num", False),
    "materials": ("table", True),
    "optimiser": ("table", False),
    "segments": ("array", True),
    "gait": ("table", False),
}
GAIT = {"friction": ("num", False), "load_n": ("num", False), "pipe_length_mm": ("num", False),
        "cycles": ("int", False), "contact_fraction": ("num", False), "min_grip_margin": ("num", False),
        "objective": ("str", False)}
OBJECTIVES = ("segments", "gait")
MATS = {"elastomer": ("str", True), "fibre": ("str", True), "Ri_mm": ("num", True), "wall_mm": ("num", True)}
OPT = {"starts": ("int", False), "max_iter": ("int", False), "seed": ("int", False)}
SEG = {
    "name": ("str", True),
    "role": ("str", True),
    "pressure_kpa": ("num", True),
    "length_mm": ("num", True),
    "alpha_deg": ("num", True),
    "alpha_bounds_deg": ("pair", True),
    "wall_bounds_mm": ("pair", False),
    "twist_deg": ("num", False),
    "contact_pressure_kpa": ("num", False),
}
ONLY = {"twist_deg": "rotator", "contact_pressure_kpa": "anchor"}


def _err(path, key, msg):
    raise DesignFileError(f"{path}: key '{key}' {msg}")


def load(path) -> Crawler:
    """Parse and validate a pipe-crawler file (``kind = "pipe_crawler"``).

    Parameters
    ----------
    path : str or os.PathLike
        The file (TOML, schema ``"softjax.pipe_crawler/1"``). Allowed ranges (user units):
        ``pipe_diameter_mm`` (0, 1000]; ``clearance_mm`` [0, D/2); ``materials.Ri_mm``, ``wall_mm``
        (0, 100]; per segment ``pressure_kpa`` (0, 1e4], ``length_mm`` (0, 1000], ``alpha_bounds_deg``
        within (0, 90] with ``alpha_deg`` inside, ``wall_bounds_mm`` within (0, 100] (the tube must
        fit into the pipe at rest), ``twist_deg`` [-360, 360], ``contact_pressure_kpa`` [0, P);
        ``optimiser.starts`` [1, 1000], ``max_iter`` [1, 1e6], ``seed`` >= 0; the optional ``[gait]``
        table (:class:`Gait`): ``friction`` [0, 10], ``load_n`` [0, 1e6] N, ``pipe_length_mm``
        (0, 1e5], ``cycles`` [1, 1000], ``contact_fraction`` (0, 1], ``min_grip_margin`` [-1, 100],
        ``objective`` "segments" or "gait".

    Returns
    -------
    Crawler
        User units (mm, kPa, deg).

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    DesignFileError
        Naming the file, the key and the value: unknown / missing keys, wrong units, text, booleans,
        lists or non-finite numbers where numbers belong, values outside their range, a tube that
        does not fit into the pipe at rest, an unsupported schema.
    """
    d = read_toml(path, "pipe-crawler file")
    path = str(path)
    check_keys(path, "", d, TOP)
    if d["kind"] != KIND:
        _err(path, "kind", f"= {d['kind']!r}; a pipe-crawler file has kind = {KIND!r}")
    check_schema(path, d, ("softjax.pipe_crawler/1",))
    check_keys(path, "materials", d["materials"], MATS)
    m = d["materials"]
    for k, law in (("elastomer", "neo-hookean"), ("fibre", "linear fibre")):
        try:
            get_material(m[k], law=law)
        except ValueError as exc:
            raise DesignFileError(f"{path}: key 'materials.{k}': {exc}") from exc
    check_in_range(path, "pipe_diameter_mm", d["pipe_diameter_mm"], 0.0, defaults.MAX_LENGTH_MM, "mm", False)
    R = 0.5 * float(d["pipe_diameter_mm"])
    for k in ("Ri_mm", "wall_mm"):
        check_in_range(path, f"materials.{k}", m[k], 0.0, 100.0, "mm", lo_inc=False)
    clearance = float(d.get("clearance_mm", 0.5))
    check_in_range(path, "clearance_mm", clearance, 0.0, R, "mm", hi_inc=False)
    op = d.get("optimiser", {})
    check_keys(path, "optimiser", op, OPT)
    for k, hi in (("starts", 1000), ("max_iter", 1_000_000), ("seed", 2**63 - 1)):
        if k in op:
            check_in_range(path, f"optimiser.{k}", op[k], 0 if k == "seed" else 1, hi)
    segs, names = [], set()
    for i, s in enumerate(d["segments"]):
        key = f"segments[{i}]"
        check_keys(path, key, s, SEG)
        if s["role"] not in ROLES:
            _err(path, f"{key}.role", f"= {s['role']!r}; allowed: {', '.join(ROLES)}")
        if s["name"] in names:
            _err(path, f"{key}.name", f"= {s['name']!r} is used twice")
        names.add(s["name"])
        if s["role"] == "rotator" and "twist_deg" not in s:
            raise DesignFileError(f"{path}: missing key '{key}.twist_deg' (a rotator turns the prongs by it)")
        for k, role in ONLY.items():
            if k in s and s["role"] != role:
                _err(path, f"{key}.{k}", f"applies to a {role} only (this segment is a {s['role']})")
        check_in_range(path, f"{key}.pressure_kpa", s["pressure_kpa"], 0.0, 1e4, "kPa", lo_inc=False)
        check_in_range(path, f"{key}.length_mm", s["length_mm"], 0.0, defaults.MAX_LENGTH_MM, "mm", False)
        lo, hi = s["alpha_bounds_deg"]
        check_in_range(path, f"{key}.alpha_bounds_deg", [lo, hi], 0.0, 90.0, "deg", lo_inc=False)
        check_in_range(path, f"{key}.alpha_deg", s["alpha_deg"], lo, hi, "deg")
        if "twist_deg" in s:
            check_in_range(path, f"{key}.twist_deg", s["twist_deg"], -360.0, 360.0, "deg")
        if "wall_bounds_mm" in s:
            check_in_range(path, f"{key}.wall_bounds_mm", s["wall_bounds_mm"], 0.0, 100.0, "mm", False)
        walls = s.get("wall_bounds_mm", [m["wall_mm"], m["wall_mm"]])
        if walls[0] <= 0 or m["Ri_mm"] + walls[1] + defaults.FIBRE_LAYER_MM >= R:
            k = f"{key}.wall_bounds_mm" if "wall_bounds_mm" in s else "materials.wall_mm"
            _err(
                path,
                k,
                f"= {walls}: needs 0 < wall and the tube (Ri {m['Ri_mm']:g} mm + wall) to fit into "
                f"the pipe at rest (outer radius < {R:g} mm)",
            )
        pc = s.get("contact_pressure_kpa", 5.0 if s["role"] == "anchor" else None)
        if pc is not None and not 0 <= pc < s["pressure_kpa"]:
            _err(
                path,
                f"{key}.contact_pressure_kpa",
                f"= {pc} must lie in [0, pressure_kpa = {s['pressure_kpa']})",
            )
        segs.append(
            CrawlerSegment(
                s["name"],
                s["role"],
                float(s["pressure_kpa"]),
                float(s["length_mm"]),
                float(s["alpha_deg"]),
                tuple(map(float, s["alpha_bounds_deg"])),
                tuple(map(float, s["wall_bounds_mm"])) if "wall_bounds_mm" in s else None,
                None if s.get("twist_deg") is None else float(s["twist_deg"]),
                None if pc is None else float(pc),
            )
        )
    return Crawler(
        path,
        d["name"],
        d.get("description", ""),
        2.0 * R,
        clearance,
        float(m["Ri_mm"]),
        float(m["wall_mm"]),
        m["elastomer"],
        m["fibre"],
        tuple(segs),
        op.get("max_iter", 60),
        op.get("starts", 3),
        op.get("seed", 0),
        _gait(path, d["gait"]) if "gait" in d else None,
    )


def _gait(path, g) -> Gait:
    """The validated ``[gait]`` table (ranges in :func:`load`)."""
    check_keys(path, "gait", g, GAIT)
    for k, lo, hi, lo_inc, unit in (("friction", 0.0, 10.0, True, ""), ("load_n", 0.0, 1e6, True, "N"),
                                    ("pipe_length_mm", 0.0, 1e5, False, "mm"), ("cycles", 1, 1000, True, ""),
                                    ("contact_fraction", 0.0, 1.0, False, ""),
                                    ("min_grip_margin", -1.0, 100.0, True, "")):
        if k in g:
            check_in_range(path, f"gait.{k}", g[k], lo, hi, unit, lo_inc=lo_inc)
    if g.get("objective", "segments") not in OBJECTIVES:
        _err(path, "gait.objective", f"= {g['objective']!r}; allowed: {', '.join(OBJECTIVES)}")
    conv = {"cycles": int, "objective": str}
    return Gait(**{k: conv.get(k, float)(v) for k, v in g.items()})
