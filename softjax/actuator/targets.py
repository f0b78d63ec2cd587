"""Forward simulation of a given design and generation of target configurations.

The design files' targets are generated with :func:`simulate` from the published designs of
docs/physics.md section 5 (the recorded finger trajectories are not public): that is their provenance.
:func:`max_errors` is a simulation's largest distance from its targets.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from softjax.actuator.chain import Pose, forward, measures
from softjax.actuator.segments import Actuator, lines, responses
from softjax.actuator.verdict import MaxErrors
from softjax.core import units
from softjax.core.cache import memo


class Simulation(NamedTuple):
    """A design at N pressures (user units): links_mm (N, n_links), bends_deg (N, nj), twists_deg
    (N, nj), ell_mm / psi_deg / theta_deg (N, n_seg), feasible (N, n_seg), pose (batched Pose, mm),
    pressures_kpa (N,)."""

    links_mm: np.ndarray
    bends_deg: np.ndarray
    twists_deg: np.ndarray
    ell_mm: np.ndarray
    psi_deg: np.ndarray
    theta_deg: np.ndarray
    feasible: np.ndarray
    pose: Pose
    pressures_kpa: np.ndarray


def simulate_internal(models, actuator: Actuator, alpha, l0, pressures):
    """alpha (n_seg,) rad, l0 (n_seg,) mm, pressures (N,) MPa -> (Measures, ell, psi, theta,
    feasible, Pose), batched over pressures. Pure JAX."""

    def one(P):
        r = responses(models, actuator, alpha, P)
        ell, psi, th = lines(models, actuator, alpha, r, l0)
        return measures(actuator, ell, psi, th), ell, psi, th, r.feasible, forward(actuator, ell, psi, th)

    return jax.vmap(one)(pressures)


def as_simulation(links, bends, twists, ell, psi, theta, feasible, pose, pressures_kpa) -> Simulation:
    """A :class:`Simulation` (NumPy, user units) from internal-unit results batched over N pressures.

    Parameters
    ----------
    links : array (N, n_links)
        Link lengths, mm.
    bends, twists : array (N, n_joints)
        Bend and twist angles at the joints, rad.
    ell, psi, theta : array (N, n_seg)
        Per-segment line length (mm), bend (rad), end twist (rad).
    feasible : array (N, n_seg) of bool
        The segments' ``ok`` flags.
    pose : Pose
        Batched :func:`softjax.actuator.chain.forward` result, mm.
    pressures_kpa : array (N,)
        The pressures, kPa.

    Returns
    -------
    Simulation
    """
    d = lambda a: np.asarray(units.rad_to_deg(np.asarray(a)))  # noqa: E731
    return Simulation(
        np.asarray(links),
        d(bends),
        d(twists),
        np.asarray(ell),
        d(psi),
        d(theta),
        np.asarray(feasible),
        jax.tree_util.tree_map(np.asarray, pose),
        np.asarray(pressures_kpa, float),
    )


def simulate(models, actuator: Actuator, alpha_deg, length_mm, pressures_kpa) -> Simulation:
    """Eager forward model of one design at the given pressures.

    Parameters
    ----------
    models : ElastomerModels
        The physics (or a stand-in with the same methods).
    actuator : Actuator
        The segment layout.
    alpha_deg, length_mm : array (n_seg,)
        Fibre angle (deg) and initial length (mm) of every segment.
    pressures_kpa : array (N,)
        Pressures, kPa.

    Returns
    -------
    Simulation
        User units (mm, degrees, kPa).
    """

    # one jitted program per (models, actuator), reused by every later call (memo)
    f = memo(("simulate", models, actuator),
             lambda: jax.jit(lambda a, l, p: simulate_internal(models, actuator, a, l, p)))
    m, ell, psi, th, ok, pose = f(
        units.deg_to_rad(alpha_deg),
        jnp.asarray(length_mm, float),
        units.kpa_to_mpa(pressures_kpa),
    )
    return as_simulation(m.links, m.bends, m.twists, ell, psi, th, ok, pose, pressures_kpa)


def max_errors(problem, sim, configurations=None) -> MaxErrors:
    """Largest |achieved - target| over the given configurations (default all): links (mm), bends
    (deg) and, when twists are targets, twists (deg); each None when no configuration is given."""
    t = problem.targets
    cs = list(range(t.n)) if configurations is None else list(configurations)
    twist = t.twists_deg is not None
    if not cs:
        return MaxErrors(None, None, None, twist)
    worst = lambda a, b: float(np.max(np.abs(a[cs] - np.asarray(b)[cs])))
    return MaxErrors(worst(sim.links_mm, t.links_mm), worst(sim.bends_deg, t.bends_deg),
                     worst(sim.twists_deg, t.twists_deg) if twist else None, twist)


def published(actuator: Actuator):
    """(alpha_deg, length_mm) of the published design recorded in the segments (None if absent)."""
    a = [s.published_alpha_deg for s in actuator.segments]
    l_ = [s.published_length_mm for s in actuator.segments]
    if any(v is None for v in a + l_):
        return None
    return np.array(a, float), np.array(l_, float)


def toml_targets(sim: Simulation, pressures_kpa, provenance: str, twist: bool, digits: int = 2) -> str:
    """The ``[targets]`` table text for a design file."""

    def mat(a):
        return "[\n" + "".join("  [" + ", ".join(f"{v:.{digits}f}" for v in row) + "],\n" for row in a) + "]"

    out = [
        f'provenance = """{provenance}"""',
        "pressures_kpa = [" + ", ".join(f"{p:g}" for p in pressures_kpa) + "]",
        "link_lengths_mm = " + mat(sim.links_mm),
        "bend_angles_deg = " + mat(sim.bends_deg),
    ]
    if twist:
        out.append("twist_angles_deg = " + mat(sim.twists_deg))
    return "\n".join(out) + "\n"
