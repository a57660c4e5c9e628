import os
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._tensortrain import TT, Axis

Path = Union[str, "os.PathLike[str]"]
Array = npt.NDArray[np.float64]

def systems() -> List[str]: ...

class System:
    def __init__(self, name: str, *, actuators: Optional[int] = None) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def params(self) -> Dict[str, Any]: ...
    @property
    def state_names(self) -> List[str]: ...
    @property
    def action_names(self) -> List[str]: ...
    @property
    def state_bounds(self) -> Tuple[Array, Array]: ...
    @property
    def action_bounds(self) -> Tuple[Array, Array]: ...
    @property
    def state_axes(self) -> List[Axis]: ...
    @property
    def action_axes(self) -> List[Axis]: ...
    @property
    def state_dims(self) -> int: ...
    @property
    def action_dims(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def eval_steps(self) -> int: ...
    def step(
        self, states: npt.ArrayLike, actions: npt.ArrayLike
    ) -> Tuple[Array, Union[float, Array]]: ...

class Policy:
    def act(self, state: npt.ArrayLike) -> Tuple[Array, Union[float, Array]]: ...
    @property
    def system(self) -> System: ...
    @property
    def state_dims(self) -> int: ...
    @property
    def action_dims(self) -> int: ...
    @property
    def beam(self) -> int: ...
    @property
    def refine(self) -> bool: ...
    @refine.setter
    def refine(self, on: bool) -> None: ...
    @property
    def advantage(self) -> TT: ...
    def save(self, path: Path) -> None: ...

def train(
    system: Union[System, str],
    output: Optional[Path] = None,
    iterations: Optional[int] = None,
    seconds: Optional[float] = None,
    seed: int = 0,
    resume: bool = False,
    grid: Optional[Tuple[int, int]] = None,
    test_starts: Optional[int] = None,
    progress: Optional[Callable[[Dict[str, Any]], Optional[bool]]] = None,
    *,
    gamma: float = ...,
    value_sweeps: int = ...,
    tolerance: float = ...,
    max_rank: int = ...,
    value_max_rank: int = ...,
    beam: int = ...,
    convergence: float = ...,
) -> Tuple[Dict[str, Any], Policy]: ...
def load(path: Path) -> Policy: ...
def evaluate(
    policy: Policy,
    starts: int = 100,
    steps: Optional[int] = None,
    seed: int = 0,
    action_noise: float = 0.0,
    kick: float = 0.0,
    added_mass: float = 0.0,
    mass_offset: Tuple[float, float] = (0.04, 0.04),
) -> Dict[str, Any]: ...
def rollout(
    policy: Policy,
    state: npt.ArrayLike,
    steps: Optional[int] = None,
    seed: int = 0,
    action_noise: float = 0.0,
    kick: float = 0.0,
) -> Dict[str, Any]: ...
