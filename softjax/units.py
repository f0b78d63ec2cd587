"""Unit conversion between the user boundary and the internal unit system, in one place.

User boundary (API arguments, design files, CLI, plots): **mm, kPa, degrees**.
Internal (every pure JAX function): **mm, MPa (= N/mm^2), radians**, so forces come out in N and
moments/torques in N*mm.

Every public function converts with these helpers and nothing else; jitted inner functions never
see kPa or degrees.
"""

import jax.numpy as jnp

KPA_PER_MPA = 1000.0


def kpa_to_mpa(p_kpa):
    """Pressure or modulus, kPa -> MPa (N/mm^2)."""
    return jnp.asarray(p_kpa, dtype=float) / KPA_PER_MPA


def mpa_to_kpa(p_mpa):
    """Pressure or modulus, MPa (N/mm^2) -> kPa."""
    return jnp.asarray(p_mpa, dtype=float) * KPA_PER_MPA


def deg_to_rad(angle_deg):
    """Angle, degrees -> radians."""
    return jnp.deg2rad(jnp.asarray(angle_deg, dtype=float))


def rad_to_deg(angle_rad):
    """Angle, radians -> degrees."""
    return jnp.rad2deg(jnp.asarray(angle_rad, dtype=float))
