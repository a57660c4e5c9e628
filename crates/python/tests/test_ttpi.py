"""TTPI from Python: systems, a short pendulum training, policies, checkpoints, evaluation."""

import doctest
import os
import shutil
import signal
import threading

import numpy as np
import pytest
import tensortrain as tt

# The pendulum's constants (robotics::ttpi::Pendulum).
G, B, DT = 9.81, 0.01, 0.01
U_MAX = 0.25 * G
THETA_DOT_MAX = 4 * np.pi
# A coarse grid and two iterations, as crates/cli/tests/ttpi.rs: the run takes milliseconds.
GRID = (24, 9)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("ttpi") / "p.ttm"
    report, policy = tt.ttpi.train("pendulum", output=out, grid=GRID, iterations=2, test_starts=2)
    return out, report, policy


def wrap(x):
    return (x + np.pi) % (2 * np.pi) - np.pi


def test_systems_and_their_properties():
    names = tt.ttpi.systems()
    assert names[0] == "pendulum" and {"cartpole", "pushing", "hard-move"} <= set(names)
    for name in names:
        s = tt.ttpi.System(name)
        lo, hi = s.state_bounds
        assert s.name == name and lo.shape == hi.shape == (s.state_dims,)
        assert len(s.state_names) == s.state_dims and len(s.action_names) == s.action_dims
        assert np.all(lo < hi) and s.dt > 0 and s.eval_steps > 0 and s.description
    s = tt.ttpi.System("pendulum")
    assert s.state_names == ["theta [rad]", "theta_dot [rad/s]"]
    lo, hi = s.action_bounds
    np.testing.assert_allclose([lo[0], hi[0]], [-U_MAX, U_MAX], rtol=1e-15)
    assert (s.dt, s.params, repr(s)) == (DT, {}, "System('pendulum')")
    assert [a.kind for a in s.state_axes] == ["uniform", "uniform"]
    h = tt.ttpi.System("hard-move", actuators=3)
    assert (h.params, h.action_dims) == ({"actuators": 3}, 6)
    assert repr(h) == "System('hard-move', actuators=3)"
    default = tt.ttpi.System("hard-move", actuators=None)
    assert tt.ttpi.System("hard-move").params == default.params == {"actuators": 8}


