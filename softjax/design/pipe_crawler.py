"""The pipe crawler of the source's chapter 3: four fibre-reinforced segments pressurised one at a time.

Roles (each segment designed on its own, at its own pressure, by the same exact-gradient machinery:
residuals through :func:`softjax.tube.solve` with implicit derivatives, trust-region LM):

* ``anchor``: must press on the pipe wall, outer radius ro = D_pipe / 2 at its pressure, while
  extending as little as possible: residuals ``(ro - D/2) / 0.01 mm`` and ``(lambda_z - 1) / 1 %``;
* ``extender``: the largest stroke ``(lambda_z - 1) l0`` at its pressure while staying clear of the wall
  (ro <= D/2 - clearance): residuals ``10 mm / stroke`` and a one-sided wall penalty;
* ``rotator`` (front segment, one fibre family): extends and twists, turning the two prongs by
  ``twist_deg``: residual ``(tau lambda_z l0 - twist) / 0.1 deg``.

Variables: the fibre angle (and, with ``wall_bounds_mm``, the wall thickness) in the transforms of
:mod:`.transforms`. A state off the loaded branch (a limit point) is replaced by a large penalty; the
result reports the limit pressure (:func:`softjax.tube.limit_pressure`) so "below the limit" is checked.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from ..errors import DesignFileError
from .designfile import check_keys, read_toml
from .optimise import levenberg_marquardt
from .transforms import Var, to_bounded, to_unconstrained

ROLES = ("anchor", "extender", "rotator")
PENALTY = 1.0e3


@dataclass(frozen=True)
class CrawlerSegment:
    """One crawler segment (user units)."""

    name: str
    role: str
    pressure_kpa: float
    length_mm: float
    alpha_deg: float
    alpha_bounds_deg: tuple[float, float]
    wall_bounds_mm: tuple[float, float] | None = None
    twist_deg: float | None = None


@dataclass(frozen=True)
class Crawler:
    path: str
    name: str
    pipe_diameter_mm: float
    clearance_mm: float
    Ri_mm: float
    wall_mm: float
    elastomer: str
    fibre: str
    segments: tuple[CrawlerSegment, ...]


TOP = {
    "schema": ("str", False),
    "name": ("str", True),
    "description": ("str", False),
    "pipe_diameter_mm": ("num", True),
    "clearance_mm": ("num", False),
    "materials": ("table", True),
    "segments": ("array", True),
}
MATS = {"elastomer": ("str", True), "fibre": ("str", True), "Ri_mm": ("num", True), "wall_mm": ("num", True)}
SEG = {
    "name": ("str", True),
    "role": ("str", True),
    "pressure_kpa": ("num", True),
    "length_mm": ("num", True),
    "alpha_deg": ("num", True),
    "alpha_bounds_deg": ("pair", True),
    "wall_bounds_mm": ("pair", False),
    "twist_deg": ("num", False),
}


def load(path) -> Crawler:
    """Parse and validate designs/pipe_crawler.toml-style files (DesignFileError naming file and key)."""
    d = read_toml(path)
    path = str(path)
    check_keys(path, "", d, TOP)
    check_keys(path, "materials", d["materials"], MATS)
    segs = []
    for i, s in enumerate(d["segments"]):
        key = f"segments[{i}]"
        check_keys(path, key, s, SEG)
        if s["role"] not in ROLES:
            raise DesignFileError(f"{path}: key '{key}.role' = {s['role']!r}; allowed: {', '.join(ROLES)}")
        if s["role"] == "rotator" and "twist_deg" not in s:
            raise DesignFileError(f"{path}: missing key '{key}.twist_deg' (a rotator turns the prongs by it)")
        lo, hi = s["alpha_bounds_deg"]
        if not lo <= s["alpha_deg"] <= hi:
            raise DesignFileError(f"{path}: key '{key}.alpha_deg' = {s['alpha_deg']} is outside [{lo}, {hi}]")
        segs.append(
            CrawlerSegment(
                s["name"],
                s["role"],
                float(s["pressure_kpa"]),
                float(s["length_mm"]),
                float(s["alpha_deg"]),
                tuple(s["alpha_bounds_deg"]),
                tuple(s["wall_bounds_mm"]) if "wall_bounds_mm" in s else None,
                s.get("twist_deg"),
            )
        )
    m = d["materials"]
    return Crawler(
        path,
        d["name"],
        float(d["pipe_diameter_mm"]),
        float(d.get("clearance_mm", 0.5)),
        float(m["Ri_mm"]),
        float(m["wall_mm"]),
        m["elastomer"],
        m["fibre"],
        tuple(segs),
    )


class SegmentProblem:
    """Residuals of one crawler segment in unconstrained variables (duck-types Problem for the LM)."""

    def __init__(self, crawler: Crawler, seg: CrawlerSegment):
        from .. import tube

        self.tube, self.c, self.s = tube, crawler, seg
        fam = (seg.alpha_deg,) if seg.role == "rotator" else (seg.alpha_deg, -seg.alpha_deg)
        self.base = tube.make_params(
            alpha_deg=fam,
            Ri=crawler.Ri_mm,
            wall=crawler.wall_mm,
            elastomer=crawler.elastomer,
            fibre=crawler.fibre,
        )
        lo, hi = seg.alpha_bounds_deg
        v = [Var(f"alpha[{seg.name}]", "alpha", float(np.deg2rad(lo)), float(np.deg2rad(hi)), "logsine")]
        if seg.wall_bounds_mm is not None:
            v.append(Var(f"wall[{seg.name}]", "length", *map(float, seg.wall_bounds_mm), "logsine"))
        self.variables = tuple(v)

    def params(self, x):
        a = x[0]
        alpha = jnp.reshape(a, (1,)) if self.s.role == "rotator" else jnp.stack([a, -a])
        p = self.base._replace(alpha=alpha)
        return p._replace(wall=x[1]) if len(x) > 1 else p

    def state(self, x):
        return self.tube.solve(self.params(x), self.s.pressure_kpa / 1000.0)

    def residuals(self, u):
        x = to_bounded(self.variables, u)
        st = self.state(x)
        R = 0.5 * self.c.pipe_diameter_mm
        s = self.s
        if s.role == "anchor":
            r = jnp.stack([(st.ro - R) / 0.01, (st.lambda_z - 1.0) / 1e-2])
        elif s.role == "extender":
            stroke = (st.lambda_z - 1.0) * s.length_mm
            wall = jax.nn.softplus((st.ro - (R - self.c.clearance_mm)) / 0.01) * 10.0
            r = jnp.stack([10.0 / jnp.maximum(stroke, 1e-3), wall])
        else:
            r = jnp.atleast_1d((jnp.rad2deg(st.tau * st.lambda_z * s.length_mm) - s.twist_deg) / 0.1)
        ok = st.on_loaded_branch
        return jnp.where(ok, r, PENALTY * (1.0 + 0.0 * r))

    def x0(self):
        x = [np.deg2rad(self.s.alpha_deg)]
        if self.s.wall_bounds_mm is not None:
            x.append(self.c.wall_mm)
        return np.array(x)


def design(crawler: Crawler, max_iter: int = 60, starts: int = 3, verbose=None) -> list[dict]:
    """Design every segment; returns one dict per segment (user units) with the state and limit."""
    from .transforms import random_starts

    out = []
    for seg in crawler.segments:
        sp = SegmentProblem(crawler, seg)
        u0 = to_unconstrained(sp.variables, sp.x0(), margin=0.02)
        U0 = np.vstack([u0, random_starts(sp.variables, starts - 1, seed=0)])
        res = levenberg_marquardt(sp, U0, max_iter=max_iter, verbose=verbose)
        x = np.asarray(to_bounded(sp.variables, jnp.asarray(res.u[res.best])))
        st = jax.jit(sp.state)(jnp.asarray(x))
        lp = jax.jit(sp.tube.limit_pressure)(sp.params(jnp.asarray(x)))
        limit = float(lp.load) * 1000.0 if bool(lp.found) else None
        out.append(
            {
                "name": seg.name,
                "role": seg.role,
                "pressure_kpa": seg.pressure_kpa,
                "length_mm": seg.length_mm,
                "alpha_deg": float(np.rad2deg(x[0])),
                "fibre_angles_deg": (
                    [float(np.rad2deg(x[0]))]
                    if seg.role == "rotator"
                    else [float(np.rad2deg(x[0])), -float(np.rad2deg(x[0]))]
                ),
                "wall_mm": float(x[1]) if len(x) > 1 else crawler.wall_mm,
                "lambda_z": float(st.lambda_z),
                "ro_mm": float(st.ro),
                "stroke_mm": float((st.lambda_z - 1.0) * seg.length_mm),
                "twist_deg": float(np.rad2deg(st.tau * st.lambda_z * seg.length_mm)),
                "on_loaded_branch": bool(st.on_loaded_branch),
                "limit_pressure_kpa": limit,
                "below_limit": limit is None or seg.pressure_kpa < limit,
                "objective": float(res.value[res.best]),
                "iterations": int(res.iterations),
            }
        )
    return out
