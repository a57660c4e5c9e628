"""scikit-learn's MLPRegressor as the peer of `robotics::mlp::fit_mlp` (issue 11, B.5).

Reads the data sets that `cargo run --release -p tt-robotics --example fit_regression_vs_mlp`
writes (NAME_dD_train.npy and NAME_dD_test.npy, (N, d + 1) float64, target in the last
column), trains `MLPRegressor(hidden_layer_sizes=(128, 128))` with Adam and early stopping
on each, and prints the held-out relative RMSE ||f - y|| / ||y|| and the wall seconds of the
fit (standardization included, like `fit_mlp`, which standardizes inside).

    target/peer-venv/bin/python scripts/fit_mlp_peer.py [DATA_DIR] [--only NAME_dD,...]
        [--activation relu|tanh] [--max-iter N] [--threads N]

Defaults: DATA_DIR target/fit_regression_data; activation relu (scikit-learn has no SiLU;
tanh is its smooth choice, both can be run); max_iter 300; batch 128 and lr 1e-3 like
`fit_mlp`'s defaults; validation_fraction 0.2 and n_iter_no_change 30 like `fit_mlp`; seed 1.
`--threads` sets OMP/OpenBLAS threads before numpy loads (default: leave as is).
"""

import argparse
import glob
import os
import sys
import time


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data_dir", nargs="?", default="target/fit_regression_data")
    ap.add_argument("--only", default="", help="comma-separated NAME_dD stems")
    ap.add_argument("--activation", default="relu", choices=["relu", "tanh", "logistic"])
    ap.add_argument("--max-iter", type=int, default=300)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    if args.threads > 0:
        for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ[k] = str(args.threads)

    import numpy as np
    from sklearn.neural_network import MLPRegressor
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.compose import TransformedTargetRegressor

    stems = sorted(
        os.path.basename(p)[: -len("_train.npy")]
        for p in glob.glob(os.path.join(args.data_dir, "*_train.npy"))
    )
    if args.only:
        keep = set(args.only.split(","))
        stems = [s for s in stems if s in keep]
    if not stems:
        sys.exit(f"no NAME_dD_train.npy files in {args.data_dir}; run the example first")

    print(f"MLPRegressor(128, 128), {args.activation}, adam, batch 128, lr 1e-3, "
          f"max_iter {args.max_iter}, early stopping (20%, patience 30), seed {args.seed}")
    print("| data set | sklearn iters | sklearn test err | sklearn s |")
    print("|---|---|---|---|")
    for stem in stems:
        train = np.load(os.path.join(args.data_dir, f"{stem}_train.npy"))
        test = np.load(os.path.join(args.data_dir, f"{stem}_test.npy"))
        x, y = train[:, :-1], train[:, -1]
        xt, yt = test[:, :-1], test[:, -1]
        mlp = MLPRegressor(
            hidden_layer_sizes=(128, 128),
            activation=args.activation,
            solver="adam",
            alpha=0.0,
            batch_size=128,
            learning_rate_init=1e-3,
            max_iter=args.max_iter,
            early_stopping=True,
            validation_fraction=0.2,
            n_iter_no_change=30,
            tol=0.0,
            random_state=args.seed,
        )
        model = TransformedTargetRegressor(
            regressor=make_pipeline(StandardScaler(), mlp), transformer=StandardScaler()
        )
        t0 = time.perf_counter()
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # ConvergenceWarning at max_iter
            model.fit(x, y)
        secs = time.perf_counter() - t0
        f = model.predict(xt)
        err = np.linalg.norm(f - yt) / np.linalg.norm(yt)
        iters = model.regressor_.steps[-1][1].n_iter_
        print(f"| {stem} | {iters} | {err:.2e} | {secs:.1f} |", flush=True)


if __name__ == "__main__":
    main()
