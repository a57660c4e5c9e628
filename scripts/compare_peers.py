"""Compare `tt cross` with teneva.cross (+ teneva.truncate) and tntorch.cross.

Every method approximates the same function on the same uniform grid (n nodes per axis
including both ends). Accuracy is measured identically for all: the relative error
||y - y_tt|| / ||y|| on 10^4 random grid multi-indices (seeded), evaluating each method's
cores with the same numpy code. Wall time includes process start for `tt` (it runs as a
subprocess and writes an .npz model) and excludes Python import time for the peers.
Evaluations are counted inside the function wrappers of the peers, and taken from the JSON
report of `tt`.
"""

import os
import sys
import tempfile
import time

import numpy as np

from peers import (arg_parser, best_reported, best_time, read_cores, run_tt, tt_eval,
                   write_cores, write_rows)

SEED = 20261213


def rosenbrock_density(d, scale):
    def f(x):
        r = np.zeros(x.shape[0])
        for i in range(d - 1):
            r += 100.0 * (x[:, i + 1] - x[:, i] ** 2) ** 2 + (1.0 - x[:, i]) ** 2
        return np.exp(-r / scale)

    terms = [
        f"100*(x{i + 1} - x{i}^2)^2 + (1 - x{i})^2" for i in range(d - 1)
    ]
    expr = f"exp(-({' + '.join(terms)}) / {scale})"
    return f, expr


def sum_of_sines(d):
    def f(x):
        return sum(np.sin((k + 1) * x[:, k]) for k in range(d))

    expr = " + ".join(f"sin({k + 1}*x{k})" for k in range(d))
    return f, expr


def gmm(d, components, sigma, seed):
    rng = np.random.default_rng(seed)
    centers = rng.uniform(-0.5, 0.5, size=(components, d))
    weights = rng.uniform(0.5, 1.0, size=components)

    def f(x):
        out = np.zeros(x.shape[0])
        for w, c in zip(weights, centers):
            out += w * np.exp(-np.sum((x - c) ** 2, axis=1) / (2 * sigma**2))
        return out

    parts = []
    for w, c in zip(weights, centers):
        sq = " + ".join(f"(x{k} - ({float(c[k])!r}))^2" for k in range(d))
        parts.append(f"{float(w)!r}*exp(-({sq}) / {float(2 * sigma**2)!r})")
    return f, " + ".join(parts)


def problems(quick):
    n = 32 if quick else 64
    return [
        dict(name="rosenbrock-density-10d", d=10, n=n, lo=-2.0, hi=2.0, tol=1e-4,
             fn=rosenbrock_density(10, 1000.0)),
        dict(name="sum-of-sines-10d", d=10, n=n, lo=-np.pi, hi=np.pi, tol=1e-6,
             fn=sum_of_sines(10)),
        dict(name="gmm5-30d", d=30, n=n, lo=-1.0, hi=1.0, tol=1e-6,
             fn=gmm(30, 5, 1.0, 7)),
    ]


def tt_rel_diff(a, b):
    """||a - b||_F / ||a||_F for TTs given as lists of (r0, n, r1) cores, by the O(d n r^3)
    Gram contraction (teneva.norm of a difference forms a rank-r^2 TT and runs out of memory
    at r = 96)."""
    def dot(x, y):
        m = np.ones((1, 1))
        for gx, gy in zip(x, y):
            m = np.einsum("ab,aic,bid->cd", m, gx, gy, optimize=True)
        return float(m[0, 0])
    aa, bb, ab = dot(a, a), dot(b, b), dot(a, b)
    return float(np.sqrt(max(aa + bb - 2 * ab, 0.0) / aa))


def rel_err(y, yh):
    return float(np.linalg.norm(y - yh) / np.linalg.norm(y))


class Counted:
    def __init__(self, f):
        self.f = f
        self.count = 0

    def __call__(self, x):
        self.count += x.shape[0]
        return self.f(x)


