"""Robots, IK and motion planning from Python: FK, Jacobians, scenes, a planar IK model on a
coarse grid, a planar reaching plan, and bad input."""

import doctest

import numpy as np
import pytest
import tensortrain as tt

# The planar3 IK problem of crates/cli/tests/robot.rs (its coarse grid: 12 x 20 nodes; the
# build takes about half a second).
BOX = [(-1.4, 1.4), (-1.4, 1.4)]
GRID = (12, 20)
TARGET = [0.8, 0.3]

# `tt robot fk --robot panda --q 0,0,0,0,0,0,0 --json` (target/release/tt, this commit).
PANDA_FK0 = {
    "position": [0.088, -2.160276953695931e-17, 0.8225999999999999],
    "quaternion": [5.657130561438503e-17, 0.9238795325112867, 0.3826834323650898,
                   -2.343260202663149e-17],
    "rotation": [[0.7071067811865476, 0.7071067811865475, 0.0],
                 [0.7071067811865475, -0.7071067811865476, -1.2246467991473532e-16],
                 [-8.659560562354932e-17, 8.659560562354934e-17, -1.0]],
}

# A two-link arm about z (links of 1 and 0.5 m): the second joint is continuous, the first
# revolute without limits in the file (they come from joint_limits).
URDF = """<?xml version="1.0"?>
<robot name="two">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="j2" type="continuous">
    <parent link="l1"/><child link="l2"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="l2"/><child link="tool"/><origin xyz="0.5 0 0"/>
  </joint>
</robot>
"""


@pytest.fixture(scope="module")
def ik(tmp_path_factory):
    out = tmp_path_factory.mktemp("ik") / "p.ttm"
    model = tt.robot.train_ik("planar3", BOX, scene="planar-obstacles", grid=GRID, output=out)
    return out, model


@pytest.fixture(scope="module")
def plan(tmp_path_factory):
    # The reaching plan of crates/cli/tests/robot.rs (planar2, grid 10 x 15, rank 10).
    out = tmp_path_factory.mktemp("plan") / "r.ttm"
    model = tt.robot.train_plan("planar2", "reach", [1.65, -1.18],
                                task_box=[(0.4, 0.8), (-0.4, 0.4)], grid=(10, 15),
                                max_rank=10, output=out)
    return out, model


def test_doctests():
    failed, attempted = doctest.testmod(tt.robot)
    assert attempted > 0 and failed == 0


def test_builtin_robots_and_their_properties():
    assert tt.robot.BUILTIN_ROBOTS[:2] == ["panda", "ur10"]
    for name in tt.robot.BUILTIN_ROBOTS:
        r = tt.robot.Robot(name)
        assert r.name == r.source == name and r.dof == len(r.joint_names)
        assert r.lower.shape == r.upper.shape == (r.dof,) and np.all(r.lower < r.upper)
        assert r.planar == name.startswith("planar") and r.task_dims == (2 if r.planar else 3)
    p = tt.robot.Robot("panda")
    assert (p.dof, p.tip, p.root) == (7, "panda_hand_tcp", "panda_link0")
    assert p.joint_names[0] == "panda_joint1" and set(p.joint_types) == {"revolute"}
    assert repr(p) == "Robot('panda', tip='panda_hand_tcp', dof=7)"
    assert tt.robot.Robot("planar4").dof == 4
    assert tt.robot.Robot("panda", tip="panda_link8").tip == "panda_link8"


def test_panda_fk_at_zero_is_the_clis():
    f = tt.robot.Robot("panda").fk(np.zeros(7))
    assert f["position"].shape == (3,) and f["quaternion"].shape == (4,)
    assert f["rotation"].shape == (3, 3)
    for key, want in PANDA_FK0.items():
        np.testing.assert_allclose(f[key], want, rtol=0, atol=1e-15, err_msg=key)


def test_batch_fk_is_the_fk_of_each_configuration():
    for name in ["panda", "ur10", "planar3"]:
        r = tt.robot.Robot(name)
        rng = np.random.default_rng(1)
        q = r.lower + (r.upper - r.lower) * rng.random((5, r.dof))
        b = r.fk(q)
        assert b["position"].shape == (5, 3) and b["quaternion"].shape == (5, 4)
        assert b["rotation"].shape == (5, 3, 3)
        for i in range(5):
            one = r.fk(q[i])
            for key in ["position", "quaternion", "rotation"]:
                np.testing.assert_array_equal(b[key][i], one[key])
        # Unit quaternions of the rotations, orthonormal rotations.
        np.testing.assert_allclose(np.linalg.norm(b["quaternion"], axis=1), 1.0, atol=1e-12)
        for rot in b["rotation"]:
            np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    # Integer configurations are converted; an empty batch is empty.
    r = tt.robot.Robot("planar3")
    np.testing.assert_allclose(r.fk(np.array([0, 0, 0]))["position"], [1.4, 0, 0], atol=1e-15)
    assert r.fk(np.zeros((0, 3)))["position"].shape == (0, 3)


