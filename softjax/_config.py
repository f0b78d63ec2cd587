"""Process-wide JAX configuration, applied once when :mod:`softjax` is imported.

**float64.** softjax computes in float64: the equilibrium solves converge to residuals of 1e-12 and
the gradient checks compare implicit derivatives with central finite differences, neither of which
float32 can support. Importing softjax therefore calls ``jax.config.update("jax_enable_x64", True)``
before any array is created (``JAX_ENABLE_X64=1`` in the environment does the same for other code).

**Persistent compilation cache**, on by default so that a fresh process does not compile again:
``$SOFTJAX_CACHE_DIR`` (default ``~/.cache/softjax/jax``); ``SOFTJAX_NO_CACHE=1`` turns it off
(:mod:`softjax.core.cache`).
"""

import jax

jax.config.update("jax_enable_x64", True)

from softjax.core.cache import configure_from_environment  # noqa: E402  (after x64)

CACHE_DIR = configure_from_environment()
