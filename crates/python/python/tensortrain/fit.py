"""Data-driven tensor trains (thesis 2.10): TT-basis regression and density estimation.

``regress(x, y, basis)`` fits ``y ~ F(x) = <W, Phi(x)>`` by alternating least squares and
returns ``(T, report)``, ``T`` a ``TT`` on a domain of basis axes (``Axis.basis``): ``T(x)``
evaluates the fitted function and the TT's other methods apply. ``density(x, basis)`` fits
``p(x) = F(x)^2 / Z`` by maximum likelihood and returns ``(Density, report)`` with ``pdf``,
``log_pdf``, ``mean_log_likelihood`` and exact ``sample``. ``load(path)`` reads either back
(the ``.ttm`` files of ``tt fit``, both ways).

Data layout: samples are ``(N, d)`` float64 arrays, one row per sample (``(N,)`` for one
variable), targets ``(N,)``. ``basis`` is ``'KIND:N'`` for every axis or a list, one per
axis: ``legendre``, ``chebyshev``, ``bspline`` (cubic; ``'bspline:N:DEGREE'``), ``fourier``,
or ``discrete`` (categories ``0..N-1``). Reports are dicts with the keys of ``tt fit --json``.
Bad input (NaN, named by row and column; a constant column without bounds; too few samples
for the rank, with the minimum) is a ``ValueError``; Ctrl-C stops a fit after its sweep.

>>> import numpy as np, tensortrain as tt
>>> rng = np.random.default_rng(0)
>>> x = rng.uniform(-1, 1, size=(2000, 3))
>>> y = x[:, 0] * x[:, 1] + np.cos(x[:, 2])
>>> T, report = tt.fit.regress(x, y, "legendre:8", bounds=(-1, 1), max_rank=4)
>>> report["validation_error"] < 1e-6
True
>>> round(float(T([0.5, -0.5, 0.0])), 5)  # 0.5 * -0.5 + cos(0)
0.75
>>> p, rep = tt.fit.density(rng.normal(0, 0.3, size=(3000, 2)), "bspline:16", bounds=(-1.5, 1.5))
>>> abs(p.pdf([0.0, 0.0]) - 1 / (2 * np.pi * 0.09)) < 0.15  # the true peak, 1.77
True
>>> p.sample(5, seed=1).shape
(5, 2)
"""

from ._tensortrain import fit as _fit

Density = _fit.Density
regress = _fit.regress
density = _fit.density
load = _fit.load

__all__ = ["Density", "regress", "density", "load"]
