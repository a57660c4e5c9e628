//! Algebra in TT format (thesis 2.6). OWNED BY THE ALGEBRA WORK: to be implemented.
