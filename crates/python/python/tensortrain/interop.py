"""Exchange with teneva and tntorch: both keep a TT as a list of cores.

teneva: a plain list of numpy arrays ``(r_{k-1}, n_k, r_k)``, the same layout as
``TT.cores`` (``r_0 = r_d = 1``). tntorch: ``tntorch.Tensor`` built from a list of torch
tensors of that shape. Only the cores travel: a TT's domain (what its indices stand for) is
not part of either format, so ``from_teneva`` takes it as an argument.
"""

import numpy as np

from ._tensortrain import TT

__all__ = ["to_teneva", "from_teneva", "to_tntorch", "from_tntorch"]


def to_teneva(tt):
    """The cores as teneva's list of C-contiguous float64 arrays (copies)."""
    return [np.ascontiguousarray(c) for c in tt.cores]


def from_teneva(cores, domain=None):
    """A ``TT`` from teneva's list of cores, on ``domain`` (default: the index grid)."""
    return TT.from_cores(list(cores), domain)


def to_tntorch(tt):
    """A ``tntorch.Tensor`` with the same cores (float64 torch tensors); needs tntorch."""
    import tntorch
    import torch

    return tntorch.Tensor([torch.from_numpy(np.ascontiguousarray(c)) for c in tt.cores])


def from_tntorch(t, domain=None):
    """A ``TT`` from a ``tntorch.Tensor`` in TT format (its ``cores``)."""
    return TT.from_cores([c.detach().cpu().numpy().astype(np.float64) for c in t.cores], domain)
