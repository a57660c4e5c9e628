"""Compare `tt sample` and `tt search` with teneva's `sample`, `sample_square` and `optima_tt`.

The same random TT (teneva.rand, seeded) goes to both sides as an .npz of cores. Our times are
the sampling / search alone as `tt ... --json` reports them (process start and file input
excluded; file loading of the model is a few ms), teneva's the in-process call, best of
`--repeat` runs. Sample quality: the same exact distribution, so we compare the mean log
probability of the samples (both should agree within the Monte-Carlo error). optima_tt: both
return the largest |P| found; we report the value each finds and the time.
"""

import os
import tempfile

import numpy as np

from peers import arg_parser, best_reported, best_time, run_tt, tt_eval, write_cores, write_rows


class ScalarChoice:
    """numpy >= 2 returns an array from `choice(n, size=1)`, which teneva 0.14.11's
    `sample_square` assigns to a scalar (a ValueError). This wrapper returns the scalar for
    `size=1` and otherwise delegates to a seeded `numpy.random.Generator` unchanged."""

    def __init__(self, seed):
        self.g = np.random.default_rng(seed)

    def choice(self, n, size=None, p=None, replace=True):
        r = self.g.choice(n, size=size, p=p, replace=replace)
        return r[0] if size == 1 else r

    def __getattr__(self, name):
        return getattr(self.g, name)


def sampling(tt_bin, repeat, quick):
    import teneva

    d, n, r, m = (30, 64, 20, 10_000) if not quick else (10, 32, 8, 2_000)
    y = teneva.rand([n] * d, r, seed=1)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        src = os.path.join(tmp, "p.npz")
        out = os.path.join(tmp, "s.npy")
        write_cores(src, y)
        best_o, _ = best_reported(repeat, lambda: run_tt(
            tt_bin, ["sample", src, "--count", str(m), "--indices", "--seed", "1",
                     "--output", out, "--json"]))
        ours = np.load(out)
        best_s, theirs = best_time(repeat // 2, lambda: teneva.sample_square(
            y, m, unique=False, seed=ScalarChoice(1)))
        best_p, _ = best_time(repeat // 2, lambda: teneva.sample(y, m, seed=1))
    lp_o = np.mean(np.log(tt_eval(y, ours) ** 2))
    lp_t = np.mean(np.log(tt_eval(y, np.asarray(theirs)) ** 2))
    flops = m * d * n * r * r * 2
    print(f"sampling {m} samples of Pr ∝ P^2, d={d}, n={n}, r={r}:")
    print(f"  tt sample            {best_o:9.4f} s  ({flops / best_o / 1e9:5.1f} GFlop/s of 2 N d n r^2)")
    print(f"  teneva.sample_square {best_s:9.4f} s  ratio {best_s / best_o:7.1f}x")
    print(f"  teneva.sample        {best_p:9.4f} s  ratio {best_p / best_o:7.1f}x")
    print(f"  mean log P^2 of the samples: tt {lp_o:.3f}, teneva {lp_t:.3f}")
    rows.append(dict(problem=f"sample/d={d},n={n},r={r},N={m}", tt_seconds=best_o,
                     teneva_sample_square_seconds=best_s, teneva_sample_seconds=best_p,
                     speedup_square=best_s / best_o, speedup_sample=best_p / best_o,
                     tt_mean_log_p2=lp_o, teneva_mean_log_p2=lp_t))
    return rows


def optima(tt_bin, repeat, quick):
    import teneva

    # (teneva.optima_tt needs about 27 s at r = 20 and several minutes at r = 60 here.)
    cases = [(10, 50, 20, 100)] if not quick else [(6, 20, 8, 50)]
    rows = []
    for d, n, r, k in cases:
        y = teneva.rand([n] * d, r, seed=2)
        with tempfile.TemporaryDirectory() as tmp:
            src = os.path.join(tmp, "p.npz")
            write_cores(src, y)
            best_o, rep = best_reported(repeat, lambda: run_tt(
                tt_bin, ["search", src, "--extrema", "--beam", str(k), "--json"]))
        best_t, (i_min, y_min, i_max, y_max) = best_time(
            repeat // 2, lambda: teneva.optima_tt(y, k))
        ours = max(abs(rep["min"]["value"]), abs(rep["max"]["value"]))
        theirs = max(abs(y_min), abs(y_max))
        print(f"optima (min and max), d={d}, n={n}, r={r}, beam {k}: tt {best_o:.4f} s, "
              f"teneva.optima_tt {best_t:.4f} s, ratio {best_t / best_o:.1f}x; "
              f"max |P| found: tt {ours:.6e}, teneva {theirs:.6e}")
        rows.append(dict(problem=f"optima/d={d},n={n},r={r},k={k}", tt_seconds=best_o,
                         teneva_seconds=best_t, speedup=best_t / best_o,
                         tt_max_abs=ours, teneva_max_abs=theirs,
                         tt_min=rep["min"]["value"], tt_max=rep["max"]["value"],
                         teneva_min=float(y_min), teneva_max=float(y_max)))
    return rows


def main():
    a = arg_parser(repeat=5).parse_args()
    write_rows(a.out, sampling(a.tt, a.repeat, a.quick) + optima(a.tt, a.repeat, a.quick))


if __name__ == "__main__":
    main()
