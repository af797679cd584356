//! Pure computation behind acego-view, in the terms of the ACE-Ego-0 paper.
//!
//! Everything here works on plain slices and nalgebra types: no file or network I/O, no GUI,
//! no threads, so the same code runs natively, in the headless report and in the browser.
#![warn(clippy::unwrap_used)]

pub mod action;
pub mod camera;
pub mod chunking;
pub mod coverage;
pub mod doctor;
pub mod morphology;
pub mod number;
pub mod parallel;
pub mod qc;
pub mod reliability;
pub mod rotation;
pub mod summary;
pub mod transform;

pub use nalgebra::{Matrix3, Vector3};
