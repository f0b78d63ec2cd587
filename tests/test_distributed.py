"""Multi-process sweeps: 2 local CPU processes joined by ``jax.distributed`` equal one process.

Two workers (tests/_distributed_worker.py) call ``jax.distributed.initialize`` with a coordinator on
localhost, each contributing one CPU device; both run the same sweeps over ``sweeps.make_mesh()``
(which then spans both processes) - a toy :func:`softjax.maps.sweeps.batch_map` in padded chunks and
a bending ``sweep_map`` (warm-started ramps) - and process 0 writes the gathered result. This test
process computes the same sweeps on its own and compares.
"""

import os
import re
import socket
import subprocess
import sys
import time

import _distributed_worker as w
import jax
import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
WORKER = os.path.join(HERE, "_distributed_worker.py")
TIMEOUT_S = 240
NPROC = 2
# outputs that depend on the number of devices by design, not on the result
DEVICE_KEYS = {"process_count", "process_index", "n_devices", "n_local_devices", "mesh_size",
               "mesh_processes", "meta_devices"}


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _worker_env() -> dict:
    env = dict(os.environ, JAX_PLATFORMS="cpu", JAX_CPU_COLLECTIVES_IMPLEMENTATION="gloo",
               JAX_NUM_CPU_DEVICES="1", PYTHONUNBUFFERED="1")
    # one CPU device per process, whatever the caller forces for itself
    flags = re.sub(r"--xla_force_host_platform_device_count=\S+", "", env.get("XLA_FLAGS", "")).strip()
    if flags:
        env["XLA_FLAGS"] = flags
    else:
        env.pop("XLA_FLAGS", None)
    return env


def _tail(path, n=4000) -> str:
    try:
        with open(path, errors="replace") as f:
            return f.read()[-n:]
    except OSError:
        return "<no output>"


def _run_workers(out_dir):
    """Start NPROC workers, wait for all (TIMEOUT_S in total); always kill what is left."""
    coordinator = f"127.0.0.1:{_free_port()}"
    env = _worker_env()
    procs, logs = [], []
    try:
        for pid in range(NPROC):
            log = os.path.join(out_dir, f"worker{pid}.log")
            logs.append(log)
            with open(log, "w") as fh:
                cmd = [sys.executable, WORKER, coordinator, str(NPROC), str(pid), out_dir]
                procs.append(subprocess.Popen(cmd, env=env, cwd=HERE, stdout=fh, stderr=subprocess.STDOUT))
        deadline = time.monotonic() + TIMEOUT_S
        for p in procs:
            try:
                p.wait(timeout=max(1.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                break
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                pass
    report = "\n".join(f"--- worker {i} (rc={p.returncode}) ---\n{_tail(log)}"
                       for i, (p, log) in enumerate(zip(procs, logs)))
    return [p.returncode for p in procs], report


def test_two_process_sweep_equals_single_process(tmp_path):
    if not hasattr(jax, "distributed") or not hasattr(jax.distributed, "initialize"):
        pytest.skip("jax.distributed is not available in this JAX build")
    out_dir = str(tmp_path)
    rcs, report = _run_workers(out_dir)
    if any(rc != 0 for rc in rcs) and "address already in use" in report.lower():
        rcs, report = _run_workers(out_dir)  # the free port was taken meanwhile: once more
    assert rcs == [0] * NPROC, f"workers failed or timed out ({TIMEOUT_S} s):\n{report}"

    dist = dict(np.load(os.path.join(out_dir, "result_dist2.npz")))
    # the sweep really ran on one mesh of 2 devices from 2 processes
    assert int(dist["process_count"]) == NPROC, report
    assert int(dist["n_devices"]) == NPROC and int(dist["n_local_devices"]) == 1, report
    assert int(dist["mesh_size"]) == NPROC and dist["mesh_processes"].tolist() == [0, 1], report
    assert int(dist["meta_devices"]) == NPROC

    # every process ends with the full, identical result
    for pid in range(1, NPROC):
        seen = dict(np.load(os.path.join(out_dir, f"seen_dist2_p{pid}.npz")))
        assert int(seen["process_index"]) == pid
        for k in dist.keys() - DEVICE_KEYS:
            np.testing.assert_array_equal(seen[k], dist[k], err_msg=f"process {pid}: {k}")

    # the same sweeps in this single process
    ref = w.run_sweeps()
    assert int(ref["process_count"]) == 1
    assert set(ref) == set(dist)
    for k in sorted(set(ref) - DEVICE_KEYS):
        a, b = dist[k], np.asarray(ref[k])
        assert a.shape == b.shape and a.dtype == b.dtype, (k, a.shape, b.shape, a.dtype, b.dtype)
        if a.dtype == bool:
            np.testing.assert_array_equal(a, b, err_msg=k)
        else:
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=0, equal_nan=True, err_msg=k)
    np.testing.assert_array_equal(dist["map_mask"], ref["map_mask"])
    assert np.isfinite(dist["map_kappa"][~dist["map_mask"]]).all() and (~dist["map_mask"]).any()
    assert np.ptp(dist["map_kappa"][~dist["map_mask"]]) > 0  # a real map, not a constant
