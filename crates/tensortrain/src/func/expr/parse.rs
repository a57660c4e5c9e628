//! The lexer and the recursive-descent parser of the expression language (the grammar is in
//! the [module docs](super)), and [`ParseError`].

use super::program::{BinOp, Node, UnOp};
use std::fmt;

/// Deepest nesting of parentheses, calls, unary signs and powers accepted (bounds the
/// parser's recursion).
const MAX_NESTING: usize = 200;

/// Deepest syntax tree accepted, e.g. a sum of this many terms (bounds the recursion of the
/// folding and compiling passes).
const MAX_TREE_DEPTH: usize = 4096;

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

/// The syntax tree of `src`, an expression of `ndim` variables (see [`super::Expr::parse`]).
pub(super) fn parse(src: &str, ndim: usize) -> Result<Node, ParseError> {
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
    Ok(tree)
}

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

/// Recursive descent, one function per precedence level.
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
        self.left_assoc(depth, [('+', BinOp::Add), ('-', BinOp::Sub)], Self::product)
    }

    /// product := unary (('*' | '/') unary)*
    fn product(&mut self, depth: usize) -> Result<Node, ParseError> {
        self.left_assoc(depth, [('*', BinOp::Mul), ('/', BinOp::Div)], Self::unary)
    }

    /// `operand ((op_0 | op_1) operand)*`, folded to the left.
    fn left_assoc(
        &mut self,
        depth: usize,
        ops: [(char, BinOp); 2],
        operand: fn(&mut Self, usize) -> Result<Node, ParseError>,
    ) -> Result<Node, ParseError> {
        let mut lhs = operand(self, depth)?;
        while let Some(&(_, op)) = ops.iter().find(|(c, _)| self.is_op(*c)) {
            self.next();
            let rhs = operand(self, depth)?;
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
