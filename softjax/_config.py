"""Process-wide JAX configuration, applied once when :mod:`softjax` is imported.

**float64.** softjax computes in float64: the equilibrium solves converge to residuals of 1e-12 and
the gradient checks compare implicit derivatives with central finite differences, neither of which
float32 can support. Importing softjax therefore calls ``jax.config.update("jax_enable_x64", True)``
before any array is created (``JAX_ENABLE_X64=1`` in the environment does the same for other code).

**Persistent compilation cache**, on by default so that a fresh process does not compile again:
``$SOFTJAX_CACHE_DIR`` (default ``~/.cache/softjax/jax``); ``SOFTJAX_NO_CACHE=1`` turns it off
(:mod:`softjax.core.cache`).

Every subpackage imports this module first, so float64 is on whichever part of softjax a program
imports first, even when ``softjax`` itself resolves to an empty namespace package (a folder named
``softjax`` without ``__init__.py`` in the current directory, such as the checkout's root when
Python starts in its parent): that case is also reported with a warning, since the bare
``import softjax`` then defines none of softjax's names.
"""

import os
import sys
import warnings

import jax

jax.config.update("jax_enable_x64", True)

from softjax.core.cache import configure_from_environment  # noqa: E402  (after x64)

CACHE_DIR = configure_from_environment()

_top = sys.modules.get("softjax")
if _top is not None and getattr(_top, "__file__", None) is None:  # a namespace package, not softjax
    warnings.warn(
        f"'import softjax' found the folder {', '.join(map(str, _top.__path__))} (no __init__.py: "
        "probably the checkout's root, because Python started in its parent folder), not the softjax "
        f"package; its subpackages still load from {os.path.dirname(__file__)} with float64 on, but "
        "'softjax.<name>' needs 'from softjax import <name>' first. Start Python in another folder.",
        stacklevel=2)
