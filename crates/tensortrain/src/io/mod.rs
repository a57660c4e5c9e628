//! Model files and `.npz` exchange. OWNED BY THE IO WORK.
