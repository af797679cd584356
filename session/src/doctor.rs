//! The projection doctor: when a source's trail does not land on the arm, search the likely
//! calibration mistakes and rank them by what the episodes show.
//!
//! A candidate is the source's config with a set of fixes applied; it is judged by reading
//! the same columns through the same layout and camera code every view uses
//! ([`acego_loaders::mixture::convert_columns`]), so the candidate that wins is exactly what
//! applying it shows. The search is bounded and deterministic:
//! - geometric readings: the product of the camera axis conventions, the extrinsic's
//!   direction, quaternion order and Euler convention (where the config gives them), the
//!   position units and the intrinsics' scale and principal point, each scored on at most
//!   [`EPISODES`] episodes without frames (at most 3 · 2 · 2 · 6 · 3 · 3 · 2 = 1296);
//! - frames: the best [`MOTION_CANDIDATES`] readings, each at frame offsets −[`MAX_OFFSET`]
//!   ..= [`MAX_OFFSET`], scored by block matching at [`SAMPLES`] steps per episode and arm,
//!   on frames decoded once (at most `EPISODES · SAMPLES · (gap + 2·MAX_OFFSET + 1)`).

use std::collections::BTreeMap;

use acego_core::Vector3;
use acego_core::action::{Arm, UnifiedAction};
use acego_core::camera::CameraModel;
use acego_core::doctor::{Evidence, Grey, Tally, motion_agreement, motion_score};
use acego_core::qc::Rule;
use acego_core::rotation::{Axis, EulerConvention};
use acego_loaders::config::{ConventionName, EulerConfig, LayoutName, PositionUnit, SourceConfig};
use acego_loaders::frames::FrameReader;
use acego_loaders::mixture::{LoadedEpisode, Source, convert_columns};

use crate::Session;

/// Episodes of a source the doctor reads.
pub const EPISODES: usize = 3;
/// Steps per episode at which the image motion is checked.
pub const SAMPLES: usize = 12;
/// Motion is judged between rows this far apart: 1/GAP_PER_S s. Long enough that the
/// motion's speed and direction change within it, which is what tells a frame offset apart:
/// over a stretch of uniform motion, frames a few steps off move the same way.
pub const GAP_PER_S: f64 = 3.0;
/// Frame offsets searched: −MAX_OFFSET ..= MAX_OFFSET steps.
pub const MAX_OFFSET: i32 = 5;
/// Geometric readings that go on to the frame-offset search.
pub const MOTION_CANDIDATES: usize = 6;
/// Candidates a diagnosis lists.
pub const LISTED: usize = 5;
/// Each fix must buy this much score: between near-equal readings the simpler one wins, and
/// a correct source's answer is "no change".
pub const FIX_COST: f64 = 0.02;

/// One change to a source's config.
#[derive(Debug, Clone, PartialEq)]
pub enum Fix {
    /// `camera.convention`.
    Convention(ConventionName),
    /// `extrinsic.invert` flipped: the given transform is T_s←cam.
    InvertExtrinsic,
    /// The extrinsic quaternion's order is the other one (`quat_xyzw` ↔ `quat_wxyz`).
    SwapQuatOrder,
    /// `extrinsic.euler`: the rpy angles follow another Euler convention.
    ExtrinsicEuler { axes: String, extrinsic: bool },
    /// `position_unit`.
    Unit(PositionUnit),
    /// `camera.intrinsics_scale` multiplied by this.
    ScaleIntrinsics(f64),
    /// `camera.cx`, `camera.cy` at the image centre.
    CentrePrincipalPoint { cx: f64, cy: f64 },
    /// `camera.frame_offset` moved by this many steps.
    FrameOffset(i32),
}

