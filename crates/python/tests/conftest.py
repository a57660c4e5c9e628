"""Shared fixtures: random TTs and their dense tensors by brute-force contraction."""

import numpy as np
import pytest

# Relative accuracy of float64 arithmetic.
EPS = np.finfo(np.float64).eps


def random_cores(modes, ranks, seed):
    """Cores (r_{k-1}, n_k, r_k) with standard normal entries; ranks are the inner ones."""
    rng = np.random.default_rng(seed)
    r = [1, *ranks, 1]
    return [rng.standard_normal((r[k], n, r[k + 1])) for k, n in enumerate(modes)]


def dense(cores):
    """The dense tensor of a list of cores, contracted left to right with numpy."""
    acc = np.ones((1, 1))
    for c in cores:
        acc = np.einsum("ia,ajb->ijb", acc, c).reshape(-1, c.shape[2])
    return acc.reshape([c.shape[1] for c in cores])


def contraction_tol(cores):
    """Bound on the roundoff of a contraction: ``d r^2 EPS`` times the largest product of
    absolute values (each entry is a sum of at most prod(r) products of d factors)."""
    d = len(cores)
    r = max(max(c.shape[0], c.shape[2]) for c in cores)
    scale = dense([np.abs(c) for c in cores]).max()
    return 4 * d * r * r * EPS * scale


@pytest.fixture
def small():
    """A 4-D TT with modes (3, 4, 2, 5) and inner ranks (2, 3, 2)."""
    return random_cores([3, 4, 2, 5], [2, 3, 2], seed=1)
