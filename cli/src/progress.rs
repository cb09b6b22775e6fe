//! A progress bar for inputs big enough to take more than a moment.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Inputs below this size finish before a bar would be worth drawing.
pub const BAR_MIN_BYTES: u64 = 4 << 20;

/// One bar, reused across stages (reading, gridding). Drawn on stderr and only
/// when stderr is a terminal, so piped output and logs stay clean.
pub struct Progress {
    bar: Option<ProgressBar>,
}

impl Progress {
    /// A bar when `input_bytes` is large and `enabled`, else nothing.
    pub fn new(input_bytes: u64, enabled: bool) -> Self {
        if !enabled || input_bytes < BAR_MIN_BYTES {
            return Progress { bar: None };
        }
        let bar = ProgressBar::with_draw_target(Some(1), ProgressDrawTarget::stderr());
        if let Ok(style) =
            ProgressStyle::with_template("{msg:>9} [{bar:40}] {percent:>3}% {elapsed_precise}")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        Progress { bar: Some(bar) }
    }

    /// Starts a stage.
    pub fn stage(&self, name: &'static str) {
        if let Some(b) = &self.bar {
            b.set_message(name);
            b.set_position(0);
        }
    }

    /// Reports `done` of `total`.
    pub fn update(&self, done: u64, total: u64) {
        if let Some(b) = &self.bar {
            b.set_length(total.max(1));
            b.set_position(done.min(total));
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