impl Fix {
    /// In words, for the panel, the CLI and the report.
    pub fn describe(&self) -> String {
        match self {
            Fix::Convention(c) => format!("camera axes are {}", c.as_str()),
            Fix::InvertExtrinsic => "the extrinsic is inverted (it maps camera to source)".into(),
            Fix::SwapQuatOrder => "the extrinsic quaternion is in the other order (xyzw, wxyz)".into(),
            Fix::ExtrinsicEuler { axes, extrinsic } => {
                format!("rpy is {} {axes}", if *extrinsic { "extrinsic" } else { "intrinsic" })
            }
            Fix::Unit(u) => format!("positions are in {}", u.as_str()),
            Fix::ScaleIntrinsics(s) => format!("intrinsics are for an image {:.3}× this size", 1.0 / s),
            Fix::CentrePrincipalPoint { cx, cy } => {
                format!("principal point at the image centre ({cx}, {cy})")
            }
            Fix::FrameOffset(k) => {
                let (how, n) = if *k > 0 { ("lags", *k) } else { ("leads", -k) };
                format!("video {how} the data by {n} step{}", if n == 1 { "" } else { "s" })
            }
        }
    }

    fn apply(&self, c: &mut SourceConfig) {
        match self {
            Fix::Convention(name) => c.camera.get_or_insert_default().convention = *name,
            Fix::InvertExtrinsic => {
                let e = c.extrinsic.get_or_insert_default();
                e.invert = !e.invert;
            }
            Fix::SwapQuatOrder => {
                let e = c.extrinsic.get_or_insert_default();
                std::mem::swap(&mut e.quat_xyzw, &mut e.quat_wxyz);
            }
            Fix::ExtrinsicEuler { axes, extrinsic } => {
                c.extrinsic.get_or_insert_default().euler =
                    Some(EulerConfig { axes: axes.clone(), extrinsic: *extrinsic });
            }
            Fix::Unit(u) => c.position_unit = Some(*u),
            Fix::ScaleIntrinsics(s) => {
                let camera = c.camera.get_or_insert_default();
                camera.intrinsics_scale = Some(camera.intrinsics_scale.unwrap_or(1.0) * s);
            }
            Fix::CentrePrincipalPoint { cx, cy } => {
                let camera = c.camera.get_or_insert_default();
                (camera.cx, camera.cy) = (Some(*cx), Some(*cy));
            }
            Fix::FrameOffset(k) => {
                let camera = c.camera.get_or_insert_default();
                camera.frame_offset = Some(camera.frame_offset.unwrap_or(0) + k);
            }
        }
    }
}

/// One reading of the source and what it scored.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Empty: the config as it is.
    pub fixes: Vec<Fix>,
    /// The source config with the fixes applied.
    pub config: SourceConfig,
    pub evidence: Evidence,
    /// `evidence.score()` less [`FIX_COST`] per fix: what the ranking sorts by.
    pub rank: f64,
}

impl Candidate {
    pub fn is_no_change(&self) -> bool {
        self.fixes.is_empty()
    }

    /// "no change", or the fixes in words.
    pub fn describe(&self) -> String {
        if self.fixes.is_empty() {
            return "no change".into();
        }
        self.fixes.iter().map(Fix::describe).collect::<Vec<_>>().join("; ")
    }

    /// The config keys this candidate changes against `current`, in words.
    pub fn edits(&self, current: &SourceConfig) -> Vec<String> {
        crate::document::source_edits(current, &self.config).iter().map(crate::KeyEdit::display).collect()
    }
}

/// The doctor's answer for one source.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnosis {
    pub source: usize,
    /// Positions of the episodes read.
    pub episodes: Vec<usize>,
    /// Best first, at most [`LISTED`]; the first is the doctor's answer.
    pub candidates: Vec<Candidate>,
    /// Readings scored (geometric plus offset variants).
    pub evaluated: usize,
    pub frames_decoded: usize,
    /// Share of the source's episodes the `projection` rule rejects now.
    pub projection_failing: f64,
    /// What limited the search (no frames, no layout, unreadable episodes).
    pub notes: Vec<String>,
}

impl Diagnosis {
    pub fn best(&self) -> Option<&Candidate> {
        self.candidates.first()
    }
}

