//! `acego-view export-rrd [PATH] --out FILE.rrd`: episodes with their QC verdicts and
//! reliability weights as a Rerun recording (re_sdk 0.36), on `frame_index` and `time`
//! timelines. Unreadable episodes are skipped with a warning; the file is written atomically,
//! and not at all when no selected episode could be read (exit 2).
//!
//! Video cameras stay encoded: each mp4 an exported episode uses is logged once, as it is
//! stored, as a static `AssetVideo` (a v3.0 file shared by many episodes is logged once), and
//! every row gets a `VideoFrameReference` to its frame's presentation time. So the recording
//! is about the size of the video it carries plus the scalars; `image` features are logged
//! as their PNG/JPEG bytes.

use std::collections::HashMap;
use std::process::ExitCode;

use acego_core::action::{ACTION_DIM, Arm, channel_name};
use acego_loaders::frames::{FrameLocation, locate};
use acego_loaders::mixture::Source;
use acego_loaders::output::ensure_outside_sources;
use acego_loaders::scan::ScanOptions;
use acego_session::Episode;
use anyhow::Context;
use re_sdk_types::archetypes::{
    AssetVideo, EncodedImage, LineStrips3D, Mesh3D, Pinhole, Points2D, Points3D, Scalars, TextDocument,
    Transform3D, VideoFrameReference,
};
use re_sdk_types::components::{MediaType, VideoTimestamp};

use crate::cli::ExportRrdArgs;
use crate::commands::qc::check;

/// Entity path of one episode.
pub fn episode_path(source: &str, index: u32) -> String {
    format!("{source}/episode_{index:06}")
}

pub fn run(args: &ExportRrdArgs) -> anyhow::Result<ExitCode> {
    let path = crate::open::resolve(args.path.as_deref())?;
    let mixture = crate::open::open(Some(&path), None)?;
    super::sources_named(&mixture, args.source.as_slice())?;
    let named = args.episodes.as_deref().map(|spec| super::EpisodeSpec::parse(spec, &mixture)).transpose()?;
    ensure_outside_sources(&mixture, &args.out)?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    }
    let session = check(mixture, &ScanOptions::default(), &crate::cli::StatsArgs::default(), &path);
    // Written beside the target and renamed; a failure leaves nothing behind.
    let tmp = args.out.with_extension(format!("rrd.partial-{}", std::process::id()));
    let (selected, exported) = match write(args, named.as_ref(), &session, &tmp) {
        Ok(n) => n,
        Err(e) => {
            std::fs::remove_file(&tmp).ok();
            return Err(e);
        }
    };
    if exported == 0 {
        std::fs::remove_file(&tmp).ok();
        match selected {
            0 => anyhow::bail!("no episode matches --source/--episodes; nothing exported"),
            n => anyhow::bail!("none of the {n} selected episodes could be read; nothing exported"),
        }
    }
    std::fs::rename(&tmp, &args.out).with_context(|| format!("{}", args.out.display()))?;
    let noun = if exported == 1 { "episode" } else { "episodes" };
    eprintln!("exported {exported} {noun} to {}", args.out.display());
    Ok(ExitCode::SUCCESS)
}

