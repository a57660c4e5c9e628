"""TT objects against numpy brute force on small shapes."""

import numpy as np
import pytest
import tensortrain as tt
from conftest import EPS, contraction_tol, dense, random_cores


def test_full_matches_contraction(small):
    T = tt.TT.from_cores(small)
    assert T.ndim == 4
    assert T.modes == [3, 4, 2, 5]
    assert T.ranks == [1, 2, 3, 2, 1]
    np.testing.assert_allclose(T.full(), dense(small), rtol=0, atol=contraction_tol(small))


def test_cores_round_trip_exactly(small):
    T = tt.TT.from_cores(small)
    for a, b in zip(T.cores, small):
        assert a.shape == b.shape and a.dtype == np.float64
        np.testing.assert_array_equal(a, b)


def test_getitem_batch_and_single(small):
    T = tt.TT.from_cores(small)
    F = dense(small)
    rng = np.random.default_rng(0)
    idx = np.stack([rng.integers(0, n, 50) for n in T.modes], axis=1)
    np.testing.assert_allclose(T[idx], F[tuple(idx.T)], rtol=0, atol=contraction_tol(small))
    assert T[(1, 2, 0, 4)] == pytest.approx(F[1, 2, 0, 4], abs=contraction_tol(small))
    # Any integer dtype, any layout.
    np.testing.assert_array_equal(T[idx.astype(np.int32)], T[idx])
    np.testing.assert_array_equal(T[np.asfortranarray(idx)], T[idx])


def test_arithmetic_matches_dense(small):
    other = random_cores([3, 4, 2, 5], [1, 2, 2], seed=2)
    A, B = tt.TT.from_cores(small), tt.TT.from_cores(other)
    Fa, Fb = dense(small), dense(other)
    atol = 4 * (contraction_tol(small) + contraction_tol(other)) * (1 + np.abs(Fb).max())
    np.testing.assert_allclose((A + B).full(), Fa + Fb, atol=atol, rtol=0)
    np.testing.assert_allclose((A - B).full(), Fa - Fb, atol=atol, rtol=0)
    np.testing.assert_allclose((A * B).full(), Fa * Fb, atol=atol, rtol=0)
    np.testing.assert_allclose((2.5 * A).full(), 2.5 * Fa, atol=atol, rtol=0)
    np.testing.assert_allclose((A * 2.5).full(), 2.5 * Fa, atol=atol, rtol=0)
    np.testing.assert_allclose((A + 1.5).full(), Fa + 1.5, atol=atol, rtol=0)
    np.testing.assert_allclose((1.5 - A).full(), 1.5 - Fa, atol=atol, rtol=0)
    np.testing.assert_allclose((-A).full(), -Fa, atol=atol, rtol=0)
    np.testing.assert_allclose((A / 4).full(), Fa / 4, atol=atol, rtol=0)
    assert (A + B).ranks == [1, 3, 5, 4, 1]


def test_reductions_match_dense(small):
    other = random_cores([3, 4, 2, 5], [2, 2, 2], seed=3)
    A, B = tt.TT.from_cores(small), tt.TT.from_cores(other)
    Fa, Fb = dense(small), dense(other)
    # Sums of 120 terms: the tolerance is the terms' absolute sum times a few EPS per term.
    n = Fa.size
    assert A.sum() == pytest.approx(Fa.sum(), abs=4 * n * EPS * np.abs(Fa).sum())
    assert A.dot(B) == pytest.approx((Fa * Fb).sum(), abs=4 * n * EPS * np.abs(Fa * Fb).sum())
    assert A.norm() == pytest.approx(np.linalg.norm(Fa), rel=4 * n * EPS)
    S = A.sum(axes=[1, 3])
    assert S.modes == [3, 2]
    np.testing.assert_allclose(S.full(), Fa.sum(axis=(1, 3)), atol=4 * n * EPS * np.abs(Fa).sum())
    # Negative axes count from the end, as in numpy.
    np.testing.assert_array_equal(A.sum(axes=[1, -1]).full(), S.full())
    np.testing.assert_array_equal(A.sum(-4).full(), A.sum(0).full())
    with pytest.raises(ValueError, match="axis -5 is out of range"):
        A.sum(-5)
    with pytest.raises(ValueError, match="axis 4 is out of range"):
        A.integrate(4)


