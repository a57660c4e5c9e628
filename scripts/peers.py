"""What the peer comparisons share: running `tt`, TT cores as .npz files, the same numpy
evaluation of every method's cores, best-of-N timing and the command line.

The comparison scripts import it from their own folder (`python scripts/NAME.py` puts
scripts/ first on the module path).
"""

import argparse
import json
import subprocess
import time

import numpy as np


def tt_eval(cores, idx):
    """Evaluate a TT given as (r0, n, r1) numpy cores at integer multi-indices (rows)."""
    v = np.ones((idx.shape[0], 1))
    for k, g in enumerate(cores):
        v = np.einsum("sa,sab->sb", v, g[:, idx[:, k], :].transpose(1, 0, 2))
    return v[:, 0]


def write_cores(path, cores):
    """Write cores as the .npz that `tt` reads (`core_0`, `core_1`, ...)."""
    np.savez(path, **{f"core_{k}": g for k, g in enumerate(cores)})


def read_cores(path, d):
    """The `d` cores of an .npz model written by `tt`."""
    z = np.load(path)
    return [z[f"core_{k}"] for k in range(d)]


def run_tt(tt_bin, args, env=None):
    """Run `tt ARGS` and return its JSON report (the last line of stdout); stop with its
    stderr if it fails."""
    res = subprocess.run([tt_bin] + args, capture_output=True, text=True, env=env)
    if res.returncode != 0:
        raise SystemExit(f"tt {' '.join(args)} failed: {res.stderr}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def best_time(repeat, f):
    """The best wall time in seconds of `repeat` calls of `f()` (at least one), and the
    result of the last call."""
    best, out = np.inf, None
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t0)
    return best, out


def best_reported(repeat, f):
    """The best of the `seconds` that `repeat` reports of `f()` give (at least one), and the
    last report: `tt`'s own timing, without process start and file input."""
    best, rep = np.inf, None
    for _ in range(max(1, repeat)):
        rep = f()
        best = min(best, rep["seconds"])
    return best, rep


def arg_parser(repeat):
    """The options every comparison takes: --tt, --quick, --repeat (default `repeat`) and
    --out."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--tt", required=True, help="the tt binary")
    ap.add_argument("--quick", action="store_true", help="smaller cases")
    ap.add_argument("--repeat", type=int, default=repeat,
                    help="best wall time of this many runs")
    ap.add_argument("--out", default=None, help="write the results as JSON here")
    return ap


def write_rows(path, rows):
    """The result rows as JSON at `path` (nothing without `--out`)."""
    if path:
        with open(path, "w") as f:
            json.dump(rows, f, indent=1)
