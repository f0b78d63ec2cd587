import jax

jax.config.update("jax_enable_x64", True)

import gc  # noqa: E402
import os  # noqa: E402

import pytest  # noqa: E402

import softjax  # noqa: E402,F401

# The test session runs without JAX's persistent compilation cache (and so do the subprocesses its tests
# start): a clean clone starts with an empty cache, and every test then compiles what it runs.
os.environ["SOFTJAX_NO_CACHE"] = "1"
from softjax.core.cache import compilation_cache, memory_maps  # noqa: E402

compilation_cache(None)

# Every executable XLA compiles for the CPU keeps a few memory mappings of JIT code until it is freed,
# and JAX keeps compiled executables for the life of the process. A pytest-xdist worker that runs
# dozens of test files compiles tens of thousands of programs (eager-mode gradients through loops
# compile one per primitive) and reached 63,000 of Linux's default 65,530 mappings
# (vm.max_map_count); the next compilation then failed to map its code and the worker died with a
# segmentation fault inside XLA. After each test file whose worker holds more than MAX_MAPS mappings
# the compiled programs are dropped (jax.clear_caches), which unmaps them.
MAX_MAPS = 20_000


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_programs():
    yield
    n = memory_maps()
    if n is not None and n > MAX_MAPS:
        jax.clear_caches()
        gc.collect()
