//! Progress bars on stderr for the core's long steps (indicatif). Hidden when stderr is not a
//! terminal or with `--quiet`.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::Mutex;
use svdag_core::{Progress, Stage};

/// Draws one bar (or spinner, for steps of unknown length) per stage.
pub struct Bars {
    bar: Mutex<Option<ProgressBar>>,
    hidden: bool,
}

impl Bars {
    /// Bars on stderr, or none at all when `quiet`.
    pub fn new(quiet: bool) -> Self {
        Bars { bar: Mutex::new(None), hidden: quiet }
    }

    fn make(&self, stage: Stage, total: u64) -> ProgressBar {
        let bar = if total > 0 { ProgressBar::new(total) } else { ProgressBar::new_spinner() };
        bar.set_draw_target(if self.hidden { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() });
        let style = if total > 0 {
            ProgressStyle::with_template("{msg:>10} [{bar:40}] {pos}/{len} {elapsed_precise}")
        } else {
            ProgressStyle::with_template("{msg:>10} {spinner} {elapsed_precise}")
        };
        bar.set_style(style.expect("valid template").progress_chars("=> "));
        bar.set_message(stage.name());
        if total == 0 {
            bar.enable_steady_tick(std::time::Duration::from_millis(100));
        }
        bar
    }
}

impl Progress for Bars {
    fn begin(&self, stage: Stage, total: u64) {
        let mut slot = self.bar.lock().expect("progress lock");
        if let Some(old) = slot.take() {
            old.finish_and_clear();
        }
        *slot = Some(self.make(stage, total));
    }

    fn advance(&self, units: u64) {
        if let Some(bar) = self.bar.lock().expect("progress lock").as_ref() {
            bar.inc(units);
        }
    }

    fn finish(&self, _stage: Stage) {
        if let Some(bar) = self.bar.lock().expect("progress lock").take() {
            bar.finish_and_clear();
        }
    }
}
