import os
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._tensortrain import TT

Path = Union[str, "os.PathLike[str]"]
Array = npt.NDArray[np.float64]
Box = Sequence[Tuple[float, float]]
SceneArg = Union[None, str, "os.PathLike[str]", Mapping[str, Any]]
Progress = Optional[Callable[[Dict[str, Any]], Optional[bool]]]

BUILTIN_ROBOTS: List[str]
BUILTIN_SCENES: List[str]

class Robot:
    def __init__(
        self,
        name: Path,
        tip: Optional[str] = None,
        joint_limits: Optional[Mapping[str, Tuple[float, float]]] = None,
    ) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def root(self) -> str: ...
    @property
    def tip(self) -> str: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def joint_types(self) -> List[str]: ...
    @property
    def lower(self) -> Array: ...
    @property
    def upper(self) -> Array: ...
    @property
    def dof(self) -> int: ...
    @property
    def planar(self) -> bool: ...
    @property
    def task_dims(self) -> int: ...
    def fk(self, q: npt.ArrayLike) -> Dict[str, Array]: ...
    def jacobian(self, q: npt.ArrayLike) -> Array: ...

class IkModel:
    def query(
        self,
        target: Sequence[float],
        alpha: Optional[float] = None,
        samples: Optional[int] = None,
        top_k: Optional[int] = None,
        refine: bool = True,
        keep: int = 16,
        seed: int = 0,
        density: str = "squared",
        explore_samples: int = 100,
        extrapolate: bool = False,
    ) -> Dict[str, Any]: ...
    def evaluate(
        self,
        cases: int = 100,
        alphas: Sequence[float] = (0.9, 0.75, 0.5, 0.0),
        samples: Sequence[int] = (1, 10, 100, 1000),
        refine_best: int = 1,
        threshold: Optional[float] = None,
        seed: int = 0,
        density: str = "squared",
    ) -> Dict[str, Any]: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def task_box(self) -> List[Tuple[float, float]]: ...
    @property
    def scene_name(self) -> str: ...
    @property
    def scene(self) -> Dict[str, Any]: ...
    @property
    def orientation(self) -> Optional[List[float]]: ...
    @property
    def free_axis(self) -> Optional[List[float]]: ...
    @property
    def task_dims(self) -> int: ...
    @property
    def ranks(self) -> List[int]: ...
    @property
    def tt(self) -> TT: ...
    @property
    def report(self) -> Optional[Dict[str, Any]]: ...
    def save(self, path: Path) -> None: ...

class PlanModel:
    def query(
        self,
        target: Optional[Sequence[float]] = None,
        alpha: Optional[float] = None,
        samples: Optional[int] = None,
        keep: int = 16,
        seed: int = 0,
        density: str = "squared",
        explore_samples: int = 100,
        refine_iters: int = 1000,
    ) -> Dict[str, Any]: ...
    def evaluate(
        self,
        cases: int = 20,
        alphas: Sequence[float] = (0.9, 0.75, 0.5, 0.0),
        samples: Sequence[int] = (1, 10, 100),
        refine_best: int = 1,
        refine_iters: int = 1000,
        threshold: float = 0.25,
        seed: int = 0,
        density: str = "squared",
    ) -> Dict[str, Any]: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def task(self) -> str: ...
    @property
    def task_box(self) -> List[Tuple[float, float]]: ...
    @property
    def start(self) -> Array: ...
    @property
    def goal(self) -> Optional[Array]: ...
    @property
    def basis(self) -> int: ...
    @property
    def steps(self) -> int: ...
    @property
    def scene(self) -> Dict[str, Any]: ...
    @property
    def ranks(self) -> List[int]: ...
    @property
    def report(self) -> Optional[Dict[str, Any]]: ...
    def save(self, path: Path) -> None: ...

def scene(name: Path) -> Dict[str, Any]: ...
def train_ik(
    robot: Union[Robot, Path],
    task_box: Box,
    scene: SceneArg = None,
    orientation: Optional[Sequence[float]] = None,
    free_axis: Optional[str] = None,
    grid: Tuple[int, int] = (40, 50),
    fine_grid: int = 200,
    max_rank: int = 60,
    max_evals: Optional[int] = None,
    tol: float = 1e-2,
    beta: Optional[float] = None,
    weights: Optional[Sequence[float]] = None,
    betas: Optional[Sequence[float]] = None,
    margin: Optional[float] = None,
    hierarchical: bool = False,
    seeds: int = 200,
    seed: int = 0,
    output: Optional[Path] = None,
    progress: Progress = None,
) -> IkModel: ...
def load_ik(path: Path) -> IkModel: ...
def train_plan(
    robot: Union[Robot, Path],
    task: str,
    start: Sequence[float],
    goal: Optional[Sequence[float]] = None,
    task_box: Optional[Box] = None,
    place_box: Optional[Box] = None,
    scene: SceneArg = None,
    orientation: Optional[Sequence[float]] = None,
    free_axis: Optional[str] = None,
    basis: int = 2,
    steps: int = 20,
    grid: Tuple[int, int] = (20, 30),
    max_rank: int = 40,
    max_evals: Optional[int] = None,
    beta: Optional[float] = None,
    seeds: int = 100,
    seed: int = 0,
    output: Optional[Path] = None,
    progress: Progress = None,
) -> PlanModel: ...
def load_plan(path: Path) -> PlanModel: ...
