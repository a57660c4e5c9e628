//! TT-cross approximation (thesis 2.1.2, 2.8). OWNED BY THE CROSS WORK.
