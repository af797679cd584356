//! One progress line on stderr while it is a terminal (redrawn at most every 100 ms, ended
//! with a newline when done); nothing when stderr is a file or a pipe, so CI logs stay clean.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

#[derive(Debug)]
pub struct Progress {
    label: String,
    tty: bool,
    drawn: Option<Instant>,
}

impl Progress {
    pub fn new(label: impl Into<String>) -> Self {
        Self { label: label.into(), tty: std::io::stderr().is_terminal(), drawn: None }
    }

    /// `done` of `total` items.
    pub fn update(&mut self, done: usize, total: usize) {
        let due = self.drawn.is_none_or(|t| t.elapsed() > Duration::from_millis(100));
        if !self.tty || !(due || done == total) {
            return;
        }
        self.drawn = Some(Instant::now());
        let width = 30;
        let filled = (done.min(total) * width).checked_div(total).unwrap_or(width);
        eprint!("\r{} [{}{}] {done}/{total}", self.label, "#".repeat(filled), " ".repeat(width - filled));
        if done >= total {
            eprintln!();
        }
        std::io::stderr().flush().ok();
    }
}
