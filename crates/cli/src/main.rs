//! The `tt` command-line tool (subcommands to come).

// The expression evaluator is used by the subcommands, which are not written yet.
#[allow(dead_code)]
mod expr;

fn main() {}
