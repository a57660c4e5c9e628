"""Ergodic controllers from a GMM and from a TT density."""

import numpy as np
import pytest
import tensortrain as tt

LO, HI = [0.0, 0.0], [1.0, 1.0]
GMM = ([0.6, 0.4], [[0.3, 0.3], [0.7, 0.6]], [np.eye(2) * 0.01, [[0.02, 0.005], [0.005, 0.01]]])


def test_gmm_controller_covers_the_density():
    c = tt.ergodic.Controller(LO, HI, gmm=GMM, u_max=0.5, dt=0.01)
    cmd = c.step([0.5, 0.5])
    assert cmd.shape == (2,)
    # First-order dynamics: the command is a velocity of norm u_max (to roundoff).
    assert np.linalg.norm(cmd) == pytest.approx(0.5, rel=1e-12)
    nxt = c.advance([0.5, 0.5], cmd)
    np.testing.assert_allclose(nxt, 0.5 + 0.01 * cmd, atol=1e-15)
    c.reset()
    run = c.simulate([0.5, 0.5], 2000)
    assert run["states"].shape == (2001, 2) and run["commands"].shape == (2000, 2)
    m = run["metric"]
    assert m[-1] < 0.2 * m[0]  # the trajectory spreads over the mixture
    assert c.steps == 2000


def test_tt_density_controller():
    dom = tt.Domain.uniform(2, 0.0, 1.0, 41)
    T = tt.cross("exp(-((x0 - 0.3)^2 + (x1 - 0.6)^2) / 0.02)", dom, tol=1e-8)
    c = tt.ergodic.Controller(LO, HI, density=T, u_max=0.5, dt=0.01)
    m = c.simulate([0.5, 0.5], 1000)["metric"]
    assert m[-1] < m[0]


def test_tt_density_controller_matches_the_mixture_controller():
    # The same two-component mixture as a closed-form GMM and as a cubic TT of its density
    # (200 nodes per axis: interpolation error ~3e-6 of the peak). Fed the same states, the
    # two controllers must give the same commands: the Fourier coefficients differ by the
    # interpolation error, so the commands (unit vectors times u_max = 1) differ by about as
    # much, far below 1e-2 (measured 7e-4 over 500 steps). Trajectories are not compared:
    # they diverge chaotically from any difference in the last bits.
    w, means, var = [0.4, 0.6], [[0.3, 0.35], [0.7, 0.6]], 0.01

    def dens(x):
        out = np.zeros(len(x))
        for wk, m in zip(w, means):
            dx = x - np.asarray(m)
            out += wk * np.exp(-0.5 * np.sum(dx * dx, 1) / var) / (2 * np.pi * var)
        return out

    covs = [(np.eye(2) * var).tolist()] * 2
    g = tt.ergodic.Controller(LO, HI, gmm=(w, means, covs))
    dom = tt.Domain.uniform(2, 0.0, 1.0, 200)
    T = tt.cross(dens, dom, tol=1e-10, max_rank=20).with_interp("cubic")
    c = tt.ergodic.Controller(LO, HI, density=T)
    s = [0.5, 0.5]
    worst = 0.0
    for _ in range(500):
        u, v = g.step(s), c.step(s)
        worst = max(worst, float(np.max(np.abs(np.asarray(u) - np.asarray(v)))))
        s = g.advance(s, u)
    assert worst < 1e-2
    assert abs(g.metric - c.metric) <= 1e-2 * g.metric


def test_controller_errors():
    with pytest.raises(TypeError, match="exactly one"):
        tt.ergodic.Controller(LO, HI)
    with pytest.raises(ValueError):
        tt.ergodic.Controller([0.0, 1.0], [1.0, 0.5], gmm=GMM)
    c = tt.ergodic.Controller(LO, HI, gmm=GMM)
    with pytest.raises(ValueError):
        c.step([0.5])
    with pytest.raises(ValueError):
        c.step([2.0, 0.5])
    # 10^13 steps aborted the interpreter on a failed allocation.
    with pytest.raises(ValueError, match="`steps` needs about"):
        c.simulate([0.5, 0.5], 10**13)


def test_second_order_controller_has_position_and_velocity_states():
    # An acceleration-controlled point mass (damping 1/s, u_max 1): states are (x, v), 2 d
    # numbers; away from the walls (where a step reflects the velocity) the command is the
    # acceleration a = -u_max b/|b| - damping v, so |a + damping v| = u_max to rounding, and
    # the semi-implicit Euler step gives v' = v + a dt, x' = x + v' dt. The metric must fall.
    c = tt.ergodic.Controller(LO, HI, gmm=GMM, second_order=1.0, dt=0.01)
    r = c.simulate([0.5, 0.5, 0.0, 0.0], 2000)
    assert r["states"].shape == (2001, 4) and r["commands"].shape == (2000, 2)
    x0, v0 = r["states"][:-1, :2], r["states"][:-1, 2:]
    x1, v1 = r["states"][1:, :2], r["states"][1:, 2:]
    a = r["commands"]
    inside = np.all((x1 > 0.05) & (x1 < 0.95), axis=1)
    assert inside.sum() > 1000
    np.testing.assert_allclose(np.linalg.norm(a + v0, axis=1)[inside], 1.0, atol=1e-9)
    np.testing.assert_allclose(v1, v0 + a * 0.01, atol=1e-12)
    np.testing.assert_allclose(x1[inside], (x0 + v1 * 0.01)[inside], atol=1e-12)
    assert r["metric"][-1] < 0.5 * r["metric"][0]
    assert len(c.advance([0.5, 0.5, 0.1, 0.0], [1.0, 0.0])) == 4
    with pytest.raises(ValueError, match="4 numbers"):
        c.advance([0.5, 0.5], [1.0, 0.0])
    with pytest.raises(ValueError):
        c.step([0.5, 0.5])
    with pytest.raises(ValueError):
        tt.ergodic.Controller(LO, HI, gmm=GMM, second_order=-1.0)