/// Log the selected episodes into `tmp`: how many were selected and how many exported.
fn write(
    args: &ExportRrdArgs,
    named: Option<&super::EpisodeSpec>,
    session: &acego_session::Session,
    tmp: &std::path::Path,
) -> anyhow::Result<(usize, usize)> {
    // The SDK's error repeats its cause and names the temporary file: the cause alone, with
    // the file asked for.
    let rec = re_sdk::RecordingStreamBuilder::new("acego-view").save(tmp).map_err(|e| {
        let mut cause: &dyn std::error::Error = &e;
        while let Some(next) = cause.source() {
            cause = next;
        }
        anyhow::anyhow!("{}: cannot write ({cause})", args.out.display())
    })?;
    let mut videos = Videos::default();
    let (mut selected, mut exported) = (0, 0);
    for &e in session.episodes() {
        let source = session.source_name(e.source).to_owned();
        let index = session.table().episode_index[e.row];
        if args.source.as_deref().is_some_and(|s| s != source)
            || named.is_some_and(|spec| !spec.holds(&source, index))
        {
            continue;
        }
        selected += 1;
        let data = match session.load_episode(e) {
            Ok(d) => d,
            Err(err) => {
                eprintln!("warning: skipping {source} episode {index}: {}", super::one_line(err));
                continue;
            }
        };
        let base = episode_path(&source, index);
        let row = session.manifest_row(e.row);
        let reasons: Vec<String> = row
            .reasons
            .iter()
            .map(|r| {
                format!("- {}: {} (value {:.4}, threshold {:.4})", r.rule, r.detail, r.value, r.threshold)
            })
            .collect();
        rec.log_static(
            format!("{base}/qc"),
            &TextDocument::new(format!("verdict: {}\n{}", row.verdict, reasons.join("\n"))),
        )?;
        if let Some(cam) = &data.loaded.camera {
            let k = cam.intrinsics;
            rec.log_static(
                format!("{base}/camera"),
                &Pinhole::from_focal_length_and_resolution(
                    [k.fx as f32, k.fy as f32],
                    [k.width as f32, k.height as f32],
                )
                .with_principal_point([k.cx as f32, k.cy as f32]),
            )?;
        }
        if let Some(actions) = data.actions() {
            for arm in Arm::BOTH {
                let strip: Vec<[f32; 3]> = actions
                    .iter()
                    .filter_map(|a| a.active_position(arm))
                    .map(|p| [p.x as f32, p.y as f32, p.z as f32])
                    .collect();
                rec.log_static(format!("{base}/trajectory/{}", arm.name()), &LineStrips3D::new([strip]))?;
            }
        }
        if let Some(Ok(robot)) = session.robot(e.source) {
            log_robot_meshes(&rec, &format!("{base}/robot"), robot)?;
        }
        let src = &session.mixture().sources[e.source];
        let timestamps = data.loaded.columns.numeric("timestamp").map(|(v, _)| v.to_vec());
        for t in 0..data.len() {
            rec.set_time_sequence("frame_index", t as i64);
            rec.set_duration_secs(
                "time",
                timestamps.as_ref().and_then(|v| v.get(t).copied()).unwrap_or(t as f64 / data.fps_hz),
            );
            if let Some(camera) = data.overlay_camera() {
                log_frame(&rec, &format!("{base}/camera/image"), &mut videos, src, &data, camera, t)?;
            }
            if let Some(actions) = data.actions() {
                let a = &actions[t];
                for j in 0..ACTION_DIM {
                    rec.log(format!("{base}/action/{}", channel_name(j)), &Scalars::single(a.0[j]))?;
                }
                let points: Vec<[f32; 3]> = Arm::BOTH
                    .iter()
                    .filter_map(|arm| a.active_position(*arm))
                    .map(|p| [p.x as f32, p.y as f32, p.z as f32])
                    .collect();
                rec.log(format!("{base}/ee"), &Points3D::new(points))?;
                if let Some(p) = data.projections() {
                    let uv: Vec<[f32; 2]> = Arm::BOTH
                        .iter()
                        .filter(|arm| p[arm.index()][t].valid)
                        .map(|arm| [p[arm.index()][t].u as f32, p[arm.index()][t].v as f32])
                        .collect();
                    rec.log(format!("{base}/camera/image/ee"), &Points2D::new(uv))?;
                }
            }
            if let Some(Ok(robot)) = session.robot(e.source) {
                let values = acego_viewers::scene3d::joint_values(session, &data, t, robot);
                for (link, pose) in &robot.graph.forward_kinematics(&values) {
                    rec.log(format!("{base}/robot/{link}"), &transform(pose))?;
                }
            }
            if let Some(w) = data.weights() {
                for (j, value) in w[t].iter().enumerate() {
                    rec.log(format!("{base}/reliability/{}", channel_name(j)), &Scalars::single(*value))?;
                }
            }
        }
        exported += 1;
    }
    rec.flush_blocking()?;
    Ok((selected, exported))
}

fn log_frame(
    rec: &re_sdk::RecordingStream,
    path: &str,
    videos: &mut Videos,
    source: &Source,
    data: &Episode,
    camera: &str,
    t: usize,
) -> anyhow::Result<()> {
    if let Some(acego_loaders::columns::Column::Image { bytes }) = data.loaded.columns.get(camera) {
        if let Some(Some(b)) = bytes.get(t) {
            rec.log(path, &EncodedImage::from_file_contents(b.clone()))?;
        }
        return Ok(());
    }
    let Ok(FrameLocation::Video { path: file, time_s }) = locate(source, &data.loaded, camera, t) else {
        return Ok(());
    };
    let Some(video) = videos.get(rec, source, &file) else { return Ok(()) };
    if let Some(i) = acego_loaders::video::nearest_index(&video.times_s, time_s) {
        let frame = VideoFrameReference::new(VideoTimestamp::from_nanos(video.times_ns[i]))
            .with_video_reference(video.entity.as_str());
        rec.log(path, &frame)?;
    }
    Ok(())
}

