# %% [markdown]
# # A tour of the `tensortrain` Python package
#
# Run it as a script (`python examples/python/tour.py`, CI does) or cell by cell in an editor
# that knows `# %%` cells. Install first: `pip install ./crates/python`.

# %%
import time

import numpy as np
import tensortrain as tt

# %% [markdown]
# ## Cross of a numpy-vectorized function
# `f` receives whole batches: an `(N, d)` float64 array, one row per point; it returns `(N,)`.

# %%
d = 6
dom = tt.Domain.uniform(d, -2.0, 2.0, 64)


def gaussian(x):
    return np.exp(-0.5 * (x**2).sum(axis=1))


T = tt.cross(gaussian, dom, tol=1e-8, seed=0)
print(T, T.info["stop"], T.info["evals"], "evaluations")

# %% [markdown]
# ## Evaluate, integrate, reduce
# The integral of `exp(-|x|^2 / 2)` over `[-2, 2]^d` is `(sqrt(2 pi) erf(sqrt 2))^d`; the
# trapezoid rule on 64 nodes gets it to about `1e-4` relative.

# %%
from math import erf, pi, sqrt

x = np.random.default_rng(0).uniform(-2, 2, (5, d))
print("T(x) - f(x):", T(x, interp="cubic") - gaussian(x))
exact = (sqrt(2 * pi) * erf(sqrt(2))) ** d
print("integral", T.integrate(), "exact", exact)
print("norm", T.norm(), "sum", T.sum())

# %% [markdown]
# ## An expression string: compiled and evaluated in Rust, no Python in the loop

# %%
t0 = time.perf_counter()
E = tt.cross("exp(-0.5 * (x0^2 + x1^2 + x2^2 + x3^2 + x4^2 + x5^2))", dom, tol=1e-8)
print(E.ranks, f"{time.perf_counter() - t0:.3f} s", "difference", (E - T).norm() / T.norm())

# %% [markdown]
# ## Condition, marginalize, sample

# %%
S = T.condition({0: 0.0, 1: 0.5})  # a TT of x2..x5
M = T.integrate(axes=[1, 2, 3, 4, 5])  # the marginal of x0 (up to normalization)
samples = tt.sample(T, 2000, seed=1)  # Pr ∝ T^2: a Gaussian of variance 1/2 per axis
print(S.ndim, M.ndim, "sample variance", samples.var(axis=0).round(2))

# %% [markdown]
# ## Build from cores, save, load

# %%
cores = [np.random.default_rng(k).standard_normal((1 if k == 0 else 3, 5, 1 if k == 3 else 3)) for k in range(4)]
R = tt.TT.from_cores(cores)
R.save("tour.npz")
U = tt.TT.load("tour.npz")
print("round trip", np.abs(U.full() - R.full()).max(), "ranks after rounding R + R:", (R + R).round(1e-12).ranks)

# %% [markdown]
# ## TTGO: a cost with a task variable, queried for one task value

# %%
model = tt.ttgo.build("(x1 - x0)^2 + (x2 - 0.25)^2", tt.Domain.uniform(3, 0.0, 1.0, 33), task_dims=1)
sol = model.query([0.6])
print("best decision for task 0.6:", sol["x"][0], "cost", sol["cost"][0])

# %% [markdown]
# ## Robot IK: a planar arm among obstacles, trained once, queried for a target

# %%
arm = tt.robot.Robot("planar3")
ik = tt.robot.train_ik(arm, [(-1.4, 1.4), (-1.4, 1.4)], scene="planar-obstacles", grid=(20, 30))
best = ik.query([0.8, 0.3], alpha=0.9, samples=50)["solutions"][0]
print("q", best["q"].round(3), "tip", arm.fk(best["q"])["position"][:2].round(6), "clearance", round(best["clearance"], 3))

# %% [markdown]
# ## TTPI: a pendulum swing-up policy, then one rollout from hanging down

# %%
report, policy = tt.ttpi.train("pendulum", iterations=12, test_starts=0)
roll = tt.ttpi.rollout(policy, [0.1, 0.0], steps=1000)
print(report["iterations"], "iterations in", round(report["seconds"], 1), "s; upright at the end:", roll["success"])

# %% [markdown]
# ## From data: a density of samples (a curved ridge), its log-likelihood and exact draws

# %%
rng = np.random.default_rng(0)
x0 = rng.normal(0, 0.35, 4000)
ridge = np.column_stack([x0, 1.2 * (x0**2 - 0.35**2) + rng.normal(0, 0.08, 4000)])
ridge = ridge[np.all(np.abs(ridge) <= 1, axis=1)]
dens, rep = tt.fit.density(ridge[:3000], "bspline:32", bounds=(-1.05, 1.05), max_rank=12, smoothness=1e-3)
print("ranks", rep["ranks"], "held-out mean log p", round(dens.mean_log_likelihood(ridge[3000:]), 3), "draws", dens.sample(3, seed=1).round(2).tolist())

# %%
import os

os.remove("tour.npz")
