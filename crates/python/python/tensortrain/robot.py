"""Robots, inverse kinematics and motion planning with TTGO (thesis 4.5).

``Robot(name_or_urdf, tip=None, joint_limits=None)`` is a serial chain (the built-ins
``panda``, ``ur10``, ``planar2`` .. ``planar7``, or a URDF file) with ``fk(q)`` and
``jacobian(q)``. ``train_ik(robot, task_box, ...)`` builds the TTGO model of an IK problem
over a box of targets (as ``tt ik train``, the same defaults and file format) and
``load_ik(path)`` reads one back; ``model.query(target)`` returns solutions sorted by cost
(as ``tt ik query --json``). ``train_plan`` / ``load_plan`` do the same for motion planning
(``tt plan``); ``scene(name)`` gives a scene's shapes.

Data layout: configurations are ``(n, dof)`` float64 arrays in the order of
``joint_names`` (one ``(dof,)`` array for one configuration); poses are in the root frame,
metres, quaternions ``[w, x, y, z]``; targets are ``[x, y]`` for planar arms and ``[x, y,
z]`` otherwise. Bad input (a wrong length, NaN, an unknown robot, a target outside the task
box, a model of another kind) is a ``ValueError``; unreadable files an ``OSError``.

>>> import numpy as np, tensortrain as tt
>>> arm = tt.robot.Robot("planar3")
>>> arm.dof, arm.planar, arm.joint_names
(3, True, ['joint0', 'joint1', 'joint2'])
>>> [round(float(v), 4) for v in arm.fk([0.0, 0.0, 0.0])["position"]]
[1.4, 0.0, 0.0]
>>> model = tt.robot.train_ik(arm, [(-1.4, 1.4), (-1.4, 1.4)], scene="planar-obstacles",
...                           grid=(12, 20))
>>> best = model.query([0.8, 0.3])["solutions"][0]
>>> bool(best["position_error"] < 1e-6)
True
>>> [round(float(v), 6) for v in arm.fk(best["q"])["position"][:2]]
[0.8, 0.3]
"""

from ._tensortrain import robot as _robot

Robot = _robot.Robot
IkModel = _robot.IkModel
PlanModel = _robot.PlanModel
BUILTIN_ROBOTS = _robot.BUILTIN_ROBOTS
BUILTIN_SCENES = _robot.BUILTIN_SCENES
scene = _robot.scene
train_ik = _robot.train_ik
load_ik = _robot.load_ik
train_plan = _robot.train_plan
load_plan = _robot.load_plan

__all__ = ["Robot", "IkModel", "PlanModel", "BUILTIN_ROBOTS", "BUILTIN_SCENES", "scene",
           "train_ik", "load_ik", "train_plan", "load_plan"]