def test_pendulum_step_is_the_documented_euler_step():
    s = tt.ttpi.System("pendulum")
    # The last row crosses theta = pi (wrapped to -pi..pi), the one before it saturates the
    # velocity at 4 pi.
    x = np.array([[0.3, -1.0], [-2.0, 5.0], [3.0, 12.566], [3.14, 3.0]])
    u = np.array([[1.0], [-2.4525], [2.0], [0.0]])
    nxt, r = s.step(x, u)
    th, thd, uu = x[:, 0], x[:, 1], u[:, 0]
    thdd = uu - 1.0 * G * 1.0 * np.sin(th) - B * thd
    th1 = wrap(th + thd * DT)
    thd1 = np.clip(thd + thdd * DT, -THETA_DOT_MAX, THETA_DOT_MAX)
    e = 0.5 * (np.abs(np.abs(th) - np.pi) + np.abs(np.abs(th1) - np.pi))
    want_r = -(1 / 1.1) * (e / 0.1) ** 2 - (0.1 / 1.1) * (np.abs(uu) / U_MAX) ** 2
    assert nxt.shape == (4, 2) and r.shape == (4,)
    assert th1[3] < 0 and thd1[2] == THETA_DOT_MAX
    np.testing.assert_allclose(nxt, np.column_stack([th1, thd1]), rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(r, want_r, rtol=1e-13)
    # One state: a 1-D next state and a float reward; lists and ints are fine.
    n1, r1 = s.step([0.3, -1], [1])
    assert n1.shape == (2,) and isinstance(r1, float)
    np.testing.assert_array_equal(n1, nxt[0])
    assert r1 == r[0]


def test_step_and_system_reject_bad_input():
    s = tt.ttpi.System("pendulum")
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        s.step(np.zeros((2, 3)), np.zeros((2, 1)))
    with pytest.raises(ValueError, match="NaN"):
        s.step([np.nan, 0.0], [0.0])
    with pytest.raises(ValueError, match=r"u \[rad/s\^2\] = 5"):
        s.step([0.0, 0.0], [5.0])
    with pytest.raises(ValueError, match="theta_dot"):
        s.step([0.0, 100.0], [0.0])
    with pytest.raises(ValueError, match="3 states but 2 actions"):
        s.step(np.zeros((3, 2)), np.zeros((2, 1)))
    with pytest.raises(TypeError, match="dtype"):
        s.step(np.array([["a", "b"]]), [0.0])
    with pytest.raises(ValueError, match="unknown system 'cart-pole'"):
        tt.ttpi.System("cart-pole")
    with pytest.raises(TypeError, match="'mass'"):
        tt.ttpi.System("pendulum", mass=2.0)
    with pytest.raises(ValueError, match="only hard-move has actuators"):
        tt.ttpi.System("pendulum", actuators=2)
    with pytest.raises(ValueError, match="actuators"):
        tt.ttpi.System("hard-move", actuators=0)


def test_training_reports_like_the_cli(trained):
    out, report, policy = trained
    assert {
        "system", "output", "value_output", "iterations", "seconds", "stop", "value_ranks",
        "advantage_ranks", "history", "params",
    } <= report.keys()
    assert (report["system"], report["iterations"]) == ("pendulum", 2)
    assert report["stop"] == "max_iterations"
    assert report["output"] == str(out) and os.path.exists(report["value_output"])
    assert report["params"]["grid"] == GRID and report["params"]["gamma"] == 0.995
    h = report["history"]
    assert [r["iteration"] for r in h] == [1, 2]
    assert h[0]["delta"] is None and h[1]["delta"] > 0  # infinite at the first iteration
    assert h[-1]["advantage_ranks"] == report["advantage_ranks"] == policy.advantage.ranks
    assert all(0 <= r["test_success"] <= 1 and r["value_evals"] > 0 for r in h)
    assert report["seconds"] == pytest.approx(h[-1]["total_seconds"])
    assert (policy.state_dims, policy.action_dims, policy.beam) == (2, 1, 10)
    assert policy.system.name == "pendulum"
    assert repr(policy).startswith("Policy(system='pendulum', state_dims=2, action_dims=1")


def test_act_on_one_state_and_on_a_batch(trained):
    _, _, policy = trained
    rng = np.random.default_rng(0)
    lo, hi = policy.system.state_bounds
    states = lo + (hi - lo) * rng.random((50, 2))
    actions, values = policy.act(states)
    assert actions.shape == (50, 1) and values.shape == (50,)
    alo, ahi = policy.system.action_bounds
    assert np.all((actions >= alo) & (actions <= ahi))
    for k in (0, 17, 49):
        a, v = policy.act(states[k])
        assert a.shape == (1,) and isinstance(v, float)
        np.testing.assert_array_equal(a, actions[k])
        assert v == pytest.approx(values[k], rel=1e-12, abs=1e-12)
    # Refinement moves actions between the nodes, still within the bounds.
    policy.refine = True
    try:
        ref, _ = policy.act(states)
        assert policy.refine and "refine=True" in repr(policy)
        assert np.all((ref >= alo) & (ref <= ahi))
    finally:
        policy.refine = False
    with pytest.raises(ValueError, match="shape"):
        policy.act([0.1, 0.0, 0.0])
    with pytest.raises(ValueError, match="NaN"):
        policy.act([np.nan, 0.0])
    with pytest.raises(ValueError, match=r"row 1: coordinate 1 = 100.*theta_dot"):
        policy.act([[0.0, 0.0], [0.0, 100.0]])


def test_save_load_round_trip_gives_the_same_actions(trained, tmp_path):
    out, _, policy = trained
    states = np.column_stack([np.linspace(-3, 3, 40), np.linspace(-10, 10, 40)])
    want, wv = policy.act(states)
    policy.save(tmp_path / "saved.ttm")
    for path in (tmp_path / "saved.ttm", out):  # a saved policy, and the checkpoint
        back = tt.ttpi.load(path)
        assert back.system.name == "pendulum" and back.beam == policy.beam
        got, gv = back.act(states)
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(gv, wv)
    with pytest.raises(ValueError, match=".ttm"):
        policy.save(tmp_path / "p.npz")


def test_resume_continues_the_iteration_count(trained, tmp_path):
    out, report, _ = trained
    ck = tmp_path / "p.ttm"
    shutil.copy(out, ck)
    shutil.copy(report["value_output"], tmp_path / "p.value.ttm")
    r3, p3 = tt.ttpi.train("pendulum", output=ck, grid=GRID, iterations=3, test_starts=0,
                           resume=True)
    assert r3["iterations"] == 3 and [h["iteration"] for h in r3["history"]] == [3]
    assert r3["history"][0]["delta"] is not None
    # The checkpoint now holds iteration 3: its actions are the returned policy's.
    x = np.array([[0.1, 0.0], [2.0, -3.0]])
    np.testing.assert_array_equal(tt.ttpi.load(ck).act(x)[0], p3.act(x)[0])
    # Nothing left to do: the same iteration, no history.
    again, _ = tt.ttpi.train("pendulum", output=ck, grid=GRID, iterations=3, resume=True)
    assert (again["iterations"], again["history"]) == (3, [])
    with pytest.raises(ValueError, match="checkpoint of 'pendulum'"):
        tt.ttpi.train(tt.ttpi.System("hard-move", actuators=2), output=ck, resume=True)
    with pytest.raises(ValueError, match="grids differ"):
        tt.ttpi.train("pendulum", output=ck, grid=(12, 9), iterations=4, resume=True)
    with pytest.raises(ValueError, match="give output"):
        tt.ttpi.train("pendulum", resume=True)
    with pytest.raises(FileNotFoundError):
        tt.ttpi.train("pendulum", output=tmp_path / "none.ttm", resume=True)


def test_evaluate_and_rollout(trained):
    _, _, policy = trained
    ev = tt.ttpi.evaluate(policy, starts=8, steps=50, seed=1)
    assert {"system", "starts", "steps", "success_rate", "mean_return", "mean_path_efficiency",
            "seconds_per_step", "action_noise", "kick", "refine_actions"} <= ev.keys()
    assert (ev["system"], ev["starts"], ev["steps"]) == ("pendulum", 8, 50)
    assert 0 <= ev["success_rate"] <= 1 and ev["mean_return"] < 0 and ev["seconds_per_step"] > 0
    assert ev["mean_path_efficiency"] is None  # the pendulum has no position
    assert tt.ttpi.evaluate(policy, starts=8, steps=50, seed=1)["mean_return"] == ev["mean_return"]
    noisy = tt.ttpi.evaluate(policy, starts=8, steps=50, seed=1, action_noise=0.2, kick=0.1)
    assert noisy["mean_return"] != ev["mean_return"]
    assert tt.ttpi.evaluate(policy, starts=3)["steps"] == policy.system.eval_steps
    tr = tt.ttpi.rollout(policy, np.array([0.1, 0.0]), steps=30)
    assert tr["states"].shape == (31, 2) and tr["actions"].shape == (30, 1)
    assert tr["rewards"].shape == (30,) and tr["success"] in (True, False)
    assert tr["return"] == pytest.approx(tr["rewards"].sum())
    np.testing.assert_array_equal(tr["states"][0], [0.1, 0.0])
    # Each step is the policy's action and the simulator's step.
    np.testing.assert_array_equal(tr["actions"], policy.act(tr["states"][:-1])[0])
    nxt, r = policy.system.step(tr["states"][:-1], tr["actions"])
    np.testing.assert_array_equal(nxt, tr["states"][1:])
    np.testing.assert_array_equal(r, tr["rewards"])
    with pytest.raises(ValueError, match="starts"):
        tt.ttpi.evaluate(policy, starts=0)
    with pytest.raises(ValueError, match="action_noise"):
        tt.ttpi.evaluate(policy, action_noise=-1.0)
    with pytest.raises(ValueError, match="pushing"):
        tt.ttpi.evaluate(policy, added_mass=0.1)
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        tt.ttpi.rollout(policy, [0.1, 0.0, 0.0], steps=5)
    with pytest.raises(ValueError, match="one state"):
        tt.ttpi.rollout(policy, np.zeros((2, 2)), steps=5)
    with pytest.raises(ValueError, match="theta_dot"):
        tt.ttpi.rollout(policy, [0.1, 50.0], steps=5)
    with pytest.raises(ValueError, match="steps"):
        tt.ttpi.rollout(policy, [0.1, 0.0], steps=0)


def test_train_rejects_bad_parameters_and_load_rejects_other_files(tmp_path):
    with pytest.raises(TypeError, match="'learning_rate'"):
        tt.ttpi.train("pendulum", learning_rate=0.1)
    with pytest.raises(ValueError, match="gamma"):
        tt.ttpi.train("pendulum", gamma=1.5)
    with pytest.raises(ValueError, match="max_rank"):
        tt.ttpi.train("pendulum", max_rank=0)
    with pytest.raises(ValueError, match="value_sweeps"):
        tt.ttpi.train("pendulum", value_sweeps=-1)
    with pytest.raises(TypeError, match="beam must be an int"):
        tt.ttpi.train("pendulum", beam="wide")
    with pytest.raises(ValueError, match="grid"):
        tt.ttpi.train("pendulum", grid=(3, 9))
    with pytest.raises(ValueError, match=".ttm"):
        tt.ttpi.train("pendulum", output=tmp_path / "p.npz")
    with pytest.raises(TypeError, match="System"):
        tt.ttpi.train(3.0)
    junk = tmp_path / "junk.ttm"
    junk.write_text("not a model")
    with pytest.raises(OSError, match="junk.ttm"):
        tt.ttpi.load(junk)
    plain = tmp_path / "plain.ttm"
    tt.cross("x0 + x1", tt.Domain.uniform(2, 0.0, 1.0, 5)).save(plain)
    with pytest.raises(ValueError, match="not a TTPI model"):
        tt.ttpi.load(plain)
    with pytest.raises(FileNotFoundError):
        tt.ttpi.load(tmp_path / "missing.ttm")


def test_overrides_and_progress(tmp_path):
    events = []
    report, policy = tt.ttpi.train(
        "pendulum", grid=GRID, iterations=3, test_starts=0, gamma=0.99, value_sweeps=2,
        max_rank=8, beam=4, tolerance=1e-2, progress=events.append,
    )
    p = report["params"]
    assert (p["gamma"], p["value_sweeps"]) == (0.99, 2)
    assert (p["value_max_rank"], p["advantage_max_rank"]) == (8, 8)
    assert (p["beam"], p["value_tolerance"], policy.beam) == (4, 1e-2, 4)
    assert max(report["advantage_ranks"]) <= 8
    phases = [(e["phase"], e["iteration"], e["update"]) for e in events if e["event"] == "phase"]
    assert phases[0] == ("reward", 0, None)
    assert ("value", 1, 2) in phases and ("advantage", 3, None) in phases
    assert [e["iteration"] for e in events if e["event"] == "iteration"] == [1, 2, 3]
    # False after an iteration stops the run there, with its checkpoint written.
    out = tmp_path / "s.ttm"
    r, _ = tt.ttpi.train("pendulum", output=out, grid=GRID, iterations=5, test_starts=0,
                         progress=lambda e: e["event"] != "iteration")
    assert (r["stop"], r["iterations"]) == ("observer", 1) and out.exists()

    # An exception of the callback stops the run and propagates.
    def boom(e):
        if e["event"] == "phase" and e["phase"] == "advantage":
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        tt.ttpi.train("pendulum", grid=GRID, iterations=2, progress=boom)
    # Iteration 0 (the reward model) is a policy too, and is written.
    r0, _ = tt.ttpi.train("pendulum", output=tmp_path / "r0.ttm", grid=GRID, iterations=0)
    assert (r0["iterations"], r0["history"], r0["value_ranks"]) == (0, [], None)
    assert tt.ttpi.load(tmp_path / "r0.ttm").system.name == "pendulum"


def sigint_after(seconds):
    threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT)).start()


