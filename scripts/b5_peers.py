"""scikit-learn peers of the B.5 comparison (issue 11): BayesianGaussianMixture and MLPRegressor.

Reads the targets that `cargo run --release -p tt-robotics --example b5_compare` writes to
target/b5/targets.json (weights, means, covariances of each target mixture, the sample
count, the cross's evaluation budget, the MLP's point count, and the held-out points with
their pdf values), and for each target
  - draws `samples` points from the target (numpy, seeded) and fits
    BayesianGaussianMixture(n_components=2k, covariance_type="full", max_iter=100), all other
    arguments scikit-learn's defaults (Dirichlet-process weights, concentration 1/(2k),
    mean prior the data mean, dof d, covariance prior the data covariance, reg_covar 1e-6,
    k-means init); its pdf is that of the posterior-mean mixture (weights_, means_,
    covariances_), as for `fit_vb` (score_samples would give the variational expectation,
    not a density);
  - trains MLPRegressor((128, 128)) (Adam, lr 1e-3, batch 128, early stopping on 20% with
    patience 30, max_iter --mlp-max-iter) on `mlp_points` inputs uniform in the domain with
    the pdf values as targets, inputs and targets standardized (as `fit_mlp` does inside);
and prints the errors of the example (relative L2 of the pdf on the target test points; RMS
error on the uniform test points over the RMS pdf on the target points) and the fit seconds.

    target/peer-venv/bin/python scripts/b5_peers.py [TARGETS_JSON] [--dims 2,4] [--ks 2,4]
        [--seeds 0,1] [--no-mlp] [--mlp-max-iter 100] [--activation relu|tanh]
        [--threads N] [--out target/b5/peers.json]
"""

