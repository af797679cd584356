//! An opened mixture: its config, the robot registry and one [`Source`] per `[[source]]`,
//! each with its dataset (or the error that kept it from opening), layout and camera.
//! A bare LeRobot folder opens as a mixture of one source with the layout auto-detected.

use std::sync::Arc;

use acego_core::camera::{CameraModel, Distortion, Intrinsics};

use crate::bytes_source::{ByteSource, is_absolute, join, parent};
use crate::columns::EpisodeColumns;
use crate::config::{
    CameraConfig, DistortionModel, KeyPart, MixtureConfig, SourceConfig, SourceKind, at_key, key_line,
};
use crate::error::LoadError;
use crate::layout::{self, EpisodeActions, Layout};
use crate::lerobot::{Dataset, EpisodeMeta};
use crate::robot::Registry;

/// A mixture of sources.
#[derive(Debug, Clone)]
pub struct Mixture {
    pub config: MixtureConfig,
    /// Where the config lives in `files` (`None` for a bare folder).
    pub config_path: Option<String>,
    /// The config file's text as read (edits are saved into it, keeping its comments).
    pub config_text: Option<String>,
    /// Files, rooted at the config file's folder (or the bare dataset folder).
    pub files: Arc<dyn ByteSource>,
    pub registry: Registry,
    pub sources: Vec<Source>,
}

/// One source of a mixture.
#[derive(Debug, Clone)]
pub struct Source {
    pub config: SourceConfig,
    /// The dataset, or why it could not be opened (the rest of the mixture still works).
    pub dataset: Result<Dataset, LoadError>,
    /// `None` when the columns match no layout: cameras, raw columns and the
    /// layout-independent rules still work.
    pub layout: Option<Layout>,
    pub camera: Option<SourceCamera>,
    /// What the user should know (no layout, missing intrinsics, config problems).
    pub notices: Vec<String>,
}

/// The camera stream trajectories are drawn on.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceCamera {
    pub key: String,
    /// (width, height) in pixels, from the feature shape or the config.
    pub image_size: Option<(f64, f64)>,
    /// Static intrinsics from the config; per-episode ones come from a column.
    pub intrinsics: Option<Intrinsics>,
    pub intrinsics_column: Option<String>,
    pub distortion: Distortion,
    /// `camera.intrinsics_scale` (1 when not set).
    pub intrinsics_scale: f64,
    /// `camera.frame_offset`: step t shows the frame of row t + this.
    pub frame_offset: i32,
}

impl SourceCamera {
    /// The model for an episode: static intrinsics, else the episode's own.
    pub fn model(&self, episode: Option<Intrinsics>) -> Option<CameraModel> {
        let mut k = self.intrinsics.or(episode)?.scaled(self.intrinsics_scale);
        if let Some((w, h)) = self.image_size
            && (k.width <= 0.0 || k.height <= 0.0)
        {
            (k.width, k.height) = (w, h);
        }
        Some(CameraModel { intrinsics: k, distortion: self.distortion })
    }
}

/// An episode read and converted.
#[derive(Debug, Clone)]
pub struct LoadedEpisode {
    pub meta: EpisodeMeta,
    pub columns: EpisodeColumns,
    /// `None` for sources without a layout.
    pub actions: Option<EpisodeActions>,
    pub camera: Option<CameraModel>,
}

/// What to open in a tree of files nobody described (a dropped zip or folder).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EntryPoint {
    /// A mixture TOML at this path.
    Config(String),
    /// A bare LeRobot folder (`root` holds `meta/info.json`), shown as source `name`.
    Folder { root: String, name: String },
}

