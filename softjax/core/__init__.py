"""Numerical core: each tool exists once here and every model and application uses it.

* :mod:`.solver` -- damped Newton root solve with implicit differentiation (the one place);
* :mod:`.continuation` -- warm-started paths and first-maximum (limit-point) location;
* :mod:`.units`, :mod:`.validation`, :mod:`.errors` -- user-unit conversion, input checks, error types;
* :mod:`.transforms` -- bounded <-> unconstrained design-variable maps (forward and inverse).
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