def test_jacobian_matches_finite_differences(tmp_path):
    # The two-link arm with a prismatic tool joint along its last link, and a tilted axis.
    urdf = URDF.replace('type="fixed"', 'type="prismatic"').replace(
        '<origin xyz="0.5 0 0"/>', '<origin xyz="0.5 0 0"/><axis xyz="1 0 0"/>'
        '<limit lower="0" upper="0.3" effort="1" velocity="1"/>').replace(
        '<axis xyz="0 0 1"/>\n  </joint>\n  <joint name="tool_joint"',
        '<axis xyz="0 0.6 0.8"/>\n  </joint>\n  <joint name="tool_joint"')
    path = tmp_path / "slider.urdf"
    path.write_text(urdf)
    slider = tt.robot.Robot(path, tip="tool", joint_limits={"j1": (-2.0, 2.0)})
    assert slider.joint_types == ["revolute", "continuous", "prismatic"]
    h = 1e-6
    for r in [tt.robot.Robot(n) for n in ["panda", "ur10", "planar3"]] + [slider]:
        rng = np.random.default_rng(2)
        q = r.lower + (r.upper - r.lower) * rng.random(r.dof)
        J = r.jacobian(q)
        assert J.shape == (6, r.dof)
        f0 = r.fk(q)
        for k in range(r.dof):
            dq = np.zeros(r.dof)
            dq[k] = h
            fp, fm = r.fk(q + dq), r.fk(q - dq)
            v = (fp["position"] - fm["position"]) / (2 * h)
            dR = (fp["rotation"] - fm["rotation"]) / (2 * h)
            w = dR @ f0["rotation"].T  # [omega]x
            omega = [w[2, 1], w[0, 2], w[1, 0]]
            np.testing.assert_allclose(J[:3, k], v, atol=1e-7)
            np.testing.assert_allclose(J[3:, k], omega, atol=1e-7)
        batch = r.jacobian(np.stack([q, q]))
        assert batch.shape == (2, 6, r.dof)
        np.testing.assert_array_equal(batch[1], J)


def test_urdf_robot_with_joint_limits(tmp_path):
    path = tmp_path / "two.urdf"
    path.write_text(URDF)
    with pytest.raises(ValueError, match="j1"):
        tt.robot.Robot(str(path))
    # The default tip: the end of the longest chain of moving joints.
    assert tt.robot.Robot(path, joint_limits={"j1": (-2.0, 2.0)}).tip == "l2"
    r = tt.robot.Robot(path, tip="tool", joint_limits={"j1": (-2.0, 2.0)})
    assert (r.name, r.source, r.tip, r.dof) == ("two", str(path), "tool", 2)
    assert r.joint_types == ["revolute", "continuous"]
    np.testing.assert_allclose(r.lower, [-2.0, -np.pi])
    np.testing.assert_allclose(r.fk([np.pi / 2, -np.pi / 2])["position"], [0.5, 1.0, 0.0],
                               atol=1e-15)
    with pytest.raises(ValueError, match="inverted"):
        tt.robot.Robot(path, joint_limits={"j1": (2.0, -2.0)})
    with pytest.raises(ValueError, match="URDF"):
        tt.robot.Robot("panda", joint_limits={"panda_joint1": (-1.0, 1.0)})
    with pytest.raises(FileNotFoundError):
        tt.robot.Robot(str(tmp_path / "missing.urdf"))


def test_scenes():
    s = tt.robot.scene("planar-obstacles")
    assert s["shapes"][0] == {"kind": "sphere", "center": [0.5, 0.5, 0.0], "radius": 0.25}
    assert len(s["shapes"]) == 4 and tt.robot.scene("none") == {"shapes": []}
    shelf = tt.robot.scene("panda-shelf")["shapes"]
    assert shelf[0]["kind"] == "box" and shelf[0]["quaternion"] == [1.0, 0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="unknown scene"):
        tt.robot.scene("kitchen")
    with pytest.raises(FileNotFoundError, match="no such file"):
        tt.robot.scene("missing/kitchen.json")


