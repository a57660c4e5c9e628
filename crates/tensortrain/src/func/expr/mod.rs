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

mod program;

use crate::func::BatchFn;
use program::{BinOp, Node, Program, UnOp};
use std::fmt;

pub use program::Scratch;

/// Rows per chunk of a batch evaluation.
pub const CHUNK: usize = 256;

/// Batches longer than this are evaluated in parallel.
const PAR_MIN_ROWS: usize = 4 * CHUNK;

/// Deepest nesting of parentheses, calls, unary signs and powers accepted (bounds the
/// parser's recursion).
const MAX_NESTING: usize = 200;

/// Deepest syntax tree accepted, e.g. a sum of this many terms (bounds the recursion of the
/// folding and compiling passes).
const MAX_TREE_DEPTH: usize = 4096;

/// A parsed and compiled expression (see the module docs).
#[derive(Clone, Debug)]
pub struct Expr {
    src: String,
    ndim: usize,
    program: Program,
}

/// Why a source string is not a valid expression: a message and the byte position it refers to.
#[derive(Clone, Debug, PartialEq)]
pub struct ParseError {
    src: String,
    pos: usize,
    msg: String,
}

impl ParseError {
    /// What is wrong and what was expected.
    pub fn message(&self) -> &str {
        &self.msg
    }
    /// Byte offset in the source of the offending character (the source length at its end).
    pub fn position(&self) -> usize {
        self.pos
    }
}

impl fmt::Display for ParseError {
    /// The message, then the source with a caret under the offending character.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let col = self.src[..self.pos].chars().count();
        writeln!(f, "{} (at column {})", self.msg, col + 1)?;
        writeln!(f, "  {}", self.src)?;
        write!(f, "  {}^", " ".repeat(col))
    }
}

impl std::error::Error for ParseError {}

impl Expr {
    /// Parse `src` as an expression of `ndim` variables `x0 .. x{ndim-1}` and compile it.
    ///
    /// # Errors
    /// A [`ParseError`] pointing at the first offending character: an unexpected character
    /// or token (saying what was expected), an unknown name or function, a wrong number of
    /// arguments, a variable `xk` with `k >= ndim`, nesting deeper than 200 levels, or a
    /// syntax tree deeper than 4096 (a sum of more than 4096 terms).
    pub fn parse(src: &str, ndim: usize) -> Result<Expr, ParseError> {
        let tokens = lex(src)?;
        let mut p = Parser {
            src,
            tokens,
            at: 0,
            ndim,
        };
        let tree = p.expr(0)?;
        let t = p.peek();
        if t.tok != Tok::End {
            return Err(p.error(
                t.pos,
                format!(
                    "expected an operator or the end of the expression, found {}",
                    t.tok.describe()
                ),
            ));
        }
        Ok(Expr {
            src: src.to_string(),
            ndim,
            program: Program::compile(tree),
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

// ---------------------------------------------------------------------------------------
// Lexer

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Op(char),
    End,
}

impl Tok {
    fn describe(&self) -> String {
        match self {
            Tok::Num(v) => format!("the number {v}"),
            Tok::Name(s) => format!("`{s}`"),
            Tok::Op(c) => format!("'{c}'"),
            Tok::End => "the end of the expression".into(),
        }
    }
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    pos: usize,
}

fn lex(src: &str) -> Result<Vec<Token>, ParseError> {
    let err = |pos: usize, msg: String| ParseError {
        src: src.to_string(),
        pos,
        msg,
    };
    let b = src.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || (c == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            let start = i;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
            if i < b.len() && b[i] == b'.' {
                i += 1;
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let mut j = i + 1;
                if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
                    j += 1;
                }
                if !b.get(j).is_some_and(u8::is_ascii_digit) {
                    return Err(err(
                        j.min(b.len()),
                        "malformed number: expected digits after the exponent".into(),
                    ));
                }
                i = j;
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
            }
            let v: f64 = src[start..i]
                .parse()
                .map_err(|_| err(start, "malformed number".into()))?;
            out.push(Token {
                tok: Tok::Num(v),
                pos: start,
            });
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push(Token {
                tok: Tok::Name(src[start..i].to_string()),
                pos: start,
            });
        } else if b"+-*/^(),".contains(&c) {
            out.push(Token {
                tok: Tok::Op(c as char),
                pos: i,
            });
            i += 1;
        } else {
            let ch = src[i..].chars().next().unwrap();
            return Err(err(
                i,
                format!("unexpected character '{ch}': expected a number, a name, an operator or a parenthesis"),
            ));
        }
    }
    out.push(Token {
        tok: Tok::End,
        pos: src.len(),
    });
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// Parser: recursive descent, one function per precedence level.

struct Parser<'a> {
    src: &'a str,
    tokens: Vec<Token>,
    at: usize,
    ndim: usize,
}

const FUNCTIONS: &str = "exp, log, sqrt, sin, cos, tan, tanh, abs, min, max";

impl Parser<'_> {
    fn peek(&self) -> &Token {
        &self.tokens[self.at]
    }
    fn next(&mut self) -> Token {
        let t = self.tokens[self.at].clone();
        if t.tok != Tok::End {
            self.at += 1;
        }
        t
    }
    fn error(&self, pos: usize, msg: String) -> ParseError {
        ParseError {
            src: self.src.to_string(),
            pos,
            msg,
        }
    }
    fn is_op(&self, c: char) -> bool {
        self.peek().tok == Tok::Op(c)
    }
    fn nesting_check(&self, depth: usize) -> Result<(), ParseError> {
        if depth > MAX_NESTING {
            return Err(self.error(
                self.peek().pos,
                format!("the expression is nested more than {MAX_NESTING} levels deep"),
            ));
        }
        Ok(())
    }
    fn tree_check(&self, node: Node) -> Result<Node, ParseError> {
        if node.depth() > MAX_TREE_DEPTH {
            return Err(self.error(
                self.peek().pos,
                format!(
                    "the expression is too long: its syntax tree is deeper than {MAX_TREE_DEPTH}"
                ),
            ));
        }
        Ok(node)
    }