/// The shallowest mixture TOML outside any dataset, else the shallowest LeRobot folder
/// (named after its folder, or `fallback_name` at the top).
pub fn find_entry_point<'a>(paths: impl Iterator<Item = &'a str>, fallback_name: &str) -> Option<EntryPoint> {
    let paths: Vec<&str> = paths.collect();
    let depth = |p: &str| p.matches('/').count();
    let datasets: Vec<&str> = paths
        .iter()
        .filter_map(|p| p.strip_suffix("meta/info.json"))
        .map(|r| r.trim_end_matches('/'))
        .collect();
    let inside_dataset = |p: &str| datasets.iter().any(|d| d.is_empty() || p.starts_with(&format!("{d}/")));
    let config = paths.iter().filter(|p| p.ends_with(".toml") && !inside_dataset(p)).min_by_key(|p| depth(p));
    if let Some(c) = config {
        return Some(EntryPoint::Config((*c).to_owned()));
    }
    let root = datasets.into_iter().min_by_key(|r| (depth(r), r.len()))?;
    let name = root.rsplit('/').next().filter(|n| !n.is_empty()).unwrap_or(fallback_name).to_owned();
    Some(EntryPoint::Folder { root: root.to_owned(), name })
}

impl Mixture {
    /// Open what an [`EntryPoint`] names.
    pub fn open_entry(files: Arc<dyn ByteSource>, entry: &EntryPoint) -> Result<Self, LoadError> {
        match entry {
            EntryPoint::Config(path) => Self::open_config(files, path),
            EntryPoint::Folder { root, name } => Self::open_folder(files, root, name),
        }
    }

    /// Open a mixture TOML at `config_path` inside `files`.
    pub fn open_config(files: Arc<dyn ByteSource>, config_path: &str) -> Result<Self, LoadError> {
        let file = files.describe(config_path);
        let bytes = files.read_all(config_path)?;
        let text = String::from_utf8(bytes).map_err(|e| LoadError::file(&file, format!("not UTF-8: {e}")))?;
        let config = MixtureConfig::parse(&file, &text)?;
        let base = parent(config_path).to_owned();
        let key =
            |parts: &[&str]| -> Vec<KeyPart> { parts.iter().map(|p| KeyPart::Key((*p).into())).collect() };
        if config.sources.is_empty() {
            return Err(at_key(
                &file,
                &text,
                &key(&["source"]),
                "no [[source]]: a mixture needs at least one",
            ));
        }
        // Robot files resolve against the mixture's folder like sources do: refuse what escapes.
        for (name, entry) in &config.robots {
            let paths = std::iter::once(("urdf", &entry.urdf))
                .chain(entry.package_roots.iter().map(|r| ("package_roots", r)));
            for (field, path) in paths {
                if let (false, Err(e)) = (is_absolute(path), join(&base, path)) {
                    return Err(at_key(&file, &text, &key(&["robots", name, field]), outside(path, &e)));
                }
            }
        }
        let registry = Registry::new_in_file(&file, config.robots.clone())?;
        let mut sources = Vec::new();
        for (i, sc) in config.sources.iter().enumerate() {
            let source_key = |field: &str| {
                vec![KeyPart::Key("source".into()), KeyPart::Index(i), KeyPart::Key(field.into())]
            };
            let path_error = |why: String| {
                Source::with_dataset(Err(at_key(&file, &text, &source_key("path"), why)), sc.clone())
            };
            let mut source = if !is_absolute(&sc.path) {
                match join(&base, &sc.path) {
                    Ok(root) => Source::open(files.clone(), &root, sc.clone()),
                    Err(e) => path_error(outside(&sc.path, &e)),
                }
            } else if let Some(tree) = files.absolute(&sc.path) {
                Source::open(tree, "", sc.clone())
            } else {
                path_error(
                    "an absolute path works only in a mixture file on disk; make it relative to the file"
                        .into(),
                )
            };
            // A folder that is not there (or not a dataset) is the mixture's `path` being wrong.
            if let Err(e @ LoadError::Bytes(_)) = &source.dataset {
                let why = format!("`{}` does not open as a LeRobot dataset: {e}", sc.path);
                source.dataset = Err(at_key(&file, &text, &source_key("path"), why));
            }
            if let Some(id) = &sc.robot
                && registry.lookup(id).is_none()
            {
                // A notice, not an error: a bare dataset's robot_type names a robot nobody
                // registered, and its episodes still audit without a morphology.
                let at =
                    key_line(&text, &source_key("robot")).map(|l| format!(" (line {l})")).unwrap_or_default();
                source.notices.push(format!("source `{}`: robot `{id}` is not in [robots]{at}", sc.name));
            }
            sources.push(source);
        }
        Ok(Self {
            config,
            config_path: Some(config_path.to_owned()),
            config_text: Some(text),
            files,
            registry,
            sources,
        })
    }

