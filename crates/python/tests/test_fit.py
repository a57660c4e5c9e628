"""Data-driven TTs from Python: regression and density fits, their reports, files and errors."""

import doctest
import os
import signal
import threading

import numpy as np
import pytest
import tensortrain as tt


def product_data(n, seed):
    """``y = x0 x1 + x1^2`` on ``[-1, 1]^2``: rank 2 in a Legendre basis of 3 functions."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, size=(n, 2))
    return x, x[:, 0] * x[:, 1] + x[:, 1] ** 2


def test_regression_recovers_a_function_in_the_span_at_its_rank():
    x, y = product_data(400, 1)
    T, rep = tt.fit.regress(x, y, "legendre:3", bounds=(-1, 1), max_rank=2)
    # In the span at its exact rank: machine precision (the ridge is 1e-12 relative).
    assert rep["validation_error"] < 1e-10 and T.ranks == [1, 2, 1]
    xt, yt = product_data(100, 2)
    assert np.max(np.abs(T(xt) - yt)) < 1e-10
    # A TT like any other: its integral over the box is int x0 x1 + x1^2 = 0 + 2 * 2/3.
    assert abs(T.integrate() - 4 / 3) < 1e-10
    assert [a.kind for a in T.domain.axes] == ["basis", "basis"]
    assert T.domain.axes[0].basis_spec == "legendre:3" and T.domain.axes[0].bounds == (-1, 1)


def test_regression_report_has_the_cli_keys_and_the_seed_fixes_the_bytes():
    x, y = product_data(500, 3)
    y = y + np.sin(3 * x[:, 0])
    T, rep = tt.fit.regress(x, y, ["chebyshev:10", "legendre:4"], max_rank=4, seed=5)
    for k in ["kind", "ndim", "rows", "n_train", "n_validation", "ranks", "sweeps",
              "local_iterations", "stop", "seconds", "history", "train_error",
              "validation_error"]:
        assert k in rep, k
    assert (rep["kind"], rep["ndim"], rep["rows"]) == ("regression", 2, 500)
    assert rep["n_train"] + rep["n_validation"] == 500 and rep["n_validation"] == 100
    assert rep["ranks"] == T.ranks and len(rep["history"]) == rep["sweeps"]
    # Bounds from the data: its range padded by 5% of the width on each side.
    lo, hi = x[:, 1].min(), x[:, 1].max()
    b = T.domain.axes[1].bounds
    assert np.allclose(b, (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)), rtol=0, atol=1e-15)
    T2, _ = tt.fit.regress(x, y, ["chebyshev:10", "legendre:4"], max_rank=4, seed=5)
    assert all(np.array_equal(a, b) for a, b in zip(T.cores, T2.cores))
    # Another seed draws another split.
    _, rep3 = tt.fit.regress(x, y, ["chebyshev:10", "legendre:4"], max_rank=4, seed=6)
    assert rep3["validation_error"] != rep["validation_error"]


def test_robust_losses_resist_outliers_and_report_relative_rmse():
    x, y = product_data(600, 4)
    bad = y.copy()
    bad[::20] += 50.0  # 5% gross outliers
    xt, yt = product_data(200, 5)
    rmse = lambda T: np.sqrt(np.mean((T(xt) - yt) ** 2))  # noqa: E731
    L2, l2 = tt.fit.regress(x, bad, "legendre:3", bounds=(-1, 1), max_rank=2)
    # Least squares is pulled by the outliers' mean, 5% of 50.
    assert rmse(L2) > 1.0
    # Least absolute deviations at the defaults (at least 4000 Adam steps: here 2 batches an
    # epoch, so up to 2000 epochs, stopped by the validation loss): the clean function again.
    L1, l1 = tt.fit.regress(x, bad, "legendre:3", bounds=(-1, 1), max_rank=2, loss="l1")
    assert rmse(L1) < 0.02, rmse(L1)
    assert l1["sweeps"] > 200
    # An explicit epoch budget is the limit as given: 200 epochs (400 steps) stop short.
    L1e, l1e = tt.fit.regress(x, bad, "legendre:3", bounds=(-1, 1), max_rank=2, loss="l1",
                              epochs=200)
    assert l1e["sweeps"] <= 200 and rmse(L1e) > rmse(L1)
    assert l1["loss"] == "l1" and "train_loss" in l1 and "validation_loss" in l1
    # The reported errors are relative RMSE against the (corrupted) targets, as for l2.
    assert 0.5 < l1["validation_error"] < 2 and 0.5 < l2["validation_error"] < 2
    _, hub = tt.fit.regress(x, bad, "legendre:3", bounds=(-1, 1), max_rank=2, loss="huber:0.1")
    assert hub["loss"] == "huber:0.1"


def test_a_density_fit_normalizes_samples_and_conditions_like_a_tt(tmp_path):
    rng = np.random.default_rng(7)
    # A product density: x0 ~ N(0, 0.3^2), x1 ~ U(-1, 1).
    x = np.column_stack([rng.normal(0, 0.3, 4000), rng.uniform(-1, 1, 4000)])
    x = x[np.abs(x[:, 0]) < 1.2]
    p, rep = tt.fit.density(x, "bspline:16", bounds=[(-1.2, 1.2), (-1.05, 1.05)], max_rank=3)
    assert rep["kind"] == "density" and rep["smoothness"] == 0.0
    assert "train_loglik" in rep and "validation_loglik" in rep
    # Z = int F^2 = 1, and the TT's own integral of F^2 agrees.
    assert abs(p.normalizer - 1.0) < 1e-12
    F = p.tt
    assert abs(F.integrate_squared() - 1.0) < 1e-12
    # On basis axes the product of weights is not the product of functions: refused; on
    # the projection onto nodes it is, up to the nodes' quadrature.
    with pytest.raises(ValueError, match="projected"):
        F * F
    with pytest.raises(ValueError, match="projected"):
        F + 1.0
    Fp = F.projected()
    assert [a.kind for a in Fp.domain.axes] == ["uniform", "uniform"]
    # Exact at the nodes, interpolated between them.
    node = np.array([[Fp.domain.axes[0].nodes[100], Fp.domain.axes[1].nodes[150]]])
    assert np.allclose(Fp(node), F(node), rtol=1e-12, atol=0)
    assert np.allclose(Fp(np.array([[0.1, 0.2]])), F(np.array([[0.1, 0.2]])), rtol=1e-3)
    assert abs((Fp * Fp).integrate() - 1.0) < 1e-2
    # pdf, log_pdf and the mean log-likelihood agree with each other.
    pts = np.array([[0.0, 0.0], [0.3, 0.5], [-0.6, -0.9]])
    v = p.pdf(pts)
    assert np.allclose(p.log_pdf(pts), np.log(v)) and np.allclose(p(pts), v)
    assert abs(p.mean_log_likelihood(pts) - np.mean(np.log(v))) < 1e-12
    # The marginal of x1 is about uniform (1/2.1 on the padded box): the product recovers it.
    assert 0.35 < float(p.pdf([0.0, 0.5])) / float(p.pdf([0.0, -0.5])) * 0.5 < 0.65
    # Exact samples: reproducible, inside the bounds, with the data's moments.
    s = p.sample(20000, seed=3)
    assert np.array_equal(s, p.sample(20000, seed=3))
    assert abs(s[:, 0].std() - x[:, 0].std()) < 0.02 and abs(s[:, 1].mean()) < 0.03
    # Saved and loaded back as a density.
    p.save(tmp_path / "p.ttm")
    q = tt.fit.load(tmp_path / "p.ttm")
    assert isinstance(q, tt.fit.Density) and np.array_equal(q.pdf(pts), v)
    # A regression loads as a TT.
    xr, yr = product_data(200, 8)
    T, _ = tt.fit.regress(xr, yr, "legendre:3", bounds=(-1, 1), max_rank=2)
    T.save(tmp_path / "r.ttm")
    assert isinstance(tt.fit.load(tmp_path / "r.ttm"), tt.TT)


def test_auto_smoothness_keeps_the_best_validation_and_discrete_axes_are_categories():
    rng = np.random.default_rng(9)
    # x1 in {0, 1, 2} with probabilities 0.5, 0.3, 0.2; x0 | x1 ~ N(x1 / 2 - 0.5, 0.2^2).
    c = rng.choice(3, size=3000, p=[0.5, 0.3, 0.2])
    x = np.column_stack([rng.normal(c / 2 - 0.5, 0.2), c.astype(float)])
    x = x[np.abs(x[:, 0]) < 1.5]
    p, rep = tt.fit.density(x, ["bspline:20", "discrete:3"], bounds=[(-1.5, 1.5), None],
                            max_rank=3, smoothness="auto")
    assert rep["smoothness"] in [0.0, 1e-4 * 2.25, 1e-3 * 2.25, 1e-2 * 2.25]
    # The categorical marginal: int F(x0, k)^2 dx0 / Z, exactly.
    F = p.tt
    probs = np.array([F.condition_idx({1: k}).integrate_squared() for k in range(3)])
    probs /= p.normalizer
    assert abs(probs.sum() - 1.0) < 1e-12
    assert np.allclose(probs, [0.5, 0.3, 0.2], atol=0.03), probs
    s = p.sample(5000, seed=1)
    assert set(np.unique(s[:, 1])) <= {0.0, 1.0, 2.0}
    # Conditioning on the category: x0 | x1 = 2 ~ N(0.5, 0.2^2), a Density of one variable
    # whose exact draws have that mean and spread.
    c2 = p.condition({1: 2.0})
    assert c2.ndim == 1 and c2.ranks == [1, 1] and c2.normalizer > 0
    d = c2.sample(20000, seed=2)[:, 0]
    assert abs(d.mean() - 0.5) < 0.03 and abs(d.std() - 0.2) < 0.03, (d.mean(), d.std())
    # p(x0 | x1 = 2) integrates to 1 (its pdf over a fine grid of the axis).
    t = np.linspace(-1.5, 1.5, 3001)
    trapezoid = getattr(np, "trapezoid", None) or np.trapz  # numpy < 2 has only trapz
    assert abs(trapezoid(c2.pdf(t[:, None]), t) - 1.0) < 1e-4
    with pytest.raises(ValueError):
        p.condition({0: 0.0, 1: 1.0})


def test_progress_can_stop_a_fit():
    x, y = product_data(2000, 10)
    y = y + np.cos(4 * x[:, 0])
    seen = []

    def on(e):
        seen.append(e)
        return e["sweep"] < 2

    T, rep = tt.fit.regress(x, y, "legendre:12", max_rank=6, progress=on)
    assert rep["stop"] == "observer" and rep["sweeps"] == 2
    assert [e["sweep"] for e in seen] == [1, 2]
    assert set(seen[0]) == {"sweep", "ranks", "train", "validation", "seconds"}

    def boom(e):
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        tt.fit.density(x, "bspline:12", progress=boom)


@pytest.fixture
def python_sigint():
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


@pytest.mark.usefixtures("python_sigint")
def test_ctrl_c_stops_a_fit():
    rng = np.random.default_rng(11)
    x = rng.uniform(-1, 1, size=(200_000, 6))
    y = np.sin(x.sum(axis=1))
    threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT)).start()
    with pytest.raises(KeyboardInterrupt, match="interrupted"):
        # Tens of sweeps over 2e5 rows at rank 10: many seconds, stopped after a sweep.
        tt.fit.regress(x, y, "legendre:10", max_rank=10, max_sweeps=40, validation=0.1)


def test_bad_input_is_a_clear_error():
    x, y = product_data(300, 12)
    cases = [
        (dict(x=x, y=y[:10], basis="legendre:3"), ValueError, "300 targets"),
        (dict(x=np.zeros((0, 2)), y=[], basis="legendre:3"), ValueError, "no samples"),
        (dict(x=np.zeros((3, 2, 2)), y=[0, 0, 0], basis="legendre:3"), ValueError, "shape"),
        (dict(x=x, y=y, basis="wavelet:3"), ValueError, "KIND:N"),
        (dict(x=x, y=y, basis=["legendre:3"] * 3), ValueError, "3 given for 2 axes"),
        (dict(x=x, y=y, basis=3), TypeError, "basis"),
        (dict(x=x, y=y, basis="legendre:3", bounds=(1, -1)), ValueError, "LO < HI"),
        (dict(x=x, y=y, basis="legendre:3", bounds="wide"), TypeError, "bounds"),
        (dict(x=x, y=y, basis="legendre:3", loss="l3"), ValueError, "huber:DELTA"),
        (dict(x=x, y=y, basis="legendre:3", solver="qr"), ValueError, "cg:ITERS"),
        (dict(x=x, y=y, basis="legendre:3", max_rank=0), ValueError, "max_rank"),
        (dict(x=x[:5], y=y[:5], basis="legendre:6", max_rank=4), ValueError, "too few"),
        (dict(x=x, y=y, basis="legendre:3", bounds=(0, 1)), ValueError, "outside"),
    ]
    for kw, exc, msg in cases:
        with pytest.raises(exc, match=msg):
            tt.fit.regress(**kw)
    nan = x.copy()
    nan[7, 1] = np.nan
    with pytest.raises(ValueError, match="row 7, column 1"):
        tt.fit.regress(nan, y, "legendre:3", bounds=(-1, 1))
    const = x.copy()
    const[:, 1] = 0.25
    with pytest.raises(ValueError, match="column 1 of the data is constant"):
        tt.fit.density(const, "legendre:3")
    with pytest.raises(ValueError, match="smoothness"):
        tt.fit.density(x, "legendre:3", smoothness=-1.0)
    with pytest.raises(ValueError, match="smoothness"):
        tt.fit.density(x, "legendre:3", smoothness="lots")
    p, _ = tt.fit.density(x, "bspline:8")
    with pytest.raises(ValueError, match="outside"):
        p.pdf([[5.0, 0.0]])
    with pytest.raises(ValueError):
        p.pdf(np.zeros((2, 3)))
    with pytest.raises(FileNotFoundError):
        tt.fit.load("/nonexistent/m.ttm")
    with pytest.raises(ValueError, match="discrete"):
        tt.Axis.basis("discrete:3", 0, 1)
    with pytest.raises(ValueError, match="KIND:N"):
        tt.Axis.basis("legendre", 0, 1)


def test_axis_basis():
    a = tt.Axis.basis("bspline:12:5", -2.0, 2.0)
    assert (a.kind, a.basis_spec, len(a), a.bounds) == ("basis", "bspline:12:5", 12, (-2.0, 2.0))
    assert repr(a) == "Axis.basis('bspline:12:5', -2, 2)"
    # The weights of a basis axis are its functions' integrals: they sum to the width for
    # B-splines (a partition of unity).
    assert abs(a.weights.sum() - 4.0) < 1e-12
    assert tt.Axis.uniform(0, 1, 3).basis_spec is None


def test_module_docstring_examples():
    assert doctest.testmod(tt.fit).failed == 0
