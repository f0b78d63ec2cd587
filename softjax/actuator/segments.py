"""Segments and actuators, and the one function that asks a physical model for a segment's state.

An actuator is an ordered list of segments fed by one pressure (docs/physics.md section 5). Each segment
is extending (tube, fibres at +-alpha), twisting (tube, one family at +alpha), expanding (tube,
+-alpha, kept for completeness; axially it behaves like an extending segment) or bending (the
bending model of section 3, fibres at +-alpha).

Per configuration pressure a segment is summarised by three numbers that the 3-D chain needs:

* ``line`` - length of the line that follows the motion (mm): ``lambda_z * l0`` for tube segments;
  for a bending segment ``l0 + Ri psi (cos phi_bar + 1)`` on the top line (phi = pi, rho = Ri) and
  ``l0 - Ri psi (1 - cos phi_bar)`` on the bottom line (phi = 0), psi = kappa * l0 (section 3, A.5.2);
* ``psi`` - bend angle (rad), ``kappa * l0`` for bending segments, 0 otherwise;
* ``theta`` - end twist (rad), ``tau * lambda_z * l0`` for tube segments (tau per deformed length), 0
  for bending segments (no twist, section 3).

plus ``feasible``: the model's ``ok`` flag (softjax.core.contract): a converged, stable, physically
admissible equilibrium on the loaded branch, below the segment's limit pressure.

Materials per segment (docs/physics.md section 5.1): every segment is made of the actuator's
``Materials.elastomer`` unless its :class:`SegmentSpec` names another (``elastomer``). A tube segment's
wall takes that elastomer's shear modulus from the materials library. A bending segment's model uses
one effective modulus (section 3.1, the source's mu_bar = 78 kPa fitted for the actuator's elastomer);
a bending segment of another elastomer E scales it by the ratio of the library moduli,
``mu_bar(E) = bending_mu_kpa * mu(E) / mu(Materials.elastomer)`` (the fitted correction factor
mu_bar / mu = 78 / 85 is kept), unless the segment sets its own ``bending_mu_kpa`` (a fit of its own).
:func:`segment_modulus_kpa` is that rule.

Fibre counts (section 2.1): a family holds ``n = fibre_density sin|alpha|`` fibres, continuous by
default (differentiable); with ``Materials.whole_fibres`` the models use the whole count
``round(fibre_density sin|alpha|)`` instead (its fibre volume per unit length ``n pi r_f^2 / sin|alpha|``),
piecewise smooth in alpha with zero derivative of the count itself (:func:`fibre_count`).

The physics is reached only through :class:`ElastomerModels` (softjax.tube / softjax.bending); tests
may pass any object with the same three methods (``respond``, ``line_length``, ``bend_pressure``).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax import bending, tube
from softjax.core import defaults, units
from softjax.core.continuation import LimitPoint
from softjax.materials import get_material

KINDS = ("extending", "twisting", "bending", "expanding")
TUBE_KINDS = ("extending", "twisting", "expanding")
FOLLOW = ("top", "bottom")


@dataclass(frozen=True)
class SegmentSpec:
    """One segment of an actuator (user units: mm, degrees).

    kind: one of :data:`KINDS`; name: label (e.g. ``"bend1"``); alpha_deg / length_mm: starting
    values for the design (the length of an extending segment is derived from the link lengths);
    alpha_bounds_deg / length_bounds_mm: bounds (None = the actuator-wide defaults);
    published_alpha_deg / published_length_mm: a reference design, reported next to the result;
    elastomer: library name of the segment's elastomer (None = the actuator's ``Materials.elastomer``);
    bending_mu_kpa: a bending segment's own effective modulus, kPa (None = scaled from the actuator's,
    :func:`segment_modulus_kpa`).
    """

    kind: str
    name: str
    alpha_deg: float = 5.0
    length_mm: float = 10.0
    alpha_bounds_deg: tuple[float, float] | None = None
    length_bounds_mm: tuple[float, float] | None = None
    published_alpha_deg: float | None = None
    published_length_mm: float | None = None
    elastomer: str | None = None
    bending_mu_kpa: float | None = None

    @property
    def families(self) -> int:
        return 1 if self.kind == "twisting" else 2


@dataclass(frozen=True)
class Materials:
    """Materials and cross-section shared by the segments (user units).

    Tube segments: ``elastomer`` (neo-Hookean wall), ``fibre``, inner radius ``Ri_mm``, wall
    ``wall_mm``, effective fibre layer ``fibre_layer_mm``, ``fibre_density`` (fibres per family per
    sin|alpha|), ``whole_fibres`` (the models use whole fibre counts ``round(fibre_density sin|alpha|)``
    instead of the continuous count). Bending segments: the fitted effective modulus ``bending_mu_kpa``
    (section 3) of a bending segment made of ``elastomer``, outer radius ``Ri_mm + wall_mm``,
    neutral-axis angle ``phi_bar_deg``. Defaults: the thesis values of :mod:`softjax.core.defaults`.
    """

    elastomer: str = "Dragon Skin 10"
    fibre: str = "Kevlar fibre"
    Ri_mm: float = defaults.RI_MM
    wall_mm: float = defaults.WALL_MM
    fibre_layer_mm: float = defaults.FIBRE_LAYER_MM
    fibre_density: float = defaults.FIBRE_DENSITY
    bending_mu_kpa: float = defaults.BENDING_MU_KPA
    phi_bar_deg: float = defaults.PHI_BAR_DEG
    whole_fibres: bool = False


def elastomer_mu_kpa(name: str) -> float:
    """Shear modulus (kPa) of a neo-Hookean library elastomer.

    Parameters
    ----------
    name : str
        Library name (:func:`softjax.materials.material_names`), e.g. ``"Smooth-Sil 950"``.

    Returns
    -------
    float
        mu, kPa.

    Raises
    ------
    ValueError
        An unknown name or a material that is not a neo-Hookean elastomer (listing the allowed ones).
    """

    return float(units.mpa_to_kpa(get_material(name, law="neo-hookean").params.mu))


def segment_elastomer(materials: Materials, seg: SegmentSpec) -> str:
    """The elastomer a segment is made of: its own, or the actuator's."""
    return seg.elastomer if seg.elastomer is not None else materials.elastomer


