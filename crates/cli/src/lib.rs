//! Library side of the `tt` command-line tool: the expression evaluator that `tt cross --expr`
//! uses, exposed so that scripts and benchmarks can use it too.

pub mod expr;