    /// Open a bare LeRobot folder (`root` inside `files`) as a one-source mixture.
    pub fn open_folder(files: Arc<dyn ByteSource>, root: &str, name: &str) -> Result<Self, LoadError> {
        let dataset = Dataset::open(files.clone(), root)?;
        let detected = layout::detect_layout(&dataset.info);
        let kind = if detected == Some(crate::config::LayoutName::HandPose) {
            SourceKind::HumanVideo
        } else {
            SourceKind::Robot
        };
        let sc = SourceConfig {
            name: name.to_owned(),
            kind,
            path: root.to_owned(),
            layout: detected,
            weight: 1.0,
            robot: dataset.info.robot_type.clone(),
            camera: None,
            columns: Default::default(),
            orientation: None,
            euler: None,
            extrinsic: None,
            gripper: None,
            hand: None,
            w_data: None,
            task_cluster_column: None,
            position_unit: None,
        };
        let source = Source::with_dataset(Ok(dataset), sc);
        let config = MixtureConfig { sources: vec![source.config.clone()], ..Default::default() };
        Ok(Self {
            config,
            config_path: None,
            config_text: None,
            files,
            registry: Registry::default(),
            sources: vec![source],
        })
    }

    pub fn source(&self, name: &str) -> Option<&Source> {
        self.sources.iter().find(|s| s.config.name == name)
    }
}

impl Source {
    /// Open a source's dataset; a failure is kept in `dataset`, not returned.
    pub fn open(files: Arc<dyn ByteSource>, root: &str, config: SourceConfig) -> Self {
        Self::with_dataset(Dataset::open(files, root), config)
    }

    fn with_dataset(dataset: Result<Dataset, LoadError>, config: SourceConfig) -> Self {
        let mut notices = Vec::new();
        let (mut layout, mut camera) = (None, None);
        if let Ok(ds) = &dataset {
            notices.extend(ds.problems.iter().map(ToString::to_string));
            (layout, camera) = resolve(ds, &config, &mut notices);
        }
        Self { config, dataset, layout, camera, notices }
    }

    pub fn kind(&self) -> SourceKind {
        self.config.kind
    }

    /// The same dataset under another source config (layout and camera resolved again).
    pub fn reconfigured(&self, config: SourceConfig) -> Self {
        Self::with_dataset(self.dataset.clone(), config)
    }

    /// The layout and camera another config of this source would give (`None`s when the
    /// dataset did not open), without copying the dataset.
    pub fn resolve_config(&self, config: &SourceConfig) -> (Option<Layout>, Option<SourceCamera>) {
        match &self.dataset {
            Ok(ds) => resolve(ds, config, &mut Vec::new()),
            Err(_) => (None, None),
        }
    }

    /// Read and convert the episode at `position` of the dataset's episode index.
    pub fn load_episode(&self, position: usize) -> Result<LoadedEpisode, LoadError> {
        let ds = self.dataset.as_ref().map_err(Clone::clone)?;
        let meta = ds.episodes.get(position).cloned().ok_or_else(|| {
            LoadError::file(ds.source().describe(ds.root()), format!("no episode at position {position}"))
        })?;
        let columns = ds.read_episode(position, None)?;
        self.convert(meta, columns)
    }

    /// Convert an episode's columns under this source's layout and camera.
    pub fn convert(&self, meta: EpisodeMeta, columns: EpisodeColumns) -> Result<LoadedEpisode, LoadError> {
        let (actions, camera) = convert_columns(self.layout.as_ref(), self.camera.as_ref(), &columns)
            .map_err(|(field, m)| {
                let file = self
                    .dataset
                    .as_ref()
                    .map_or_else(|_| meta.data_path.to_string(), |d| d.source().describe(&meta.data_path));
                LoadError::field(&file, field, m)
            })?;
        Ok(LoadedEpisode { meta, columns, actions, camera })
    }
}

