//! Syntax tree, constant folding, compilation to a register program, and the chunked VM.
//!
//! The program is a list of instructions `dst = op(a, b)` over registers that each hold one
//! column of [`super::CHUNK`] values; operands are a register, a gathered variable column, or
//! a constant. Registers are allocated as a stack during a post-order walk, so an instruction
//! either writes a fresh register or overwrites one of its own operands, and any other
//! register operand is distinct from the destination.

/// Unary operations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum UnOp {
    Neg,
    Exp,
    Log,
    Sqrt,
    Sin,
    Cos,
    Tan,
    Tanh,
    Abs,
    /// Internal: copy (used by the lowering of integer powers).
    Copy,
}

/// Binary operations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Min,
    Max,
}

/// Largest `|k|` for which `a^k` is lowered to multiplications.
const MAX_POWI: i64 = 64;

/// A syntax-tree node; `depth` caches the height so that the parser can bound it cheaply.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Node {
    Const(f64),
    Var(usize),
    Un {
        op: UnOp,
        a: Box<Node>,
        depth: usize,
    },
    Bin {
        op: BinOp,
        a: Box<Node>,
        b: Box<Node>,
        depth: usize,
    },
    /// `a^k` by repeated multiplication (only after folding).
    PowI {
        a: Box<Node>,
        k: i32,
        depth: usize,
    },
}

impl Node {
    pub(super) fn un(op: UnOp, a: Node) -> Node {
        let depth = a.depth() + 1;
        Node::Un {
            op,
            a: Box::new(a),
            depth,
        }
    }
    pub(super) fn bin(op: BinOp, a: Node, b: Node) -> Node {
        let depth = a.depth().max(b.depth()) + 1;
        Node::Bin {
            op,
            a: Box::new(a),
            b: Box::new(b),
            depth,
        }
    }
    fn powi(a: Node, k: i32) -> Node {
        let depth = a.depth() + 1;
        Node::PowI {
            a: Box::new(a),
            k,
            depth,
        }
    }
    pub(super) fn depth(&self) -> usize {
        match self {
            Node::Const(_) | Node::Var(_) => 1,
            Node::Un { depth, .. } | Node::Bin { depth, .. } | Node::PowI { depth, .. } => *depth,
        }
    }

    /// Fold constant subexpressions and lower small integer powers; evaluation semantics are
    /// unchanged (folding uses the same scalar kernels as the VM).
    pub(super) fn fold(self) -> Node {
        match self {
            Node::Const(_) | Node::Var(_) => self,
            Node::Un { op, a, .. } => match (op, a.fold()) {
                (_, Node::Const(v)) => Node::Const(un(op, v)),
                (
                    UnOp::Neg,
                    Node::Un {
                        op: UnOp::Neg, a, ..
                    },
                ) => *a,
                (_, a) => Node::un(op, a),
            },
            Node::PowI { a, k, .. } => match a.fold() {
                Node::Const(v) => Node::Const(powi(v, k)),
                a => Node::powi(a, k),
            },
            Node::Bin { op, a, b, .. } => match (op, a.fold(), b.fold()) {
                (_, Node::Const(x), Node::Const(y)) => Node::Const(bin(op, x, y)),
                (BinOp::Pow, a, Node::Const(k))
                    if k.fract() == 0.0 && k.abs() <= MAX_POWI as f64 =>
                {
                    match k as i32 {
                        // powf(x, 0) is 1 for every x, NaN included.
                        0 => Node::Const(1.0),
                        1 => a,
                        k => Node::powi(a, k),
                    }
                }
                // x * 1, 1 * x, x / 1 and x - 0 are exactly x (NaN and -0 included).
                (BinOp::Mul, a, Node::Const(c)) | (BinOp::Mul, Node::Const(c), a) if c == 1.0 => a,
                (BinOp::Div, a, Node::Const(1.0)) => a,
                (BinOp::Sub, a, Node::Const(c)) if c == 0.0 && c.is_sign_positive() => a,
                (_, a, b) => Node::bin(op, a, b),
            },
        }
    }
}

