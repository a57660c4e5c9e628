//! Unit quaternions and the S^3 manifold (thesis 3.4.2).
