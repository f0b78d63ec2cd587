import jax

jax.config.update("jax_enable_x64", True)

import os  # noqa: E402

import softjax  # noqa: E402,F401

# The test session runs without JAX's persistent compilation cache (and so do the subprocesses its tests
# start): three clean-clone CI runs lost a pytest-xdist worker to a segmentation fault inside JAX's
# cache code while it serialised or loaded an executable (compilation_cache.put_executable_and_time /
# get_executable_and_time), with a shared folder and with one folder per worker alike. Every test
# still compiles what it runs; only the on-disk copies are skipped.
os.environ["SOFTJAX_NO_CACHE"] = "1"
from softjax.core.cache import compilation_cache  # noqa: E402

compilation_cache(None)
