"""TTGO (tensor-train global optimization) from Python.

``build(cost, domain, task_dims=...)`` models ``exp(-beta C^2)`` of a cost ``C(task,
decision)`` over the domain's box (task axes first) once; ``model.query(task)`` then returns
solutions for one task value as arrays (``x`` is ``(m, decision_dims)``, best first).
``model.save(path)`` writes the model; ``load(path, cost)`` reads it back with the cost its
queries refine on (the file keeps the model, not the cost).

>>> import tensortrain as tt
>>> dom = tt.Domain.uniform(3, 0.0, 1.0, 33)
>>> model = tt.ttgo.build("(x1 - x0)^2 + (x2 - 0.25)^2", dom, task_dims=1)
>>> sol = model.query([0.6])
>>> [round(v, 4) for v in sol["x"][0]]
[0.6, 0.25]
"""

from ._tensortrain import TtgoModel
from ._tensortrain import build
from ._tensortrain import load

__all__ = ["TtgoModel", "build", "load"]