def segment_modulus_kpa(materials: Materials, seg: SegmentSpec) -> float:
    """The modulus the segment's model uses, kPa (docs/physics.md sections 3.1 and 5.1).

    Parameters
    ----------
    materials : Materials
        The actuator's materials.
    seg : SegmentSpec
        The segment.

    Returns
    -------
    float
        Tube segments: mu of the segment's elastomer (library). Bending segments: its own
        ``bending_mu_kpa`` if set, else ``materials.bending_mu_kpa * mu(elastomer) /
        mu(materials.elastomer)`` (equal to ``materials.bending_mu_kpa`` for the actuator's elastomer).
    """
    name = segment_elastomer(materials, seg)
    if seg.kind != "bending":
        return elastomer_mu_kpa(name)
    if seg.bending_mu_kpa is not None:
        return float(seg.bending_mu_kpa)
    if name == materials.elastomer:
        return float(materials.bending_mu_kpa)
    return float(materials.bending_mu_kpa) * elastomer_mu_kpa(name) / elastomer_mu_kpa(materials.elastomer)


def fibre_count(density, alpha, whole: bool):
    """Fibres per family, ``density sin|alpha|``, or its nearest whole number when ``whole``.

    Parameters
    ----------
    density : float
        Fibres per family per unit sin|alpha| (the thesis: 13).
    alpha : array
        Fibre angle from the hoop direction, rad.
    whole : bool
        Round to whole fibres (``jnp.round``: half to even; its derivative is zero).

    Returns
    -------
    array
        Fibres per family (same shape as ``alpha``).
    """
    n = density * jnp.abs(jnp.sin(alpha))
    return jnp.round(n) if whole else n


@dataclass(frozen=True)
class Actuator:
    """An ordered list of segments with its materials and the line that follows the motion.

    follow: ``"top"`` (finger on top of the actuator, the source's designs) or ``"bottom"``
    (glove-mounted); first_link: ``"base"`` (first link from the actuator's base) or
    ``"first_joint"`` (links start at the middle of the first bending segment, as for the thumb).
    """

    segments: tuple[SegmentSpec, ...]
    materials: Materials = field(default_factory=Materials)
    follow: str = "top"
    first_link: str = "base"

    def __post_init__(self):
        if self.follow not in FOLLOW:
            raise ValueError(f"follow = {self.follow!r}; allowed: {FOLLOW}")
        if self.first_link not in ("base", "first_joint"):
            raise ValueError(f"first_link = {self.first_link!r}; allowed: 'base', 'first_joint'")
        for s in self.segments:
            if s.kind not in KINDS:
                raise ValueError(f"segment {s.name!r}: kind = {s.kind!r}; allowed: {KINDS}")
        if not any(s.kind == "bending" for s in self.segments):
            raise ValueError("an actuator needs at least one bending segment (a joint)")

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(s.kind for s in self.segments)

    @property
    def joints(self) -> tuple[int, ...]:
        """Segment indices of the bending segments (one joint at the middle of each)."""
        return tuple(i for i, k in enumerate(self.kinds) if k == "bending")

    def with_follow(self, follow: str) -> Actuator:
        return Actuator(self.segments, self.materials, follow, self.first_link)


