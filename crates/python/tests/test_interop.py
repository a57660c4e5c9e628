"""Interop with teneva and tntorch (skipped when they are not installed)."""

import numpy as np
import pytest
import tensortrain as tt
from conftest import EPS, contraction_tol, dense, random_cores


def test_core_lists_round_trip(small):
    T = tt.TT.from_cores(small)
    cores = tt.to_teneva(T)
    assert all(c.flags["C_CONTIGUOUS"] and c.dtype == np.float64 for c in cores)
    U = tt.from_teneva(cores)
    for a, b in zip(U.cores, small):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(T.to_teneva(), tt.TT.from_teneva(cores).cores):
        np.testing.assert_array_equal(a, b)


def test_teneva_agrees():
    teneva = pytest.importorskip("teneva")
    cores = random_cores([3, 4, 5], [2, 3], 4)
    T = tt.TT.from_cores(cores)
    Y = tt.to_teneva(T)
    F = dense(cores)
    atol = contraction_tol(cores)
    np.testing.assert_allclose(teneva.full(Y), F, atol=atol, rtol=0)
    assert teneva.sum(Y) == pytest.approx(T.sum(), abs=4 * F.size * EPS * np.abs(F).sum())
    assert teneva.norm(Y) == pytest.approx(T.norm(), rel=4 * F.size * EPS)
    assert teneva.get(Y, [1, 2, 3]) == pytest.approx(T[(1, 2, 3)], abs=atol)
    Z = teneva.rand([3, 4, 5], 2, seed=1)
    np.testing.assert_allclose(tt.from_teneva(Z).full(), teneva.full(Z), atol=contraction_tol(Z), rtol=0)


def test_tntorch_agrees():
    pytest.importorskip("torch")
    pytest.importorskip("tntorch")
    cores = random_cores([3, 4, 5], [2, 3], 4)
    T = tt.TT.from_cores(cores)
    t = tt.to_tntorch(T)
    np.testing.assert_allclose(t.torch().numpy(), dense(cores), atol=contraction_tol(cores), rtol=0)
    np.testing.assert_allclose(tt.from_tntorch(t).full(), T.full(), atol=contraction_tol(cores), rtol=0)
