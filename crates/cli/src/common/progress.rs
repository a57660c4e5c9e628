//! Progress bars on stderr, hidden when stderr is not a terminal: [`bar`] for any loop, and
//! [`Bar`] for cross, an [`Observer`] of its sweeps.

use super::output::num;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::ops::ControlFlow;
use tensortrain::cross::{CrossEvent, Observer};

/// A progress bar of `len` steps drawn on stderr with `template` (indicatif's syntax) when
/// stderr is a terminal, hidden otherwise.
///
/// # Panics
/// If `template` is not a valid indicatif template (templates are literals in this crate).
pub fn bar(len: usize, template: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(
        Some(len as u64),
        if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    bar.set_style(ProgressStyle::with_template(template).expect("static template"));
    bar
}

/// A progress bar over the sweeps of a cross, drawn on stderr when it is a terminal.
pub struct Bar {
    bar: ProgressBar,
    rank: usize,
    error: f64,
}

impl Bar {
    /// A bar of `max_sweeps` steps.
    pub fn new(max_sweeps: usize) -> Self {
        let bar = bar(
            max_sweeps,
            "{spinner} sweep {pos}/{len} {wide_msg} [{elapsed}]",
        );
        bar.enable_steady_tick(std::time::Duration::from_millis(150));
        Bar {
            bar,
            rank: 1,
            error: f64::NAN,
        }
    }
    /// Remove the bar from the terminal.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Observer for Bar {
    fn event(&mut self, ev: &CrossEvent<'_>) -> ControlFlow<()> {
        match ev {
            CrossEvent::Sweep {
                sweep,
                ranks,
                evals,
                validation_error,
                ..
            } => {
                self.bar.set_position(*sweep as u64);
                let rmax = ranks.iter().copied().max().unwrap_or(1);
                self.rank = rmax;
                self.error = *validation_error;
                self.bar.set_message(format!(
                    "max rank {rmax}, {evals} evaluations, validation error {}",
                    num(*validation_error)
                ));
            }
            CrossEvent::Batch { evals, .. } => {
                // Long sweeps: show the evaluations as they happen.
                let err = if self.error.is_nan() {
                    "pending".to_string()
                } else {
                    num(self.error)
                };
                self.bar.set_message(format!(
                    "max rank {}, {evals} evaluations, validation error {err}",
                    self.rank
                ));
            }
        }
        ControlFlow::Continue(())
    }
}