#[inline(always)]
fn un(op: UnOp, x: f64) -> f64 {
    match op {
        UnOp::Neg => -x,
        UnOp::Exp => x.exp(),
        UnOp::Log => x.ln(),
        UnOp::Sqrt => x.sqrt(),
        UnOp::Sin => x.sin(),
        UnOp::Cos => x.cos(),
        UnOp::Tan => x.tan(),
        UnOp::Tanh => x.tanh(),
        UnOp::Abs => x.abs(),
        UnOp::Copy => x,
    }
}

/// NaN-propagating minimum (branch-free, so it vectorizes).
#[inline(always)]
fn fmin(a: f64, b: f64) -> f64 {
    let m = if a < b { a } else { b };
    if a.is_nan() {
        a
    } else {
        m
    }
}

/// NaN-propagating maximum.
#[inline(always)]
fn fmax(a: f64, b: f64) -> f64 {
    let m = if a > b { a } else { b };
    if a.is_nan() {
        a
    } else {
        m
    }
}

#[inline(always)]
fn bin(op: BinOp, a: f64, b: f64) -> f64 {
    match op {
        BinOp::Add => a + b,
        BinOp::Sub => a - b,
        BinOp::Mul => a * b,
        BinOp::Div => a / b,
        BinOp::Pow => a.powf(b),
        BinOp::Min => fmin(a, b),
        BinOp::Max => fmax(a, b),
    }
}

