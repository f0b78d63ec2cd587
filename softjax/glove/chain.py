"""A minimal 3-D chain of textile segments that bend and twist at once (the glove's twisting thumb,
docs/physics.md section 6.5).

NOTE: softjax.actuator.chain is the project's 3-D chain (the elastomer designs); softjax.glove and
softjax.actuator are on one import layer and may not import each other, so this module composes the chain
itself, with the same frame and the same joint measures (docs/physics.md section 5.2): the line is
carried by a frame R = [t, n, b] (columns), the base frame t = +x, n = +z, b = -y; a bending piece turns
the tangent towards -n (about b by -psi) and a twist turns the frame about t (right-handed). Should the
design chain be moved to a lower layer, this module reduces to a call of it.

The one difference: a textile segment with its knit's wale at an angle bends AND twists along its whole
length (docs/physics.md section 4.7), at constant rates, so its piece is the rigid motion
exp(xi) of SE(3) with the body twist xi = (omega; v) = ((tau, 0, -psi); (ell, 0, 0)) in the local
frame: a helix of length ``ell`` whose tangent turns by ``psi`` while the frame turns by ``tau`` about
it. tau = 0 is exactly the circular arc of the design chain; psi = tau = 0 a straight piece of length
ell. Pure JAX (jax.scipy.linalg.expm: differentiable forward and reverse).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

__all__ = ["BASE_FRAME", "ChainPose", "piece", "compose"]

BASE_FRAME = np.column_stack([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
"""The base frame [t, n, b] as columns: t = +x, n = +z (top side), b = t x n = -y (as the design chain)."""


def piece(ell, psi, tau):
    """The rigid motion of one piece in its local frame: (R (3, 3), p (3,)).

    Parameters
    ----------
    ell : float
        Length along the line, mm.
    psi : float
        Bend: the tangent turns by psi towards -n, rad.
    tau : float
        Twist: the frame turns by tau about the tangent (right-handed), rad, at a constant rate along the
        piece (together with the bend).

    Returns
    -------
    (R, p)
        Rotation (3, 3) of the end frame and displacement (3,) of the end, mm, both in the local frame
        of the piece's start. Jittable, differentiable in all three.
    """
    z = 0.0 * ell
    xi = jnp.array([[z, psi, z, ell],       # hat(w) with w = (tau, 0, -psi): rows of [[0, -w3, w2], ...]
                    [-psi, z, -tau, z],
                    [z, tau, z, z],
                    [z, z, z, z]])
    g = jax.scipy.linalg.expm(xi)
    return g[:3, :3], g[:3, 3]


class ChainPose(NamedTuple):
    """A chain of pieces (mm): ``points`` (k + 1, 3) piece boundaries from the base (origin);
    ``frames`` (k + 1, 3, 3) frames [t, n, b] as columns there; ``middles`` (k, 3) the middle of each
    piece (the joints are the middles of the bending pieces)."""

    points: jnp.ndarray
    frames: jnp.ndarray
    middles: jnp.ndarray


def compose(ell, psi, tau) -> ChainPose:
    """Walk the pieces (:func:`piece`) from the base frame :data:`BASE_FRAME`.

    Parameters
    ----------
    ell, psi, tau : array (k,)
        Length (mm), bend (rad) and twist (rad) of each piece (a straight gap: psi = tau = 0).

    Returns
    -------
    ChainPose
        Boundaries, frames and middles (the middle: the piece of half length, half bend, half twist).
        Pure JAX; the number of pieces is static.
    """
    ell, psi, tau = (jnp.asarray(a, float) for a in (ell, psi, tau))
    p = jnp.zeros(3)
    R = jnp.asarray(BASE_FRAME)
    points, frames, middles = [p], [R], []
    for i in range(ell.shape[0]):
        Rh, ph = piece(ell[i] / 2.0, psi[i] / 2.0, tau[i] / 2.0)
        middles.append(p + R @ ph)
        Ri, pi = piece(ell[i], psi[i], tau[i])
        p = p + R @ pi
        R = R @ Ri
        points.append(p)
        frames.append(R)
    return ChainPose(jnp.stack(points), jnp.stack(frames), jnp.stack(middles))
