"""Domains and evaluation at points against analytic functions of exact rank."""

import numpy as np
import pytest
import tensortrain as tt
from conftest import EPS


def test_axis_kinds():
    u = tt.Axis.uniform(-1.0, 1.0, 5)
    np.testing.assert_allclose(u.nodes, np.linspace(-1, 1, 5), atol=4 * EPS)
    c = tt.Axis.chebyshev(-1.0, 1.0, 4)
    k = np.arange(4)
    np.testing.assert_allclose(c.nodes, np.sort(np.cos((2 * k + 1) * np.pi / 8)), atol=4 * EPS)
    g = tt.Axis.gauss_legendre(-1.0, 1.0, 6)
    x, w = np.polynomial.legendre.leggauss(6)
    np.testing.assert_allclose(g.nodes, x, atol=16 * EPS)
    np.testing.assert_allclose(g.weights, w, atol=16 * EPS)
    p = tt.Axis.points([0.0, 0.5, 2.0])
    np.testing.assert_array_equal(p.nodes, [0.0, 0.5, 2.0])
    assert len(tt.Axis.discrete(4)) == 4
    assert [a.kind for a in (u, c, g, p)] == ["uniform", "chebyshev", "gauss_legendre", "points"]
    with pytest.raises(ValueError):
        tt.Axis.points([1.0, 0.0])
    with pytest.raises(ValueError):
        tt.Axis.uniform(1.0, 0.0, 5)


def test_domains():
    D = tt.Domain([tt.Axis.uniform(0, 1, 3), tt.Axis.discrete(2), tt.Axis.chebyshev(0, 1, 4)])
    assert D.ndim == 3 and D.modes == [3, 2, 4]
    assert tt.Domain.uniform(2, 0, 1, 5) == tt.Domain([tt.Axis.uniform(0, 1, 5)] * 2)
    assert tt.Domain.chebyshev(2, 0, 1, 5).modes == [5, 5]
    assert tt.Domain.gauss_legendre(3, 0, 1, 5).modes == [5, 5, 5]
    assert tt.Domain.points([[0, 1], [0, 1, 2]]).modes == [2, 3]
    assert tt.Domain.discrete([2, 3]).modes == [2, 3]
    np.testing.assert_array_equal(D.nodes(1), [0.0, 1.0])


def affine_tt(domain, a, b):
    """f(x) = b + sum_k a_k x_k as a rank-2 TT on the nodes of `domain`."""
    d = domain.ndim
    cores = []
    for k in range(d):
        x = domain.nodes(k)
        c = np.zeros((1 if k == 0 else 2, len(x), 1 if k == d - 1 else 2))
        ones, lin = np.ones_like(x), a[k] * x + (b if k == 0 else 0.0)
        if d == 1:
            c[0, :, 0] = lin
        elif k == 0:
            c[0, :, 0], c[0, :, 1] = lin, ones
        elif k == d - 1:
            c[0, :, 0], c[1, :, 0] = ones, lin
        else:
            c[0, :, 0], c[1, :, 0], c[1, :, 1] = ones, lin, ones
        cores.append(c)
    return tt.TT.from_cores(cores, domain)


def test_call_is_exact_for_affine_functions():
    # Linear and cubic interpolation reproduce affine functions exactly (up to roundoff).
    dom = tt.Domain([tt.Axis.uniform(-1, 1, 7), tt.Axis.chebyshev(0, 2, 6), tt.Axis.points([0, 0.3, 1.0])])
    a, b = np.array([1.5, -2.0, 0.5]), 0.25
    T = affine_tt(dom, a, b)
    rng = np.random.default_rng(0)
    x = np.column_stack([rng.uniform(-1, 1, 200), rng.uniform(0, 2, 200), rng.uniform(0, 1, 200)])
    exact = b + x @ a
    tol = 64 * EPS * (abs(b) + np.abs(x) @ np.abs(a)).max()
    for interp in ("linear", "cubic"):
        np.testing.assert_allclose(T(x, interp=interp), exact, atol=tol, rtol=0)
    # One point, a list, float32 and Fortran order all work.
    assert T(x[0]) == pytest.approx(exact[0], abs=tol)
    assert T(list(x[0])) == pytest.approx(exact[0], abs=tol)
    np.testing.assert_allclose(T(np.asfortranarray(x)), exact, atol=tol, rtol=0)
    x32 = x.astype(np.float32)
    np.testing.assert_allclose(T(x32), b + x32.astype(float) @ a, atol=tol, rtol=0)
    # Nearest: the value at the nearest node.
    assert T.with_interp("nearest").interp == "nearest"


def test_call_outside_domain_is_value_error():
    T = affine_tt(tt.Domain.uniform(2, 0, 1, 3), np.ones(2), 0.0)
    with pytest.raises(ValueError, match="outside"):
        T(np.array([[2.0, 0.5]]))
    with pytest.raises(ValueError, match="interp"):
        T(np.array([[0.5, 0.5]]), interp="spline")


def test_integrate_and_marginals():
    dom = tt.Domain.gauss_legendre(3, 0.0, 1.0, 4)
    a = np.array([1.0, 2.0, 3.0])
    T = affine_tt(dom, a, 1.0)
    # Gauss-Legendre with 4 nodes integrates affine functions exactly: 1 + sum(a) / 2.
    assert T.integrate() == pytest.approx(1 + a.sum() / 2, abs=64 * EPS * 4)
    M = T.integrate(axes=[1, 2])  # a function of x0: 1 + a0 x0 + (a1 + a2) / 2
    x0 = np.array([[0.2], [0.7]])
    np.testing.assert_allclose(M(x0), 1 + a[0] * x0[:, 0] + (a[1] + a[2]) / 2, atol=256 * EPS)