    /// sum := product (('+' | '-') product)*
    fn expr(&mut self, depth: usize) -> Result<Node, ParseError> {
        self.nesting_check(depth)?;
        let mut lhs = self.product(depth)?;
        while self.is_op('+') || self.is_op('-') {
            let op = if self.next().tok == Tok::Op('+') {
                BinOp::Add
            } else {
                BinOp::Sub
            };
            let rhs = self.product(depth)?;
            lhs = self.tree_check(Node::bin(op, lhs, rhs))?;
        }
        Ok(lhs)
    }

    /// product := unary (('*' | '/') unary)*
    fn product(&mut self, depth: usize) -> Result<Node, ParseError> {
        let mut lhs = self.unary(depth)?;
        while self.is_op('*') || self.is_op('/') {
            let op = if self.next().tok == Tok::Op('*') {
                BinOp::Mul
            } else {
                BinOp::Div
            };
            let rhs = self.unary(depth)?;
            lhs = self.tree_check(Node::bin(op, lhs, rhs))?;
        }
        Ok(lhs)
    }

    /// unary := ('-' | '+') unary | power
    fn unary(&mut self, depth: usize) -> Result<Node, ParseError> {
        self.nesting_check(depth)?;
        if self.is_op('-') {
            self.next();
            let a = self.unary(depth + 1)?;
            return self.tree_check(Node::un(UnOp::Neg, a));
        }
        if self.is_op('+') {
            self.next();
            return self.unary(depth + 1);
        }
        self.power(depth)
    }

    /// power := atom ('^' unary)?   (right-associative through `unary`)
    fn power(&mut self, depth: usize) -> Result<Node, ParseError> {
        let base = self.atom(depth)?;
        if self.is_op('^') {
            self.next();
            let exp = self.unary(depth + 1)?;
            return self.tree_check(Node::bin(BinOp::Pow, base, exp));
        }
        Ok(base)
    }