class Response(NamedTuple):
    """Equilibrium of one segment at one pressure (internal units): lambda_z (-), tau (rad/mm of
    deformed length), kappa (rad/mm), feasible (bool: the model's ``ok`` -- converged, stable,
    physically admissible and below the segment's limit pressure)."""

    lambda_z: jnp.ndarray
    tau: jnp.ndarray
    kappa: jnp.ndarray
    feasible: jnp.ndarray


class ElastomerModels:
    """Dispatch to softjax.tube (extending, twisting, expanding) and softjax.bending (bending).

    Base parameters are built once, eagerly and validated, from :class:`Materials`; the fibre angle
    is swapped in under tracing (``params._replace(alpha=...)``) so the response is differentiable
    in alpha and pressure by implicit differentiation through softjax.core.solver.solve.

    Parameters
    ----------
    materials : Materials
        Materials and cross-section (user units).
    tube_opts : softjax.tube.Options, optional
        Static options of the tube solves and limit searches (default ``tube.Options()``, mode
        ``"free"``).
    bending_opts : softjax.bending.Options, optional
        Static options of the bending solves (default ``bending.Options()``).
    """

    def __init__(self, materials: Materials = Materials(), tube_opts=None, bending_opts=None):
        self._tube, self._bending = tube, bending
        self.tube_opts = tube.Options() if tube_opts is None else tube_opts
        self.bending_opts = bending.Options() if bending_opts is None else bending_opts
        self.whole = False  # whole fibre counts besides materials.whole_fibres (see with_whole)
        m = self.materials = materials
        self.Ri = float(m.Ri_mm)
        self.phi_bar = float(units.deg_to_rad(m.phi_bar_deg))
        wall = dict(Ri=m.Ri_mm, wall=m.wall_mm, fibre_layer=m.fibre_layer_mm, elastomer=m.elastomer,
                    fibre=m.fibre, fibre_density=m.fibre_density)
        self.tube_params = tube.make_params(alpha_deg=(40.0, -40.0), **wall)
        self.twist_params = tube.make_params(alpha_deg=(5.0,), **wall)
        self.bend_params = bending.make_params(
            alpha_deg=(5.0, -5.0),
            Ri=m.Ri_mm,
            Ro=m.Ri_mm + m.wall_mm,
            fibre_layer=m.fibre_layer_mm,
            mu_kpa=m.bending_mu_kpa,
            phi_bar_deg=m.phi_bar_deg,
        )

    def _key(self):
        return (type(self), self.materials, self.tube_opts, self.bending_opts)

    def __eq__(self, other):
        # equal configuration, equal models: problems built twice from one file compare equal, so
        # their compiled programs are reused (softjax.actuator.optimise.design_program)
        return isinstance(other, ElastomerModels) and self._key() == other._key()

    def __hash__(self):
        return hash(self._key())

    def __repr__(self):
        # stable across processes (a key of the traced programs kept on disk, softjax.core.cache.Program)
        return f"ElastomerModels({self.materials!r}, {self.tube_opts!r}, {self.bending_opts!r})"

    def with_whole(self, whole):
        """A copy whose fibre counts are whole where ``whole`` is true: a Python or traced boolean
        scalar (the design program takes it as an argument, so one compiled program evaluates both the
        continuous design and its fabrication-rounded recipe). With ``materials.whole_fibres`` the
        counts are whole whatever ``whole``. Used inside compiled programs; the copy compares and
        hashes as the original (``whole`` is a value, not configuration)."""

        m = copy.copy(self)
        m.whole = whole
        return m

    def segment_moduli(self, actuator: Actuator):
        """Per-segment moduli (MPa, (n_seg,) NumPy) when some segment has its own elastomer or
        bending modulus (:func:`segment_modulus_kpa`); None when every segment uses the actuator's
        materials (the base parameters then hold the moduli)."""
        if all(s.elastomer is None and s.bending_mu_kpa is None for s in actuator.segments):
            return None
        kpa = [segment_modulus_kpa(self.materials, s) for s in actuator.segments]
        return np.asarray(units.kpa_to_mpa(np.asarray(kpa, float)))

    def _params(self, kind, alpha, mu=None):
        if kind == "twisting":
            p = self.twist_params._replace(alpha=jnp.reshape(alpha, (1,)))
        elif kind == "bending":
            p = self.bend_params._replace(alpha=jnp.stack([alpha, -alpha]))
        else:
            p = self.tube_params._replace(alpha=jnp.stack([alpha, -alpha]))
        if mu is not None:
            p = p._replace(mu_limited=mu, mu_extensible=mu) if kind == "bending" else p._replace(mu=mu)
        whole = True if self.materials.whole_fibres else self.whole
        if whole is not False:
            # V_k = n pi r_f^2 / sin|alpha| with the whole count n: density = n / sin|alpha|
            s = jnp.maximum(jnp.abs(jnp.sin(alpha)), 1e-12)
            d = fibre_count(p.density, alpha, True) / s  # p.density: materials.fibre_density
            p = p._replace(density=d if whole is True else jnp.where(whole, d, p.density))
        return p

    def limit_pressure(self, kind: str, alpha, mu=None):
        """Pressure (MPa) above which a tube segment with fibre angle ``alpha`` (rad) has no answer:
        its first pressure maximum on the loaded branch, or the largest pressure the limit search
        covered when it found none (:func:`softjax.tube.limit_pressure`). ``mu``: the segment's wall
        modulus, MPa (None: the actuator's). A flag threshold only: no derivatives flow through it.
        Jittable."""
        p = jax.lax.stop_gradient(self._params(kind, alpha, mu))
        return self._tube.limit_pressure(p, opts=self.tube_opts).load

    def respond(self, kind: str, alpha, pressure, mu=None, p_limit=None) -> Response:
        """State of a ``kind`` segment with fibre angle ``alpha`` (rad) at ``pressure`` (MPa).

        ``mu``: the segment's modulus, MPa (tube wall, or the bending model's effective modulus;
        None: the actuator's, :meth:`segment_moduli`). ``feasible`` is the model's ``ok``: for a tube
        segment, converged, stable, admissible and at most its :meth:`limit_pressure` (``p_limit``,
        MPa, when the caller has it already); for a bending segment, ``softjax.bending.solve(...).ok``.
        Jittable, vmappable; assumes valid input.
        """
        p = self._params(kind, alpha, mu)
        if kind == "bending":
            st = self._bending.solve(p, pressure, opts=self.bending_opts)
            one = jnp.ones_like(st.kappa)
            return Response(one, 0.0 * one, st.kappa, st.ok)
        if p_limit is None:
            p_limit = self.limit_pressure(kind, alpha, mu)
        # the limit as a bare pressure bound: found, at p_limit (the contract's below_limit is then
        # pressure <= p_limit, the same ok as the full LimitPoint of limit_pressure)
        bound = LimitPoint(jnp.asarray(True), jnp.nan, p_limit, jnp.nan)
        st = self._tube.solve(p, pressure, limit=bound, opts=self.tube_opts)
        return Response(st.lambda_z, st.tau, 0.0 * st.lambda_z, st.ok)

    def line_length(self, kind: str, alpha, resp: Response, l0, follow: str):
        """Length (mm) of the following line of a segment of initial length ``l0`` (mm)."""
        if kind != "bending":
            return resp.lambda_z * l0
        p = self._params(kind, alpha)
        if follow == "top":
            return self._bending.top_line_length(p, resp.kappa, l0)
        return self._bending.bottom_line_length(p, resp.kappa, l0)

    def bend_pressure(self, alpha, kappa, mu=None):
        """Pressure (MPa) at which a bending segment reaches curvature ``kappa`` (rad/mm):
        the explicit inverse model of section 3. ``mu``: its effective modulus, MPa (None: the
        actuator's)."""
        return self._bending.pressure_of_curvature(self._params("bending", alpha, mu), kappa)


