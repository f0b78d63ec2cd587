"""float64 is on whichever way softjax is reached, even through an empty namespace package.

A folder named ``softjax`` without ``__init__.py`` in the current directory (the checkout's root
when Python starts in its parent) makes ``import softjax`` an empty namespace package, so
``softjax/__init__.py`` never runs; every subpackage still enables float64 itself
(``softjax._config``), and the situation is reported with a warning.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import jax.numpy as jnp
import numpy as np

from softjax import bending, tube

SCRIPT = """
import json, warnings
warnings.simplefilter("always")
with warnings.catch_warnings(record=True) as seen:
    from softjax import bending, tube
import jax, jax.numpy as jnp
st = tube.state(tube.make_params((40.0, -40.0)), 20.0)
print(json.dumps({"x64": bool(jax.config.jax_enable_x64), "dtype": str(jnp.asarray(1.0).dtype),
                  "lambda_z": float(st.lambda_z), "bend": float(bending.bend_angle_deg(
                      bending.make_params(), 40.0, 60.0)),
                  "warnings": [str(w.message) for w in seen]}))
"""


def _run(cwd):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "JAX_ENABLE_X64")}
    out = subprocess.run([sys.executable, "-c", SCRIPT], cwd=cwd, env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_float64_and_a_warning_through_an_empty_namespace_package(tmp_path):
    (tmp_path / "softjax").mkdir()  # a folder named softjax, no __init__.py: the checkout-root trap
    got = _run(tmp_path)
    assert got["x64"] and got["dtype"] == "float64"
    # the same states as this (float64) process, to rounding
    ref = float(tube.state(tube.make_params((40.0, -40.0)), 20.0).lambda_z)
    np.testing.assert_allclose(got["lambda_z"], ref, rtol=1e-12)
    np.testing.assert_allclose(got["bend"], float(bending.bend_angle_deg(bending.make_params(), 40.0, 60.0)),
                               rtol=1e-12)
    assert any("namespace" in w or "no __init__.py" in w for w in got["warnings"]), got["warnings"]


def test_an_ordinary_import_is_float64_and_silent(tmp_path):
    got = _run(tmp_path)
    assert got["x64"] and got["dtype"] == "float64"
    assert not [w for w in got["warnings"] if "softjax" in w], got["warnings"]
    assert jnp.asarray(1.0).dtype == jnp.float64  # and this process too
