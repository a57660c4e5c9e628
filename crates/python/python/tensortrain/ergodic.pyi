from typing import Any, Dict, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

from ._tensortrain import TT

class Controller:
    def __init__(
        self,
        lo: Sequence[float],
        hi: Sequence[float],
        density: Optional[TT] = None,
        gmm: Optional[Tuple[Sequence[float], Sequence[Sequence[float]], Sequence[Sequence[Sequence[float]]]]] = None,
        basis_size: int = 10,
        u_max: Optional[float] = None,
        dt: Optional[float] = None,
        max_rank: Optional[int] = None,
        second_order: Optional[float] = None,
    ) -> None: ...
    def step(self, state: Sequence[float]) -> npt.NDArray[np.float64]: ...
    def advance(self, state: Sequence[float], command: Sequence[float]) -> npt.NDArray[np.float64]: ...
    def simulate(self, start: Sequence[float], steps: int) -> Dict[str, Any]: ...
    @property
    def metric(self) -> float: ...
    @property
    def steps(self) -> int: ...
    def reset(self) -> None: ...