def base_moduli(models, actuator: Actuator) -> np.ndarray:
    """Every segment's modulus, MPa, (n_seg,) NumPy: its own (:func:`moduli`) or, where every segment
    uses the actuator's materials, the models' base parameters (tube wall mu; the bending model's
    effective modulus). Used by :func:`responses` with relative ``scale`` factors (tolerances)."""
    mu = moduli(models, actuator)
    if mu is not None:
        return np.asarray(mu, float)
    out = []
    for k in actuator.kinds:
        if k == "bending":
            out.append(float(models.bend_params.mu_limited))
        elif k == "twisting":
            out.append(float(models.twist_params.mu))
        else:
            out.append(float(models.tube_params.mu))
    return np.asarray(out, float)


def moduli(models, actuator: Actuator):
    """Per-segment moduli (MPa, (n_seg,)) of ``models`` for ``actuator``, or None (every segment uses
    the models' own; also for stand-in models without ``segment_moduli``)."""
    f = getattr(models, "segment_moduli", None)
    return None if f is None else f(actuator)


def responses(models, actuator: Actuator, alpha, pressure, scale=None) -> Response:
    """Equilibrium of every segment at one pressure: alpha (n_seg,) rad, pressure () MPa ->
    :class:`Response` with fields (n_seg,). Pure JAX; vmap over pressure for configurations.

    Segments of the same kind go through one vmapped solve (one traced solve per kind keeps the
    compiled program small); per-segment moduli (:func:`moduli`) are vmapped with the angles.
    ``scale`` (n_seg,), optional: relative factors multiplying every segment's modulus
    (:func:`base_moduli`; traced, so sampled material spreads need no recompilation,
    softjax.actuator.tolerance). None (default): the moduli as they are, by the unchanged code path."""
    kinds = actuator.kinds
    mu = moduli(models, actuator)
    if scale is not None:
        mu = jnp.asarray(base_moduli(models, actuator)) * scale
    out = [None] * len(kinds)
    for kind in dict.fromkeys(kinds):
        idx = [i for i, k in enumerate(kinds) if k == kind]
        if mu is None:
            r = jax.vmap(lambda a, k=kind: models.respond(k, a, pressure))(alpha[np.array(idx)])
        else:
            r = jax.vmap(lambda a, m, k=kind: models.respond(k, a, pressure, mu=m))(
                alpha[np.array(idx)], jnp.asarray(mu[np.array(idx)])
            )
        for j, i in enumerate(idx):
            out[i] = Response(*(jnp.asarray(f[j]) for f in r))
    return Response(
        *(jnp.stack([jnp.asarray(o[f], float) for o in out]) for f in range(3)),
        jnp.stack([jnp.asarray(o.feasible) for o in out]),
    )


