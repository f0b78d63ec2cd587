"""Files: atomic JSON output (:mod:`.jsonio`)."""

from softjax import _config  # noqa: F401  (float64 and the cache, whichever part is imported first)