/// An episode read once, and its frames by row as they are decoded.
struct Sampled {
    loaded: LoadedEpisode,
    /// Sample steps `t` (motion between rows `t` and `t + gap`).
    steps: Vec<usize>,
    /// Rows the offset search can ask for, and those decoded (grey).
    wanted: Vec<usize>,
    frames: BTreeMap<usize, Grey>,
}

/// Projected pixel positions per step and arm under one reading (`None`: invalid).
type Trail = Vec<[Option<(f64, f64)>; 2]>;

/// Where the doctor's frames come from: the picture of `camera` at `row` of an episode of
/// `source` (a copy of the source without frame offset, so rows are rows), `Ok(None)` while
/// it is still being decoded (the browser's decoder answers later).
pub type FrameSource<'a> = dyn FnMut(&Source, &LoadedEpisode, &str, usize) -> Result<Option<acego_loaders::frames::RgbImage>, String>
    + 'a;

/// A diagnosis under way: the episodes read, their frames arriving (all at once natively,
/// over several UI frames in the browser), then [`DoctorJob::finish`] scores.
pub struct DoctorJob {
    source: usize,
    positions: Vec<usize>,
    sampled: Vec<Sampled>,
    gap: usize,
    /// The source without frame offset, for frames by row.
    frame_source: Source,
    camera: Option<String>,
    notes: Vec<String>,
}

impl std::fmt::Debug for DoctorJob {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DoctorJob")
            .field("source", &self.source)
            .field("pending", &self.pending())
            .finish_non_exhaustive()
    }
}

impl Session {
    /// Diagnose source `s`'s projection (see the module docs for the search and its bounds),
    /// decoding frames natively.
    pub fn doctor_projection(&self, s: usize) -> Result<Diagnosis, String> {
        let mut job = self.doctor_job(s)?;
        let mut reader = FrameReader::new();
        job.fetch_frames(usize::MAX, &mut |source, ep, camera, row| {
            reader.frame(source, ep, camera, row).map(|f| Some(f.image)).map_err(|e| e.to_string())
        });
        Ok(job.finish(self))
    }

    /// Start diagnosing source `s`: read its sampled episodes.
    pub fn doctor_job(&self, s: usize) -> Result<DoctorJob, String> {
        let source = self.mixture().sources.get(s).ok_or_else(|| format!("no source {s}"))?;
        let name = &source.config.name;
        let ds = source.dataset.as_ref().map_err(|e| format!("source `{name}`: {e}"))?;
        source.layout.as_ref().ok_or_else(|| format!("source `{name}` has no action layout"))?;
        let camera = source.camera.as_ref().ok_or_else(|| format!("source `{name}` has no camera model"))?;
        let mut notes = Vec::new();
        let n = ds.episodes.len();
        let k = EPISODES.min(n);
        let mut positions: Vec<usize> = (0..k).map(|i| i * (n - 1) / (k - 1).max(1)).collect();
        positions.dedup();
        let gap = ((ds.fps() / GAP_PER_S).round() as usize).max(1);
        let have_frames = !camera.key.is_empty() && ds.info.feature(&camera.key).is_some();
        let mut sampled = Vec::new();
        for &p in &positions {
            let meta = ds.episodes[p].clone();
            match ds.read_episode(p, None) {
                Ok(columns) => {
                    let steps = sample_steps(columns.len, gap);
                    let wanted = if have_frames {
                        wanted_rows(&steps, gap, camera.frame_offset, columns.len)
                    } else {
                        Vec::new()
                    };
                    let loaded = LoadedEpisode { meta, columns, actions: None, camera: None };
                    sampled.push(Sampled { loaded, steps, wanted, frames: BTreeMap::new() });
                }
                Err(e) => notes.push(format!("episode {}: {e}", meta.episode_index)),
            }
        }
        if sampled.is_empty() {
            return Err(format!("source `{name}`: none of its episodes could be read"));
        }
        if !have_frames {
            notes.push("no camera frames: ranked on the trajectories alone".into());
        }
        Ok(DoctorJob {
            source: s,
            positions,
            sampled,
            gap,
            frame_source: frame_source(source),
            camera: have_frames.then(|| camera.key.clone()),
            notes,
        })
    }
}

