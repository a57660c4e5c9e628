# %% [markdown]
# # Cross of an expensive black box, its batches spread over a dask cluster
#
# `tensortrain.cross` calls `f` with whole batches (an `(N, d)` array), so `f` may split each
# batch into chunks and send them to any engine. Here `dask.distributed` with a `LocalCluster`
# (worker processes on this machine). For a real cluster replace the `LocalCluster(...)` by
# the scheduler's address: `Client("tcp://scheduler-host:8786")` (or a `dask_jobqueue`
# cluster on SLURM/PBS, a `dask_kubernetes` one...); nothing else changes. The chunks travel
# as numpy arrays; `simulate` must be importable by the workers (here it lives in this file,
# which dask pickles by value).
#
# Usage: `pip install "dask[distributed]"`, then `python examples/python/dask_cross.py`.

# %%
import os
import time

import numpy as np
import tensortrain as tt

# Seconds of "simulation" per point: a stand-in for a simulator or a slow model (the test
# sets it to 0 through the environment).
COST_PER_POINT = float(os.environ.get("TT_DASK_COST_PER_POINT", "1e-3"))


def simulate(x):
    """The expensive black box: a smooth function of d variables, COST_PER_POINT s a point."""
    time.sleep(COST_PER_POINT * len(x))
    return np.exp(-0.5 * (x**2).sum(axis=1)) * (1 + 0.5 * np.sin(x.sum(axis=1)))


def distributed(client, chunks):
    """A batch function that evaluates each batch as `chunks` pieces on the cluster, in order."""

    def f(x):
        parts = np.array_split(x, min(chunks, len(x)))
        futures = client.map(simulate, parts, pure=False)
        return np.concatenate(client.gather(futures))

    return f


# %%
def main():
    from dask.distributed import Client, LocalCluster

    dom = tt.Domain.uniform(5, -2.0, 2.0, 24)
    params = dict(tol=1e-6, max_rank=8, seed=0)
    t0 = time.perf_counter()
    serial = tt.cross(simulate, dom, **params)
    t_serial = time.perf_counter() - t0
    print(f"serial: {t_serial:.2f} s, {serial.info['evals']} evaluations, ranks {serial.ranks}")
    times = {}
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            f = distributed(client, chunks=4 * workers)
            f(np.zeros((workers, dom.ndim)))  # warm the workers up
            t0 = time.perf_counter()
            T = tt.cross(f, dom, **params)
            times[workers] = time.perf_counter() - t0
            # The same batches in the same order: the same TT, bit for bit.
            assert all(a.tobytes() == b.tobytes() for a, b in zip(T.cores, serial.cores))
            print(f"{workers} worker(s): {times[workers]:.2f} s")
    print(f"speed-up 2 workers / 1 worker: {times[1] / times[2]:.2f}x")


if __name__ == "__main__":
    main()
