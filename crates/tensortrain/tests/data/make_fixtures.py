"""Regenerate the numpy-written fixtures used by the Rust tests (needs numpy; the Rust
tests themselves never run Python).  Run from this folder: python3 make_fixtures.py"""
import io
import numpy as np

# A rank-2 TT with two cores, no axes entry, nodes for axis 1 only (as teneva/tntorch users
# would save it), compressed.
g0 = np.arange(6, dtype=np.float64).reshape(1, 3, 2)
g1 = np.arange(8, dtype=np.float64).reshape(2, 4, 1)
np.savez_compressed("numpy_tt.npz", core_0=g0, core_1=g1,
                    nodes_1=np.array([0.5, 1.0, 2.0, 4.0]))

# .npy edge cases, all holding the values 0, 1, ..., 5 in C order of shape (2, 3).
a = np.arange(6).reshape(2, 3)
arrays = {
    "c_f8": a.astype("<f8"),
    "c_i8": a.astype("<i8").ravel(),
    "f_f4": np.asfortranarray(a.astype("<f4")),
    "c_i4": a.astype("<i4"),
    "be_f8": a.astype(">f8"),
    "c_u2": a.astype("<u2"),
    "c_b1": (a % 2).astype("|b1"),
    "scalar": np.array(3.5),
    "empty": np.zeros((0, 3)),
}
np.savez("numpy_npy_cases.npz", **arrays)
buf = io.BytesIO()
np.lib.format.write_array(buf, a.astype("<f8"), version=(2, 0))
with open("numpy_v2.npy", "wb") as f:
    f.write(buf.getvalue())