def test_round_recovers_ranks(small):
    A = tt.TT.from_cores(small)
    R = (A + A).round(1e-12)
    assert R.ranks == A.ranks
    # Rounding to relative Frobenius accuracy tol: ||R - 2A|| <= tol ||2A|| (plus roundoff).
    err = np.linalg.norm(R.full() - 2 * dense(small))
    assert err <= (1e-12 + 100 * EPS) * np.linalg.norm(2 * dense(small))
    assert max(A.round(1e-12, max_rank=1).ranks) == 1


def test_dtype_conversion_and_layout(small):
    ints = [np.arange(c.size).reshape(c.shape) for c in random_cores([3, 4], [2], 0)]
    T = tt.TT.from_cores(ints)
    np.testing.assert_array_equal(T.full(), dense([c.astype(float) for c in ints]))
    T32 = tt.TT.from_cores([c.astype(np.float32) for c in small])
    np.testing.assert_array_equal(T32.cores[0], small[0].astype(np.float32).astype(np.float64))
    # A non-contiguous view (every other slice of a bigger array) is copied.
    big = np.random.default_rng(0).standard_normal((2, 8, 3))
    view = big[:, ::2, :]
    assert not view.flags["C_CONTIGUOUS"]
    T2 = tt.TT.from_cores([small[0], view, np.ones((3, 2, 1))])
    np.testing.assert_array_equal(T2.cores[1], view)


def test_bad_input_errors(small):
    with pytest.raises(TypeError, match="float64"):
        tt.TT.from_cores([c.astype(np.complex128) for c in small])
    with pytest.raises(ValueError, match="3-D"):
        tt.TT.from_cores([np.ones((3, 4))])
    with pytest.raises(ValueError, match="rank"):
        tt.TT.from_cores([small[0], small[2]])
    T = tt.TT.from_cores(small)
    with pytest.raises(ValueError, match=r"shape \(N, 4\)"):
        T[np.zeros((3, 2), dtype=int)]
    with pytest.raises(ValueError, match="out of range"):
        T[np.array([[0, 0, 2, 0]])]
    with pytest.raises(TypeError, match="integer"):
        T[np.zeros((1, 4))]
    with pytest.raises(ValueError, match=r"shape \(N, 4\)"):
        T(np.zeros((2, 3)))
    with pytest.raises(TypeError, match="float64"):
        T(np.array([["a", "b", "c", "d"]]))
    # These made a TT of NaN cores, reported as "core entry NaN ... is not finite".
    with pytest.raises(ValueError, match="divisor must be finite and nonzero"):
        T / 0.0
    with pytest.raises(ValueError, match="divisor"):
        T / 1e-320
    for c in [float("nan"), float("inf")]:
        with pytest.raises(ValueError, match="scalar must be finite"):
            T + c
        with pytest.raises(ValueError, match="scalar must be finite"):
            c * T


def test_full_refuses_huge():
    cores = [np.ones((1, 1000, 1))] * 4
    with pytest.raises(ValueError, match="2\\^27"):
        tt.TT.from_cores(cores).full()


def test_condition_matches_dense(small):
    T = tt.TT.from_cores(small)
    F = dense(small)
    C = T.condition({1: 2, 3: 4})
    np.testing.assert_allclose(C.full(), F[:, 2, :, 4], atol=contraction_tol(small), rtol=0)
    C = T.condition_idx({0: 1})
    np.testing.assert_allclose(C.full(), F[1], atol=contraction_tol(small), rtol=0)