impl DoctorJob {
    /// Frames still to decode.
    pub fn pending(&self) -> usize {
        self.sampled.iter().map(|e| e.wanted.len() - e.frames.len()).sum()
    }

    /// Frames to decode in all.
    pub fn wanted(&self) -> usize {
        self.sampled.iter().map(|e| e.wanted.len()).sum()
    }

    /// Ask `frames` for up to `budget` missing frames; a frame that cannot be had drops the
    /// episode's remaining ones (with a note), so the job always comes to an end.
    pub fn fetch_frames(&mut self, budget: usize, frames: &mut FrameSource<'_>) {
        let Some(camera) = self.camera.clone() else { return };
        let mut asked = 0;
        for ep in &mut self.sampled {
            let missing: Vec<usize> =
                ep.wanted.iter().copied().filter(|r| !ep.frames.contains_key(r)).collect();
            for r in missing {
                if asked >= budget {
                    return;
                }
                asked += 1;
                match frames(&self.frame_source, &ep.loaded, &camera, r) {
                    Ok(Some(f)) => {
                        ep.frames.insert(r, Grey::from_rgb(f.width as usize, f.height as usize, &f.rgb));
                    }
                    Ok(None) => return,
                    Err(e) => {
                        self.notes.push(format!("episode {}: {e}", ep.loaded.meta.episode_index));
                        ep.wanted.retain(|w| ep.frames.contains_key(w));
                        break;
                    }
                }
            }
        }
    }

    /// Score every reading on what has arrived (see the module docs).
    pub fn finish(&self, session: &Session) -> Diagnosis {
        let s = self.source;
        let source = &session.mixture().sources[s];
        let layout = source.layout.as_ref().map_or(LayoutName::HandPose, |l| l.name);
        let sampled = &self.sampled;
        // Stage 1: every geometric reading, on the trajectories alone.
        let mut scored: Vec<(Vec<Fix>, SourceConfig, Tally, Vec<Trail>)> = Vec::new();
        for fixes in geometric_fixes(source, layout, sampled) {
            let mut config = source.config.clone();
            fixes.iter().for_each(|f| f.apply(&mut config));
            let Some((tally, trails)) = evaluate(source, &config, sampled) else { continue };
            scored.push((fixes, config, tally, trails));
        }
        let mut evaluated = scored.len();
        let rank_of = |e: &Evidence, fixes: usize| e.score() - FIX_COST * fixes as f64;
        scored.sort_by(|a, b| {
            let (ea, eb) = (Evidence::of(&a.2, None), Evidence::of(&b.2, None));
            rank_of(&eb, b.0.len()).total_cmp(&rank_of(&ea, a.0.len()))
        });

        // Stage 2: frame offsets for the best readings, judged by the image motion.
        let offset0 = source.camera.as_ref().map_or(0, |c| c.frame_offset);
        let have_frames = sampled.iter().any(|e| !e.frames.is_empty());
        let mut candidates = Vec::new();
        for (i, (fixes, config, tally, trails)) in scored.iter().enumerate() {
            let offsets: Vec<i32> = if have_frames && i < MOTION_CANDIDATES {
                (-MAX_OFFSET..=MAX_OFFSET).collect()
            } else {
                vec![0]
            };
            for k in offsets {
                let motion =
                    have_frames.then(|| motion_of(sampled, trails, self.gap, offset0 + k).unwrap_or(0.5));
                let mut fixes = fixes.clone();
                let mut config = config.clone();
                if k != 0 {
                    let fix = Fix::FrameOffset(k);
                    fix.apply(&mut config);
                    fixes.push(fix);
                    evaluated += 1;
                }
                let evidence = Evidence::of(tally, motion);
                let rank = rank_of(&evidence, fixes.len());
                candidates.push(Candidate { fixes, config, evidence, rank });
            }
        }
        // Stable: equal ranks keep the enumeration order (fewer and earlier fixes first).
        candidates.sort_by(|a, b| b.rank.total_cmp(&a.rank));
        candidates.truncate(LISTED);

        let rows: Vec<usize> = session.episodes().iter().filter(|e| e.source == s).map(|e| e.row).collect();
        let failing = rows.iter().filter(|&&r| session.evaluation().rows[r].fired(Rule::Projection)).count();
        Diagnosis {
            source: s,
            episodes: self.positions.clone(),
            candidates,
            evaluated,
            frames_decoded: sampled.iter().map(|e| e.frames.len()).sum(),
            projection_failing: failing as f64 / rows.len().max(1) as f64,
            notes: self.notes.clone(),
        }
    }
}