class ResponseTable(NamedTuple):
    """Every segment's response at every configuration of a batch of designs and its first derivatives
    (:func:`response_table`): ``value`` a :class:`Response` with fields (S, N, n_seg); ``d_alpha``,
    ``d_pressure``, ``d_modulus`` (S, N, n_seg, 3): d(lambda_z, tau, kappa)/d(the segment's fibre
    angle, rad), /d(the configuration's pressure, MPa) and /d(the segment's modulus, MPa; zero when
    the table was built without moduli); None when built without derivatives."""

    value: Response
    d_alpha: jnp.ndarray | None
    d_pressure: jnp.ndarray | None
    d_modulus: jnp.ndarray | None


def response_table(models, actuator: Actuator, alpha, P, scale=None,
                   derivatives: bool = True) -> ResponseTable:
    """The responses of every segment at every configuration of S designs, from one flat batch of solves.

    The states of one segment kind at all S x N x n_kind (design, configuration, segment) points go
    through one ``vmap`` of :meth:`ElastomerModels.respond`, with (``derivatives``) their derivatives
    w.r.t. the angle, the pressure and the modulus from ``jax.jacfwd`` (implicit differentiation
    through the solves); a tube segment's limit pressure depends on its angle and modulus only, so it
    is searched once per (design, segment), S x n_kind searches in one ``vmap``, and handed to the
    solves. Flat batches keep the traced program shallow (one batching level instead of one per
    nested loop: designs, configurations, segments). Pure JAX.

    Parameters
    ----------
    models : ElastomerModels
        The physics (stand-in models: ``respond`` only).
    actuator : Actuator
        The layout.
    alpha : array (S, n_seg)
        Fibre angles, rad.
    P : array (S, N)
        Configuration pressures, MPa.
    scale : array (S, n_seg), optional
        Relative factors of every segment's modulus (:func:`base_moduli`; as :func:`responses`).
    derivatives : bool
        Also the first derivatives (static).

    Returns
    -------
    ResponseTable
        Fields (S, N, n_seg) and derivatives (S, N, n_seg, 3).
    """
    kinds = actuator.kinds
    S, n = alpha.shape
    N = P.shape[1]
    mu = moduli(models, actuator)
    if scale is not None:
        mu = jnp.asarray(base_moduli(models, actuator)) * scale  # (S, n)
    elif mu is not None:
        mu = jnp.broadcast_to(jnp.asarray(mu, float), (S, n))
    val = jnp.zeros((S, N, n, 3))
    ders = [jnp.zeros((S, N, n, 3)) for _ in range(3)]
    ok = jnp.zeros((S, N, n), bool)
    for kind in dict.fromkeys(kinds):
        idx = np.array([i for i, k in enumerate(kinds) if k == kind])
        nk = len(idx)
        a = alpha[:, idx]  # (S, nk)
        m = None if mu is None else mu[:, idx]
        lim = None
        if kind != "bending" and hasattr(models, "limit_pressure"):  # (stand-in models decide themselves)
            lim = jax.vmap(lambda a_, m_, k=kind: models.limit_pressure(k, a_, m_))(
                a.ravel(), None if m is None else m.ravel()).reshape(S, nk)

        def fields(a_, p_, m_, l_, k=kind):
            kw = {} if m_ is None else {"mu": m_}
            r = models.respond(k, a_, p_, **kw, **({} if l_ is None else {"p_limit": l_}))
            v = jnp.stack([r.lambda_z, r.tau, r.kappa])
            return v, (v, r.feasible)

        def one(a_, p_, m_, l_):
            if not derivatives:
                v, (_, f) = fields(a_, p_, m_, l_)
                return v, None, None, None, f
            if m_ is None:
                (ja, jp), (v, f) = jax.jacfwd(fields, argnums=(0, 1), has_aux=True)(a_, p_, m_, l_)
                return v, ja, jp, jnp.zeros_like(ja), f
            (ja, jp, jm), (v, f) = jax.jacfwd(fields, argnums=(0, 1, 2), has_aux=True)(a_, p_, m_, l_)
            return v, ja, jp, jm, f

        def grid(x, nk=nk):  # (S, nk) -> (S N nk,): every configuration of every design
            return None if x is None else jnp.broadcast_to(x[:, None, :], (S, N, nk)).ravel()

        v, ja, jp, jm, f = jax.vmap(one)(grid(a), jnp.broadcast_to(P[:, :, None], (S, N, nk)).ravel(),
                                         grid(m), grid(lim))
        val = val.at[:, :, idx].set(v.reshape(S, N, nk, 3))
        if derivatives:
            ders = [d.at[:, :, idx].set(x.reshape(S, N, nk, 3)) for d, x in zip(ders, (ja, jp, jm))]
        ok = ok.at[:, :, idx].set(f.reshape(S, N, nk))
    value = Response(val[..., 0], val[..., 1], val[..., 2], ok)
    return ResponseTable(value, *(ders if derivatives else (None, None, None)))


