"""TTPI: policy iteration with tensor trains (thesis chapter 5) on built-in systems.

``System(name, **params)`` is a simulator (``systems()`` lists them) with a batched, checked
``step(states, actions) -> (next_states, rewards)``; ``train(system, ...)`` runs TTPI and
returns ``(report, policy)``, writing a checkpoint after each iteration when given ``output``
(``resume=True`` continues it); ``load(path)`` reads a policy back with its system;
``evaluate(policy)`` and ``rollout(policy, state)`` run the evaluation protocol and one
trajectory.

Data layout: states are ``(n, ds)`` and actions ``(n, da)`` float64 arrays, one row per
state, in the order of ``state_names`` and ``action_names`` (discrete coordinates as the
floats ``0.0, 1.0, ..`` of their categories); a 1-D ``(ds,)`` state is answered with a 1-D
action and a float. Reports are dicts with the keys of ``tt ttpi train --json`` and
``tt ttpi eval --json``. Bad input (a wrong width, NaN, a state outside the domain) is a
``ValueError``; unreadable files an ``OSError``; Ctrl-C raises ``KeyboardInterrupt``.

>>> import numpy as np, tensortrain as tt
>>> sys = tt.ttpi.System("pendulum")
>>> sys.state_names, sys.action_names
(['theta [rad]', 'theta_dot [rad/s]'], ['u [rad/s^2]'])
>>> nxt, r = sys.step(np.array([[0.1, 0.0]]), np.array([[1.0]]))
>>> nxt.shape, r.shape
((1, 2), (1,))
>>> report, policy = tt.ttpi.train(sys, grid=(24, 9), iterations=2, test_starts=0)
>>> report["iterations"], report["stop"]
(2, 'max_iterations')
>>> action, value = policy.act([0.1, 0.0])
>>> action.shape
(1,)
>>> tt.ttpi.rollout(policy, [0.1, 0.0], steps=50)["states"].shape
(51, 2)
"""

from ._tensortrain import ttpi as _ttpi

System = _ttpi.System
Policy = _ttpi.Policy
systems = _ttpi.systems
train = _ttpi.train
load = _ttpi.load
evaluate = _ttpi.evaluate
rollout = _ttpi.rollout

__all__ = ["System", "Policy", "systems", "train", "load", "evaluate", "rollout"]
