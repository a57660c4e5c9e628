"""Ergodic control (thesis chapter 3): cover a reference density with a trajectory.

``Controller(lo, hi, density=T)`` for a ``TT`` density on the box, or
``Controller(lo, hi, gmm=(weights, means, covariances))`` for a Gaussian mixture; then
``command = c.step(state)`` (first-order dynamics: a velocity of norm ``u_max``),
``state = c.advance(state, command)``, or ``c.simulate(start, steps)``.
"""

from ._tensortrain import Controller

__all__ = ["Controller"]
