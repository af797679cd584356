//! Readers for everything acego-view opens: LeRobot v2.x/v3.0 datasets (lazily), camera
//! frames from mp4 video or parquet image bytes, mixture configs, the five action layouts,
//! the robot registry with URDFs and meshes; and the writer of the built-in demo mixture.
//!
//! Parsing goes through [`bytes_source::ByteSource`], never `std::fs`, so everything but the
//! `native` pieces (local files, video decoding) builds for wasm32.
#![warn(clippy::unwrap_used)]

pub mod bytes_source;
pub mod columns;
pub mod config;
pub mod demo;
mod digest;
pub mod error;
pub mod frames;
pub mod guard;
pub mod http_source;
pub mod layout;
pub mod lerobot;
pub mod manifest;
pub mod mixture;
#[cfg(feature = "native")]
pub mod output;
mod parquet_io;
pub mod review;
pub mod robot;
pub mod scan;
pub mod stats_file;
mod thrift_check;
pub mod triage;
#[cfg(feature = "native")]
pub mod video;
pub mod window;
pub mod zip;

pub use bytes_source::{ByteError, ByteSource, MemorySource};
pub use error::LoadError;
