//! The function of `--function NAME` (a built-in test function) or `--expr SRC` (an
//! expression in `x0..x{D-1}`), as `tt cross` and the TTGO commands take it, with what the
//! library says about it.

use super::error::{lib_err_as, usage, Flags};
use anyhow::Result;
use tensortrain::func::expr::Expr;
use tensortrain::func::BatchFn;
use tensortrain::testfns::{self, TransformKind};

/// A function of `dim` variables and what the commands need to know about it.
pub struct Function {
    /// The function.
    pub f: Box<dyn BatchFn + Send>,
    /// The function's name or the expression's source.
    pub label: String,
    /// The box without `--bounds`: the built-in function's standard domain, `[-1, 1]^D` for
    /// an expression.
    pub default_bounds: Vec<(f64, f64)>,
    /// Whether the function is a density (TTGO maximizes it; its cost is `-P`).
    pub is_density: bool,
    /// The cost-to-density transform the function prefers (exp-neg-squared for expressions).
    pub preferred: TransformKind,
    /// The scale the function prefers for that transform, if any.
    pub preferred_beta: Option<f64>,
}

/// The built-in function `name` or the expression `expr` (`name` first) in `dim` variables.
///
/// # Errors
/// Usage errors for an unknown name, an invalid expression or neither given (library
/// parameters named by `flags`).
pub fn function(
    name: Option<&str>,
    expr: Option<&str>,
    dim: usize,
    flags: &Flags,
) -> Result<Function> {
    if let Some(name) = name {
        let f = testfns::by_name(name, dim).map_err(|e| lib_err_as(e, flags))?;
        Ok(Function {
            default_bounds: f.bounds(),
            is_density: f.is_density(),
            preferred: f.preferred_transform(),
            preferred_beta: f.preferred_beta(),
            f: Box::new(f),
            label: name.to_string(),
        })
    } else if let Some(src) = expr {
        let e = Expr::parse(src, dim).map_err(|e| usage(format!("--expr: {e}")))?;
        Ok(Function {
            f: Box::new(e),
            label: src.to_string(),
            default_bounds: vec![(-1.0, 1.0); dim],
            is_density: false,
            preferred: TransformKind::ExpNegSquared,
            preferred_beta: None,
        })
    } else {
        Err(usage("give --function NAME or --expr EXPR"))
    }
}