import argparse
import json
import os
import sys
import time


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("targets", nargs="?", default="target/b5/targets.json")
    ap.add_argument("--dims", default="")
    ap.add_argument("--ks", default="")
    ap.add_argument("--seeds", default="")
    ap.add_argument("--no-mlp", action="store_true")
    ap.add_argument("--mlp-max-iter", type=int, default=100)
    ap.add_argument("--activation", default="relu", choices=["relu", "tanh"])
    ap.add_argument("--vb-max-iter", type=int, default=100)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--out", default="target/b5/peers.json")
    args = ap.parse_args()
    if args.threads > 0:
        for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ[k] = str(args.threads)

    import numpy as np
    from sklearn.compose import TransformedTargetRegressor
    from sklearn.mixture import BayesianGaussianMixture
    from sklearn.neural_network import MLPRegressor
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    try:
        with open(args.targets) as f:
            data = json.load(f)
    except FileNotFoundError:
        sys.exit(f"{args.targets} not found; run the b5_compare example first")
    lo, hi = data["lo"], data["hi"]

    def keep(t):
        for key, sel in (("d", args.dims), ("k", args.ks), ("seed", args.seeds)):
            if sel and t[key] not in {int(v) for v in sel.split(",")}:
                return False
        return True

    def gmm_pdf(weights, means, covs, x):
        d = x.shape[1]
        logs = []
        for w, m, c in zip(weights, means, covs):
            chol = np.linalg.cholesky(c)
            z = np.linalg.solve(chol, (x - m).T)
            logs.append(np.log(w) - 0.5 * np.sum(z * z, axis=0)
                        - np.sum(np.log(np.diag(chol))) - 0.5 * d * np.log(2 * np.pi))
        logs = np.array(logs)
        top = logs.max(axis=0)
        return np.exp(top) * np.sum(np.exp(logs - top), axis=0)

    def errors(pred_t, true_t, pred_u, true_u):
        rel = np.sqrt(np.sum((pred_t - true_t) ** 2) / np.sum(true_t ** 2))
        rms_t = np.sqrt(np.mean(true_t ** 2))
        return rel, np.sqrt(np.mean((pred_u - true_u) ** 2)) / rms_t

    targets = [t for t in data["targets"] if keep(t)]
    if not targets:
        sys.exit("no target matches the selection")
    print(f"scikit-learn peers on {len(targets)} targets; BGMM max_iter {args.vb_max_iter}, "
          f"MLP (128,128) {args.activation} max_iter {args.mlp_max_iter}")
    rows = []
    for t in targets:
        d, k, seed = t["d"], t["k"], t["seed"]
        weights = np.array(t["weights"])
        means = np.array(t["means"])
        covs = np.array(t["covariances"]).reshape(k, d, d)
        xt = np.array(t["test_target"]).reshape(-1, d)
        xu = np.array(t["test_uniform"]).reshape(-1, d)
        pt, pu = np.array(t["pdf_target"]), np.array(t["pdf_uniform"])
        rng = np.random.default_rng(7919 * seed + 101 * d + k)
        comp = rng.choice(k, size=t["samples"], p=weights / weights.sum())
        chols = np.linalg.cholesky(covs)
        z = rng.standard_normal((t["samples"], d))
        train = means[comp] + np.einsum("nij,nj->ni", chols[comp], z)
        row = {"d": d, "k": k, "seed": seed}

        vb = BayesianGaussianMixture(n_components=2 * k, covariance_type="full",
                                     max_iter=args.vb_max_iter, random_state=seed)
        t0 = time.perf_counter()
        vb.fit(train)
        secs = time.perf_counter() - t0
        pred = lambda x: gmm_pdf(vb.weights_, vb.means_, vb.covariances_, x)
        et, eu = errors(pred(xt), pt, pred(xu), pu)
        row["sk_vb"] = {"err_target": et, "err_uniform": eu, "seconds": secs,
                        "iters": int(vb.n_iter_), "converged": bool(vb.converged_),
                        "effective": int(np.sum(vb.weights_ * t["samples"] >= 1.0))}

        if not args.no_mlp:
            xm = rng.uniform(lo, hi, size=(t["mlp_points"], d))
            ym = gmm_pdf(weights, means, covs, xm)
            net = MLPRegressor(hidden_layer_sizes=(128, 128), activation=args.activation,
                               solver="adam", learning_rate_init=1e-3, batch_size=128,
                               max_iter=args.mlp_max_iter, early_stopping=True,
                               validation_fraction=0.2, n_iter_no_change=30,
                               random_state=seed)
            model = TransformedTargetRegressor(
                regressor=make_pipeline(StandardScaler(), net), transformer=StandardScaler())
            t0 = time.perf_counter()
            model.fit(xm, ym)
            secs = time.perf_counter() - t0
            et, eu = errors(model.predict(xt), pt, model.predict(xu), pu)
            row["sk_mlp"] = {"err_target": et, "err_uniform": eu, "seconds": secs,
                             "iters": int(model.regressor_[-1].n_iter_),
                             "points": t["mlp_points"]}
        rows.append(row)
        line = f"d={d:<2} k={k} seed={seed}"
        for name in ("sk_vb", "sk_mlp"):
            if name in row:
                r = row[name]
                line += (f" | {name}: err {r['err_target']:.2e} (unif {r['err_uniform']:.1e})"
                         f" {r['seconds']:.2f}s it {r['iters']}")
        print(line, flush=True)

    print("\nMeans over seeds:\n| d | k | sk_vb err | sk_vb unif | sk_vb s | sk_mlp err | "
          "sk_mlp unif | sk_mlp s |\n|---|---|---|---|---|---|---|---|")
    for d, k in sorted({(r["d"], r["k"]) for r in rows}):
        group = [r for r in rows if r["d"] == d and r["k"] == k]
        line = f"| {d} | {k} |"
        for name in ("sk_vb", "sk_mlp"):
            if name not in group[0]:
                line += " - | - | - |"
                continue
            m = lambda key: np.mean([r[name][key] for r in group])
            line += f" {m('err_target'):.2e} | {m('err_uniform'):.1e} | {m('seconds'):.2f} |"
        print(line)
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(rows, f, indent=1)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
