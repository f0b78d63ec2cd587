"""Materials: strain-energy laws of invariants, the material library, kinematics and stresses.

:mod:`.laws` holds the laws (few-line pure functions ``W(I1, I4, params)``) and the thesis library;
:mod:`.kinematics` the invariants; :mod:`.quantity` the stresses, obtained only by ``jax.grad`` of
the energies.
"""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
from softjax.materials.laws import *  # noqa: F401,F403
from softjax.materials.laws import LIBRARY  # noqa: F401
