//! Arithmetic expressions of `x0 .. x{D-1}`, parsed once and evaluated over whole batches:
//! the language of `tt cross --expr`, of cost and scene files and of the Python bindings.
//!
//! # Syntax
//!
//! | construct | meaning |
//! | --- | --- |
//! | `x0`, `x1`, ... | the variables; `xk` must have `k < ndim` |
//! | `1`, `1.5`, `.5`, `1e-3`, `2E+4` | numeric literals |
//! | `pi`, `e` | constants |
//! | `a + b`, `a - b`, `a * b`, `a / b` | arithmetic, left-associative |
//! | `a ^ b` | power, right-associative: `2^3^2 = 2^9` |
//! | `-a`, `+a` | unary minus and plus, looser than `^`: `-x0^2 = -(x0^2)`, `2^-1 = 0.5` |
//! | `exp log sqrt sin cos tan tanh abs` | functions of one argument (`log` is natural) |
//! | `min(a, b, ...)`, `max(a, b, ...)` | two or more arguments |
//!
//! From loosest to tightest: `+ -` (binary), `* /`, unary `- +`, `^`, then atoms (literals,
//! names, calls, parentheses). Whitespace is ignored. There is no implicit multiplication:
//! `2x0` is an error.
//!
//! # Semantics
//!
//! IEEE `f64` throughout: `log(-1)` and `sqrt(-1)` give NaN, `1/0` gives infinity, and such
//! values pass through to the caller, which decides how to report them (cross approximation
//! rejects non-finite values with the point that produced them). `min` and `max` propagate
//! NaN (unlike [`f64::min`]). Integer powers `a^k` with `|k| <= 64` are computed by repeated
//! multiplication (square and multiply), other powers by [`f64::powf`].
//!
//! # Evaluation
//!
//! [`Expr::parse`] builds a syntax tree, folds constant subexpressions, and compiles it to a
//! flat register program over column vectors. [`Expr::eval_batch`] takes a row-major batch
//! (`len x ndim`) and processes it in chunks of [`CHUNK`] rows: each variable the expression
//! uses is gathered into a contiguous column, then each instruction runs over the whole
//! chunk as one tight loop (which the compiler vectorizes for the arithmetic), reusing the
//! same scratch registers. Long batches are split over rayon's threads chunk by chunk.
//!
//! # Examples
//!
//! ```
//! use tensortrain::func::expr::Expr;
//! let f = Expr::parse("exp(-(x0^2 + x1^2))", 2)?;
//! let mut out = [0.0; 2];
//! f.eval_batch(&[0.0, 0.0, 1.0, 1.0], &mut out);
//! assert_eq!(out, [1.0, (-2.0f64).exp()]);
//! # Ok::<(), tensortrain::Error>(())
//! ```
//!
//! An expression is a [`BatchFn`], so cross approximation and TTGO take it like any other
//! function, and a [`ParseError`] converts into [`crate::Error::Expr`] with `?`:
//!
//! ```
//! use tensortrain::cross::{cross_on_domain, CrossParams};
//! use tensortrain::func::expr::Expr;
//! use tensortrain::Domain;
//!
//! let f = Expr::parse("x0 * x1 + x2", 3)?;
//! let domain = Domain::uniform(3, -1.0, 1.0, 16)?;
//! let (tt, _report) = cross_on_domain(&domain, &f, &CrossParams::default(), None)?;
//! assert_eq!(tt.max_rank(), 2);
//!
//! let err = Expr::parse("x0 +", 1).unwrap_err();
//! assert!(matches!(tensortrain::Error::from(err), tensortrain::Error::Expr(_)));
//! # Ok::<(), tensortrain::Error>(())
//! ```

mod parse;
mod program;

use crate::func::BatchFn;
use program::Program;
use std::fmt;

pub use parse::ParseError;
pub use program::Scratch;

/// Rows per chunk of a batch evaluation.
pub const CHUNK: usize = 256;