/// The mp4 files logged so far, by source and path; `None` for one that could not be read
/// (warned about once).
#[derive(Default)]
struct Videos {
    logged: HashMap<(String, String), Option<LoggedVideo>>,
}

struct LoggedVideo {
    entity: String,
    /// The frames' presentation times as Rerun reads them from the mp4.
    times_ns: Vec<i64>,
    times_s: Vec<f64>,
}

impl Videos {
    fn get(&mut self, rec: &re_sdk::RecordingStream, source: &Source, file: &str) -> Option<&LoggedVideo> {
        self.logged
            .entry((source.config.name.clone(), file.to_owned()))
            .or_insert_with(|| {
                log_video(rec, source, file)
                    .map_err(|e| {
                        let why = super::one_line(format_args!("{e:#}"));
                        eprintln!("warning: {}: video not exported: {why}", source.config.name);
                    })
                    .ok()
            })
            .as_ref()
    }
}

/// Log one mp4 as a static asset at `/{source}/{file}`.
fn log_video(rec: &re_sdk::RecordingStream, source: &Source, file: &str) -> anyhow::Result<LoggedVideo> {
    let ds = source.dataset.as_ref().map_err(Clone::clone)?;
    // Our demuxer first, with its read budget: the SDK parses the same bytes with no bound,
    // and a box tree that points back at itself kept `export-rrd` spinning for ever.
    acego_loaders::video::VideoIndex::open(ds.source().clone(), file)?;
    let bytes = ds.source().read_all(file)?;
    let asset = AssetVideo::from_file_contents(bytes, Some(MediaType::mp4()));
    let times_ns = acego_loaders::guard::guarded(|| asset.read_frame_timestamps_nanos())
        .map_err(|m| anyhow::anyhow!("the SDK's demuxer gave up: {m}"))?
        .with_context(|| ds.source().describe(file))?;
    let entity = format!("{}/{file}", source.config.name);
    rec.log_static(entity.as_str(), &asset)?;
    let times_s = times_ns.iter().map(|&ns| ns as f64 * 1e-9).collect();
    Ok(LoggedVideo { entity, times_ns, times_s })
}

/// A rigid transform as Rerun's Transform3D (translation + column-major 3×3).
fn transform(pose: &nalgebra::Isometry3<f64>) -> Transform3D {
    let r = pose.rotation.to_rotation_matrix();
    let m = r.matrix();
    let cols: [[f32; 3]; 3] = std::array::from_fn(|c| std::array::from_fn(|k| m[(k, c)] as f32));
    let t = pose.translation.vector;
    Transform3D::from_translation_mat3x3([t.x as f32, t.y as f32, t.z as f32], cols)
}

/// Each link's visuals as static meshes under the link's entity (primitives tessellated),
/// placed by their visual origin; the link entities get a transform per frame.
fn log_robot_meshes(
    rec: &re_sdk::RecordingStream,
    base: &str,
    robot: &acego_loaders::robot::LoadedRobot,
) -> anyhow::Result<()> {
    use acego_loaders::robot::VisualGeometry;
    let primitives = acego_viewers::scene3d::Primitives::default();
    for (k, v) in robot.visuals.iter().enumerate() {
        let (mesh, scale) = match &v.geometry {
            VisualGeometry::Mesh(m) => (m.clone(), [1.0f32; 3]),
            VisualGeometry::Box { size } => (primitives.cube.clone(), size.map(|x| x as f32)),
            VisualGeometry::Cylinder { radius, length } | VisualGeometry::Capsule { radius, length } => {
                (primitives.cylinder.clone(), [*radius as f32, *radius as f32, *length as f32])
            }
            VisualGeometry::Sphere { radius } => (primitives.sphere.clone(), [*radius as f32; 3]),
            VisualGeometry::Missing { .. } => continue,
        };
        let path = format!("{base}/{}/visual_{k}", v.link);
        let positions: Vec<[f32; 3]> =
            mesh.positions.iter().map(|p| [p[0] * scale[0], p[1] * scale[1], p[2] * scale[2]]).collect();
        let triangles: Vec<[u32; 3]> = mesh.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
        let rgba = v.rgba.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
        let color = u32::from_be_bytes(rgba);
        rec.log_static(
            path.as_str(),
            &Mesh3D::new(positions)
                .with_triangle_indices(triangles)
                .with_vertex_normals(mesh.normals.clone())
                .with_albedo_factor(color),
        )?;
        rec.log_static(path.as_str(), &transform(&v.origin))?;
    }
    Ok(())
}