def test_scene_files(tmp_path):
    f = tmp_path / "one.json"
    f.write_text('{"shapes": [{"kind": "sphere", "center": [0.5, 0.0, 0.2], "radius": 0.1}]}')
    assert tt.robot.scene(f) == {"shapes": [{"kind": "sphere", "center": [0.5, 0.0, 0.2],
                                             "radius": 0.1}]}
    bad = tmp_path / "bad.json"
    bad.write_text('{"shapes": [{"kind": "sphere", "center": [0, 0, 0], "radius": -1}]}')
    with pytest.raises(ValueError, match="radius"):
        tt.robot.scene(bad)
    # A directory cannot be read as a file: an OSError, not a ValueError.
    with pytest.raises(OSError, match="cannot read the scene file"):
        tt.robot.scene(tmp_path)


def test_ik_query_reaches_the_target(ik):
    _, model = ik
    assert model.task_box == BOX and model.task_dims == 2 and model.scene_name == "planar-obstacles"
    assert model.robot.name == "planar3" and model.orientation is None
    assert model.scene == tt.robot.scene("planar-obstacles")
    assert len(model.ranks) == 6 and model.tt.ndim == 5
    rep = model.report
    assert rep["robot"] == "planar3" and rep["dims"] == 5 and rep["ranks"] == model.ranks
    assert rep["evaluations"] > 0 and rep["output"].endswith("p.ttm")
    r = model.query(TARGET, alpha=0.9, samples=50)
    sols = r["solutions"]
    assert sols and r["target"] == TARGET and r["extrapolated"] is False
    assert r["query_seconds"] >= 0 and r["refine_seconds"] >= 0 and r["candidates"] >= 1
    costs = [s["cost"] for s in sols]
    assert costs == sorted(costs)
    arm = tt.robot.Robot("planar3")
    for s in sols:
        assert s["q"].shape == (3,) and s["initial_q"].shape == (3,)
        assert np.all(s["q"] >= arm.lower) and np.all(s["q"] <= arm.upper)
        # The reported position error is the FK's distance to the target.
        p = arm.fk(s["q"])["position"]
        assert abs(np.hypot(*(p[:2] - TARGET)) - s["position_error"]) < 1e-12
        assert s["orientation_error"] == 0.0
    best = sols[0]
    assert best["position_error"] < 1e-3 and best["clearance"] > 0.0
    # Defaults (top-k search) and the other search options.
    assert model.query(TARGET)["solutions"][0]["position_error"] < 1e-3
    assert len(model.query(TARGET, keep=2)["solutions"]) <= 2
    assert model.query(TARGET, top_k=20)["solutions"]
    lin = model.query(TARGET, samples=20, density="linear", explore_samples=0)
    assert 1 <= lin["candidates"] <= 20
    raw = model.query(TARGET, refine=False)["solutions"][0]
    np.testing.assert_array_equal(raw["q"], raw["initial_q"])
    a, b = model.query(TARGET, samples=30, seed=3), model.query(TARGET, samples=30, seed=3)
    np.testing.assert_array_equal(a["solutions"][0]["q"], b["solutions"][0]["q"])


def test_ik_model_saves_and_loads(ik, tmp_path):
    out, model = ik
    loaded = tt.robot.load_ik(out)
    assert loaded.report is None and loaded.ranks == model.ranks
    a, b = model.query(TARGET), loaded.query(TARGET)
    np.testing.assert_array_equal(a["solutions"][0]["q"], b["solutions"][0]["q"])
    model.save(tmp_path / "again.ttm")
    again = tt.robot.load_ik(tmp_path / "again.ttm")
    assert again.task_box == BOX and "planar3" in repr(again)


def test_ik_bad_input(ik, plan, tmp_path):
    _, model = ik
    with pytest.raises(ValueError, match="outside the task box.*extrapolate=True"):
        model.query([2.0, 0.0])
    x = model.query([1.5, 0.0], extrapolate=True)
    assert x["extrapolated"] is True
    for target in [[0.8], [0.8, 0.3, 0.0], [np.nan, 0.3]]:
        with pytest.raises(ValueError, match="target"):
            model.query(target)
    for kw, msg in [({"keep": 0}, "keep"), ({"alpha": 1.0}, "alpha"), ({"samples": 0}, "samples"),
                    ({"top_k": 5, "samples": 5}, "not both"), ({"density": "cubic"}, "density")]:
        with pytest.raises(ValueError, match=msg):
            model.query(TARGET, **kw)
    # Files: a plan model, a plain TT, garbage, a missing file.
    with pytest.raises(ValueError, match="tt ik train"):
        tt.robot.load_ik(plan[0])
    with pytest.raises(ValueError, match="tt plan train"):
        tt.robot.load_plan(ik[0])
    tt.cross("x0 + x1", tt.Domain.uniform(2, 0.0, 1.0, 5)).save(tmp_path / "t.ttm")
    with pytest.raises(ValueError):
        tt.robot.load_ik(tmp_path / "t.ttm")
    (tmp_path / "junk.ttm").write_bytes(b"not a model")
    with pytest.raises(OSError):
        tt.robot.load_ik(tmp_path / "junk.ttm")
    with pytest.raises(FileNotFoundError, match="missing.ttm"):
        tt.robot.load_ik(tmp_path / "missing.ttm")


