//! One module per subcommand.

pub mod demo;
pub mod doctor;
pub mod export;
pub mod export_rrd;
pub mod graph;
pub mod qc;
pub mod report;
pub mod scan;