def linearised(table: ResponseTable, alpha, P, mu=None) -> Response:
    """One design's responses (fields (N, n_seg)) from its row of a :class:`ResponseTable`, carrying
    the first derivatives w.r.t. ``alpha`` (n_seg,) rad, ``P`` (N,) MPa and ``mu`` (n_seg,) MPa (the
    segments' moduli, optional): the tabulated value plus ``d_alpha (alpha - stop_gradient(alpha))``
    and the like, which is the value exactly (the increments are zero) and whose forward derivative is
    the tabulated one. Exact for first derivatives only (``jacfwd`` of a design or of a perturbation);
    second derivatives need :func:`responses`. A table without derivatives gives its values."""
    v = table.value
    if table.d_alpha is None:
        return v
    sg = jax.lax.stop_gradient
    incs = [(table.d_alpha, (alpha - sg(alpha))[None, :]), (table.d_pressure, (P - sg(P))[:, None])]
    if mu is not None:
        incs.append((table.d_modulus, (mu - sg(mu))[None, :]))
    f = [getattr(v, name) + sum(d[..., j] * inc for d, inc in incs)
         for j, name in enumerate(("lambda_z", "tau", "kappa"))]
    return Response(f[0], f[1], f[2], v.feasible)


def lines(models, actuator: Actuator, alpha, resp: Response, l0):
    """Following-line length (mm), bend psi (rad) and end twist theta (rad) of every segment,
    each (n_seg,), from the responses (fields (n_seg,)) and initial lengths l0 (n_seg,) mm."""
    ell = jnp.stack(
        [
            models.line_length(k, alpha[i], Response(*(f[i] for f in resp)), l0[i], actuator.follow)
            for i, k in enumerate(actuator.kinds)
        ]
    )
    return ell, resp.kappa * l0, resp.tau * resp.lambda_z * l0
