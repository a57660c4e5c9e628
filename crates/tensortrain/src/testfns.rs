//! Analytic test functions with known structure and optima. OWNED BY THE TESTFNS WORK.
//! The registry below is the contract the CLI codes against.

use crate::error::Result;
use crate::func::BatchFn;

/// A test function with metadata.
pub trait TestFunction: BatchFn + Send {
    /// Registry name.
    fn name(&self) -> &str;
    /// Standard domain, one `(lo, hi)` per variable.
    fn bounds(&self) -> Vec<(f64, f64)>;
    /// Known global minimizer and minimum value, if known.
    fn optimum(&self) -> Option<(Vec<f64>, f64)>;
}

/// Names accepted by [`by_name`].
pub const NAMES: &[&str] = &[];

/// Build the test function `name` in `d` variables.
///
/// # Errors
/// Unknown name (the message lists [`NAMES`]) or a `d` it does not support.
pub fn by_name(name: &str, d: usize) -> Result<Box<dyn TestFunction>> {
    let _ = (name, d);
    todo!("by_name")
}