@pytest.fixture
def python_sigint():
    """Python's own Ctrl-C handler for the test, whatever the runner set (a job started in
    the background with `&` or `nohup` ignores SIGINT, and Python then installs none)."""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


needs_sigint = pytest.mark.usefixtures("python_sigint")


@needs_sigint
def test_ctrl_c_stops_training_after_a_checkpoint_and_it_resumes(tmp_path):
    out = tmp_path / "c.ttm"
    started = []

    def on(e):
        # Ctrl-C soon after the first checkpoint, while the second iteration runs.
        if e["event"] == "iteration" and not started:
            started.append(e["iteration"])
            sigint_after(0.05)

    # The default grid and no convergence stop: this would run for minutes.
    with pytest.raises(KeyboardInterrupt, match="holds iteration") as info:
        tt.ttpi.train("pendulum", output=out, iterations=1000, seconds=600, convergence=0.0,
                      test_starts=0, progress=on)
    k = int(str(info.value).split("holds iteration ")[1].split()[0])
    assert k >= 1
    r, _ = tt.ttpi.train("pendulum", output=out, iterations=k + 1, test_starts=0, resume=True)
    assert [h["iteration"] for h in r["history"]] == [k + 1]


@needs_sigint
def test_ctrl_c_in_the_first_iteration_keeps_the_reward_model(tmp_path):
    out = tmp_path / "c0.ttm"

    def on(e):
        # Ctrl-C as the first value update starts: iteration 1 never completes.
        if e["event"] == "phase" and e["phase"] == "value" and e["update"] == 1:
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(KeyboardInterrupt, match="holds iteration 0"):
        tt.ttpi.train("pendulum", output=out, grid=GRID, iterations=5, test_starts=0,
                      progress=on)
    # The reward model was written, and resuming from it is the straight run.
    r, p = tt.ttpi.train("pendulum", output=out, grid=GRID, iterations=2, test_starts=0,
                         resume=True)
    assert [h["iteration"] for h in r["history"]] == [1, 2]
    _, straight = tt.ttpi.train("pendulum", grid=GRID, iterations=2, test_starts=0)
    states = np.array([[0.1, 0.0], [2.5, -1.0], [-3.0, 4.0]])
    (a, score), (a0, score0) = p.act(states), straight.act(states)
    assert np.array_equal(a, a0) and np.array_equal(score, score0)


