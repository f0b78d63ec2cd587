"""The compiled-program tables of softjax.core.cache: ``memo`` (in process) and ``Program`` (traced
programs kept on disk with jax.export): one build per key, the same numbers from a loaded program as
from the traced one, derivatives computed inside the program, a new shape a new program."""

import uuid

import jax
import jax.numpy as jnp
import numpy as np

from softjax.core import cache


def test_memo_builds_once_per_key_and_not_for_unhashable_keys():
    calls = []
    key = ("test-memo", uuid.uuid4().hex)
    a = cache.memo(key, lambda: calls.append(1) or object())
    b = cache.memo(key, lambda: calls.append(1) or object())
    assert a is b and len(calls) == 1 and cache.memoised(key)
    c = cache.memo(["unhashable"], lambda: calls.append(1) or object())
    d = cache.memo(["unhashable"], lambda: calls.append(1) or object())
    assert c is not d and len(calls) == 3 and not cache.memoised(["unhashable"])


def _fn(x, w):
    # a value and its exact gradient, both computed inside the program
    f = lambda x: jnp.sum(w * jnp.sin(x) ** 2)
    return f(x), jax.grad(f)(x)


def test_program_traced_once_then_loaded_from_disk_with_equal_results():
    key = ("test-program", uuid.uuid4().hex)  # a key no earlier run has written
    x, w = np.linspace(0.1, 1.0, 5), np.arange(1.0, 6.0)
    first = cache.Program(_fn, key, "test")
    v1, g1 = first(x, w)
    if not jax.config.jax_enable_compilation_cache or not jax.config.jax_compilation_cache_dir:
        assert first.exported == first.loaded == 0  # no cache folder: simply jitted
        return
    assert first.exported == 1 and first.loaded == 0
    again = cache.Program(_fn, key, "test")  # a fresh object, as in a new process
    v2, g2 = again(x, w)
    assert again.loaded == 1 and again.exported == 0
    np.testing.assert_array_equal(np.asarray(v1), np.asarray(v2))
    np.testing.assert_allclose(np.asarray(g2), w * np.sin(2 * x), rtol=1e-14)  # d/dx w sin^2 x
    v3, _ = again(x[:3], w[:3])  # another shape: another program (traced, not the 5-element one)
    assert again.exported == 1
    np.testing.assert_allclose(float(v3), float(np.sum(w[:3] * np.sin(x[:3]) ** 2)), rtol=1e-14)


def test_a_program_jax_cannot_export_still_runs_and_says_why_it_was_not_kept():
    if not jax.config.jax_enable_compilation_cache or not jax.config.jax_compilation_cache_dir:
        return  # nothing is kept without a cache folder
    calls = []

    def with_callback(x):  # a host callback: jax.export refuses it
        jax.debug.callback(lambda v: calls.append(float(v)), x[0])
        return 2.0 * x

    prog = cache.Program(with_callback, ("test-callback", uuid.uuid4().hex), "test")
    y = prog(np.arange(3.0))
    jax.effects_barrier()
    np.testing.assert_array_equal(np.asarray(y), [0.0, 2.0, 4.0])
    assert calls == [0.0]
    assert prog.exported == 0 and prog.not_kept == 1 and prog.reason.startswith("not exportable")
