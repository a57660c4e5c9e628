//! What the subcommands share, and nothing else: domain arguments, the function of
//! `--function`/`--expr`, model files, output, error classification, the progress bar, and the
//! two pieces of work that several commands run (a cross job, a TTGO problem). Nothing here depends on a subcommand or on the
//! dispatcher, so the binary's modules form a tree: `main` -> `cmd::*` -> `common`.

pub mod cross_job;
pub mod domain;
pub mod error;
pub mod function;
pub mod model;
pub mod output;
pub mod problem;
pub mod progress;
pub mod robot;
pub mod robot_task;
pub mod table;
#[cfg(test)]
pub mod testing;

pub use domain::{build_domain, parse_list, parse_nonempty_list, AxisKindArg, DomainArgs};
pub use error::{lib_err, lib_err_as, rob_err_as, usage, Flags, StdoutClosed, UsageError};
pub use function::function;
pub use model::{check_model_path, has_ext, load_model, save_model};
pub(crate) use output::outln;
pub use output::{
    check_output_path, check_table_path, count, count_as, duration, num, num_full, num_sig, nums,
    write_table,
};
pub use table::read_table;
