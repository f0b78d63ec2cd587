"""Process-wide JAX configuration, applied once when :mod:`softjax` is imported.

softjax computes in float64: the equilibrium solves converge to residuals of 1e-12 and the
gradient checks compare implicit derivatives with central finite differences, neither of which
float32 can support. Importing softjax therefore calls ``jax.config.update("jax_enable_x64", True)``
before any array is created. Set it yourself before importing other JAX code if you want the whole
process to agree (``JAX_ENABLE_X64=1`` in the environment does the same).
"""

import jax

jax.config.update("jax_enable_x64", True)