/// Every row the offset search can ask for around the sample steps.
fn wanted_rows(steps: &[usize], gap: usize, offset0: i32, len: usize) -> Vec<usize> {
    let mut rows = std::collections::BTreeSet::new();
    for &t in steps {
        for k in -MAX_OFFSET..=MAX_OFFSET {
            for base in [t, t + gap] {
                let r = base as i64 + i64::from(offset0 + k);
                if (0..len as i64).contains(&r) {
                    rows.insert(r as usize);
                }
            }
        }
    }
    rows.into_iter().collect()
}

/// `SAMPLES` steps spread over an episode, leaving room for the offsets and the gap.
fn sample_steps(len: usize, gap: usize) -> Vec<usize> {
    let margin = MAX_OFFSET as usize;
    let (lo, hi) = (margin, len.saturating_sub(gap + margin + 1));
    if hi <= lo {
        return Vec::new();
    }
    let mut v: Vec<usize> = (0..SAMPLES).map(|i| lo + i * (hi - lo) / (SAMPLES - 1)).collect();
    v.dedup();
    v
}

/// The alternatives of every dimension the source's config and layout make meaningful, as
/// their product (the config as it is comes first).
fn geometric_fixes(source: &Source, layout: LayoutName, sampled: &[Sampled]) -> Vec<Vec<Fix>> {
    let c = &source.config;
    let mut dims: Vec<Vec<Fix>> = Vec::new();
    let convention = c.camera.as_ref().map(|k| k.convention).unwrap_or_default();
    dims.push(ConventionName::ALL.into_iter().filter(|n| *n != convention).map(Fix::Convention).collect());
    let extrinsic = c.extrinsic.clone().unwrap_or_default();
    if layout == LayoutName::EefPose {
        dims.push(vec![Fix::InvertExtrinsic]);
        if extrinsic.quat_xyzw.is_some() || extrinsic.quat_wxyz.is_some() {
            dims.push(vec![Fix::SwapQuatOrder]);
        }
        if let Some(rpy) = extrinsic.rpy {
            dims.push(euler_alternatives(rpy, extrinsic.euler.as_ref()));
        }
    }
    let unit = c.position_unit.unwrap_or_default();
    dims.push(PositionUnit::ALL.into_iter().filter(|u| *u != unit).map(Fix::Unit).collect());
    let mut scales = vec![0.5, 2.0];
    let decoded = decoded_scale(source, sampled);
    if let Some(r) = decoded.filter(|r| scales.iter().all(|s| (s - r).abs() > 1e-3)) {
        scales.push(r);
    }
    dims.push(scales.into_iter().map(Fix::ScaleIntrinsics).collect());
    if let Some(k) = source.camera.as_ref().and_then(|k| k.intrinsics)
        && k.width > 0.0
        && ((k.cx - k.width / 2.0).abs() > 2.0 || (k.cy - k.height / 2.0).abs() > 2.0)
    {
        dims.push(vec![Fix::CentrePrincipalPoint { cx: k.width / 2.0, cy: k.height / 2.0 }]);
    }
    let mut product: Vec<Vec<Fix>> = vec![Vec::new()];
    for dim in dims {
        let mut next = Vec::with_capacity(product.len() * (dim.len() + 1));
        for base in &product {
            next.push(base.clone());
            for fix in &dim {
                let mut v = base.clone();
                v.push(fix.clone());
                next.push(v);
            }
        }
        product = next;
    }
    product.sort_by_key(Vec::len);
    product
}

