from typing import Any, Callable, Dict, Optional, Union

import numpy as np
import numpy.typing as npt

from ._tensortrain import TT as TT
from ._tensortrain import Axis as Axis
from ._tensortrain import Domain as Domain
from ._tensortrain import __version__ as __version__
from ._tensortrain import max_memory as max_memory
from ._tensortrain import set_max_memory as set_max_memory

def sample(
    tt: TT,
    n: int,
    alpha: float = 0.0,
    seed: int = 0,
    density: str = "squared",
    spread: bool = False,
) -> npt.NDArray[np.float64]: ...
from . import ttgo as ttgo
from . import ergodic as ergodic
from . import ttpi as ttpi
from . import robot as robot
from . import fit as fit
from .interop import from_teneva as from_teneva
from .interop import from_tntorch as from_tntorch
from .interop import to_teneva as to_teneva
from .interop import to_tntorch as to_tntorch

def cross(
    f: Union[str, Callable[[npt.NDArray[np.float64]], npt.ArrayLike]],
    domain: Domain,
    tol: float = 1e-6,
    max_rank: int = 32,
    max_evals: Optional[int] = None,
    seed: int = 0,
    max_sweeps: Optional[int] = None,
    method: str = "one_site",
    progress: Union[None, str, Callable[[Dict[str, Any]], Optional[bool]]] = None,
) -> TT: ...