def run_teneva(p, nodes, test_idx, y_test):
    import teneva

    f = Counted(p["fn"][0])
    def grid_f(idx):
        return f(nodes[idx])

    t0 = time.perf_counter()
    y0 = teneva.rand([p["n"]] * p["d"], 1, seed=SEED)
    info = {}
    y = teneva.cross(grid_f, y0, e=p["tol"], nswp=50, dr_max=2, info=info, cache={})
    y = teneva.truncate(y, p["tol"])
    secs = time.perf_counter() - t0
    err = rel_err(y_test, tt_eval(y, test_idx))
    return dict(method="teneva", seconds=secs, evals=f.count, error=err,
                max_rank=max(g.shape[2] for g in y))


def run_tntorch(p, nodes, test_idx, y_test):
    import torch
    import tntorch as tn

    torch.manual_seed(SEED)
    f = Counted(p["fn"][0])

    def fun(*xs):
        x = torch.stack(xs, dim=1).numpy()
        return torch.from_numpy(f(x))

    dom = [torch.tensor(nodes, dtype=torch.float64)] * p["d"]
    t0 = time.perf_counter()
    t = tn.cross(function=fun, domain=dom, eps=p["tol"], rmax=100, max_iter=50,
                 verbose=False, suppress_warnings=True)
    secs = time.perf_counter() - t0
    cores = [c.detach().numpy() for c in t.cores]
    err = rel_err(y_test, tt_eval(cores, test_idx))
    return dict(method="tntorch", seconds=secs, evals=f.count, error=err,
                max_rank=max(c.shape[2] for c in cores))


def run_cross(p, tt_bin, test_idx, y_test, threads, tol):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "model.npz")
        args = ["cross", "--expr", p["fn"][1], "--dim", str(p["d"]),
                "--bounds", f"{p['lo']!r}:{p['hi']!r}", "--grid", str(p["n"]),
                "--tol", str(tol), "--seed", "0", "--output", out, "--json"]
        env = dict(os.environ)
        if threads:
            env["RAYON_NUM_THREADS"] = str(threads)
        t0 = time.perf_counter()
        rep = run_tt(tt_bin, args, env=env)
        secs = time.perf_counter() - t0
        cores = read_cores(out, p["d"])
    err = rel_err(y_test, tt_eval(cores, test_idx))
    return dict(method="tt", seconds=secs, evals=rep["evals"], error=err,
                max_rank=rep["max_rank"], internal_seconds=rep["seconds"], tol=tol)


def run_rounding(tt_bin, quick, repeat):
    """teneva.truncate against `tt round` on the same TT: S = A + 1e-3 B with A, B random
    rank-r TTs (rank 2r), rounded back to rank r (the error is then about 1e-3, and both
    should reach the same quasi-optimal value). Our time is the rounding alone as `tt round --json`
    reports it (file input/output excluded), teneva's the in-process call."""
    import teneva

    grid = [(10, 32, 8), (10, 32, 32), (10, 64, 32), (30, 64, 32)]
    if quick:
        grid = grid[:2]
    rows = []
    print("\nrounding: A + 1e-3 B (rank 2r) back to rank r")
    print(f"{'case':<20}{'teneva s':>10}{'tt s':>10}{'ratio':>8}{'teneva err':>12}{'tt err':>10}")
    for d, n, r in grid:
        a = teneva.rand([n] * d, r, seed=1)
        b = teneva.rand([n] * d, r, seed=2)
        s = teneva.add(a, teneva.mul(1e-3, b))
        best_t, y = best_time(repeat, lambda: teneva.truncate(s, 1e-12, r))
        err_teneva = tt_rel_diff(s, y)
        with tempfile.TemporaryDirectory() as tmp:
            src = os.path.join(tmp, "s.npz")
            out = os.path.join(tmp, "y.npz")
            write_cores(src, s)
            best_o, _ = best_reported(repeat, lambda: run_tt(
                tt_bin, ["round", src, "--tol", "1e-12", "--max-rank", str(r),
                         "--output", out, "--json"]))
            ours = read_cores(out, d)
        err_ours = tt_rel_diff(s, ours)
        case = f"d={d},n={n},r={r}"
        print(f"{case:<20}{best_t:>10.4f}{best_o:>10.4f}{best_t / best_o:>7.1f}x"
              f"{err_teneva:>12.3e}{err_ours:>10.3e}")
        rows.append(dict(problem=f"round/{case}", teneva_seconds=best_t, tt_seconds=best_o,
                         speedup=best_t / best_o, teneva_error=err_teneva, tt_error=err_ours))
    return rows


