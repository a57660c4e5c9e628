//! Gaussian mixture densities (thesis 3.6.3).
