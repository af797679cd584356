//! One episode as the views, the report and the exports show it: what the loaders read, and
//! what it looks like under the thresholds in force (re-derived when those change).

use acego_core::action::{ACTION_DIM, UnifiedAction};
use acego_core::camera::Projection;
use acego_core::qc::{EpisodeDerived, Marker};
use acego_loaders::mixture::LoadedEpisode;

/// One row of the episode list: where it comes from and its statistics row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EpisodeRef {
    pub source: usize,
    /// Position in the source dataset's episode index.
    pub position: usize,
    /// Row of the statistics table.
    pub row: usize,
}

/// A loaded episode and its derived data.
#[derive(Debug, Clone)]
pub struct Episode {
    pub reference: EpisodeRef,
    pub loaded: LoadedEpisode,
    pub fps_hz: f64,
    pub horizon_steps: usize,
    /// Camera keys of the episode (video and image features).
    pub cameras: Vec<String>,
    /// The camera the trajectories are drawn on.
    pub main_camera: Option<String>,
    /// Under the thresholds in force; `None` for sources without a layout.
    pub(crate) derived: Option<EpisodeDerived>,
    /// The session generation `derived` was computed at.
    pub(crate) generation: u64,
}

impl Episode {
    pub fn len(&self) -> usize {
        self.loaded.meta.length
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The camera the trajectories are projected into: the main camera, else the first.
    pub fn overlay_camera(&self) -> Option<&str> {
        self.main_camera.as_deref().or_else(|| self.cameras.first().map(String::as_str))
    }

    /// What a shared compare clock needs of this episode.
    pub fn pace(&self) -> crate::Pace {
        crate::Pace { len: self.len(), fps_hz: self.fps_hz, horizon_steps: self.horizon_steps }
    }

    /// The session generation this episode's derived data belongs to.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    pub fn derived(&self) -> Option<&EpisodeDerived> {
        self.derived.as_ref()
    }

    /// The unified actions after fix-ups (`None` without a layout).
    pub fn actions(&self) -> Option<&[UnifiedAction]> {
        self.derived.as_ref().map(|d| d.actions.as_slice())
    }

    /// Per arm and step; `None` without a camera model or a layout.
    pub fn projections(&self) -> Option<&[Vec<Projection>; 2]> {
        self.derived.as_ref()?.projections.as_ref()
    }

    /// W_{t,j} (`None` without a layout).
    pub fn weights(&self) -> Option<&[[f64; ACTION_DIM]]> {
        self.derived.as_ref().map(|d| d.weights.as_slice())
    }

    /// M per step and arm.
    pub fn mask(&self) -> Option<&[[bool; 2]]> {
        self.derived.as_ref().map(|d| d.mask.as_slice())
    }

    /// w_step per hand (human sources).
    pub fn w_step(&self) -> Option<&[Vec<f64>; 2]> {
        self.derived.as_ref()?.w_step.as_ref()
    }

    pub fn markers(&self) -> &[Marker] {
        self.derived.as_ref().map_or(&[], |d| d.markers.as_slice())
    }
}
