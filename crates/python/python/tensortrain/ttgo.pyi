import os
from typing import Any, Callable, Dict, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

from ._tensortrain import Domain, TT

class TtgoModel:
    def query(
        self,
        task: Sequence[float],
        k: Optional[int] = None,
        keep: Optional[int] = None,
        refine: bool = True,
        seed: int = 0,
        samples: Optional[int] = None,
        alpha: float = 0.0,
        explore_samples: Optional[int] = None,
        diversity: Optional[Union[float, str]] = None,
        density: str = "squared",
    ) -> Dict[str, Any]: ...
    def prepare(self, density: str = "squared") -> None: ...
    @property
    def tt(self) -> TT: ...
    @property
    def task_dims(self) -> int: ...
    @property
    def decision_dims(self) -> int: ...
    @property
    def report(self) -> str: ...
    def save(self, path: str) -> None: ...

def build(
    cost: Union[str, Callable[[npt.NDArray[np.float64]], npt.ArrayLike]],
    domain: Domain,
    task_dims: int = 0,
    tol: Optional[float] = None,
    max_rank: int = 32,
    max_evals: Optional[int] = None,
    seed: int = 0,
    transform: str = "exp_neg_squared",
    beta: Optional[float] = None,
    maximize: bool = False,
    fine_nodes: Optional[int] = None,
    progress: Optional[Callable[[Dict[str, Any]], Optional[bool]]] = None,
) -> TtgoModel: ...
def load(
    path: Union[str, "os.PathLike[str]"],
    cost: Union[str, Callable[[npt.NDArray[np.float64]], npt.ArrayLike]],
    maximize: bool = False,
) -> TtgoModel: ...
