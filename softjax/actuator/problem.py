"""The design problem: targets, bounds, design variables and the objectives (docs/physics.md section 5).

Design variables (in :func:`variables`, mapped to unconstrained space by :mod:`softjax.core.transforms` only):
the fibre angle of every segment, the initial length of every bending and twisting segment, and the
pressure of every configuration. The initial lengths of extending / expanding segments *follow from
the link lengths* (section 5): for fixed other variables, the link lengths are affine in them, so
each link's extending lengths are the (ridge-regularised) least-squares fit of that link's target
lengths over the N configurations, a closed-form differentiable function of the other variables
(variable projection).

Objectives (``objective=``):

* ``"links"`` (default): residuals ``w_L (L - L*)`` (mm) for every link, ``w_b (psi - psi*)`` and
  ``w_t (theta - theta*)`` (degrees) for every joint, in every configuration at its pressure;
  f = sum of squares.
* ``"source"`` (thesis eq. 4.13 / A.36): ``sqrt(c1) (twist - target)`` (rad), ``(extending length
  - required)`` (mm) per link, ``sqrt(c2) (P(kappa*) - P_config)`` (MPa) per bending segment with
  c1 = 100, c2 = 1000; the bend is matched through the explicit inverse model P(kappa), the required
  extension is the target link length minus the bending segments' line lengths at the target bend.
  The source's units are not stated; internal units (mm, rad, MPa) are our reading.

Infeasibility: a segment whose model state at a configuration pressure is not ``ok`` (not converged,
unstable, physically inadmissible, or above the segment's limit pressure; softjax.core.contract) makes
that configuration infeasible. Its responses are replaced (``jnp.where``, before
anything else uses them) by the unloaded state, and every residual of the configuration by the
penalty ``PENALTY * (1 + P / P_hi)``: finite, larger than any feasible residual, increasing with the
pressure. Derivatives are taken in forward mode (``jax.jacfwd``: 10-20 variables), where the
``where`` also removes the non-converged branch's tangents, so no NaN reaches the optimiser.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.actuator.chain import link_matrix, measures, twist_matrix
from softjax.actuator.segments import Actuator, Response, base_moduli, linearised, lines, moduli, responses
from softjax.core import units
from softjax.core.problem import LeastSquaresObjective
from softjax.core.transforms import Var, to_unconstrained

PENALTY = 1.0e3

TARGET_MM = 1e-3
"""A link length within this of its target (mm, 1 micrometre) is met: far below any fabrication
resolution (the recipe rounds to 0.5 mm), so an optimiser that reaches it has answered the design
question (:meth:`Problem.residual_tolerances`)."""
TARGET_DEG = 1e-3
"""A bend or twist angle within this of its target (degrees) is met (as :data:`TARGET_MM`)."""
C1_SOURCE, C2_SOURCE = 100.0, 1000.0


@dataclass(frozen=True)
class Targets:
    """N target configurations (user units). links_mm (N, n_links); bends_deg (N, n_joints);
    twists_deg (N, n_joints) or None (not matched); pressures_kpa (N,) the pressures that generated
    them (provenance / reference only); name; provenance (free text)."""

    links_mm: tuple
    bends_deg: tuple
    twists_deg: tuple | None = None
    pressures_kpa: tuple | None = None
    name: str = "targets"
    provenance: str = ""

    @property
    def n(self) -> int:
        return len(self.links_mm)


BENDING_LENGTH_RULES = ("bounds", "source")
"""``Bounds.bending_length_rule``: the upper bending length of ``bending_length_mm`` as given, or the
source's rule (:func:`source_bending_length`)."""


@dataclass(frozen=True)
class Bounds:
    """Bounds (user units), the source's by default (section 5). ``bending_length_rule``:
    ``"bounds"`` (the upper bending length is ``bending_length_mm[1]``) or ``"source"`` (it is
    replaced by :func:`source_bending_length`)."""

    alpha_deg: tuple[float, float] = (5.0, 50.0)
    bending_length_mm: tuple[float, float] = (10.0, 30.0)
    twisting_length_mm: tuple[float, float] = (10.0, 40.0)
    pressure_kpa: tuple[float, float] = (0.0, 80.0)
    bending_length_rule: str = "bounds"


