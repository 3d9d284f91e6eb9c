//! The terminal progress bar (vision.md §19.3): an `indicatif` bar on stderr for any render or
//! sweep above 200 frame-planes (or any evaluation), hidden when stderr is not a terminal. The
//! `back` binary and the eval example show it; the library itself reports through `Progress`.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;

/// Operations this small finish before a bar would help.
const SHOW_ABOVE: u64 = 200;

pub struct Bar {
    bar: Mutex<Option<ProgressBar>>,
    show_above: u64,
    unit: &'static str,
}

impl Default for Bar {
    /// The bar of renders and sweeps, in frame-planes.
    fn default() -> Self {
        Bar::new(SHOW_ABOVE, "frame-planes")
    }
}

impl Bar {
    /// A bar for operations of more than `show_above` steps of `unit`.
    pub fn new(show_above: u64, unit: &'static str) -> Bar {
        Bar { bar: Mutex::new(None), show_above, unit }
    }

    /// Whether the bar is on the terminal (started, and stderr is one).
    pub fn shown(&self) -> bool {
        self.bar.lock().is_ok_and(|b| b.is_some())
    }

    /// Replaces the bar's message (what is going on inside the current step).
    pub fn say(&self, message: &str) {
        if let Ok(b) = self.bar.lock() {
            if let Some(bar) = b.as_ref() {
                bar.set_message(message.to_string());
            }
        }
    }
}

impl crate::Progress for Bar {
    fn start(&self, label: &str, total: u64) {
        if total <= self.show_above || !std::io::stderr().is_terminal() {
            return;
        }
        let bar = ProgressBar::new(total).with_message(label.to_string());
        let template = format!("{{msg}} [{{bar:30}}] {{pos}}/{{len}} {}, {{per_sec}} ({{eta}} left)", self.unit);
        if let Ok(style) = ProgressStyle::with_template(&template) {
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
