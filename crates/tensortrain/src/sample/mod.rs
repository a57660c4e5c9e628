//! TT distributions (thesis 2.9): normalizing constants, marginals, exact and prioritized
//! sampling (Algorithms 1 and 4), and conditioning on any subset of axes, one value or a whole
//! batch of values at once.
