//! The `acego-view` application: CLI commands, the GUI, and what they open.
#![warn(clippy::unwrap_used)]

pub mod cli;
pub mod commands;
pub mod gui;
pub mod open;
pub mod progress;
pub mod render;
pub mod reviews;
pub mod stats;