/// Batches longer than this are evaluated in parallel.
const PAR_MIN_ROWS: usize = 4 * CHUNK;

/// A parsed and compiled expression (see the module docs).
#[derive(Clone, Debug)]
pub struct Expr {
    src: String,
    ndim: usize,
    program: Program,
}

impl Expr {
    /// Parse `src` as an expression of `ndim` variables `x0 .. x{ndim-1}` and compile it.
    ///
    /// # Errors
    /// A [`ParseError`] pointing at the first offending character: an unexpected character
    /// or token (saying what was expected), an unknown name or function, a wrong number of
    /// arguments, a variable `xk` with `k >= ndim`, nesting deeper than 200 levels, or a
    /// syntax tree deeper than 4096 (a sum of more than 4096 terms).
    pub fn parse(src: &str, ndim: usize) -> Result<Expr, ParseError> {
        Ok(Expr {
            src: src.to_string(),
            ndim,
            program: Program::compile(parse::parse(src, ndim)?),
        })
    }

    /// Number of variables.
    pub fn ndim(&self) -> usize {
        self.ndim
    }

    /// The source text.
    pub fn source(&self) -> &str {
        &self.src
    }

    /// The value, if the whole expression folded to a constant.
    pub fn constant(&self) -> Option<f64> {
        self.program.constant()
    }

    /// Number of instructions of the compiled program (after folding and lowering).
    pub fn num_instructions(&self) -> usize {
        self.program.len()
    }

    /// Evaluate at one point.
    ///
    /// Runs the same program as [`Expr::eval_batch`], so the results agree bit for bit.
    ///
    /// # Panics
    /// If `x.len() != ndim`.
    pub fn eval(&self, x: &[f64]) -> f64 {
        let mut out = [0.0];
        self.eval_batch_with(x, &mut out, &mut Scratch::default());
        out[0]
    }

    /// Evaluate the rows of the row-major batch `x` (`out.len()` rows of `ndim` values) into
    /// `out`, in parallel when the batch is long.
    ///
    /// # Panics
    /// If `x.len() != out.len() * ndim`.
    pub fn eval_batch(&self, x: &[f64], out: &mut [f64]) {
        use rayon::prelude::*;
        let d = self.ndim;
        check_len(x.len(), out.len(), d);
        if out.len() <= PAR_MIN_ROWS {
            return self.eval_batch_with(x, out, &mut Scratch::default());
        }
        out.par_chunks_mut(CHUNK)
            .enumerate()
            .for_each_init(Scratch::default, |scratch, (c, o)| {
                let start = c * CHUNK;
                let xs = &x[start * d..(start + o.len()) * d];
                self.program.run(xs, d, o, scratch);
            });
    }

    /// Evaluate a batch on the calling thread, using `scratch` for the registers (it grows
    /// on first use and is then reused without allocating).
    ///
    /// # Panics
    /// If `x.len() != out.len() * ndim`.
    pub fn eval_batch_with(&self, x: &[f64], out: &mut [f64], scratch: &mut Scratch) {
        let d = self.ndim;
        check_len(x.len(), out.len(), d);
        for (c, o) in out.chunks_mut(CHUNK).enumerate() {
            let start = c * CHUNK;
            self.program
                .run(&x[start * d..(start + o.len()) * d], d, o, scratch);
        }
    }
}

fn check_len(inputs: usize, rows: usize, d: usize) {
    assert!(
        rows.checked_mul(d) == Some(inputs),
        "a batch of {rows} rows of {d} variables needs {} inputs, got {inputs}",
        rows.saturating_mul(d)
    );
}

impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.src)
    }
}

impl BatchFn for Expr {
    fn ndim(&self) -> usize {
        self.ndim
    }
    fn eval_points(&self, x: &[f64], out: &mut [f64]) -> crate::Result<()> {
        crate::func::check_batch(x.len(), out.len(), self.ndim)?;
        self.eval_batch(x, out);
        Ok(())
    }
}

#[cfg(test)]
mod tests;
