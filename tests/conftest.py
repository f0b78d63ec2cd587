import jax

jax.config.update("jax_enable_x64", True)

import gc  # noqa: E402
import os  # noqa: E402
import pathlib  # noqa: E402

import pytest  # noqa: E402

import softjax  # noqa: E402,F401

# The test session (both xdist workers and the subprocesses its tests start) shares one persistent
# compilation cache, under the ignored .pytest_cache/ of the checkout: a program that several test files
# compile (the tube solves, the index-finger design program, ...) is compiled once per run and loaded
# by every later file and worker. JAX locks each entry (the cache is bounded, softjax.core.cache), so
# the two workers never read one half-written. A clean clone starts with an empty cache.
_CACHE = pathlib.Path(__file__).resolve().parents[1] / ".pytest_cache" / "softjax-jax"
os.environ.pop("SOFTJAX_NO_CACHE", None)
os.environ["SOFTJAX_CACHE_DIR"] = str(_CACHE)
from softjax.core.cache import compilation_cache, memory_maps  # noqa: E402

compilation_cache(str(_CACHE))

# Every executable XLA compiles for the CPU (or loads from the cache) keeps a few memory mappings of
# JIT code until it is freed, and JAX keeps compiled executables for the life of the process. A
# pytest-xdist worker that runs dozens of test files holds tens of thousands of programs (eager-mode
# gradients through loops compile one per primitive) and reached 63,000 of Linux's default 65,530
# mappings (vm.max_map_count); the next compilation then failed to map its code and the worker died
# with a segmentation fault inside XLA. After each test file whose worker holds more than MAX_MAPS
# mappings the compiled programs are dropped (jax.clear_caches), which unmaps them.
MAX_MAPS = 20_000


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_programs():
    yield
    n = memory_maps()
    if n is not None and n > MAX_MAPS:
        jax.clear_caches()
        gc.collect()
