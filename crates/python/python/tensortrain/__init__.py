"""Tensor trains with numpy arrays in and out (Python bindings of the Rust library).

Data layout: a TT of ``d`` dimensions has cores of shape ``(r_{k-1}, n_k, r_k)``
(``float64``, ``r_0 = r_d = 1``); batches are ``(N, d)`` arrays, one row per point
(``float64``) or multi-index (integers).

>>> import numpy as np, tensortrain as tt
>>> dom = tt.Domain.uniform(3, 0.0, 1.0, 33)
>>> T = tt.cross(lambda x: np.sin(x.sum(axis=1)), dom, tol=1e-10)
>>> T.ranks
[1, 2, 2, 1]
>>> float(T(np.array([[0.5, 0.5, 0.5]]))[0])  # doctest: +ELLIPSIS
0.99749...
"""

from ._tensortrain import TT, Axis, Domain, cross, __version__
from . import ergodic, ttgo
from .interop import from_teneva, from_tntorch, to_teneva, to_tntorch

__all__ = ["TT", "Axis", "Domain", "cross", "sample", "ttgo", "ergodic", "to_teneva", "from_teneva", "to_tntorch", "from_tntorch", "__version__"]


def sample(tt, n, alpha=0.0, seed=0, density="squared", spread=False):
    """``n`` samples ``(n, d)`` of ``Pr ∝ tt^2`` (``density='squared'``) or ``Pr ∝ tt``
    (``'linear'``, nonnegative TTs); the same seed gives the same samples.

    ``alpha`` in ``[0, 1)`` is the sample priority (0: exact sampling; towards 1: the
    modes); ``spread`` spreads a sample on a continuous axis over its node's cell.
    """
    return tt.sample(n, alpha=alpha, seed=seed, density=density, spread=spread)
