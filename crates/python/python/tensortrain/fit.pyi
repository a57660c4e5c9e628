import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._tensortrain import TT, Domain

Path = Union[str, "os.PathLike[str]"]
Array = npt.NDArray[np.float64]
Basis = Union[str, Sequence[str]]
Bounds = Optional[Union[Tuple[float, float], Sequence[Optional[Tuple[float, float]]]]]
Progress = Optional[Callable[[Dict[str, Any]], Any]]

class Density:
    def pdf(self, x: npt.ArrayLike) -> Union[float, Array]: ...
    def __call__(self, x: npt.ArrayLike) -> Union[float, Array]: ...
    def log_pdf(self, x: npt.ArrayLike) -> Union[float, Array]: ...
    def mean_log_likelihood(self, x: npt.ArrayLike) -> float: ...
    def sample(self, n: int, seed: int = 0) -> Array: ...
    def condition(self, fixed: Dict[int, float]) -> "Density": ...
    @property
    def tt(self) -> TT: ...
    @property
    def normalizer(self) -> float: ...
    @property
    def ndim(self) -> int: ...
    @property
    def ranks(self) -> List[int]: ...
    @property
    def domain(self) -> Domain: ...
    def save(self, path: Path) -> None: ...

def regress(
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    basis: Basis,
    bounds: Bounds = None,
    max_rank: int = 8,
    initial_rank: int = 1,
    seed: int = 0,
    validation: float = 0.2,
    ridge: float = 1e-12,
    loss: str = "l2",
    max_sweeps: int = 40,
    batch: int = 512,
    solver: str = "auto",
    progress: Progress = None,
    epochs: Optional[int] = None,
    learning_rate: float = 2e-3,
) -> Tuple[TT, Dict[str, Any]]: ...
def density(
    x: npt.ArrayLike,
    basis: Basis,
    bounds: Bounds = None,
    max_rank: int = 8,
    initial_rank: int = 1,
    seed: int = 0,
    validation: float = 0.2,
    smoothness: Optional[Union[float, str]] = None,
    max_sweeps: int = 40,
    batch: int = 512,
    progress: Progress = None,
) -> Tuple[Density, Dict[str, Any]]: ...
def load(path: Path) -> Union[TT, Density]: ...
