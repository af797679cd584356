//! A synthetic `hand_pose` LeRobot v3.0 dataset (both hands' 21 joints in camera space),
//! written by acego-view's own LeRobot writer: the scan bench's sources and, through
//! `cargo run --release -p acego-loaders --example synthetic_dataset`, the web bench's.

use std::path::Path;

use acego_loaders::lerobot::writer::{DatasetSpec, EpisodeRows, FeatureDef, FeatureKind, video_file};
use acego_loaders::output::write_tree_atomic;

/// A hand that translates along a circle: joints spread around the wrist, thumb opening.
fn hand(t: f64, side: f64) -> Vec<f32> {
    let wrist = [side * 0.12 + 0.05 * (t * 1.3).sin(), 0.1 + 0.02 * (t * 0.7).cos(), 0.45 + 0.03 * t.sin()];
    (0..21)
        .flat_map(|j| {
            let f = f64::from(j);
            let open = if j == 4 { 0.03 * (t * 2.1).sin() } else { 0.0 };
            [wrist[0] + 0.004 * f * side + open, wrist[1] - 0.006 * f, wrist[2] + 0.001 * (f * 0.7).sin()]
        })
        .map(|v| v as f32)
        .collect()
}

/// A v3.0 `hand_pose` dataset of `episodes` × `steps` written to `dir`; `seed` shifts the
/// motion. `video`: an H.264 mp4 of (height, width) holding every episode's frames back to
/// back, as the camera `observation.images.cam`.
pub fn write_source(
    dir: &Path,
    episodes: usize,
    steps: usize,
    seed: usize,
    video: Option<(Vec<u8>, usize, usize)>,
) {
    let mut features = acego_loaders::lerobot::writer::hand_pose_features();
    let camera = "observation.images.cam";
    if let Some((_, height, width)) = &video {
        let kind = FeatureKind::Video { height: *height, width: *width, codec: "h264" };
        features.push(FeatureDef { name: camera.into(), kind, names: None });
    }
    let episodes = (0..episodes)
        .map(|e| {
            let mut rows =
                EpisodeRows { task: "pick up the cube".into(), length: steps, ..Default::default() };
            for (h, side) in [("left", -1.0), ("right", 1.0)] {
                let joints: Vec<f32> =
                    (0..steps).flat_map(|k| hand((k + e + seed) as f64 / 30.0, side)).collect();
                rows.floats.insert(format!("action.hand_pose.{h}.joints_cam"), joints);
                rows.floats.insert(format!("action.hand_pose.{h}.presence"), vec![1.0; steps]);
                rows.floats.insert(format!("action.hand_pose.{h}.visible"), vec![1.0; steps]);
            }
            rows
        })
        .collect();
    let spec = DatasetSpec { fps: 30.0, robot_type: "bench".into(), features, episodes };
    let mut files = spec.write().expect("synthetic dataset");
    files.extend(video.map(|(mp4, _, _)| (video_file(camera), mp4)));
    write_tree_atomic(dir, &files).expect("write");
}
