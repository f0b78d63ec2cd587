import jax

jax.config.update("jax_enable_x64", True)

import os  # noqa: E402

import softjax  # noqa: E402,F401

# Each pytest-xdist worker keeps its own persistent-compilation-cache folder (below the one the
# session was given), so no worker loads an executable another process is writing or has written:
# two clean-clone runs crashed a worker with a segmentation fault inside JAX's cache read
# (compilation_cache.get_executable_and_time) while both workers shared one folder.
_worker = os.environ.get("PYTEST_XDIST_WORKER")
if _worker and not os.environ.get("SOFTJAX_NO_CACHE"):
    from softjax.core.cache import compilation_cache, default_cache_dir

    _base = os.environ.get("SOFTJAX_CACHE_DIR") or default_cache_dir()
    _own = os.path.join(_base, f"pytest-{_worker}")
    os.environ["SOFTJAX_CACHE_DIR"] = _own  # subprocesses started by this worker's tests use it too
    compilation_cache(_own)
