"""FElupe, imported on first use: the one place the finite-element checks reach the optional extra.

FElupe (and its JAX constitution module) is an optional dependency (``pip install -e ".[fe]"``), so
it is imported only when a finite-element model is built, never by ``import softjax`` or
``import softjax.fe``.
"""

from __future__ import annotations


def felupe():
    """``(felupe, felupe.constitution.jax)``, or a ModuleNotFoundError that says how to install them."""
    try:
        import felupe as fem  # optional extra: imported only when an FE model is built
        import felupe.constitution.jax as fjax  # optional extra (`fe`)
    except ModuleNotFoundError as exc:  # pragma: no cover - depends on the environment
        raise ModuleNotFoundError(
            "softjax.fe needs FElupe with its automatic-differentiation extra: "
            'install the optional extra with  pip install -e ".[fe]"') from exc
    if not hasattr(fjax, "Hyperelastic"):  # pragma: no cover
        raise ModuleNotFoundError('felupe.constitution.jax is unavailable: pip install -e ".[fe]"')
    return fem, fjax
