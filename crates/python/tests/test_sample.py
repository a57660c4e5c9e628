"""Sampling: determinism and the distribution Pr ∝ T^2."""

import numpy as np
import pytest
import tensortrain as tt
from conftest import dense, random_cores


def test_sample_determinism_and_shape():
    T = tt.TT.from_cores(random_cores([5, 6, 7], [2, 3], 0))
    a = tt.sample(T, 100, seed=4)
    b = tt.sample(T, 100, seed=4)
    assert a.shape == (100, 3) and a.dtype == np.float64
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, tt.sample(T, 100, seed=5))


def chi2_ok(counts, p):
    """Pearson's statistic below mean + 6 standard deviations of its chi^2 law (k - 1 dof):
    a false alarm has probability far below 1e-6."""
    n = counts.sum()
    expected = n * p
    stat = ((counts - expected) ** 2 / expected).sum()
    dof = len(p) - 1
    return stat <= dof + 6 * np.sqrt(2 * dof), stat


def test_sample_matches_p_squared_1d():
    v = np.array([0.5, -1.0, 2.0, 0.25, 1.5])
    T = tt.TT.from_cores([v.reshape(1, 5, 1)])
    x = tt.sample(T, 20000, seed=1)
    counts = np.bincount(x[:, 0].astype(int), minlength=5)
    ok, stat = chi2_ok(counts, v**2 / (v**2).sum())
    assert ok, stat


def test_sample_matches_p_squared_2d_on_a_domain():
    cores = random_cores([4, 3], [2], 7)
    dom = tt.Domain([tt.Axis.points([0.0, 0.1, 0.5, 0.9]), tt.Axis.uniform(-1, 1, 3)])
    T = tt.TT.from_cores(cores, dom)
    x = tt.sample(T, 30000, seed=2)
    i0 = np.searchsorted(dom.nodes(0), x[:, 0])
    i1 = np.searchsorted(dom.nodes(1), x[:, 1])
    counts = np.bincount(i0 * 3 + i1, minlength=12)
    p = dense(cores).ravel() ** 2
    ok, stat = chi2_ok(counts, p / p.sum())
    assert ok, stat


def test_sample_bad_parameters():
    T = tt.TT.from_cores(random_cores([3, 3], [2], 0))
    with pytest.raises(ValueError, match="alpha"):
        tt.sample(T, 10, alpha=1.0)
    with pytest.raises(ValueError, match="density"):
        tt.sample(T, 10, density="cubed")