/// `x^k` by the same left-to-right square-and-multiply sequence the compiled program uses.
fn powi(x: f64, k: i32) -> f64 {
    let m = k.unsigned_abs();
    let mut r = x;
    for bit in (0..(31 - m.leading_zeros())).rev() {
        r *= r;
        if (m >> bit) & 1 == 1 {
            r *= x;
        }
    }
    if k < 0 {
        1.0 / r
    } else {
        r
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Operand {
    Reg(usize),
    /// Index into the gathered variable columns.
    Col(usize),
    Const(f64),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Instr {
    Un {
        op: UnOp,
        dst: usize,
        a: Operand,
    },
    Bin {
        op: BinOp,
        dst: usize,
        a: Operand,
        b: Operand,
    },
}

/// A compiled expression.
#[derive(Clone, Debug)]
pub(super) struct Program {
    instrs: Vec<Instr>,
    /// Variable index of each gathered column.
    cols: Vec<usize>,
    nregs: usize,
    result: Operand,
}

/// Reusable scratch memory for [`super::Expr::eval_batch_with`]: the gathered variable columns
/// and the registers of one chunk.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    cols: Vec<f64>,
    regs: Vec<f64>,
}

impl Program {
    pub(super) fn compile(tree: Node) -> Program {
        let mut p = Program {
            instrs: Vec::new(),
            cols: Vec::new(),
            nregs: 0,
            result: Operand::Const(0.0),
        };
        p.result = p.emit(&tree.fold(), 0);
        p
    }

    pub(super) fn len(&self) -> usize {
        self.instrs.len()
    }

    pub(super) fn constant(&self) -> Option<f64> {
        match self.result {
            Operand::Const(c) => Some(c),
            _ => None,
        }
    }

    #[cfg(test)]
    pub(super) fn count(&self, pred: impl Fn(&str) -> bool) -> usize {
        self.instrs
            .iter()
            .filter(|i| {
                let name = match i {
                    Instr::Un { op, .. } => format!("{op:?}"),
                    Instr::Bin { op, .. } => format!("{op:?}"),
                };
                pred(&name)
            })
            .count()
    }

    fn use_reg(&mut self, r: usize) -> usize {
        self.nregs = self.nregs.max(r + 1);
        r
    }

    /// Emit code for `node` with registers `sp..` free; returns where the value is.
    fn emit(&mut self, node: &Node, sp: usize) -> Operand {
        match node {
            Node::Const(c) => Operand::Const(*c),
            Node::Var(j) => {
                let c = match self.cols.iter().position(|v| v == j) {
                    Some(c) => c,
                    None => {
                        self.cols.push(*j);
                        self.cols.len() - 1
                    }
                };
                Operand::Col(c)
            }
            Node::Un { op, a, .. } => {
                let a = self.emit(a, sp);
                let dst = self.use_reg(sp);
                self.instrs.push(Instr::Un { op: *op, dst, a });
                Operand::Reg(dst)
            }
            Node::Bin { op, a, b, .. } => {
                let a = self.emit(a, sp);
                let next = if matches!(a, Operand::Reg(_)) {
                    sp + 1
                } else {
                    sp
                };
                let b = self.emit(b, next);
                let dst = self.use_reg(sp);
                self.instrs.push(Instr::Bin { op: *op, dst, a, b });
                Operand::Reg(dst)
            }
            Node::PowI { a, k, .. } => {
                let mut base = self.emit(a, sp);
                let dst = self.use_reg(sp);
                let m = k.unsigned_abs();
                let bits = 31 - m.leading_zeros();
                // The running product lives in `dst`; if the base is there too and is needed
                // again (m not a power of two), keep a copy of it in the next register.
                if base == Operand::Reg(dst) && m.count_ones() > 1 {
                    let t = self.use_reg(sp + 1);
                    self.instrs.push(Instr::Un {
                        op: UnOp::Copy,
                        dst: t,
                        a: base,
                    });
                    base = Operand::Reg(t);
                }
                let mut acc = base;
                for bit in (0..bits).rev() {
                    self.instrs.push(Instr::Bin {
                        op: BinOp::Mul,
                        dst,
                        a: acc,
                        b: acc,
                    });
                    acc = Operand::Reg(dst);
                    if (m >> bit) & 1 == 1 {
                        self.instrs.push(Instr::Bin {
                            op: BinOp::Mul,
                            dst,
                            a: acc,
                            b: base,
                        });
                    }
                }
                if *k < 0 {
                    self.instrs.push(Instr::Bin {
                        op: BinOp::Div,
                        dst,
                        a: Operand::Const(1.0),
                        b: acc,
                    });
                } else if acc != Operand::Reg(dst) {
                    self.instrs.push(Instr::Un {
                        op: UnOp::Copy,
                        dst,
                        a: acc,
                    });
                }
                Operand::Reg(dst)
            }
        }
    }

    /// Evaluate one chunk: `x` holds `out.len()` rows of `d` values.
    pub(super) fn run(&self, x: &[f64], d: usize, out: &mut [f64], s: &mut Scratch) {
        let n = out.len();
        if n == 0 {
            return;
        }
        if s.cols.len() < self.cols.len() * n {
            s.cols.resize(self.cols.len() * n, 0.0);
        }
        if s.regs.len() < self.nregs * n {
            s.regs.resize(self.nregs * n, 0.0);
        }
        let cols = &mut s.cols[..self.cols.len() * n];
        for (col, &j) in cols.chunks_exact_mut(n).zip(&self.cols) {
            for (c, row) in col.iter_mut().zip(x.chunks_exact(d)) {
                *c = row[j];
            }
        }
        let cols = &s.cols[..self.cols.len() * n];
        let regs = &mut s.regs[..self.nregs * n];
        for ins in &self.instrs {
            match *ins {
                Instr::Un { op, dst, a } => {
                    let (lo, rest) = regs.split_at_mut(dst * n);
                    let (o, hi) = rest.split_at_mut(n);
                    let a = resolve(a, dst, lo, hi, cols, n);
                    run_un(op, o, a);
                }
                Instr::Bin { op, dst, a, b } => {
                    let (lo, rest) = regs.split_at_mut(dst * n);
                    let (o, hi) = rest.split_at_mut(n);
                    let a = resolve(a, dst, lo, hi, cols, n);
                    let b = resolve(b, dst, lo, hi, cols, n);
                    run_bin(op, o, a, b);
                }
            }
        }
        match self.result {
            Operand::Reg(r) => out.copy_from_slice(&regs[r * n..(r + 1) * n]),
            Operand::Col(c) => out.copy_from_slice(&cols[c * n..(c + 1) * n]),
            Operand::Const(v) => out.fill(v),
        }
    }
}

/// An input of one instruction over a chunk.
#[derive(Clone, Copy)]
enum In<'a> {
    /// The destination register itself (the instruction updates it in place).
    Out,
    Slice(&'a [f64]),
    Const(f64),
}

fn resolve<'a>(
    a: Operand,
    dst: usize,
    lo: &'a [f64],
    hi: &'a [f64],
    cols: &'a [f64],
    n: usize,
) -> In<'a> {
    match a {
        Operand::Reg(r) if r == dst => In::Out,
        Operand::Reg(r) if r < dst => In::Slice(&lo[r * n..(r + 1) * n]),
        Operand::Reg(r) => In::Slice(&hi[(r - dst - 1) * n..(r - dst) * n]),
        Operand::Col(c) => In::Slice(&cols[c * n..(c + 1) * n]),
        Operand::Const(v) => In::Const(v),
    }
}

