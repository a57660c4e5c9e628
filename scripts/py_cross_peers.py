#!/usr/bin/env python3
"""Cross of a numpy-vectorized callable from Python: tensortrain against teneva (and
tntorch when installed), on the same callable, grid and accuracy measure.

Usage (after `pip install ./crates/python teneva`): python scripts/py_cross_peers.py
The Rosenbrock density exp(-R(x)/1000), 10-D on [-2, 2], 64 uniform nodes per axis (the
peer comparison of docs/PERFORMANCE.md). Accuracy: relative error on 10^4 seeded random grid
multi-indices. teneva: cross(e=1e-4, nswp=50, dr_max=2, cache={}) + truncate(1e-4), as in
scripts/compare_peers.py; tntorch: cross(eps=1e-4, rmax=100, max_iter=50); tensortrain's
tolerance is tightened by 10x steps until its error is at most the best peer's. Best wall time of 3 runs; evaluations counted in the callable.
"""

import time

import numpy as np
import tensortrain as tt

D, N, LO, HI, SCALE, SEED = 10, 64, -2.0, 2.0, 1000.0, 20261213


class Counted:
    def __init__(self):
        self.count = 0

    def __call__(self, x):
        self.count += x.shape[0]
        r = np.zeros(x.shape[0])
        for i in range(D - 1):
            r += 100.0 * (x[:, i + 1] - x[:, i] ** 2) ** 2 + (1.0 - x[:, i]) ** 2
        return np.exp(-r / SCALE)


def best(f, repeat=3):
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = f()
        s = time.perf_counter() - t0
        if out is None or s < out[0]:
            out = (s, r)
    return out


def main():
    nodes = np.linspace(LO, HI, N)
    rng = np.random.default_rng(SEED)
    idx = rng.integers(0, N, (10_000, D))
    y = Counted()(nodes[idx])
    rel = lambda v: float(np.linalg.norm(v - y) / np.linalg.norm(y))
    rows = []

    try:
        import teneva

        def run_teneva():
            f = Counted()
            y0 = teneva.rand([N] * D, 1, seed=SEED)
            Y = teneva.cross(lambda i: f(nodes[i]), y0, e=1e-4, nswp=50, dr_max=2, info={}, cache={})
            Y = teneva.truncate(Y, 1e-4)
            return Y, f.count

        s, (Y, ev) = best(run_teneva)
        rows.append(("teneva", 1e-4, s, ev, rel(teneva.get_many(Y, idx)), max(g.shape[2] for g in Y)))
    except ImportError:
        print("teneva not installed: skipped")

    try:
        import torch
        import tntorch as tn

        def run_tntorch():
            torch.manual_seed(SEED)
            f = Counted()

            def fun(*xs):
                return torch.from_numpy(f(torch.stack(xs, dim=1).numpy()))

            grid = [torch.tensor(nodes, dtype=torch.float64)] * D
            t = tn.cross(function=fun, domain=grid, eps=1e-4, rmax=100, max_iter=50,
                         verbose=False, suppress_warnings=True)
            return [c.detach().numpy() for c in t.cores], f.count

        s, (cores, ev) = best(run_tntorch)
        rows.append(("tntorch", 1e-4, s, ev, rel(tt.TT.from_cores(cores)[idx]),
                     max(c.shape[2] for c in cores)))
    except ImportError:
        print("tntorch not installed: skipped")

    dom = tt.Domain.uniform(D, LO, HI, N)
    target = min((r[4] for r in rows), default=1e-4)
    tol = 1e-4
    while True:
        def run_tt():
            f = Counted()
            T = tt.cross(f, dom, tol=tol, max_rank=64, seed=0)
            return T, f.count

        s, (T, ev) = best(run_tt)
        err = rel(T[idx])
        if err <= target or tol < 1e-9:
            break
        tol /= 10
    rows.insert(0, ("tensortrain (Python callable)", tol, s, ev, err, max(T.ranks)))
    print(f"| method | tolerance | wall s | evals | test error | max rank |")
    print("|---|---|---|---|---|---|")
    for m, t, s, ev, e, r in rows:
        print(f"| {m} | {t:.0e} | {s:.3f} | {ev:,} | {e:.1e} | {r} |")


if __name__ == "__main__":
    main()
