//! The views of acego-view, drawn with egui and shared by the GUI and the headless report:
//! the episode view (camera frame + projected trajectories), timeline, reliability heatmap,
//! episode list, sources and QC panels, over the live [`acego_session::Session`].
#![warn(clippy::unwrap_used)]

pub mod chunking_view;
pub mod compare_view;
pub mod coverage_view;
pub mod deep_link;
pub mod doctor_view;
pub mod egui_raster;
pub mod episode_list;
pub mod episode_view;
pub mod heatmap;
pub mod layout;
pub mod morphology_view;
pub mod panes;
pub mod plots;
pub mod qc_panel;
pub mod review_panel;
pub mod scene3d;
pub mod series;
pub mod sources_panel;
pub mod style;
pub mod texture;
pub mod timeline;
pub mod triage_view;
pub mod workbench;