fn run_un(op: UnOp, o: &mut [f64], a: In<'_>) {
    macro_rules! go {
        ($f:expr) => {{
            let f = $f;
            match a {
                In::Out => o.iter_mut().for_each(|v| *v = f(*v)),
                In::Slice(s) => o.iter_mut().zip(s).for_each(|(v, &x)| *v = f(x)),
                In::Const(c) => o.fill(f(c)),
            }
        }};
    }
    match op {
        UnOp::Neg => go!(|x: f64| -x),
        UnOp::Exp => go!(f64::exp),
        UnOp::Log => go!(f64::ln),
        UnOp::Sqrt => go!(f64::sqrt),
        UnOp::Sin => go!(f64::sin),
        UnOp::Cos => go!(f64::cos),
        UnOp::Tan => go!(f64::tan),
        UnOp::Tanh => go!(f64::tanh),
        UnOp::Abs => go!(f64::abs),
        UnOp::Copy => go!(|x: f64| x),
    }
}

fn run_bin(op: BinOp, o: &mut [f64], a: In<'_>, b: In<'_>) {
    macro_rules! go {
        ($f:expr) => {{
            let f = $f;
            match (a, b) {
                (In::Out, In::Out) => o.iter_mut().for_each(|v| *v = f(*v, *v)),
                (In::Out, In::Slice(s)) => o.iter_mut().zip(s).for_each(|(v, &y)| *v = f(*v, y)),
                (In::Out, In::Const(c)) => o.iter_mut().for_each(|v| *v = f(*v, c)),
                (In::Slice(s), In::Out) => o.iter_mut().zip(s).for_each(|(v, &x)| *v = f(x, *v)),
                (In::Const(c), In::Out) => o.iter_mut().for_each(|v| *v = f(c, *v)),
                (In::Slice(s), In::Slice(t)) => o
                    .iter_mut()
                    .zip(s.iter().zip(t))
                    .for_each(|(v, (&x, &y))| *v = f(x, y)),
                (In::Slice(s), In::Const(c)) => {
                    o.iter_mut().zip(s).for_each(|(v, &x)| *v = f(x, c))
                }
                (In::Const(c), In::Slice(t)) => {
                    o.iter_mut().zip(t).for_each(|(v, &y)| *v = f(c, y))
                }
                (In::Const(c), In::Const(d)) => o.fill(f(c, d)),
            }
        }};
    }
    match op {
        BinOp::Add => go!(|x: f64, y: f64| x + y),
        BinOp::Sub => go!(|x: f64, y: f64| x - y),
        BinOp::Mul => go!(|x: f64, y: f64| x * y),
        BinOp::Div => go!(|x: f64, y: f64| x / y),
        BinOp::Pow => go!(f64::powf),
        BinOp::Min => go!(fmin),
        BinOp::Max => go!(fmax),
    }
}
