"""Automatic choice of the segment layout and materials (docs/physics.md section 5, "Automatic layouts").

:func:`search` enumerates the layouts of a :class:`~.layouts.Grammar` within a segment budget, prunes
them by the exact lower bounds of :func:`~.layouts.lower_bound`, designs the rest with the package's
Levenberg-Marquardt (:func:`softjax.actuator.optimise.levenberg_marquardt`, multi-start) and ranks them.

Batching. Candidates that share a *template* -- the same joints, first link and following line, and
gaps no larger than the template's -- share one compiled program: the template holds every slot any
of them uses, and a candidate is a 0/1 mask over the slots plus one modulus factor per slot (its
materials, through the traced ``scale`` of :func:`softjax.actuator.segments.responses`). An absent slot
contributes nothing: its line length and twist are replaced (``jnp.where``) by 0, its states do not
count for feasibility, its extending length drops out of the link least squares (a zero column), and
its variables have zero derivative. For the present slots the residuals equal those of the candidate's
own :class:`~softjax.actuator.problem.Problem` (checked in tests/test_layout_search.py). Every
(candidate, start) is one row of the optimiser's batch; rows are evaluated in fixed-size chunks with one
``jax.vmap`` (one compilation per template and chunk size) and a row whose point did not change is not
evaluated again.
The targets are arguments of the compiled program, so target sets of the same shape reuse it.

Stages: (1) bounds (no fitting); (2) screening: every candidate whose bound does not exceed the
incumbent, ``screen_iter`` iterations from the source's initial guess; a candidate whose lower bound
exceeds the best screened objective (an objective some design reaches) cannot win and is pruned;
(3) design: the candidates within ``keep_rel`` of the best screened objective and the best
``keep_per_size`` of every segment count, ``starts`` starts (the screened point first), ``max_iter``
iterations. Ranking and the Pareto front: :func:`rank`.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import jax
import jax.numpy as jnp
import numpy as np

from softjax.actuator.chain import link_matrix, twist_matrix
from softjax.actuator.layout.grammar import (
    BoundData,
    Grammar,
    Layout,
    candidates,
    kinds_of,
    lower_bound,
    structures,
)
from softjax.actuator.optimise import levenberg_marquardt
from softjax.actuator.problem import PENALTY, Problem, safe_responses
from softjax.actuator.segments import Actuator, SegmentSpec, elastomer_mu_kpa, lines
from softjax.core import units
from softjax.core.cache import memo, memoised
from softjax.core.errors import DesignFileError
from softjax.core.transforms import random_starts, to_bounded

CHUNK = 8
"""Rows per compiled call (batches are padded to a multiple)."""

TIE_REL, TIE_PRECISION = 0.1, 0.01
"""Two objectives tie when the larger is within ``TIE_REL`` of the smaller plus ``m TIE_PRECISION^2``
(m residuals at the targets' precision, 0.01 mm / 0.01 deg): :func:`rank`."""


# ---- the template: one compiled program for many layouts -------------------------------------------
class Template:
    """The slots of a set of structures, their design problem and their compiled residual Jacobian.

    Parameters
    ----------
    capacity : tuple of (int, int)
        (twisting, extending) slots per gap.
    base : DesignFile-like
        Supplies ``actuator`` (materials, follow, first_link, joint names), ``bounds``, ``weights``.
    targets : Targets
        Targets of the search (shapes; their values are arguments of the compiled program).
    models : ElastomerModels
        The physics.
    """

    def __init__(self, capacity, base, targets, models):
        self.capacity = tuple(tuple(c) for c in capacity)
        self.kinds = kinds_of(self.capacity)
        self.slot_gap, self.slot_rank = [], []  # gap of every slot, and its rank within its kind in the gap
        names, g, count = [], 0, {}
        jn = joint_names(base.actuator, len(targets.bends_deg[0]))
        for k in self.kinds:
            if k == "bending":
                names.append(jn[g])
                self.slot_gap.append(g)
                self.slot_rank.append(0)
                g += 1
                count = {}
            else:
                count[k] = count.get(k, 0) + 1
                names.append(f"g{g}_{k[0]}{count[k]}")
                self.slot_gap.append(g)
                self.slot_rank.append(count[k] - 1)
        segs = tuple(SegmentSpec(k, n) for k, n in zip(self.kinds, names))
        a = base.actuator
        self.actuator = Actuator(segs, a.materials, a.follow, a.first_link)
        bounds = dataclasses.replace(base.bounds, bending_length_rule="bounds")
        self.problem = Problem(self.actuator, targets, bounds, base.weights, "links", models)
        self.variables = self.problem.variables
        self.twist = targets.twists_deg is not None
        self.n_config = targets.n
        self._fun = None

    def mask(self, layout: Layout) -> np.ndarray:
        """(n_slots,) bool: the slots the layout uses."""
        out = []
        for k, g, r in zip(self.kinds, self.slot_gap, self.slot_rank):
            t, e = layout.gaps[g] if k != "bending" else (0, 0)
            out.append(k == "bending" or (k == "twisting" and r < t) or (k == "extending" and r < e))
        return np.array(out)

    def scale(self, layout: Layout, tube_material: str) -> np.ndarray:
        """(n_slots,) modulus factors: mu(material) / mu(actuator elastomer) per slot."""
        base = elastomer_mu_kpa(self.actuator.materials.elastomer)
        out, j = [], 0
        for k in self.kinds:
            if k == "bending":
                out.append(elastomer_mu_kpa(layout.materials[j]) / base)
                j += 1
            else:
                out.append(elastomer_mu_kpa(tube_material) / base)
        return np.array(out)

    def fits(self, structure) -> bool:
        return all(t <= ct and e <= ce for (t, e), (ct, ce) in zip(structure, self.capacity))

    def variable_index(self, mask) -> np.ndarray:
        """Indices of the variables a layout with this mask uses (its own Problem's order)."""
        return np.array([j for j, v in enumerate(self.variables) if v.segment < 0 or mask[v.segment]])

    # ---- residuals ---------------------------------------------------------------------------
    def residuals(self, u, mask, scale, links_mm, bends_deg, twists_deg):
        """Residuals (m,) of the ``"links"`` objective of the layout ``mask`` with modulus factors
        ``scale`` at unconstrained ``u`` (template variables); targets in mm / deg. Pure JAX."""
        pb, act, models = self.problem, self.actuator, self.problem.models
        x = to_bounded(self.variables, u)
        alpha, l0, P = pb.split(x)
        resp, _ = safe_responses(pb, alpha, P, scale)
        ok = jnp.all(resp.feasible | ~mask[None, :], axis=1)
        proj = np.array([not pb.free_length(i) for i in range(len(self.kinds))])
        fixed = jax.vmap(lambda r: lines(models, act, alpha, r, l0)[0])(resp)
        fixed = jnp.where(jnp.asarray(proj)[None, :] | ~mask[None, :], 0.0, fixed)
        A = link_matrix(act)
        l0 = list(l0)
        for k in range(A.shape[0]):
            E = [i for i in range(A.shape[1]) if A[k, i] == 1.0 and proj[i]]
            if not E:
                continue
            b = links_mm[:, k] - fixed @ jnp.asarray(A[k])
            M = jnp.where(mask[np.array(E)][None, :], resp.lambda_z[:, E], 0.0)
            G = M.T @ M
            G = G + pb.ridge * (jnp.trace(G) + 1.0) * jnp.eye(len(E))
            sol = jnp.linalg.solve(G, M.T @ b)
            for j, i in enumerate(E):
                l0[i] = jnp.maximum(sol[j], 1.0)
        l0 = jnp.stack(l0)
        ell, psi, theta = jax.vmap(lambda r: lines(models, act, alpha, r, l0))(resp)
        ell = jnp.where(mask[None, :], ell, 0.0)
        theta = jnp.where(mask[None, :], theta, 0.0)
        w = pb.weights
        parts = [w.link_mm * (ell @ jnp.asarray(A).T - links_mm),
                 w.bend_deg * (units.rad_to_deg(psi[:, np.array(act.joints)]) - bends_deg)]
        if self.twist:
            tw = theta @ jnp.asarray(twist_matrix(act)).T
            parts.append(w.twist_deg * (units.rad_to_deg(tw) - twists_deg))
        r = jnp.concatenate(parts, axis=1)
        pen = PENALTY * (1.0 + P / units.kpa_to_mpa(pb.bounds.pressure_kpa[1]))
        return jnp.where(ok[:, None], r, pen[:, None]).ravel(), l0

    def jacobian(self):
        """The compiled ``(U (C, n), masks (C, n_slots), scales (C, n_slots), targets) -> (J, r)``."""
        if self._fun is None:
            def f(u, m, s, L, B, T):
                r, _ = self.residuals(u, m, s, L, B, T)
                return r, r

            self._fun = jax.jit(jax.vmap(jax.jacfwd(f, has_aux=True), in_axes=(0, 0, 0, None, None, None)))
        return self._fun

    def set_targets(self, targets) -> None:
        """Use the same compiled program for other targets of the same shape."""
        self.problem = dataclasses.replace(self.problem, targets=targets)

    def target_args(self):
        t = self.problem.targets
        tw = np.zeros(np.shape(t.bends_deg)) if t.twists_deg is None else np.asarray(t.twists_deg, float)
        return (jnp.asarray(t.links_mm, float), jnp.asarray(t.bends_deg, float), jnp.asarray(tw))


def joint_names(actuator: Actuator, n_joints: int) -> list[str]:
    """The names of the design file's bending segments (``mcp``, ``pip``, ...) when it has
    ``n_joints`` of them, else ``bend1``, ``bend2``, ..."""
    names = [actuator.segments[i].name for i in actuator.joints]
    return names if len(names) == n_joints else [f"bend{j + 1}" for j in range(n_joints)]


class BatchedRows:
    """``U (S, n) -> (J, r)`` for rows of (mask, scale): the ``fun`` given to the optimiser. Rows are
    evaluated in chunks of :data:`CHUNK` (padded); a row at the point it was last evaluated at (or the one
    before) is taken from the cache."""

    def __init__(self, template: Template, masks, scales):
        self.t = template
        self.masks = jnp.asarray(masks, bool)
        self.scales = jnp.asarray(scales, float)
        self.args = template.target_args()
        self.cache = [dict() for _ in range(len(masks))]
        self.evaluated = 0
        self.variables = template.variables

    def __call__(self, U):
        U = np.asarray(U, float)
        S = U.shape[0]
        todo = [s for s in range(S) if U[s].tobytes() not in self.cache[s]]
        fun = self.t.jacobian()
        for c0 in range(0, len(todo), CHUNK):
            idx = todo[c0:c0 + CHUNK]
            pad = idx + [idx[-1]] * (CHUNK - len(idx))
            J, r = fun(jnp.asarray(U[pad]), self.masks[np.array(pad)], self.scales[np.array(pad)], *self.args)
            J, r = np.asarray(J), np.asarray(r)
            self.evaluated += len(idx)
            for j, s in enumerate(idx):
                c = self.cache[s]
                if len(c) >= 2:
                    c.pop(next(iter(c)))
                c[U[s].tobytes()] = (J[j], r[j])
        J = np.stack([self.cache[s][U[s].tobytes()][0] for s in range(S)])
        r = np.stack([self.cache[s][U[s].tobytes()][1] for s in range(S)])
        return J, r


# ---- the search ------------------------------------------------------------------------------------
@dataclass
class Candidate:
    """One layout's outcome. stage: ``"pruned"`` (not fitted: its lower bound), ``"screened"`` (short
    fit only) or ``"designed"`` (full multi-start design); objective: sum of squares (mm, deg) of its
    best start (None when pruned); x: its bounded design (own variables, internal units); status and
    message: the optimiser's outcome of that start; cost: :func:`fabrication_cost`."""

    layout: Layout
    lower_bound: float
    bound_reason: str = ""
    stage: str = "pruned"
    objective: float | None = None
    status: str = ""
    message: str = ""
    x: np.ndarray | None = None
    variables: tuple = ()
    cost: int | None = None
    rank: int | None = None
    pareto: bool = False
    prune_reason: str = ""


@dataclass
class SearchResult:
    """All candidates (ranked first, in rank order, then the pruned ones), the grammar, the number of
    structures, timings (s: the search's run-level record, measured by :func:`search` around its
    stages, ``bounds_s``, ``screen_s``, ``design_s``, ``total_s``; the candidates carry none) and the
    template slots."""

    candidates: list
    grammar: Grammar
    n_structures: int
    timings: dict = field(default_factory=dict)
    n_residuals: int = 0
    rows_evaluated: int = 0

    @property
    def best(self) -> Candidate:
        return self.candidates[0]

    @property
    def ranked(self) -> list:
        return [c for c in self.candidates if c.rank is not None]


def grammar_for(df, targets, max_segments: int = 8, twist: bool | None = None, **kw) -> Grammar:
    """The grammar of a design file's targets: joints from the targets, twist allowed exactly when
    they measure twist angles (unless ``twist`` says otherwise); materials as in :mod:`.layouts`."""
    mats = df.actuator.materials
    nj = len(targets.bends_deg[0])
    if max_segments < nj:
        raise DesignFileError(
            f"--max-segments = {max_segments}: the targets have {nj} joints, each a bending segment; "
            f"allowed: at least {nj}"
        )
    tw = targets.twists_deg is not None if twist is None else bool(twist)
    bm = kw.pop("bending_materials", tuple(dict.fromkeys((mats.elastomer, "Smooth-Sil 950"))))
    return Grammar(nj, df.actuator.first_link, max_segments, tw, tube_material=mats.elastomer,
                   bending_materials=bm, **kw)


def fabrication_cost(layout: Layout, alphas_deg, tube_material: str = "Dragon Skin 10") -> int:
    """Fabrication cost: the distinct fibre windings (angles rounded to 1 deg; a twisting segment's
    single family counted apart from a two-family +-angle) plus the elastomers beyond the first (each
    another casting).

    Parameters
    ----------
    layout : Layout
        The candidate.
    alphas_deg : sequence of float (n_segments,)
        Its fibre angles, deg.
    tube_material : str
        The elastomer of its tube segments.

    Returns
    -------
    int
    """
    angles = {(k == "twisting", int(round(abs(a)))) for k, a in zip(layout.kinds, alphas_deg)}
    used = set(layout.materials) | ({tube_material} if any(k != "bending" for k in layout.kinds) else set())
    return len(angles) + len(used) - 1


def _fit(template, layouts, grammar, U0_rows, max_iter, verbose):
    """Design ``layouts`` on ``template`` from ``U0_rows`` (list of (S_i, n) per layout). Returns
    per layout (objective, status, message, u) of its best start and the rows evaluated."""
    masks, scales, U0, owner = [], [], [], []
    for i, (lay, U) in enumerate(zip(layouts, U0_rows)):
        m, s = template.mask(lay), template.scale(lay, grammar.tube_material)
        for u in np.atleast_2d(U):
            masks.append(m)
            scales.append(s)
            U0.append(u)
            owner.append(i)
    rows = BatchedRows(template, masks, scales)
    t0 = time.perf_counter()  # the optimiser does not time itself: its seconds for the progress line
    res = levenberg_marquardt(template.problem, np.array(U0), max_iter=max_iter, verbose=None, fun=rows)
    seconds = time.perf_counter() - t0
    owner = np.array(owner)
    out = []
    for i in range(len(layouts)):
        idx = np.flatnonzero(owner == i)
        b = idx[int(np.argmin(res.value[idx]))]
        out.append((float(res.value[b]), res.status[b], res.message[b], res.u[b]))
    if verbose is not None:
        verbose(f"  {len(layouts)} candidate(s) x {len(U0) // max(len(layouts), 1)} start(s): "
                f"{res.iterations} iterations, {rows.evaluated} row evaluations, {seconds:.1f} s")
    return out, rows.evaluated


def _template(capacity, df, tg, models) -> Template:
    """A :class:`Template`, reused (with its compiled program) for equal capacity, actuator materials,
    follow, first link, bounds, weights, models and target shapes (the target values are arguments):
    kept in :func:`softjax.core.cache.memo`, the one table of compiled programs."""
    a = df.actuator
    key = ("layout_template", tuple(capacity), a.materials, a.follow, a.first_link, df.bounds, df.weights,
           models, np.shape(tg.links_mm), np.shape(tg.bends_deg), tg.twists_deg is not None,
           tuple(joint_names(a, len(tg.bends_deg[0]))))
    fresh = not memoised(key)
    tp = memo(key, lambda: Template(capacity, df, tg, models))
    if not fresh:
        tp.set_targets(tg)
    return tp


def _capacity(structs):
    return tuple((max(s[g][0] for s in structs), max(s[g][1] for s in structs))
                 for g in range(len(structs[0])))


def search(df, models, targets="default", max_segments: int = 8, twist: bool | None = None, starts: int = 3,
           max_iter: int = 60, screen_iter: int = 12, seed: int = 0, keep_rel: float = 3.0,
           keep_per_size: int = 2, grammar: Grammar | None = None, capacity=None,
           verbose=None) -> SearchResult:
    """Choose the layout and materials for a design file's targets (see the module docstring).

    Parameters
    ----------
    df : DesignFile
        Materials, bounds, weights, follow, first_link and the target sets.
    models : ElastomerModels
        The physics (for ``df.actuator.materials``).
    targets : str or Targets
        A target-set name of ``df`` or a :class:`~.problem.Targets`.
    max_segments : int
        Budget on the total number of segments.
    twist : bool, optional
        Allow twisting segments (default: exactly when the targets measure twist).
    starts, max_iter : int
        Starts (the screened point first, then random ones of ``seed``) and iterations of the design stage.
    screen_iter : int
        Iterations of the screening stage (one start: the source's initial guess).
    seed : int
        Seed of the random starts.
    keep_rel : float
        Designed: every candidate whose screened objective is at most ``(1 + keep_rel)`` times the best.
    keep_per_size : int
        ... and the best ``keep_per_size`` of every segment count (the Pareto front's simple end).
    grammar : Grammar, optional
        Replaces the grammar derived from ``df`` (:func:`grammar_for`).
    capacity : tuple of (int, int), optional
        At most this many (twisting, extending) segments per gap, and the template's slots: searches of
        same-shaped targets with one capacity share one compiled program (default: the grammar's
        limits; the template is the smallest that holds the candidates to fit).
    verbose : callable, optional
        Progress printer.

    Returns
    -------
    SearchResult

    Raises
    ------
    DesignFileError
        Objective ``"source"`` (layouts are ranked by the ``"links"`` objective), a budget below the
        number of joints, or no candidate left.
    """
    t0 = time.perf_counter()
    say = verbose or (lambda s: None)
    tg = df.targets[targets] if isinstance(targets, str) else targets
    gr = grammar or grammar_for(df, tg, max_segments, twist)
    mats, b, w = df.actuator.materials, df.bounds, df.weights
    data = BoundData(np.asarray(tg.links_mm), np.asarray(tg.bends_deg),
                     None if tg.twists_deg is None else np.asarray(tg.twists_deg), w.link_mm, w.bend_deg,
                     w.twist_deg, float(b.bending_length_mm[1]), mats.Ri_mm, mats.phi_bar_deg,
                     df.actuator.follow, df.actuator.first_link)
    structs = structures(gr)
    if capacity is not None:
        structs = [s for s in structs if all(t <= c and e <= d for (t, e), (c, d) in zip(s, capacity))]
    if not structs:
        raise DesignFileError(f"no layout of {gr.n_joints} joints within --max-segments {max_segments}")
    bounds = {s: lower_bound(s, data) for s in structs}
    n_mat = len(set(gr.bending_materials)) ** gr.n_joints
    say(f"layout search: {len(structs)} structures x {n_mat} material "
        f"choices within {gr.max_segments} segments (twist {'allowed' if gr.twist else 'not allowed'})")
    cands = {s: [Candidate(lay, *bounds[s]) for lay in candidates(gr, s)] for s in structs}
    lb_min = min(v[0] for v in bounds.values())
    first = [s for s in structs if bounds[s][0] <= lb_min]
    templates, rows_total = [], 0
    t_b = time.perf_counter()

    def template_for(group):
        for tp in templates:
            if all(tp.fits(s) for s in group):
                return tp
        tp = _template(_capacity(group) if capacity is None else tuple(capacity), df, tg, models)
        templates.append(tp)
        say(f"  template {' '.join(k[0].upper() for k in tp.kinds)}: {len(tp.variables)} variables "
            "(compiles on its first call)")
        return tp

    def screen(group):
        nonlocal rows_total
        tp = template_for(group)
        lays = [c for s in group for c in cands[s]]
        u0 = tp.problem.u_from_x(tp.problem.x0_source())
        out, n = _fit(tp, [c.layout for c in lays], gr, [u0[None]] * len(lays), screen_iter, verbose)
        rows_total += n
        for c, (f, st, msg, u) in zip(lays, out):
            c.stage, c.objective, c.status, c.message = "screened", f, st, msg
            c._u, c._tp = u, tp

    screen(first)
    best = min(c.objective for s in first for c in cands[s])
    second = [s for s in structs if s not in first and bounds[s][0] <= best]
    for s in structs:
        if s not in first and s not in second:
            for c in cands[s]:
                c.prune_reason = (f"lower bound {bounds[s][0]:.4g} ({bounds[s][1]}) > best screened "
                                  f"objective {best:.4g}")
    if second:
        screen(second)
    t_screen = time.perf_counter() - t_b
    screened = [c for s in structs for c in cands[s] if c.stage == "screened"]
    best = min(c.objective for c in screened)
    keep = {id(c) for c in screened if c.objective <= (1.0 + keep_rel) * best}
    by_size = {}
    for c in sorted(screened, key=lambda c: c.objective):
        by_size.setdefault(c.layout.n_segments, []).append(c)
    for lst in by_size.values():
        keep |= {id(c) for c in lst[:keep_per_size]}
    chosen = [c for c in screened if id(c) in keep]
    say(f"  screened {len(screened)} candidates ({t_screen:.1f} s); designing {len(chosen)} with {starts} "
        f"start(s), at most {max_iter} iterations")
    t_d = time.perf_counter()
    for tp in templates:
        mine = [c for c in chosen if c._tp is tp]
        if not mine:
            continue
        R = random_starts(tp.variables, max(starts - 1, 0), seed)
        U0 = [np.vstack([c._u[None], R]) for c in mine]
        out, n = _fit(tp, [c.layout for c in mine], gr, U0, max_iter, verbose)
        rows_total += n
        for c, (f, st, msg, u) in zip(mine, out):
            c.stage, c.objective, c.status, c.message, c._u = "designed", f, st, msg, u
    t_design = time.perf_counter() - t_d
    for c in screened:
        tp = c._tp
        idx = tp.variable_index(tp.mask(c.layout))
        x = np.asarray(to_bounded(tp.variables, jnp.asarray(c._u)))
        c.x, c.variables = x[idx], tuple(tp.variables[j] for j in idx)
        alphas = [float(units.rad_to_deg(v)) for v, var in zip(c.x, c.variables) if var.kind == "alpha"]
        c.cost = fabrication_cost(c.layout, alphas, gr.tube_material)
        del c._u, c._tp
    all_c = [c for s in structs for c in cands[s]]
    m = tg.n * (len(tg.links_mm[0]) + len(tg.bends_deg[0]) * (2 if tg.twists_deg is not None else 1))
    ordered = rank(all_c, m)
    timings = {"bounds_s": t_b - t0, "screen_s": t_screen, "design_s": t_design,
               "total_s": time.perf_counter() - t0}
    return SearchResult(ordered, gr, len(structs), timings, m, rows_total)


def rank(cands, n_residuals: int) -> list:
    """Rank the fitted candidates and mark the Pareto front; the pruned ones follow, unranked.

    Objectives within ``TIE_REL`` of the best plus ``n_residuals TIE_PRECISION^2`` are indistinguishable
    (the targets are given to 0.01 mm / 0.01 deg): those come first, fewest segments, then lowest
    fabrication cost, then objective; the rest follow by objective (then segments, cost). Designed
    candidates rank before screened-only ones of the same objective class. The Pareto front: the fitted
    candidates no other one beats in objective, segment count and fabrication cost at once (no worse in
    all three, better in one).
    """
    fitted = [c for c in cands if c.objective is not None]
    if not fitted:
        raise DesignFileError("layout search: no candidate could be fitted")
    best = min(c.objective for c in fitted)
    tie = best * (1.0 + TIE_REL) + n_residuals * TIE_PRECISION**2
    top = sorted([c for c in fitted if c.objective <= tie],
                 key=lambda c: (c.stage != "designed", c.layout.n_segments, c.cost, c.objective))
    rest = sorted([c for c in fitted if c.objective > tie],
                  key=lambda c: (c.objective, c.layout.n_segments, c.cost))
    ordered = top + rest
    for i, c in enumerate(ordered):
        c.rank = i + 1
    for c in fitted:
        key = (c.objective, c.layout.n_segments, c.cost)
        c.pareto = not any(
            all(a <= b for a, b in zip(k2, key)) and any(a < b for a, b in zip(k2, key))
            for k2 in ((o.objective, o.layout.n_segments, o.cost) for o in fitted if o is not c)
        )
    pruned = sorted([c for c in cands if c.objective is None],
                    key=lambda c: (c.lower_bound, c.layout.n_segments))
    return ordered + pruned


# ---- the chosen layout as a design file ------------------------------------------------------------
def layout_actuator(df, layout: Layout, x=None, variables=()) -> Actuator:
    """The actuator of a layout with the file's materials, follow and first link; joints named as the
    file's bending segments; a bending segment of another elastomer than the file's names it. With a
    design ``x`` (its :attr:`Candidate.variables`), the starting values are that design's."""
    jn = joint_names(df.actuator, sum(1 for k in layout.kinds if k == "bending"))
    base = df.actuator.materials.elastomer
    start = {}
    for v, xv in zip(variables, [] if x is None else x):
        start[(v.segment, v.kind)] = xv
    segs, j, count = [], 0, {}
    for i, k in enumerate(layout.kinds):
        a = float(units.rad_to_deg(start.get((i, "alpha"), units.deg_to_rad(5.0))))
        ln = float(start.get((i, "length"), 10.0))
        if k == "bending":
            mat = layout.materials[j]
            segs.append(SegmentSpec(k, jn[j], a, ln, elastomer=None if mat == base else mat))
            j += 1
        else:
            count[k] = count.get(k, 0) + 1
            segs.append(SegmentSpec(k, f"{'ext' if k == 'extending' else 'twist'}{count[k]}", a, ln))
    return Actuator(tuple(segs), df.actuator.materials, df.actuator.follow, df.actuator.first_link)


def layout_design_file(df, cand: Candidate):
    """The design file ``df`` with the candidate's layout and materials (its design as the starting
    values): run it through :func:`softjax.actuator.run.design` for the full recipe."""
    act = layout_actuator(df, cand.layout, cand.x, cand.variables)
    bounds = dataclasses.replace(df.bounds, bending_length_rule="bounds")
    return dataclasses.replace(df, actuator=act, bounds=bounds,
                               name=f"{df.name} (layout search: {cand.layout.code()})")


def candidate_problem(df, cand: Candidate, models, targets="default") -> Problem:
    """The candidate's own :class:`~.problem.Problem` (for checks against the template)."""
    act = layout_actuator(df, cand.layout)
    tg = df.targets[targets] if isinstance(targets, str) else targets
    return Problem(act, tg, dataclasses.replace(df.bounds, bending_length_rule="bounds"), df.weights, "links",
                   models)


__all__ = ["Candidate", "SearchResult", "Template", "search", "rank", "grammar_for",
           "layout_design_file", "layout_actuator", "fabrication_cost", "candidate_problem"]
