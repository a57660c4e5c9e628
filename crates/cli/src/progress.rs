//! Progress bar for cross: an [`Observer`] that draws on stderr, hidden when stderr is not a
//! terminal.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::ops::ControlFlow;
use tensortrain::cross::{CrossEvent, Observer};

pub struct Bar {
    bar: ProgressBar,
}

impl Bar {
    pub fn new(max_sweeps: usize) -> Self {
        let bar = ProgressBar::with_draw_target(
            Some(max_sweeps as u64),
            if std::io::stderr().is_terminal() {
                ProgressDrawTarget::stderr()
            } else {
                ProgressDrawTarget::hidden()
            },
        );
        bar.set_style(
            ProgressStyle::with_template("{spinner} sweep {pos}/{len} {wide_msg} [{elapsed}]")
                .expect("static template"),
        );
        Bar { bar }
    }
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Observer for Bar {
    fn event(&mut self, ev: &CrossEvent<'_>) -> ControlFlow<()> {
        let CrossEvent::Sweep {
            sweep,
            ranks,
            evals,
            validation_error,
            ..
        } = ev;
        self.bar.set_position(*sweep as u64);
        let rmax = ranks.iter().copied().max().unwrap_or(1);
        self.bar.set_message(format!(
            "max rank {rmax}, {evals} evals, validation error {validation_error:.2e}"
        ));
        ControlFlow::Continue(())
    }
}
