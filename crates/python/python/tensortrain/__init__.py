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

from ._tensortrain import TT, Axis, Domain, __version__, max_memory, set_max_memory
from ._tensortrain import cross as _cross
from . import ergodic, fit, robot, ttgo, ttpi
from .interop import from_teneva, from_tntorch, to_teneva, to_tntorch

__all__ = ["TT", "Axis", "Domain", "cross", "sample", "ttgo", "ergodic", "ttpi", "robot", "fit", "to_teneva", "from_teneva", "to_tntorch", "from_tntorch", "max_memory", "set_max_memory", "__version__"]


def sample(tt, n, alpha=0.0, seed=0, density="squared", spread=False):
    """``n`` samples ``(n, d)`` of ``Pr ∝ tt^2`` (``density='squared'``) or ``Pr ∝ tt``
    (``'linear'``, nonnegative TTs); the same seed gives the same samples.

    ``alpha`` in ``[0, 1)`` is the sample priority (0: exact sampling; towards 1: the
    modes); ``spread`` spreads a sample on a continuous axis over its node's cell.
    """
    return tt.sample(n, alpha=alpha, seed=seed, density=density, spread=spread)


def cross(f, domain, tol=1e-6, max_rank=32, max_evals=None, seed=0, max_sweeps=None,
          method="one_site", progress=None):
    """TT-cross of ``f`` on the nodes of ``domain``; returns a ``TT`` on that domain.

    ``f``: a callable taking an ``(N, d)`` float64 array (whole batches, one row per point)
    and returning ``(N,)`` values, or an expression string in ``x0 .. x{d-1}`` (compiled and
    evaluated in Rust, no Python in the loop). ``tol``: target relative error on a held-out
    validation set; ``max_rank``; ``max_evals``: a hard budget of distinct evaluations;
    ``seed``: the same seed gives the same TT. ``method``: ``'one_site'`` (default) or
    ``'two_site'``. ``progress``: a callable receiving a dict per event (``event`` =
    ``'batch'`` or ``'sweep'``, ``evals``, ``max_evals``, ``sweep``, and for sweeps ``ranks``
    and ``validation_error``); returning ``False`` stops the run. ``progress='tqdm'`` shows a
    tqdm bar of the evaluations (needs tqdm). Exceptions of ``f`` propagate with their
    traceback; NaN is a ``ValueError`` naming the point; Ctrl-C raises ``KeyboardInterrupt``.
    ``T.info`` holds the run's report.
    """
    bar = None
    if isinstance(progress, str):
        if progress != "tqdm":
            raise ValueError(f"progress: expected a callable or 'tqdm', got {progress!r}")
        from tqdm.auto import tqdm

        bar = tqdm(total=max_evals, unit="evals")

        def progress(event):
            bar.update(event["evals"] - bar.n)
            if event["event"] == "sweep":
                bar.set_postfix(sweep=event["sweep"], rank=max(event["ranks"]),
                                err=f"{event['validation_error']:.1e}")

    try:
        return _cross(f, domain, tol=tol, max_rank=max_rank, max_evals=max_evals, seed=seed,
                      max_sweeps=max_sweeps, method=method, progress=progress)
    finally:
        if bar is not None:
            bar.close()
