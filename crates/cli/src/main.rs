//! `tt`: the command-line tool for tensor-train methods.
//!
//! Exit codes, decided here and nowhere else: 0 success (or stdout closed by its reader),
//! 1 a failure while running (unreadable file, non-finite function value, numerical
//! failure), 2 bad usage or invalid arguments (clap's own usage errors are 2 as well).
//!
//! Layout: `main` parses and dispatches to one module per subcommand in [`cmd`]; those use
//! only the shared [`common`] module and the figures of [`plot`].

mod cmd;
mod common;
#[allow(dead_code)] // parts of the figure API are used by later commands only
mod plot;

use clap::{Parser, Subcommand};
use common::{StdoutClosed, UsageError};
use std::process::ExitCode;

/// Tensor-train methods: approximate, inspect, evaluate, compress and convert TT models.
#[derive(Parser, Debug)]
#[command(name = "tt", version, about, long_about = None, propagate_version = true)]
struct Cli {
    /// Memory limit (see `--help`).
    #[arg(
        long,
        global = true,
        value_name = "SIZE",
        value_parser = parse_memory,
        help = memory_help(false),
        long_help = memory_help(true)
    )]
    max_memory: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

/// The help of `--max-memory`, with this machine's default.
fn memory_help(long: bool) -> String {
    let default = tensortrain::memory::human(tensortrain::memory::default_limit());
    let short = format!("Memory limit, e.g. 8G, 512M or bytes [default: {default}]");
    if !long {
        return short;
    }
    format!(
        "{short}\n\nK, M, G and T are powers of 1024. Every size that comes from the arguments \
         (grids, sample counts, validation sets, trajectories, the cross cache) is checked \
         against the limit before it is allocated, and an error names the option to lower. \
         The default is half of the physical memory, or of the address-space limit \
         (`ulimit -v`) where that is smaller."
    )
}

/// `--max-memory`: the library's size syntax, with its message.
fn parse_memory(s: &str) -> Result<usize, String> {
    tensortrain::memory::parse_size(s).map_err(|e| match e {
        tensortrain::Error::InvalidParam { reason, .. } => reason,
        e => e.to_string(),
    })
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Approximate a built-in test function or an expression by TT-cross and save the model.
    Cross(cmd::cross::CrossArgs),
    /// Run cross on a built-in default problem (a 10-D Gaussian mixture) and print the report.
    Demo(cmd::demo::DemoArgs),
    /// Show a model's dimensions, modes, ranks, parameter count, norm and axes.
    Info(cmd::info::InfoArgs),
    /// Evaluate a model at points or multi-indices.
    Eval(cmd::eval::EvalArgs),
    /// Compress a model by TT-rounding to a relative accuracy and/or a maximum rank.
    Round(cmd::round::RoundArgs),
    /// Convert between the native model format (.ttm) and numpy's .npz, by extension.
    Convert(cmd::convert::ConvertArgs),
    /// List the built-in test functions with their standard domains and known optima.
    Functions(cmd::functions::FunctionsArgs),
    /// Draw samples from a model's TT distribution (Pr ∝ P^2, or Pr ∝ P with --linear).
    Sample(cmd::sample::SampleArgs),
    /// TTGO: build (or load) a model of a cost, condition on a task, return the best solutions.
    Optimize(cmd::optimize::OptimizeArgs),
    /// Plot TTGO samples over the cost contours of a 2-D slice, one panel per alpha (PNG+SVG).
    Plot(cmd::plot::PlotArgs),
    /// Deterministic top-k search (largest |P|) or the extrema of a model (Algorithm 5).
    Search(cmd::search::SearchArgs),
    /// Appendix B.1: TTGO against uniform initialization with the same local solver.
    Benchmark(cmd::benchmark::BenchmarkArgs),
    /// Ergodic exploration with TT (thesis chapter 3): run, bench, compare.
    Ergodic(cmd::ergodic::ErgodicArgs),
    /// Robots and scenes: joints, limits and collision shapes (info), forward kinematics
    /// (fk), scene shapes (scene).
    Robot(cmd::robot::RobotArgs),
    /// Inverse kinematics with TTGO (thesis 4.5.1): train a model over a box of targets,
    /// query it for a target, evaluate it against uniform initialization (Table 4.1).
    Ik(cmd::ik::IkArgs),
    /// Motion planning with TTGO over motion primitives (thesis 4.5.2-4.5.3): train, query
    /// (the joint trajectory), eval.
    Plan(cmd::plan::PlanArgs),
    /// Policy iteration with tensor trains (thesis chapter 5): train, eval, act, step, rollout.
    Ttpi(cmd::ttpi::TtpiArgs),
    /// Fit a TT-basis model to data: regression (targets last) or a density (--density).
    Fit(cmd::fit::FitArgs),
}

fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Cross(a) => cmd::cross::run(a),
        Command::Demo(a) => cmd::demo::run(a),
        Command::Info(a) => cmd::info::run(a),
        Command::Eval(a) => cmd::eval::run(a),
        Command::Round(a) => cmd::round::run(a),
        Command::Convert(a) => cmd::convert::run(a),
        Command::Functions(a) => cmd::functions::run(a),
        Command::Sample(a) => cmd::sample::run(a),
        Command::Optimize(a) => cmd::optimize::run(a),
        Command::Plot(a) => cmd::plot::run(a),
        Command::Search(a) => cmd::search::run(a),
        Command::Benchmark(a) => cmd::benchmark::run(a),
        Command::Ergodic(a) => cmd::ergodic::run(a),
        Command::Robot(a) => cmd::robot::run(a),
        Command::Ik(a) => cmd::ik::run(a),
        Command::Plan(a) => cmd::plan::run(a),
        Command::Ttpi(a) => cmd::ttpi::run(a),
        Command::Fit(a) => cmd::fit::run(a),
    }
}

/// What an error means for the exit code.
#[derive(Debug, PartialEq, Eq)]
enum Outcome {
    /// The reader closed stdout: a normal end of output, exit 0 without a message.
    StdoutClosed,
    /// Bad usage: exit 2.
    Usage,
    /// A failure while running: exit 1.
    Failure,
}

fn outcome(e: &anyhow::Error) -> Outcome {
    for cause in e.chain() {
        let broken_pipe = cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe);
        if cause.is::<StdoutClosed>() || broken_pipe {
            return Outcome::StdoutClosed;
        }
        if cause.is::<UsageError>() {
            return Outcome::Usage;
        }
    }
    Outcome::Failure
}

/// The context chain in one line, skipping a cause already spelled out by its parent
/// (library errors include their source in their own message).
fn message(e: &anyhow::Error) -> String {
    let mut msg = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !msg.contains(&c) {
            msg = format!("{msg}: {c}");
        }
    }
    msg
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if cli.max_memory.is_some() {
        tensortrain::memory::set_limit(cli.max_memory).expect("parse_size gives sizes >= 1");
    }
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => match outcome(&e) {
            Outcome::StdoutClosed => ExitCode::SUCCESS,
            Outcome::Usage => {
                eprintln!("error: {}", message(&e));
                ExitCode::from(2)
            }
            Outcome::Failure => {
                eprintln!("error: {}", message(&e));
                ExitCode::from(1)
            }
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Context;

    #[test]
    fn exit_outcomes_follow_the_error_chain() {
        let usage = common::usage("--dim must be at least 1");
        assert_eq!(outcome(&usage), Outcome::Usage);
        assert_eq!(outcome(&usage.context("while parsing")), Outcome::Usage);
        let io = anyhow::Error::new(std::io::Error::other("disk full"));
        assert_eq!(outcome(&io), Outcome::Failure);
        let pipe = anyhow::Error::new(std::io::Error::from(std::io::ErrorKind::BrokenPipe));
        assert_eq!(outcome(&pipe), Outcome::StdoutClosed);
        assert_eq!(
            outcome(&anyhow::Error::new(StdoutClosed)),
            Outcome::StdoutClosed
        );
        let lib = common::lib_err(tensortrain::Error::Format("bad magic".into()));
        assert_eq!(outcome(&lib), Outcome::Failure);
        let r: anyhow::Result<()> = Err(std::io::Error::other("x")).context("cannot read 'm'");
        assert_eq!(message(&r.unwrap_err()), "cannot read 'm': x");
    }

    #[test]
    fn the_command_line_is_consistent() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }
}
