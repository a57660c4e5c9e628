//! Exploration strategies and their comparison (thesis 3.6.1).