@dataclass(frozen=True)
class LengthRule:
    """The source's maximum bending length (docs/physics.md section 5.3), per bending segment.

    largest_bend_deg: the largest target bend angle over every joint and configuration, deg;
    pressure_kpa: the pressure limit (upper pressure bound), kPa; segments: names of the bending
    segments it bounds; alpha_deg: the fibre angle of each (its lower alpha bound: the angle that
    bends most), deg; bend_per_length_deg_per_mm: each one's bend per unit length at the pressure
    limit, deg/mm; max_length_mm: ``ceil(largest_bend / bend_per_length)``, whole mm, the upper
    length bound it sets.
    """

    largest_bend_deg: float
    pressure_kpa: float
    segments: tuple[str, ...]
    alpha_deg: tuple[float, ...]
    bend_per_length_deg_per_mm: tuple[float, ...]
    max_length_mm: tuple[float, ...]


@dataclass(frozen=True)
class Weights:
    """Objective weights: per mm of link error and per degree of bend / twist error."""

    link_mm: float = 1.0
    bend_deg: float = 1.0
    twist_deg: float = 1.0


@dataclass(frozen=True)
class Problem(LeastSquaresObjective):
    """A complete design problem. ``models``: an object with ``respond``, ``line_length`` and
    ``bend_pressure`` (see :mod:`.segments`); ``objective``: ``"links"`` or ``"source"``."""

    actuator: Actuator
    targets: Targets
    bounds: Bounds = field(default_factory=Bounds)
    weights: Weights = field(default_factory=Weights)
    objective: str = "links"
    models: object = None
    ridge: float = 1e-12
    length_rule: LengthRule | None = None

    def __post_init__(self):
        if self.objective not in ("links", "source"):
            raise ValueError(f"objective = {self.objective!r}; allowed: 'links', 'source'")
        check_weights(self.weights, self.targets.twists_deg is not None, self.objective)
        A = link_matrix(self.actuator)
        L = np.asarray(self.targets.links_mm, float)
        B = np.asarray(self.targets.bends_deg, float)
        nj = len(self.actuator.joints)
        if L.ndim != 2 or L.shape[1] != A.shape[0]:
            raise ValueError(
                f"targets: link lengths must be (N, {A.shape[0]}) for this layout, got {L.shape}"
            )
        if B.shape != (L.shape[0], nj):
            raise ValueError(f"targets: bend angles must be ({L.shape[0]}, {nj}), got {B.shape}")
        if self.targets.twists_deg is not None and np.shape(self.targets.twists_deg) != B.shape:
            raise ValueError(
                f"targets: twist angles must be {B.shape}, got {np.shape(self.targets.twists_deg)}"
            )
        for i, k in enumerate(self.actuator.kinds):
            if k in ("extending", "expanding") and not np.any(A[:, i] == 1.0):
                raise ValueError(
                    f"segment {self.actuator.segments[i].name!r} ({k}) lies in no link: "
                    "its length cannot follow from the link lengths"
                )

    # ---- variables -------------------------------------------------------------------------
    @property
    def variables(self) -> tuple[Var, ...]:
        return variables(self)

    def free_length(self, i: int) -> bool:
        return self.actuator.kinds[i] in ("bending", "twisting")

    def x0_source(self) -> np.ndarray:
        """The source's initial guess (internal units): every alpha = 5 deg (the file's alpha_deg),
        every bending / twisting length its file value (10 mm), pressures equally spaced in (0, P_hi]."""
        x = []
        for v in self.variables:
            s = self.actuator.segments[v.segment] if v.segment >= 0 else None
            if v.kind == "alpha":
                x.append(float(units.deg_to_rad(s.alpha_deg)))
            elif v.kind == "length":
                x.append(s.length_mm)
            else:
                hi = self.bounds.pressure_kpa[1]
                x.append(float(units.kpa_to_mpa(hi * (v.config + 1) / self.targets.n)))
        return np.array(x)

    def u_from_x(self, x, margin: float = 1e-2) -> np.ndarray:
        """Unconstrained vector (n,) of the bounded values x (n,), internal units, moved ``margin``
        inside the bounds (:func:`softjax.core.transforms.to_unconstrained`). Eager (NumPy)."""
        return np.asarray(to_unconstrained(self.variables, x, margin))

    # ---- evaluation ------------------------------------------------------------------------
    def split(self, x):
        """Bounded vector x -> (alpha (n_seg,) rad, l0 (n_seg,) mm with 0 for projected lengths,
        pressures (N,) MPa)."""
        n = len(self.actuator.kinds)
        alpha, l0, P = [None] * n, [jnp.zeros(())] * n, []
        for j, v in enumerate(self.variables):
            if v.kind == "alpha":
                alpha[v.segment] = x[j]
            elif v.kind == "length":
                l0[v.segment] = x[j]
            else:
                P.append(x[j])
        return jnp.stack(alpha), jnp.stack(l0), jnp.stack(P)

    def evaluate(self, x) -> Evaluation:
        """Forward model of the design ``x`` (bounded, internal units) at every configuration."""
        return evaluate(self, x)

    def evaluate_design(self, alpha, l0, pressures) -> Evaluation:
        """Forward model of a design with every initial length given (see :func:`evaluate_design`)."""
        return evaluate_design(self, alpha, l0, pressures)

    def residuals_of_x(self, x):
        """Residual vector (m,) of the chosen objective at the bounded design ``x`` (n,), internal
        units (mm, rad, MPa). Pure JAX."""
        if self.objective == "source":
            return source_residuals(self, x)
        return self.evaluate(x).residuals

    def residual_tolerances(self):
        """Tolerance of every residual (m,) of the ``"links"`` objective: the weight times
        :data:`TARGET_MM` for a link, :data:`TARGET_DEG` for a bend or twist. A design whose residuals
        are all within them meets every target (a stopping test of
        :func:`softjax.core.optim.least_squares`: ``r_abs``). None for the ``"source"`` objective,
        whose residuals are not target errors."""
        if self.objective != "links":
            return None
        t, w = self.targets, self.weights
        n_l = np.shape(t.links_mm)[1]
        n_j = np.shape(t.bends_deg)[1]
        row = [w.link_mm * TARGET_MM] * n_l + [w.bend_deg * TARGET_DEG] * n_j
        if t.twists_deg is not None:
            row += [w.twist_deg * TARGET_DEG] * n_j
        return np.tile(np.asarray(row, float), t.n)

    # ---- compiled programs: structure (static) and values (traced) -------------------------
    def structure(self):
        """Hashable key of everything that shapes this problem's compiled programs: the layout
        (kinds, following line, first link, whether segments have their own moduli), the number of
        configurations, whether twists are matched, the bounds, the objective, the ridge and the
        models themselves (materials and options: their numbers are compiled in). Problems with equal
        structure share one compiled design program whatever their :meth:`values` (targets,
        weights)."""
        m, act = self.models, self.actuator
        # the models enter by value (their numbers are compiled in: traced material parameters trip
        # an XLA CPU (YNNPACK) runtime error in this program, jaxlib 0.10)
        return (act.kinds, act.follow, act.first_link, moduli(m, act) is None, self.targets.n,
                self.targets.twists_deg is None, self.bounds, self.objective, self.ridge, m)

    def values(self) -> dict:
        """The numbers a compiled program takes as arguments (NumPy pytree): target link lengths (mm),
        bend and twist angles (deg) and the three objective weights. (The models' parameters are
        compiled in: ``models`` is part of :meth:`structure`.)"""
        t, w = self.targets, self.weights
        return {"links": np.asarray(t.links_mm, float), "bends": np.asarray(t.bends_deg, float),
                "twists": None if t.twists_deg is None else np.asarray(t.twists_deg, float),
                "weights": np.array([w.link_mm, w.bend_deg, w.twist_deg], float)}

    def with_values(self, values: dict, whole=None) -> Problem:
        """A copy carrying ``values`` (from :meth:`values`, traced inside a compiled program) and,
        where ``whole`` (a Python or traced boolean scalar) is true, whole fibre counts
        (``models.with_whole``; stand-in models without it ignore ``whole``).
        Not validated and not hashable: for use inside compiled programs only."""

        p = copy.copy(self)
        t = dataclasses.replace(self.targets, links_mm=values["links"], bends_deg=values["bends"],
                                twists_deg=values["twists"])
        wv = values["weights"]
        object.__setattr__(p, "targets", t)
        object.__setattr__(p, "weights", Weights(wv[0], wv[1], wv[2]))
        if whole is not None and hasattr(self.models, "with_whole"):
            object.__setattr__(p, "models", self.models.with_whole(whole))
        return p

    def infeasible_configurations(self, r) -> np.ndarray:
        """Number of infeasible configurations in residual vectors: those whose residuals are all the
        penalty ``PENALTY * (1 + P / P_hi)`` (>= ``PENALTY``, equal within the configuration).

        Parameters
        ----------
        r : array (S, m) or (m,)
            Residual vectors of the chosen objective (:meth:`residuals_of_x`), m = N x per-configuration.

        Returns
        -------
        ndarray (S,) of int
            Penalised configurations per residual vector (0: the design is feasible).
        """
        R = np.asarray(r, float).reshape(-1, self.targets.n, np.shape(r)[-1] // self.targets.n)
        pen = (R[..., 0] >= PENALTY) & np.all(R == R[..., :1], axis=-1)
        return np.sum(pen, axis=-1)


WEIGHT_KEYS = {
    "link_mm": "objective.link_weight_per_mm",
    "bend_deg": "objective.bend_weight_per_deg",
    "twist_deg": "objective.twist_weight_per_deg",
}
"""Design-file key of each :class:`Weights` field."""


def check_weights(weights: Weights, twists: bool, objective: str = "links") -> None:
    """Refuse objective weights that are not finite and >= 0, or that make the objective identically zero.

    Parameters
    ----------
    weights : Weights
        Per mm of link error, per degree of bend / twist error.
    twists : bool
        The targets match twist angles (else ``twist_deg`` does not enter the objective).
    objective : str
        ``"links"`` (weighted) or ``"source"`` (unweighted: only finiteness and sign are checked).

    Raises
    ------
    ValueError
        Naming the weights (field and design-file key) and their values.
    """
    vals = {k: getattr(weights, k) for k in WEIGHT_KEYS}
    for k, v in vals.items():
        if not (np.isfinite(v) and v >= 0.0):
            raise ValueError(f"weights.{k} ({WEIGHT_KEYS[k]}) = {v}: must be finite and >= 0")
    used = [k for k in WEIGHT_KEYS if twists or k != "twist_deg"]
    if objective == "links" and all(vals[k] == 0.0 for k in used):
        names = ", ".join(f"weights.{k} ({WEIGHT_KEYS[k]}) = {vals[k]:g}" for k in used)
        raise ValueError(
            f"objective weights {names} are all zero: the 'links' objective is identically zero and "
            "there is nothing to optimise; set at least one weight > 0"
        )


def variables(problem: Problem) -> tuple[Var, ...]:
    b, out = problem.bounds, []
    for i, s in enumerate(problem.actuator.segments):
        lo, hi = s.alpha_bounds_deg or b.alpha_deg
        out.append(
            Var(
                f"alpha[{s.name}]",
                "alpha",
                float(units.deg_to_rad(lo)),
                float(units.deg_to_rad(hi)),
                "logsine",
                segment=i,
            )
        )
        if problem.free_length(i):
            default = b.bending_length_mm if s.kind == "bending" else b.twisting_length_mm
            lo, hi = s.length_bounds_mm or default
            out.append(Var(f"length[{s.name}]", "length", float(lo), float(hi), "logsine", segment=i))
    lo, hi = b.pressure_kpa
    for c in range(problem.targets.n):
        p_lo, p_hi = float(units.kpa_to_mpa(lo)), float(units.kpa_to_mpa(hi))
        out.append(Var(f"pressure[{c + 1}]", "pressure", p_lo, p_hi, "sine", config=c))
    return tuple(out)


class Evaluation(NamedTuple):
    """Forward model of one design at N configurations (internal units, mm / rad / MPa).

    alpha (n_seg,), l0 (n_seg,) initial lengths incl. projected ones, pressures (N,), ell / psi /
    theta (N, n_seg) per-segment line length, bend, end twist; links (N, n_links), bends (N, nj),
    twists (N, nj); feasible (N, n_seg); residuals (m,) of the "links" objective.
    """

    alpha: jnp.ndarray
    l0: jnp.ndarray
    pressures: jnp.ndarray
    ell: jnp.ndarray
    psi: jnp.ndarray
    theta: jnp.ndarray
    links: jnp.ndarray
    bends: jnp.ndarray
    twists: jnp.ndarray
    feasible: jnp.ndarray
    residuals: jnp.ndarray


def safe_responses(problem: Problem, alpha, P, scale=None, table=None):
    """Responses (N, n_seg) at the pressures P (N,) with non-ok states replaced by the unloaded one,
    and the per-configuration ok (N,). ``scale`` (n_seg,): relative modulus factors
    (:func:`softjax.actuator.segments.responses`; None: the moduli as they are). ``table``: this
    design's row of a :class:`~softjax.actuator.segments.ResponseTable` built at these angles,
    pressures and moduli (first derivatives only, :func:`~softjax.actuator.segments.linearised`)
    instead of solving here."""
    act, models = problem.actuator, problem.models
    if table is not None:
        mu = None if scale is None else jnp.asarray(base_moduli(models, act)) * scale
        resp = linearised(table, alpha, P, mu)
    elif scale is None:
        resp = jax.vmap(lambda p: responses(models, act, alpha, p))(P)  # fields (N, n_seg)
    else:
        resp = jax.vmap(lambda p: responses(models, act, alpha, p, scale))(P)
    ok = resp.feasible
    safe = Response(
        jnp.where(ok, resp.lambda_z, 1.0), jnp.where(ok, resp.tau, 0.0), jnp.where(ok, resp.kappa, 0.0), ok
    )
    return safe, jnp.all(ok, axis=1)


def _project_lengths(problem: Problem, alpha, l0, lam, ell_fixed, L_req):
    """Fill the extending / expanding lengths of l0 by the per-link least-squares fit.

    lam (N, n_seg) axial stretches; ell_fixed (N, n_seg) line lengths of the other segments (0 for
    projected ones); L_req (N, n_links) the lengths the links must reach."""
    A = link_matrix(problem.actuator)
    l0 = list(l0)
    for k in range(A.shape[0]):
        E = [i for i in range(A.shape[1]) if A[k, i] == 1.0 and not problem.free_length(i)]
        if not E:
            continue
        b = L_req[:, k] - ell_fixed @ jnp.asarray(A[k])
        M = lam[:, E]  # (N, m)
        G = M.T @ M
        G = G + problem.ridge * (jnp.trace(G) + 1.0) * jnp.eye(len(E))
        sol = jnp.linalg.solve(G, M.T @ b)
        for j, i in enumerate(E):
            l0[i] = jnp.maximum(sol[j], 1.0)
    return jnp.stack(l0)


def evaluate(problem: Problem, x) -> Evaluation:
    alpha, l0, P = problem.split(x)
    resp, ok_cfg = safe_responses(problem, alpha, P)
    return _evaluate_from(problem, alpha, l0, P, resp, ok_cfg)


def _evaluate_from(problem: Problem, alpha, l0, P, resp, ok_cfg, l0_given=None, use_given=None) -> Evaluation:
    """:func:`evaluate` from the responses; with ``l0_given`` (n_seg,) and the traced bool
    ``use_given``, every initial length is ``l0_given`` where it is true (:func:`evaluate_design`)."""
    act, models, t = problem.actuator, problem.models, problem.targets
    L_t = jnp.asarray(t.links_mm, float)
    fixed = jax.vmap(lambda r: lines(models, act, alpha, r, l0)[0])(resp)
    proj = jnp.array([not problem.free_length(i) for i in range(len(act.kinds))])
    l0 = _project_lengths(problem, alpha, l0, resp.lambda_z, jnp.where(proj, 0.0, fixed), L_t)
    if l0_given is not None:
        l0 = jnp.where(use_given, jnp.asarray(l0_given, float), l0)
    return _measure(problem, alpha, l0, P, resp, ok_cfg)


def point(problem: Problem, x, l0_given, use_given, table=None):
    """Residuals (m,) of the chosen objective and the :class:`Evaluation` of the bounded design ``x``,
    from one set of equilibrium solves: the function the compiled design program differentiates
    (softjax.actuator.optimise.design_program). ``l0_given`` (n_seg,) mm and the bool ``use_given``:
    where true, the evaluation is that of the design with every initial length given (no projection;
    :func:`evaluate_design`, the residuals then are its ``"links"`` residuals). ``table``: the
    design's responses solved beforehand (a row of :func:`softjax.actuator.segments.response_table`;
    first derivatives only), else they are solved here. Pure JAX."""
    alpha, l0, P = problem.split(x)
    resp, ok_cfg = safe_responses(problem, alpha, P, table=table)
    ev = _evaluate_from(problem, alpha, l0, P, resp, ok_cfg, l0_given, use_given)
    if problem.objective == "source":
        return _source_from(problem, alpha, l0, P, resp, ok_cfg), ev
    return ev.residuals, ev


def _measure(problem: Problem, alpha, l0, P, resp, ok_cfg) -> Evaluation:
    act, models = problem.actuator, problem.models
    ell, psi, theta = jax.vmap(lambda r: lines(models, act, alpha, r, l0))(resp)
    m = jax.vmap(lambda e, p, th: measures(act, e, p, th))(ell, psi, theta)
    r = link_residuals(problem, m.links, m.bends, m.twists, ok_cfg, P)
    return Evaluation(alpha, l0, P, ell, psi, theta, m.links, m.bends, m.twists, resp.feasible, r)


def link_residuals(problem: Problem, links, bends, twists, ok_cfg, P):
    """Residuals (m,) of the ``"links"`` objective from measures at the N configurations.

    Parameters
    ----------
    problem : Problem
        Targets, weights and pressure bounds.
    links : array (N, n_links)
        Link lengths, mm.
    bends, twists : array (N, n_joints)
        Bend and twist angles, rad.
    ok_cfg : array (N,) of bool
        Every state of the configuration is ``ok``; else its residuals are the penalty.
    P : array (N,)
        Configuration pressures, MPa.

    Returns
    -------
    jax.Array (m,)
        Weighted errors (mm, deg) configuration by configuration. Pure JAX.
    """
    t, w = problem.targets, problem.weights
    L_t = jnp.asarray(t.links_mm, float)
    parts = [w.link_mm * (links - L_t), w.bend_deg * (units.rad_to_deg(bends) - jnp.asarray(t.bends_deg))]
    if t.twists_deg is not None:
        parts.append(w.twist_deg * (units.rad_to_deg(twists) - jnp.asarray(t.twists_deg)))
    r = jnp.concatenate(parts, axis=1)  # (N, per-config residuals)
    pen = PENALTY * (1.0 + P / units.kpa_to_mpa(problem.bounds.pressure_kpa[1]))
    r = jnp.where(ok_cfg[:, None], r, pen[:, None])
    return r.ravel()


def evaluate_design(problem: Problem, alpha, l0, pressures) -> Evaluation:
    """Forward model of a design whose every initial length is given (no projection of the extending
    lengths): a recipe as built, e.g. its fabrication-rounded values.

    Parameters
    ----------
    problem : Problem
        The design problem (its models decide continuous or whole fibre counts).
    alpha : array (n_seg,)
        Fibre angle of every segment, rad.
    l0 : array (n_seg,)
        Initial length of every segment, extending ones included, mm.
    pressures : array (N,)
        Configuration pressures, MPa.

    Returns
    -------
    Evaluation
        As :meth:`Problem.evaluate`; ``feasible`` (N, n_seg) the models' ``ok`` of every state (an
        infeasible configuration's responses are the unloaded state and its residuals the penalty).
        Pure JAX.
    """
    alpha, l0, P = jnp.asarray(alpha, float), jnp.asarray(l0, float), jnp.asarray(pressures, float)
    resp, ok_cfg = safe_responses(problem, alpha, P)
    return _measure(problem, alpha, l0, P, resp, ok_cfg)


def source_bending_length(models, actuator: Actuator, targets: Targets, bounds: Bounds) -> LengthRule:
    """The source's maximum bending length (docs/physics.md section 5.3). Eager.

    ``L_max = ceil(psi_max / kappa(P_hi))``: psi_max the largest target bend angle over every joint
    and configuration (rad), kappa(P_hi) the bend per unit length (rad/mm) a bending segment reaches
    at the pressure limit P_hi (the upper pressure bound) with its lower alpha bound (the fibre angle
    that bends most) and its own modulus; rounded up to a whole mm. It is the shortest segment that
    still reaches the largest bend within the pressure limit; the rule makes it the upper length
    bound of every bending segment without its own ``length_bounds_mm``.

    Parameters
    ----------
    models : ElastomerModels
        The physics (or a stand-in with ``respond``).
    actuator : Actuator
        The layout.
    targets : Targets
        The target configurations (degrees).
    bounds : Bounds
        Alpha and pressure bounds (user units).

    Returns
    -------
    LengthRule
        The numbers, per bending segment bounded by it (possibly none).

    Raises
    ------
    ValueError
        A segment whose state at the pressure limit is not ``ok`` (no bend per length to divide by),
        or a rule length not above the lower bending-length bound.
    """

    psi_max = float(np.max(np.abs(np.asarray(targets.bends_deg, float))))
    p_hi = float(bounds.pressure_kpa[1])
    mu = moduli(models, actuator)
    names, alphas, kap, lmax = [], [], [], []
    for i, s in enumerate(actuator.segments):
        if s.kind != "bending" or s.length_bounds_mm is not None:
            continue
        a_lo = float((s.alpha_bounds_deg or bounds.alpha_deg)[0])
        kw = {} if mu is None else {"mu": jnp.asarray(mu[i])}
        a_rad, p_mpa = jnp.asarray(units.deg_to_rad(a_lo)), jnp.asarray(units.kpa_to_mpa(p_hi))
        r = models.respond("bending", a_rad, p_mpa, **kw)
        k = float(units.rad_to_deg(r.kappa))
        if not (bool(r.feasible) and np.isfinite(k) and k > 0.0):
            raise ValueError(
                f"bounds.bending_length_rule = 'source': segment {s.name!r} has no ok bending state at "
                f"the pressure limit {p_hi:g} kPa with alpha = {a_lo:g} deg (bend per length {k:g} deg/mm)"
            )
        L = float(math.ceil(psi_max / k - 1e-9))
        lo = float(bounds.bending_length_mm[0])
        if not L > lo:
            raise ValueError(
                f"bounds.bending_length_rule = 'source': the largest target bend {psi_max:g} deg at "
                f"{k:.4g} deg/mm ({p_hi:g} kPa, alpha {a_lo:g} deg) gives a maximum bending length of "
                f"{L:g} mm for segment {s.name!r}, not above the lower bound bounds.bending_length_mm[0] = "
                f"{lo:g} mm; lower that bound or use bending_length_rule = 'bounds'"
            )
        names.append(s.name)
        alphas.append(a_lo)
        kap.append(k)
        lmax.append(L)
    return LengthRule(psi_max, p_hi, tuple(names), tuple(alphas), tuple(kap), tuple(lmax))


def with_length_rule(problem: Problem) -> Problem:
    """``problem`` with the source's bending-length rule applied when its bounds ask for it
    (``bending_length_rule = "source"``): every bending segment without its own length bounds gets
    ``(bending_length_mm[0], LengthRule.max_length_mm)`` and its starting length clipped into them.
    Otherwise ``problem`` unchanged. Eager."""

    if problem.bounds.bending_length_rule != "source" or problem.length_rule is not None:
        return problem
    rule = source_bending_length(problem.models, problem.actuator, problem.targets, problem.bounds)
    lo = float(problem.bounds.bending_length_mm[0])
    hi = dict(zip(rule.segments, rule.max_length_mm))
    segs = tuple(
        dataclasses.replace(
            s, length_bounds_mm=(lo, hi[s.name]), length_mm=float(np.clip(s.length_mm, lo, hi[s.name]))
        )
        if s.name in hi
        else s
        for s in problem.actuator.segments
    )
    act = dataclasses.replace(problem.actuator, segments=segs)
    return dataclasses.replace(problem, actuator=act, length_rule=rule)


def source_residuals(problem: Problem, x):
    """Residuals of the source's objective (4.13 / A.36), see module docstring. Pure JAX."""
    alpha, l0, P = problem.split(x)
    # tube segments at the configuration pressures; bending segments are never solved here
    resp, ok_cfg = safe_responses(problem, alpha, P)  # bending responses computed but unused
    return _source_from(problem, alpha, l0, P, resp, ok_cfg)


def _source_from(problem: Problem, alpha, l0, P, resp, ok_cfg):
    """:func:`source_residuals` from the responses (N, n_seg) and per-configuration ok (N,)."""
    act, models, t = problem.actuator, problem.models, problem.targets
    n = len(act.kinds)
    joints = act.joints
    tube_idx = [i for i, k in enumerate(act.kinds) if k != "bending"]
    psi_t = units.deg_to_rad(t.bends_deg)  # (N, nj)
    kappa_t = jnp.zeros((t.n, n))
    for j, i in enumerate(joints):
        kappa_t = kappa_t.at[:, i].set(psi_t[:, j] / l0[i])
    tgt = Response(resp.lambda_z, resp.tau, kappa_t, resp.feasible)
    tgt = tgt._replace(lambda_z=jnp.where(jnp.array([k == "bending" for k in act.kinds]), 1.0, tgt.lambda_z))
    fixed = jax.vmap(lambda r: lines(models, act, alpha, r, l0)[0])(tgt)
    proj = np.array([not problem.free_length(i) for i in range(n)])
    L_t = jnp.asarray(t.links_mm, float)
    l0p = _project_lengths(problem, alpha, l0, resp.lambda_z, jnp.where(proj, 0.0, fixed), L_t)
    ell, _, theta = jax.vmap(lambda r: lines(models, act, alpha, r, l0p))(tgt)
    A = link_matrix(act)
    has_ext = [k for k in range(A.shape[0]) if any(A[k, i] == 1.0 and proj[i] for i in range(n))]
    r_ext = (ell @ A.T - L_t)[:, has_ext]
    parts = [r_ext]
    if t.twists_deg is not None and tube_idx:
        tw = theta @ jnp.asarray(twist_matrix(act)).T
        parts.append(jnp.sqrt(C1_SOURCE) * (tw - units.deg_to_rad(t.twists_deg)))
    mu = moduli(models, act)
    kw = [{} if mu is None else {"mu": jnp.asarray(mu[i])} for i in range(n)]
    pb = jnp.stack(
        [jax.vmap(lambda k, a=alpha[i], w=kw[i]: models.bend_pressure(a, k, **w))(kappa_t[:, i])
         for i in joints],
        axis=1,
    )
    parts.append(jnp.sqrt(C2_SOURCE) * (pb - P[:, None]))
    r = jnp.concatenate(parts, axis=1)
    pen = PENALTY * (1.0 + P / units.kpa_to_mpa(problem.bounds.pressure_kpa[1]))
    return jnp.where(ok_cfg[:, None], r, pen[:, None]).ravel()
