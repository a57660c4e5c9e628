"""The dask example: a cross whose batches run on a LocalCluster with 1 and 2 worker
processes, checked there to give the serial cross's TT bit for bit (skipped without
dask.distributed). It runs as a script, as a user runs it: worker processes unpickle the
example's functions from its `__main__` by value."""

import os
import pathlib
import subprocess
import sys

import pytest

pytest.importorskip("dask.distributed")
EXAMPLE = pathlib.Path(__file__).resolve().parents[3] / "examples" / "python" / "dask_cross.py"


def test_dask_example_runs_and_matches_serial(tmp_path):
    env = dict(os.environ, TT_DASK_COST_PER_POINT="0")
    r = subprocess.run([sys.executable, str(EXAMPLE)], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-4000:]
    assert "2 worker(s)" in r.stdout and "speed-up" in r.stdout
