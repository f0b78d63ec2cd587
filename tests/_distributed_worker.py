"""Worker for tests/test_distributed.py: one process of a multi-process (multi-host style) CPU sweep.

Usage: ``python _distributed_worker.py COORDINATOR NUM_PROCESSES PROCESS_ID OUT_DIR``; with
``NUM_PROCESSES == 0`` it runs the same sweeps in a plain single process (no jax.distributed) - the
reference. Process 0 (or the single process) writes ``OUT_DIR/result_<tag>.npz``.

The sweeps are defined here once (:func:`run_sweeps`) so that the distributed and the reference runs
execute exactly the same code.
"""

from __future__ import annotations

import os
import sys

import numpy as np

ALPHA = np.linspace(5.0, 85.0, 8)
PRESSURE = np.linspace(0.0, 60.0, 5)
TOY_N, TOY_CHUNK = 7, 4  # 2 chunks of 4 over the mesh, the last one padded


def toy(element, shared):
    """Tiny element-wise function with a replicated ``shared`` argument."""
    import jax.numpy as jnp

    a, b = element
    return {"f": jnp.sin(a) * shared[0] + b ** 2 * shared[1], "g": jnp.stack([a + b, a * b])}


def run_sweeps() -> dict:
    import jax
    import jax.numpy as jnp

    import softjax
    from softjax.maps import sweeps

    mesh = sweeps.make_mesh()
    a = np.linspace(-1.0, 2.0, TOY_N)
    b = np.linspace(0.5, 3.5, TOY_N) ** 1.5
    out = sweeps.batch_map(toy, (a, b), jnp.array([1.5, -0.25]), chunk_size=TOY_CHUNK, mesh=mesh,
                           progress=False)
    res = softjax.maps.sweep_map("bending", ("alpha", ALPHA), ("pressure", PRESSURE), mesh=mesh,
                                 progress=False)
    d = {"toy_f": out["f"], "toy_g": out["g"]}
    d.update({f"map_{k}": np.asarray(v) for k, v in res.to_npz_dict().items()})
    d["map_mask"] = res.mask
    d["process_count"] = np.array(jax.process_count())
    d["process_index"] = np.array(jax.process_index())
    d["n_devices"] = np.array(len(jax.devices()))
    d["n_local_devices"] = np.array(len(jax.local_devices()))
    d["mesh_size"] = np.array(mesh.devices.size)
    d["mesh_processes"] = np.array(sorted({dev.process_index for dev in mesh.devices.flat}))
    d["meta_devices"] = np.array(res.meta["devices"])
    return d


def main(argv):
    coordinator, nproc, pid, out_dir = argv[1], int(argv[2]), int(argv[3]), argv[4]
    import jax

    if nproc > 0:
        # before any other JAX call (and before importing softjax)
        jax.distributed.initialize(coordinator_address=coordinator, num_processes=nproc, process_id=pid,
                                   initialization_timeout=120)
    d = run_sweeps()
    tag = f"dist{nproc}" if nproc > 0 else "single"
    if jax.process_index() == 0:
        path = os.path.join(out_dir, f"result_{tag}.npz")
        np.savez(path + ".tmp.npz", **d)
        os.replace(path + ".tmp.npz", path)
    # every process also records what it saw (its gathered result must equal process 0's)
    np.savez(os.path.join(out_dir, f"seen_{tag}_p{pid}.npz"), **d)
    if nproc > 0:
        jax.distributed.shutdown()
    print(f"worker {pid}/{nproc} done", flush=True)


if __name__ == "__main__":
    main(sys.argv)