def main():
    ap = arg_parser(repeat=3)
    ap.add_argument("--threads", type=int, default=None, help="RAYON_NUM_THREADS for tt")
    args = ap.parse_args()
    rows = []
    for p in problems(args.quick):
        nodes = np.linspace(p["lo"], p["hi"], p["n"])
        rng = np.random.default_rng(SEED)
        test_idx = rng.integers(0, p["n"], size=(10_000, p["d"]))
        y_test = p["fn"][0](nodes[test_idx])
        results = []
        for runner in ("teneva", "tntorch"):
            best = None
            for _ in range(args.repeat):
                try:
                    if runner == "teneva":
                        r = run_teneva(p, nodes, test_idx, y_test)
                    else:
                        r = run_tntorch(p, nodes, test_idx, y_test)
                except Exception as e:  # report and go on
                    r = dict(method=runner, error=float("nan"), seconds=float("nan"),
                             evals=0, max_rank=0, failed=str(e)[:200])
                if best is None or r["seconds"] < best["seconds"]:
                    best = r
            best["problem"] = p["name"]
            results.append(best)
        # Equal or better accuracy: tighten our tolerance until our test error is at most the
        # best peer's (the tolerance used is reported).
        # Errors below 1e-12 are rounding noise for every method: treat them as equal.
        target = max(1e-12, min((r["error"] for r in results if np.isfinite(r["error"])),
                                default=np.inf))
        ours = None
        for tol in (p["tol"] * f for f in (1, 0.1, 0.01, 0.001)):
            ours = None
            for _ in range(args.repeat):
                r = run_cross(p, args.tt, test_idx, y_test, args.threads, tol)
                if ours is None or r["seconds"] < ours["seconds"]:
                    ours = r
            if ours["error"] <= target:
                break
        ours["problem"] = p["name"]
        results.insert(0, ours)
        peers = [r for r in results if r["method"] != "tt" and np.isfinite(r["seconds"])]
        ours = results[0]
        fastest = min(peers, key=lambda r: r["seconds"]) if peers else None
        for r in results:
            r["speedup_vs_fastest_peer"] = (
                fastest["seconds"] / ours["seconds"] if (fastest and r is ours) else None)
            rows.append(r)
        print(f"\n{p['name']} (d={p['d']}, n={p['n']}, peers at tol={p['tol']}, "
              f"tt at tol={ours['tol']:g})")
        print(f"{'method':<9}{'seconds':>10}{'evals':>10}{'test err':>11}{'rank':>6}")
        for r in results:
            print(f"{r['method']:<9}{r['seconds']:>10.4f}{r['evals']:>10}"
                  f"{r['error']:>11.2e}{r['max_rank']:>6}")
        if fastest:
            print(f"tt vs fastest peer ({fastest['method']}): "
                  f"{fastest['seconds'] / ours['seconds']:.1f}x faster wall time, "
                  f"{ours['evals'] / max(fastest['evals'], 1):.2f}x the evaluations")
    rows.extend(run_rounding(args.tt, args.quick, args.repeat))
    write_rows(args.out, rows)


if __name__ == "__main__":
    sys.exit(main())