/// An episode's unified actions under `layout` and the camera model `camera` gives it (static
/// intrinsics, else the episode's own); `Err((column, message))` as [`Layout::convert`].
pub fn convert_columns(
    layout: Option<&Layout>,
    camera: Option<&SourceCamera>,
    columns: &EpisodeColumns,
) -> Result<(Option<EpisodeActions>, Option<CameraModel>), (String, String)> {
    let actions = layout.map(|l| l.convert(columns)).transpose()?;
    let episode_intrinsics = camera
        .and_then(|c| c.intrinsics_column.as_deref())
        .and_then(|col| columns.numeric(col))
        .and_then(|(v, w)| (w == 6).then(|| Intrinsics::from_array(v[0..6].try_into().expect("width 6"))))
        .or_else(|| actions.as_ref().and_then(|a| a.intrinsics));
    Ok((actions, camera.and_then(|c| c.model(episode_intrinsics))))
}

/// A source config's layout and camera on an opened dataset; what the user should know goes
/// to `notices`.
fn resolve(
    ds: &Dataset,
    config: &SourceConfig,
    notices: &mut Vec<String>,
) -> (Option<Layout>, Option<SourceCamera>) {
    let mut layout = None;
    let name = config.layout.or_else(|| layout::detect_layout(&ds.info));
    match name.map(|n| Layout::resolve(n, config)) {
        Some(Ok(l)) => {
            if let Some(m) = l.missing_features(&ds.info) {
                notices.push(format!("source `{}`: {m}", config.name));
            }
            layout = Some(l);
        }
        Some(Err(m)) => notices.push(format!("source `{}`: {m}", config.name)),
        None => notices.push(layout::no_layout_notice(&config.name)),
    }
    let camera = resolve_camera(ds, config.camera.as_ref(), layout.as_ref(), &config.name, notices);
    (layout, camera)
}

fn resolve_camera(
    ds: &Dataset,
    config: Option<&CameraConfig>,
    layout: Option<&Layout>,
    source: &str,
    notices: &mut Vec<String>,
) -> Option<SourceCamera> {
    let default = CameraConfig::default();
    let c = config.unwrap_or(&default);
    let key = match &c.key {
        Some(k) => {
            if ds.info.feature(k).is_none_or(|f| !f.is_camera()) {
                let cameras: Vec<&str> = ds.info.cameras().map(|(k, _)| k).collect();
                let has = if cameras.is_empty() { "none".to_owned() } else { cameras.join(", ") };
                notices.push(format!(
                    "source `{source}`: camera.key `{k}` is not a camera feature of the dataset (its cameras: {has})"
                ));
            }
            k.clone()
        }
        // No camera stream: projections still work from configured intrinsics (no frames).
        None => match ds.info.cameras().next() {
            Some((k, _)) => k.to_owned(),
            None if c.fx.is_some() => String::new(),
            None => return None,
        },
    };
    let image_size = ds
        .info
        .feature(&key)
        .and_then(crate::lerobot::FeatureSpec::image_size)
        .map(|(h, w)| (f64::from(w), f64::from(h)))
        .or(c.width.zip(c.height));
    let intrinsics = match (c.fx, c.fy, c.cx, c.cy) {
        (Some(fx), Some(fy), Some(cx), Some(cy)) => {
            let (width, height) = image_size.unwrap_or((0.0, 0.0));
            Some(Intrinsics { fx, fy, cx, cy, width, height })
        }
        _ => None,
    };
    let layout_column =
        layout.and_then(|l| l.columns.get("camera")).filter(|col| ds.info.feature(col).is_some());
    let intrinsics_column = c.intrinsics_column.clone().or_else(|| layout_column.cloned());
    if layout.is_some() && intrinsics.is_none() && intrinsics_column.is_none() {
        notices.push(format!(
            "source `{source}`: no camera intrinsics; set `[source.camera]` fx, fy, cx, cy or intrinsics_column to project trajectories"
        ));
    }
    let distortion = match &c.distortion {
        None => Distortion::None,
        Some(d) => match (d.model, d.k.as_slice()) {
            (DistortionModel::BrownConrady, [k1, k2, p1, p2, k3]) => {
                Distortion::BrownConrady { k1: *k1, k2: *k2, p1: *p1, p2: *p2, k3: *k3 }
            }
            (DistortionModel::KannalaBrandt, [k1, k2, k3, k4]) => {
                Distortion::KannalaBrandt { k1: *k1, k2: *k2, k3: *k3, k4: *k4 }
            }
            (model, k) => {
                notices.push(format!(
                    "source `{source}`: camera.distortion.k has {} values, wrong for {model:?}",
                    k.len()
                ));
                Distortion::None
            }
        },
    };
    Some(SourceCamera {
        key,
        image_size,
        intrinsics,
        intrinsics_column,
        distortion,
        intrinsics_scale: c.intrinsics_scale.unwrap_or(1.0),
        frame_offset: c.frame_offset.unwrap_or(0),
    })
}

