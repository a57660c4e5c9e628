//! Analytic test functions with known structure and optima. OWNED BY THE TESTFNS WORK.
