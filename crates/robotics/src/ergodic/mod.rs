//! Ergodic control with tensor trains (thesis chapter 3).