def test_keep_best_keeps_the_best_quick_test(tmp_path):
    out = tmp_path / "k.ttm"
    r, _ = tt.ttpi.train("pendulum", output=out, grid=GRID, iterations=3, test_starts=4,
                         keep_best=True)
    tests = [h["test_success"] for h in r["history"]]
    best = r["best"]
    assert best["test_success"] == max(tests)
    # The latest of equals.
    assert best["iteration"] == max(h["iteration"] for h in r["history"]
                                    if h["test_success"] == max(tests))
    assert best["output"] == str(tmp_path / "k.best.ttm")
    assert (tmp_path / "k.best.ttm").exists() and (tmp_path / "k.best.value.ttm").exists()
    kept = tt.ttpi.load(tmp_path / "k.best.ttm")
    assert kept.system.name == "pendulum"
    # Without keep_best there is no best, and keep_best needs output and a quick test.
    r, _ = tt.ttpi.train("pendulum", grid=GRID, iterations=1, test_starts=0)
    assert r["best"] is None
    with pytest.raises(ValueError, match="give output"):
        tt.ttpi.train("pendulum", grid=GRID, iterations=1, keep_best=True)
    with pytest.raises(ValueError, match="test_starts > 0"):
        tt.ttpi.train("pendulum", output=out, grid=GRID, iterations=1, test_starts=0,
                      keep_best=True)


@needs_sigint
def test_ctrl_c_stops_an_evaluation(trained):
    _, _, policy = trained
    sigint_after(0.2)
    with pytest.raises(KeyboardInterrupt):
        # Millions of policy steps: seconds to minutes, stopped after 0.2 s.
        tt.ttpi.evaluate(policy, starts=100_000, steps=1000)


def test_module_docstring_examples():
    failed, attempted = doctest.testmod(tt.ttpi)
    assert attempted > 0 and failed == 0
