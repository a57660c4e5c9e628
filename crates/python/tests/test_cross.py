"""Cross of Python callables and expressions: accuracy, errors, progress, determinism."""

import signal

import numpy as np
import pytest
import tensortrain as tt

DOM = tt.Domain.uniform(4, 0.0, 1.0, 17)


def grid(dom):
    """All points of a small domain, (prod n, d), in C order of the multi-index."""
    axes = [dom.nodes(k) for k in range(dom.ndim)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dom.ndim)


def sin_sum(x):
    return np.sin(x.sum(axis=1))


def test_cross_of_rank2_callable_is_exact():
    calls = []

    def f(x):
        assert x.dtype == np.float64 and x.ndim == 2 and x.shape[1] == 4
        assert x.flags["C_CONTIGUOUS"]
        calls.append(len(x))
        return sin_sum(x)

    T = tt.cross(f, DOM, tol=1e-12, max_rank=8, seed=1)
    # sin(a + b) = sin a cos b + cos a sin b: rank 2 at every bond.
    assert T.ranks == [1, 2, 2, 2, 1]
    assert T.domain == DOM
    F = sin_sum(grid(DOM)).reshape(DOM.modes)
    # An exact-rank cross interpolates through its pivots: the error is roundoff of the
    # skeleton, bounded well below the 1e-10 asked for by the issue.
    assert np.linalg.norm(T.full() - F) <= 1e-10 * np.linalg.norm(F)
    assert max(calls) > 1  # called with whole batches
    assert T.info["stop"] == "converged" and T.info["evals"] == sum(calls)


def test_expression_matches_callable():
    E = tt.cross("sin(x0 + x1 + x2 + x3)", DOM, tol=1e-12, seed=1)
    F = sin_sum(grid(DOM)).reshape(DOM.modes)
    assert np.linalg.norm(E.full() - F) <= 1e-10 * np.linalg.norm(F)
    with pytest.raises(ValueError, match="expression"):
        tt.cross("sin(x0 +", DOM)
    with pytest.raises(ValueError, match="expression"):
        tt.cross("x7", DOM)


def test_determinism():
    a = tt.cross(sin_sum, DOM, tol=1e-8, seed=3)
    b = tt.cross(sin_sum, DOM, tol=1e-8, seed=3)
    for x, y in zip(a.cores, b.cores):
        assert x.tobytes() == y.tobytes()
    e1 = tt.cross("exp(-x0*x1) + x2*x3", DOM, seed=5)
    e2 = tt.cross("exp(-x0*x1) + x2*x3", DOM, seed=5)
    assert all(x.tobytes() == y.tobytes() for x, y in zip(e1.cores, e2.cores))


class Boom(Exception):
    pass


def test_exception_propagates_with_traceback():
    def f(x):
        raise Boom("from inside f")

    with pytest.raises(Boom, match="from inside f") as info:
        tt.cross(f, DOM)
    names = [entry.name for entry in info.traceback]
    assert "f" in names


def test_nan_is_reported_with_the_point():
    def f(x):
        y = sin_sum(x)
        y[(np.abs(x - 0.5) < 1e-12).all(axis=1)] = np.nan
        return y + np.where((x > 0.49).all(axis=1) & (x < 0.51).all(axis=1), np.nan, 0.0)

    with pytest.raises(ValueError, match=r"NaN.*point \[0\.5, 0\.5, 0\.5, 0\.5\]"):
        tt.cross(f, tt.Domain.uniform(4, 0.0, 1.0, 3), tol=1e-12)


def test_wrong_return_shape_or_type():
    with pytest.raises(ValueError, match=r"returned shape \[\d+, 2\]"):
        tt.cross(lambda x: x[:, :2], DOM)
    with pytest.raises(ValueError, match=r"returned shape \[\]"):
        tt.cross(lambda x: 1.0, DOM)
    with pytest.raises(TypeError, match="float64"):
        tt.cross(lambda x: ["a"] * len(x), DOM)
    with pytest.raises(TypeError, match="callable"):
        tt.cross(42, DOM)
    # numpy would keep the real parts with a ComplexWarning only.
    with pytest.raises(TypeError, match="complex values"):
        tt.cross(lambda x: sin_sum(x) + 1j, DOM)


def test_bad_parameters():
    with pytest.raises(ValueError, match="tolerance"):
        tt.cross(sin_sum, DOM, tol=-1.0)
    with pytest.raises(ValueError, match="max_rank"):
        tt.cross(sin_sum, DOM, max_rank=0)
    with pytest.raises(ValueError, match="method"):
        tt.cross(sin_sum, DOM, method="three_site")


def test_max_evals_is_a_budget():
    evals = []
    T = tt.cross(lambda x: evals.append(len(x)) or sin_sum(x), DOM, tol=1e-14, max_evals=300)
    assert sum(evals) <= 300 and T.info["evals"] <= 300


def test_progress_callback_and_stop():
    events = []
    tt.cross(sin_sum, DOM, tol=1e-12, progress=events.append)
    assert any(e["event"] == "sweep" for e in events)
    assert all(e["evals"] <= e["max_evals"] for e in events)
    # Returning False stops the run.
    T = tt.cross(sin_sum, DOM, tol=1e-14, progress=lambda e: False)
    assert T.info["stop"] == "observer"
    with pytest.raises(Boom):
        tt.cross("x0", DOM, progress=lambda e: (_ for _ in ()).throw(Boom("progress")))


@pytest.fixture
def python_sigint():
    """Python's own SIGINT handler for the test: a process started in the background by a
    non-interactive shell inherits SIGINT ignored, and Python then keeps it ignored, so a
    raised SIGINT would never become a KeyboardInterrupt (what Ctrl-C gives at a terminal)."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_keyboard_interrupt_stops_cleanly(python_sigint):
    calls = [0]

    def f(x):
        calls[0] += 1
        if calls[0] == 2:
            signal.raise_signal(signal.SIGINT)
        return sin_sum(x)

    with pytest.raises(KeyboardInterrupt):
        tt.cross(f, tt.Domain.uniform(6, 0.0, 1.0, 33), tol=1e-14, max_rank=20)
    # The interpreter is still fine afterwards.
    assert tt.cross(sin_sum, DOM, tol=1e-10).ranks == [1, 2, 2, 2, 1]


def test_keyboard_interrupt_during_expression_cross(python_sigint):
    # The signal arrives while Rust runs (GIL released); the observer raises it.
    def handler_progress(e, fired=[False]):
        if not fired[0]:
            fired[0] = True
            signal.raise_signal(signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        tt.cross("sin(x0 + x1) * exp(-x2 * x3)", DOM, tol=1e-14, progress=handler_progress)


def test_cross_of_a_tt_model_is_a_callable():
    T = tt.cross(sin_sum, DOM, tol=1e-10)
    U = tt.cross(T, DOM, tol=1e-10)  # a TT is a callable of (N, d) points
    assert np.linalg.norm(U.full() - T.full()) <= 1e-9 * T.norm()


def test_tqdm_progress():
    pytest.importorskip("tqdm")
    T = tt.cross(sin_sum, DOM, tol=1e-10, progress="tqdm")
    assert T.ranks == [1, 2, 2, 2, 1]
    with pytest.raises(ValueError, match="tqdm"):
        tt.cross(sin_sum, DOM, progress="bar")
