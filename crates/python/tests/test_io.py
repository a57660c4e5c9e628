"""Model files: round trips and corrupt input."""

import numpy as np
import pytest
import tensortrain as tt
from conftest import random_cores


def test_ttm_round_trip_is_exact(tmp_path):
    dom = tt.Domain([tt.Axis.uniform(0, 1, 3), tt.Axis.chebyshev(-1, 1, 4), tt.Axis.discrete(5)])
    T = tt.TT.from_cores(random_cores([3, 4, 5], [2, 3], 0), dom).with_interp("cubic")
    T.save(tmp_path / "m.ttm")
    U = tt.TT.load(tmp_path / "m.ttm")
    assert U.domain == dom and U.interp == "cubic"
    for a, b in zip(T.cores, U.cores):
        np.testing.assert_array_equal(a, b)


def test_npz_round_trip(tmp_path):
    dom = tt.Domain.uniform(3, 0, 1, 4)
    T = tt.TT.from_cores(random_cores([4, 4, 4], [2, 2], 1), dom)
    T.save(str(tmp_path / "m.npz"))
    U = tt.TT.load(str(tmp_path / "m.npz"))
    np.testing.assert_array_equal(U.full(), T.full())
    z = np.load(tmp_path / "m.npz")
    assert len(z.files) >= 3


def test_corrupt_and_missing_files(tmp_path):
    T = tt.TT.from_cores(random_cores([3, 3], [2], 0))
    p = tmp_path / "m.ttm"
    T.save(p)
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0xFF
    p.write_bytes(bytes(data))
    with pytest.raises(OSError, match="model file"):
        tt.TT.load(p)
    p.write_bytes(b"not a model")
    with pytest.raises(OSError):
        tt.TT.load(p)
    with pytest.raises(OSError):
        tt.TT.load(tmp_path / "missing.ttm")