    /// atom := number | constant | variable | function '(' args ')' | '(' sum ')'
    fn atom(&mut self, depth: usize) -> Result<Node, ParseError> {
        let t = self.next();
        match t.tok {
            Tok::Num(v) => Ok(Node::Const(v)),
            Tok::Op('(') => {
                let inner = self.expr(depth + 1)?;
                self.close_paren(t.pos)?;
                Ok(inner)
            }
            Tok::Name(name) => self.name(name, t.pos, depth),
            other => Err(self.error(
                t.pos,
                format!(
                    "expected a number, a variable, a function or '(', found {}",
                    other.describe()
                ),
            )),
        }
    }

    fn close_paren(&mut self, open: usize) -> Result<(), ParseError> {
        let t = self.next();
        if t.tok != Tok::Op(')') {
            let col = self.src[..open].chars().count() + 1;
            return Err(self.error(
                t.pos,
                format!(
                    "expected ')' to close the '(' at column {col}, found {}",
                    t.tok.describe()
                ),
            ));
        }
        Ok(())
    }

    fn name(&mut self, name: String, pos: usize, depth: usize) -> Result<Node, ParseError> {
        if let Some(digits) = name.strip_prefix('x') {
            if !digits.is_empty() && digits.bytes().all(|c| c.is_ascii_digit()) {
                let range = match self.ndim {
                    0 => "no variables".to_string(),
                    1 => "variable x0".to_string(),
                    n => format!("variables x0..x{}", n - 1),
                };
                return match digits.parse::<usize>() {
                    Ok(k) if k < self.ndim => Ok(Node::Var(k)),
                    _ => Err(self.error(
                        pos,
                        format!(
                            "{name} is out of range: the expression has dim {}, {range}",
                            self.ndim
                        ),
                    )),
                };
            }
        }
        match name.as_str() {
            "pi" => return Ok(Node::Const(std::f64::consts::PI)),
            "e" => return Ok(Node::Const(std::f64::consts::E)),
            _ => {}
        }
        let un = match name.as_str() {
            "exp" => Some(UnOp::Exp),
            "log" => Some(UnOp::Log),
            "sqrt" => Some(UnOp::Sqrt),
            "sin" => Some(UnOp::Sin),
            "cos" => Some(UnOp::Cos),
            "tan" => Some(UnOp::Tan),
            "tanh" => Some(UnOp::Tanh),
            "abs" => Some(UnOp::Abs),
            _ => None,
        };
        let nary = match name.as_str() {
            "min" => Some(BinOp::Min),
            "max" => Some(BinOp::Max),
            _ => None,
        };
        if un.is_none() && nary.is_none() {
            return Err(self.error(
                pos,
                format!(
                    "unknown name `{name}`: expected a variable x0..x{}, a constant (pi, e) or \
                     a function ({FUNCTIONS})",
                    self.ndim.saturating_sub(1)
                ),
            ));
        }
        let open = self.peek().pos;
        if !self.is_op('(') {
            return Err(self.error(
                open,
                format!(
                    "expected '(' after the function `{name}`, found {}",
                    self.peek().tok.describe()
                ),
            ));
        }
        self.next();
        let mut args = vec![self.expr(depth + 1)?];
        while self.is_op(',') {
            self.next();
            args.push(self.expr(depth + 1)?);
        }
        self.close_paren(open)?;
        if let Some(op) = un {
            if args.len() != 1 {
                return Err(self.error(
                    pos,
                    format!("`{name}` takes 1 argument, got {}", args.len()),
                ));
            }
            return self.tree_check(Node::un(op, args.pop().unwrap()));
        }
        let op = nary.unwrap();
        if args.len() < 2 {
            return Err(self.error(
                pos,
                format!("`{name}` takes at least 2 arguments, got {}", args.len()),
            ));
        }
        if args.len() > MAX_TREE_DEPTH {
            return Err(self.error(
                pos,
                format!("`{name}` takes at most {MAX_TREE_DEPTH} arguments"),
            ));
        }
        let mut it = args.into_iter();
        let first = it.next().unwrap();
        let node = it.fold(first, |acc, a| Node::bin(op, acc, a));
        self.tree_check(node)
    }
}

#[cfg(test)]
mod tests;