/// The Euler conventions that turn `rpy` into a rotation other than the configured one's.
fn euler_alternatives(rpy: [f64; 3], configured: Option<&EulerConfig>) -> Vec<Fix> {
    let axis = |c: char| match c {
        'x' => Axis::X,
        'y' => Axis::Y,
        _ => Axis::Z,
    };
    let matrix = |axes: &str, extrinsic: bool| {
        let a: Vec<Axis> = axes.chars().map(axis).collect();
        EulerConvention { axes: [a[0], a[1], a[2]], extrinsic }.to_matrix(rpy)
    };
    let now = configured.map_or(("xyz".to_owned(), true), |e| (e.axes.to_lowercase(), e.extrinsic));
    let mut seen = vec![matrix(&now.0, now.1)];
    let mut out = Vec::new();
    for axes in ["xyz", "xzy", "yxz", "yzx", "zxy", "zyx"] {
        for extrinsic in [true, false] {
            let m = matrix(axes, extrinsic);
            if seen.iter().all(|s| (s - m).abs().max() > 1e-6) {
                seen.push(m);
                out.push(Fix::ExtrinsicEuler { axes: axes.into(), extrinsic });
            }
        }
    }
    out
}

/// Decoded image width over the width the intrinsics assume, when they differ (from the
/// first frame that arrived).
fn decoded_scale(source: &Source, sampled: &[Sampled]) -> Option<f64> {
    let ep = sampled.iter().find(|e| !e.frames.is_empty())?;
    let (_, model) =
        convert_columns(source.layout.as_ref(), source.camera.as_ref(), &ep.loaded.columns).ok()?;
    let assumed = model?.intrinsics.width;
    let width = ep.frames.values().next()?.width as f64;
    let r = width / assumed;
    (assumed > 0.0 && (r - 1.0).abs() > 1e-3).then_some(r)
}

/// The source with no frame offset, so frames come by row and the search adds its own.
fn frame_source(source: &Source) -> Source {
    let mut config = source.config.clone();
    if let Some(c) = config.camera.as_mut() {
        c.frame_offset = None;
    }
    source.reconfigured(config)
}

/// The trajectory tally and the projected trails of every sampled episode under `config`;
/// `None` when the reading does not convert or has no camera model.
fn evaluate(source: &Source, config: &SourceConfig, sampled: &[Sampled]) -> Option<(Tally, Vec<Trail>)> {
    let (layout, camera) = source.resolve_config(config);
    let mut tally = Tally::default();
    let mut trails = Vec::new();
    for ep in sampled {
        let (actions, model) = convert_columns(layout.as_ref(), camera.as_ref(), &ep.loaded.columns).ok()?;
        let (actions, model) = (actions?, model?);
        trails.push(trail(&actions.actions, &model, &mut tally));
    }
    Some((tally, trails))
}

fn trail(actions: &[UnifiedAction], model: &CameraModel, tally: &mut Tally) -> Trail {
    let mut out = vec![[None, None]; actions.len()];
    for arm in Arm::BOTH {
        let points: Vec<Option<Vector3<f64>>> = actions.iter().map(|a| a.active_position(arm)).collect();
        tally.add(&points, model);
        for (t, p) in points.iter().enumerate() {
            out[t][arm.index()] = p.map(|p| model.project(p)).filter(|q| q.valid).map(|q| (q.u, q.v));
        }
    }
    out
}