#[cfg(feature = "native")]
/// A folder that is no dataset (no `meta/info.json`) but holds mixture TOMLs or datasets:
/// the error says which to open instead of only that `info.json` is missing.
fn folder_hint(path: &std::path::Path, e: LoadError) -> LoadError {
    if path.join("meta/info.json").exists() {
        return e;
    }
    let mut tomls = Vec::new();
    let mut datasets = Vec::new();
    for entry in std::fs::read_dir(path).into_iter().flatten().flatten().take(10_000) {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.ends_with(".toml") && entry.path().is_file() {
            tomls.push(name);
        } else if entry.path().join("meta/info.json").is_file() {
            datasets.push(name);
        }
    }
    tomls.sort();
    datasets.sort();
    let shown = |names: &[String]| {
        let list: Vec<String> = names.iter().take(5).map(|n| path.join(n).display().to_string()).collect();
        list.join(", ") + if names.len() > 5 { ", …" } else { "" }
    };
    let hint = match (tomls.is_empty(), datasets.is_empty()) {
        (false, _) => format!("a folder of mixtures: open one of {}", shown(&tomls)),
        (true, false) => format!("a folder of datasets: open one of {}", shown(&datasets)),
        (true, true) => return e,
    };
    LoadError::file(path.display().to_string(), format!("not a LeRobot dataset (no meta/info.json); {hint}"))
}

/// Why a mixture's relative `path` cannot be used: one climbing above the mixture's folder
/// is refused (a mixture must not reach files its folder does not hold), with the way out.
fn outside(path: &str, e: &crate::bytes_source::ByteError) -> String {
    match e {
        crate::bytes_source::ByteError::Escapes { .. } => {
            format!("`{path}` climbs out of the mixture's folder; give an absolute path for files elsewhere")
        }
        e => format!("`{path}`: {e}"),
    }
}

/// Open what a user points at: a mixture TOML file, or a LeRobot folder (local files).
#[cfg(feature = "native")]
pub fn open_path(path: &std::path::Path) -> Result<Mixture, LoadError> {
    use crate::bytes_source::LocalSource;
    let shown = path.display().to_string();
    if path.is_dir() {
        let name =
            path.file_name().map_or_else(|| "dataset".to_owned(), |n| n.to_string_lossy().into_owned());
        return Mixture::open_folder(Arc::new(LocalSource::new(path)), "", &name)
            .map_err(|e| folder_hint(path, e));
    }
    if !path.exists() {
        return Err(LoadError::file(shown, "not found"));
    }
    let dir = path.parent().map_or_else(|| std::path::PathBuf::from("."), std::path::Path::to_path_buf);
    let file = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    Mixture::open_config(Arc::new(LocalSource::new(dir)), &file)
}
