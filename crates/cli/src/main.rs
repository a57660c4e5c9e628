//! `tt`: the command-line tool for tensor-train methods.
//!
//! Exit codes: 0 success, 1 a failure while running (unreadable file, non-finite function
//! value, numerical failure), 2 bad usage or invalid arguments.

mod args;
#[macro_use]
mod commands;
mod ergodic;
mod ergodic_compare;
#[allow(dead_code)] // parts of the figure API are used by later commands only
mod plot;

mod progress;
mod ttgo_bench;
mod ttgo_cmd;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let code = if e.downcast_ref::<commands::UsageError>().is_some() {
                2
            } else {
                1
            };
            // Print the context chain, skipping a cause already spelled out by its parent
            // (library errors include their source in their own message).
            let mut msg = e.to_string();
            for cause in e.chain().skip(1) {
                let c = cause.to_string();
                if !msg.contains(&c) {
                    msg = format!("{msg}: {c}");
                }
            }
            eprintln!("error: {msg}");
            ExitCode::from(code)
        }
    }
}