/// Block-matching agreement of a reading's trails with the frames at `offset`.
fn motion_of(sampled: &[Sampled], trails: &[Trail], gap: usize, offset: i32) -> Option<f64> {
    let mut agreements = Vec::new();
    for (ep, trail) in sampled.iter().zip(trails) {
        let frame = |t: usize| {
            let r = t as i64 + i64::from(offset);
            usize::try_from(r).ok().and_then(|r| ep.frames.get(&r))
        };
        for &t in &ep.steps {
            let (Some(before), Some(after)) = (frame(t), frame(t + gap)) else { continue };
            for arm in 0..2 {
                let (Some(a), Some(b)) = (trail[t][arm], trail.get(t + gap).and_then(|x| x[arm])) else {
                    continue;
                };
                agreements.extend(motion_agreement(before, after, a, b));
            }
        }
    }
    motion_score(&agreements)
}

impl Diagnosis {
    /// The diagnosis as the CLI's `--json`, the report and the web build publish it.
    pub fn to_json(&self, session: &Session) -> serde_json::Value {
        let current = &session.mixture().sources[self.source].config;
        let num = |v: f64| serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, Into::into);
        let candidates: Vec<serde_json::Value> = self
            .candidates
            .iter()
            .map(|c| {
                let e = &c.evidence;
                serde_json::json!({
                    "change": c.describe(),
                    "fixes": c.fixes.iter().map(Fix::describe).collect::<Vec<_>>(),
                    "edits": c.edits(current),
                    "rank": num(c.rank),
                    "score": num(e.score()),
                    "in_image": num(e.in_image),
                    "plausible_depth": num(e.plausible_depth),
                    "smooth": num(e.smooth),
                    "moving": num(e.moving),
                    "motion": e.motion.map_or(serde_json::Value::Null, num),
                })
            })
            .collect();
        serde_json::json!({
            "source": session.source_name(self.source),
            "projection_failing": num(self.projection_failing),
            "episodes": self.episodes,
            "evaluated": self.evaluated,
            "frames_decoded": self.frames_decoded,
            "notes": self.notes,
            "candidates": candidates,
        })
    }
}

/// One episode whose video windows disagree with its metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowFinding {
    pub episode: crate::EpisodeRef,
    pub episode_index: u32,
    /// The worst disagreement (frames).
    pub frames: f64,
    /// Per camera, what was found.
    pub what: String,
}

impl WindowFinding {
    /// The finding as the CLI's `--json` and the report's `doctor.json` publish it.
    pub fn to_json(&self, session: &Session) -> serde_json::Value {
        serde_json::json!({
            "source": session.source_name(self.episode.source),
            "episode_index": self.episode_index,
            "frames": self.frames,
            "found": self.what,
        })
    }
}

impl Session {
    /// The episodes `sync.window` fires on, in table order, with what it found.
    pub fn window_findings(&self) -> Vec<WindowFinding> {
        let table = self.table();
        self.episodes()
            .iter()
            .filter(|e| self.evaluation().rows[e.row].fired(Rule::SyncWindow))
            .map(|e| WindowFinding {
                episode: *e,
                episode_index: table.episode_index[e.row],
                frames: table.window_error_frames[e.row],
                what: table.detail(e.row, Rule::SyncWindow).unwrap_or_default().to_owned(),
            })
            .collect()
    }
}

impl Session {
    /// Where an episode of source `s` projects under another config of the source (a
    /// doctor's candidate), per arm and step; `None` when that reading does not convert.
    pub fn projections_under(
        &self,
        s: usize,
        config: &SourceConfig,
        loaded: &LoadedEpisode,
    ) -> Option<[Vec<acego_core::camera::Projection>; 2]> {
        let (layout, camera) = self.mixture().sources.get(s)?.resolve_config(config);
        let (actions, model) = convert_columns(layout.as_ref(), camera.as_ref(), &loaded.columns).ok()?;
        let (actions, model) = (actions?, model?);
        Some(Arm::BOTH.map(|arm| {
            let points: Vec<Option<Vector3<f64>>> =
                actions.actions.iter().map(|a| a.active_position(arm)).collect();
            model.project_trajectory(&points)
        }))
    }
}
