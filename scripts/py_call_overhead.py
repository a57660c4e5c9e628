#!/usr/bin/env python3
"""Per-call cost of `TT.__call__` and `TT.__getitem__` from Python, at 1 and 10^5 points.

Usage (after `pip install ./crates/python`): python scripts/py_call_overhead.py
A TT with d = 10, n = 64, inner ranks 8 on [-1, 1]^10 (random cores, seed 0), linear
interpolation; points uniform in the box. Prints the median over 7 repeats of the mean
time per call (timeit, autoranged loop counts).
"""

import timeit

import numpy as np
import tensortrain as tt

D, N, R = 10, 64, 8


def tensor():
    rng = np.random.default_rng(0)
    r = [1] + [R] * (D - 1) + [1]
    cores = [rng.standard_normal((r[k], N, r[k + 1])) / np.sqrt(r[k]) for k in range(D)]
    return tt.TT.from_cores(cores, tt.Domain.uniform(D, -1.0, 1.0, N))


def per_call(stmt, g):
    t = timeit.Timer(stmt, globals=g)
    loops, _ = t.autorange()
    return float(np.median(t.repeat(repeat=7, number=loops))) / loops


def main():
    T = tensor()
    rng = np.random.default_rng(1)
    rows = []
    for n in (1, 100_000):
        x = rng.uniform(-1, 1, (n, D))
        idx = rng.integers(0, N, (n, D))
        g = {"T": T, "x": x, "idx": idx, "x0": x[0], "np": np}
        rows.append((n, "T(x)", per_call("T(x)", g)))
        rows.append((n, "T[idx]", per_call("T[idx]", g)))
        if n == 1:
            rows.append((n, "T(x0) (one (d,) point, float out)", per_call("T(x0)", g)))
            rows.append((n, "np.asarray(x) (reference)", per_call("np.asarray(x)", g)))
    print(f"d = {D}, n = {N}, r = {R}, tensortrain {tt.__version__}, numpy {np.__version__}")
    print("| points | call | time per call | per point |")
    print("|---|---|---|---|")
    for n, what, s in rows:
        print(f"| {n} | `{what}` | {s * 1e6:.2f} µs | {s / n * 1e9:.1f} ns |")


if __name__ == "__main__":
    main()