def test_robot_bad_input():
    r = tt.robot.Robot("panda")
    with pytest.raises(ValueError, match=r"\(N, 7\)"):
        r.fk([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="panda_joint3 is NaN"):
        r.fk([0, 0, np.nan, -1, 0, 1, 0])
    with pytest.raises(ValueError, match="configuration 1"):
        r.jacobian(np.array([[0, 0, 0, -1, 0, 1, 0], [0, 0, 0, -1, 0, np.inf, 0]]))
    with pytest.raises(ValueError, match="unknown robot"):
        tt.robot.Robot("r2d2")
    with pytest.raises(ValueError, match="tip"):
        tt.robot.Robot("panda", tip="nowhere")


def test_train_ik_bad_input():
    cases = [
        (dict(task_box=[(-1, 1)]), "2-D targets"),
        (dict(task_box=[(1, -1), (0, 1)]), "inverted"),
        (dict(task_box=[(5, 6), (5, 6)]), "out of reach"),
        (dict(task_box=BOX, beta=0.0), "beta"),
        (dict(task_box=BOX, tol=-1.0), "tol"),
        (dict(task_box=BOX, seeds=10**9), "seeds"),
        (dict(task_box=BOX, weights=[0, 1, 1]), "position weight"),
        (dict(task_box=BOX, weights=[1, 1]), "three values"),
        (dict(task_box=BOX, orientation=[1, 1, 0, 0]), "unit quaternion"),
        (dict(task_box=BOX, free_axis="z"), "free_axis"),
        (dict(task_box=BOX, grid=(1, 20)), "grid"),
        (dict(task_box=BOX, scene="kitchen"), "unknown scene"),
    ]
    for kw, msg in cases:
        with pytest.raises(ValueError, match=msg):
            tt.robot.train_ik("planar3", **kw)
    with pytest.raises(TypeError):
        tt.robot.train_ik(3, BOX)


def test_train_ik_scene_dict_and_progress():
    events = []
    scene = {"shapes": [{"kind": "sphere", "center": [0.5, 0.5, 0.0], "radius": 0.25}]}
    m = tt.robot.train_ik("planar2", [(-1, 1), (-1, 1)], scene=scene, grid=(8, 12), max_rank=8,
                          seeds=0, fine_grid=0, progress=events.append)
    assert m.scene == scene and m.scene_name == "dict"
    assert events and {e["event"] for e in events} <= {"batch", "sweep"}
    assert m.query([0.3, -0.6])["solutions"][0]["position_error"] < 1e-3
    # The build's notes name the Python keywords, not the CLI's flags (this small rank
    # leaves the model short of its tolerance, and the note says what to raise).
    text = m.report["text"]
    assert "consider a higher max_rank, or another beta" in text and "--" not in text
    with pytest.raises(ValueError, match="scene dict"):
        tt.robot.train_ik("planar2", [(-1, 1), (-1, 1)], scene={"shapes": [{"kind": "cone"}]})


def test_reaching_plan(plan, tmp_path):
    out, model = plan
    assert (model.task, model.basis, model.steps) == ("reach", 2, 20)
    assert model.task_box == [(0.4, 0.8), (-0.4, 0.4)] and model.goal is None
    np.testing.assert_array_equal(model.start, [1.65, -1.18])
    assert model.report["task"] == "reach" and model.report["dims"] == 8
    r = model.query([0.6, -0.2])
    plans = r["plans"]
    assert plans and r["candidates"] >= 1 and r["refine_seconds"] >= 0
    assert [p["cost"] for p in plans] == sorted(p["cost"] for p in plans)
    best = plans[0]
    traj = best["trajectory"]
    assert traj.shape == (best["points"], 2) == (29, 2)
    assert best["configurations"].shape == (1, 2) and best["clearance"] is None
    # The motion starts at the start and ends at the decided configuration, on the target.
    np.testing.assert_allclose(traj[0], model.start, atol=1e-12)
    np.testing.assert_allclose(traj[-1], best["configurations"][0], atol=1e-12)
    arm = tt.robot.Robot("planar2")
    end = arm.fk(traj[-1])["position"][:2]
    assert abs(np.hypot(*(end - [0.6, -0.2])) - best["position_error"]) < 1e-12
    assert best["position_error"] < 1e-3
    assert len(model.query([0.6, -0.2], keep=1, refine_iters=50)["plans"]) == 1
    with pytest.raises(ValueError, match="outside the task box"):
        model.query([2.0, 2.0])
    for kw, msg in [({"keep": 0}, "keep"), ({"refine_iters": 0}, "refine_iters")]:
        with pytest.raises(ValueError, match=msg):
            model.query([0.6, -0.2], **kw)
    with pytest.raises(ValueError, match="2 coordinates"):
        model.query([0.6])
    loaded = tt.robot.load_plan(out)
    assert loaded.report is None and loaded.ranks == model.ranks
    model.save(tmp_path / "again.ttm")
    assert tt.robot.load_plan(tmp_path / "again.ttm").task == "reach"


def test_train_plan_bad_input():
    box = [(0.4, 0.8), (-0.4, 0.4)]
    cases = [
        (dict(task="reach", start=[0.0]), "start"),
        (dict(task="reach", start=[0.0, 0.0]), "task_box"),
        (dict(task="fly", start=[0.0, 0.0], task_box=box), "task"),
        (dict(task="fixed", start=[0.0, 0.0]), "goal"),
        (dict(task="reach", start=[0.0, 0.0], task_box=box, goal=[1.0, 1.0]), "goal"),
        (dict(task="pick-place", start=[0.0, 0.0], task_box=box), "place_box"),
        (dict(task="reach", start=[0.0, 0.0], task_box=box, place_box=box), "place_box"),
        (dict(task="reach", start=[0.0, 0.0], task_box=box, beta=0.0), "beta"),
    ]
    for kw, msg in cases:
        with pytest.raises(ValueError, match=msg):
            tt.robot.train_plan("planar2", **kw)


def test_ik_evaluate_is_table_4_1s_protocol(ik):
    _, model = ik
    e = model.evaluate(cases=4, alphas=[0.9], samples=[1, 10])
    assert {"rows", "cases", "threshold", "density", "seconds"} <= e.keys()
    assert (e["cases"], e["threshold"], e["density"]) == (4, 0.02, "squared")
    rows = e["rows"]
    assert [(r["method"], r["alpha"], r["samples"]) for r in rows] == [
        ("uniform", None, 1), ("ttgo", 0.9, 1), ("uniform", None, 10), ("ttgo", 0.9, 10),
    ]
    for r in rows:
        assert 0 <= r["success"] <= 1 and r["c_f"] <= r["c_i"] and r["ms_per_query"] > 0
        assert r["authors_success"] is None  # the authors' union scoring: 3-D robots only
    # Every draw is seeded: the same call gives the same numbers.
    again = model.evaluate(cases=4, alphas=[0.9], samples=[1, 10])
    strip = lambda rs: [{k: v for k, v in r.items() if k != "ms_per_query"} for r in rs]
    assert strip(again["rows"]) == strip(rows)
    with pytest.raises(ValueError, match="refine_best"):
        model.evaluate(cases=2, refine_best=0)
    with pytest.raises(ValueError, match="density"):
        model.evaluate(cases=2, density="cubed")


def test_plan_evaluate_is_the_tables_protocol(plan):
    _, model = plan
    e = model.evaluate(cases=2, alphas=[0.9], samples=[1, 10], refine_iters=50)
    assert (e["cases"], e["threshold"]) == (2, 0.25)
    assert [(r["method"], r["samples"]) for r in e["rows"]] == [
        ("uniform", 1), ("ttgo", 1), ("uniform", 10), ("ttgo", 10),
    ]
    assert all(r["authors_success"] is None and r["c_f"] <= r["c_i"] for r in e["rows"])
    with pytest.raises(ValueError, match="refine_iters"):
        model.evaluate(cases=2, refine_iters=0)


def test_fk_flags_configurations_outside_the_limits():
    arm = tt.robot.Robot("planar3")
    inside = arm.fk([0.0, 0.0, 0.0])
    assert inside["within_limits"] and inside["outside_limits"] == [] and inside["tip"] == arm.tip
    out = arm.fk([0.0, 3.0, 0.0])  # planar3's limits are +-pi/1.1 = +-2.856
    assert not out["within_limits"] and len(out["outside_limits"]) == 1
    assert "outside" in out["outside_limits"][0]
    batch = arm.fk(np.array([[0.0, 0.0, 0.0], [0.0, 3.0, 0.0]]))
    assert batch["within_limits"].tolist() == [True, False]
