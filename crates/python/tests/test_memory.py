"""The process-wide memory limit that user-sized allocations are checked against."""

import pytest
import tensortrain as tt


def test_the_memory_limit_is_settable_and_named_in_errors():
    T = tt.cross("x0 + x1", tt.Domain.uniform(2, 0.0, 1.0, 9))
    default = tt.max_memory()
    assert default > 0
    try:
        assert tt.set_max_memory("1M") == 1 << 20
        assert tt.max_memory() == 1 << 20
        # 10^6 samples of 2 coordinates need about 16 MB.
        with pytest.raises(ValueError, match=r"memory limit is 1\.0 MiB.*set_max_memory"):
            tt.sample(T, 10**6)
        assert tt.set_max_memory(64 << 20) == 64 << 20
        assert tt.sample(T, 10**6).shape == (10**6, 2)
        with pytest.raises(ValueError, match="max_memory"):
            tt.set_max_memory(0)
        with pytest.raises(ValueError, match="max_memory"):
            tt.set_max_memory("12X")
        with pytest.raises(TypeError, match="set_max_memory"):
            tt.set_max_memory(1.5)
    finally:
        assert tt.set_max_memory(None) == default
