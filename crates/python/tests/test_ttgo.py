"""TTGO from Python: expression and callable costs, solutions as arrays."""

import numpy as np
import pytest
import tensortrain as tt

DOM = tt.Domain.uniform(3, 0.0, 1.0, 33)
TASK = 0.6
# Minimum of the cost for task x0 = t: (x1, x2) = (t, 0.25). The local solver stops at a
# gradient below 1e-8 (its default) on a cost with unit curvature, so the minimizer is
# found to about that accuracy plus the finite-difference error, far below 1e-5.
TOL = 1e-5


def cost(x):
    return (x[:, 1] - x[:, 0]) ** 2 + (x[:, 2] - 0.25) ** 2


def test_expression_cost():
    model = tt.ttgo.build("(x1 - x0)^2 + (x2 - 0.25)^2", DOM, task_dims=1)
    assert model.task_dims == 1 and model.decision_dims == 2
    sol = model.query([TASK])
    assert sol["x"].shape[1] == 2 and sol["x"].shape[0] == sol["cost"].shape[0] >= 1
    np.testing.assert_allclose(sol["x"][0], [TASK, 0.25], atol=TOL)
    assert sol["cost"][0] <= TOL**2
    assert model.tt.ndim == 3


def test_callable_cost_matches_expression_and_is_deterministic():
    a = tt.ttgo.build(cost, DOM, task_dims=1, seed=1)
    b = tt.ttgo.build(cost, DOM, task_dims=1, seed=1)
    sa, sb = a.query([TASK]), b.query([TASK])
    np.testing.assert_array_equal(sa["x"], sb["x"])
    np.testing.assert_allclose(sa["x"][0], [TASK, 0.25], atol=TOL)
    unrefined = a.query([TASK], refine=False)
    assert unrefined["x"].shape[1] == 2


def test_saved_model_loads_with_its_cost_and_answers_alike(tmp_path):
    a = tt.ttgo.build(cost, DOM, task_dims=1, seed=1)
    path = tmp_path / "m.ttm"
    a.save(path)
    b = tt.ttgo.load(path, cost)
    assert (b.task_dims, b.decision_dims) == (1, 2)
    # Loading right-orthogonalizes the cores again (a few ulps of change in each value).
    x = np.random.default_rng(0).random((200, 3))
    np.testing.assert_allclose(a.tt(x), b.tt(x), rtol=1e-12, atol=1e-12)
    sa, sb = a.query([TASK]), b.query([TASK])
    np.testing.assert_allclose(sb["x"][0], [TASK, 0.25], atol=TOL)
    np.testing.assert_allclose(sa["x"][0], sb["x"][0], atol=TOL)
    with pytest.raises(TypeError, match="cost must be"):
        tt.ttgo.load(path, 3)
    with pytest.raises(OSError):
        tt.ttgo.load(tmp_path / "missing.ttm", cost)


def test_query_knobs():
    model = tt.ttgo.build(cost, DOM, task_dims=1, seed=1)
    # Prioritized sampling instead of top-k, no exploration samples, best candidates.
    sol = model.query([TASK], samples=50, alpha=0.9, explore_samples=0, diversity="best")
    np.testing.assert_allclose(sol["x"][0], [TASK, 0.25], atol=TOL)
    again = model.query([TASK], samples=50, alpha=0.9, explore_samples=0, diversity="best")
    np.testing.assert_array_equal(sol["x"], again["x"])
    assert model.query([TASK], diversity=0.2)["x"].shape[1] == 2
    # Samples of the linear density max(P, 0) find the same minimum (made beforehand by
    # prepare, which changes nothing but when).
    model.prepare("linear")
    lin = model.query([TASK], samples=50, alpha=0.9, explore_samples=0, density="linear")
    np.testing.assert_allclose(lin["x"][0], [TASK, 0.25], atol=TOL)
    with pytest.raises(ValueError, match="density"):
        model.query([TASK], samples=10, density="cubic")
    with pytest.raises(ValueError, match="prepare: density"):
        model.prepare("cubic")
    with pytest.raises(ValueError, match="too large: `samples` or `explore_samples`"):
        model.query([TASK], samples=10**12, alpha=0.9)
    with pytest.raises(ValueError, match="not both"):
        model.query([TASK], k=10, samples=10)
    with pytest.raises(ValueError):
        model.query([TASK], samples=10, alpha=1.5)
    with pytest.raises(TypeError, match="diversity"):
        model.query([TASK], diversity="wide")


def test_errors():
    with pytest.raises(ValueError, match="task"):
        tt.ttgo.build(cost, DOM, task_dims=4)

    def bad(x):
        raise ZeroDivisionError("in the cost")

    with pytest.raises(ZeroDivisionError):
        tt.ttgo.build(bad, DOM, task_dims=1)
    model = tt.ttgo.build(cost, DOM, task_dims=1)
    with pytest.raises(ValueError):
        model.query([0.5, 0.5])
