//! The progress bar of long vision operations (vision.md §19.3): an `indicatif` bar on stderr
//! for any render or sweep above 200 frame-planes, hidden when stderr is not a terminal.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;

/// Operations this small finish before a bar would help.
const SHOW_ABOVE: u64 = 200;

#[derive(Default)]
pub struct Bar {
    bar: Mutex<Option<ProgressBar>>,
}

impl back_vision::Progress for Bar {
    fn start(&self, label: &str, total: u64) {
        if total <= SHOW_ABOVE || !std::io::stderr().is_terminal() {
            return;
        }
        let bar = ProgressBar::new(total).with_message(label.to_string());
        if let Ok(style) =
            ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} frame-planes, {per_sec} ({eta} left)")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        if let Ok(mut b) = self.bar.lock() {
            *b = Some(bar);
        }
    }

    fn advance(&self, n: u64) {
        if let Ok(b) = self.bar.lock() {
            if let Some(bar) = b.as_ref() {
                bar.inc(n);
            }
        }
    }

    fn finish(&self) {
        if let Ok(mut b) = self.bar.lock() {
            if let Some(bar) = b.take() {
                bar.finish_and_clear();
            }
        }
    }
}
