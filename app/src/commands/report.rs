//! `acego-view --headless report [PATH] --out DIR`: the inspector's views rendered offscreen
//! (egui_kittest driving the same `acego-viewers` code, no window or display, drawn by wgpu
//! or, without an adapter, on the CPU: `--renderer`) into
//! a report folder: `index.html` (offline, sortable), PNGs, `summary.json`, the manifest
//! (JSONL + Parquet) and optionally SARIF. Written atomically; exit 0 / 1 / 2.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::process::ExitCode;
use std::rc::Rc;

use acego_core::qc::{Rule, Verdict};
use acego_loaders::frames::FrameReader;
use acego_loaders::manifest;
use acego_loaders::output::{TreeWriter, ensure_outside_sources};
use acego_loaders::scan::ScanOptions;
use acego_session::Alignment;
use acego_session::{Episode, EpisodeRef, Session, TOOL_VERSION};
use acego_viewers::compare_view;
use acego_viewers::episode_view::{self, ImageView};
use acego_viewers::scene3d::{OrbitCamera, Primitives};
use acego_viewers::{chunking_view, coverage_view, heatmap, qc_panel, texture};
use egui_kittest::Harness;
use image::RgbaImage;

use crate::cli::ReportArgs;
use crate::commands::qc::{check, gate, parse_fail_on};
use crate::render::Renderer;

/// Frames per contact sheet.
const SHEET_FRAMES: usize = 6;
const FRAME_SIZE: [f32; 2] = [400.0, 320.0];

/// The view being drawn by the offscreen harness.
type View<'a> = Box<dyn FnMut(&mut egui::Ui) + 'a>;

/// One offscreen egui + wgpu harness for the whole report (one device, not one per picture).
struct Offscreen<'a> {
    harness: Harness<'a, Option<View<'a>>>,
}

impl<'a> Offscreen<'a> {
    fn new(renderer: &Renderer) -> Self {
        let harness = renderer.harness(Harness::builder().with_size([900.0, 600.0])).build_ui_state(
            |ui, view: &mut Option<View<'a>>| {
                egui::CentralPanel::default().show(ui, |ui| {
                    if let Some(v) = view.as_mut() {
                        v(ui);
                    }
                });
            },
            None,
        );
        // Names come from the user's files: a character no bundled font has is drawn as a
        // box, never a panic (the test harness panics by default).
        harness.ctx.set_missing_glyph_policy(egui::epaint::text::MissingGlyphPolicy::Tofu);
        Self { harness }
    }

    /// Render one view at `size` points.
    fn render(&mut self, size: [f32; 2], view: impl FnMut(&mut egui::Ui) + 'a) -> Result<RgbaImage, String> {
        *self.harness.state_mut() = Some(Box::new(view));
        self.harness.set_size(egui::vec2(size[0], size[1]));
        self.harness.run();
        let image = self.harness.render().map_err(|e| format!("offscreen rendering failed: {e}"));
        *self.harness.state_mut() = None;
        image
    }
}

fn png(img: &RgbaImage) -> Vec<u8> {
    let mut out = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new(&mut out);
    image::ImageEncoder::write_image(
        encoder,
        img.as_raw(),
        img.width(),
        img.height(),
        image::ExtendedColorType::Rgba8,
    )
    .ok();
    out
}

/// Steps to show for an episode: where its rules fire (spike, NaN, off-image steps),
/// else evenly spaced.
fn sheet_steps(data: &Episode) -> Vec<usize> {
    let mut steps: Vec<usize> = data.markers().iter().map(|m| m.step).collect();
    steps.dedup();
    if steps.len() > SHEET_FRAMES {
        let stride = steps.len() as f64 / SHEET_FRAMES as f64;
        steps = (0..SHEET_FRAMES).map(|k| steps[(k as f64 * stride) as usize]).collect();
    }
    if steps.is_empty() {
        let len = data.len().max(1);
        steps = (0..SHEET_FRAMES).map(|k| k * (len - 1) / (SHEET_FRAMES - 1)).collect();
    }
    steps
}

/// The overlay view at each step, tiled 3 wide.
fn contact_sheet(
    off: &mut Offscreen<'_>,
    session: &Session,
    data: &Rc<Episode>,
    frames: &mut FrameReader,
) -> Result<RgbaImage, String> {
    let source = &session.mixture().sources[data.reference.source];
    let camera = data.overlay_camera();
    let mut tiles = Vec::new();
    for t in sheet_steps(data) {
        let frame = camera.and_then(|c| frames.frame(source, &data.loaded, c, t).ok());
        let image = frame.map(|f| {
            egui::ColorImage::from_rgb([f.image.width as usize, f.image.height as usize], &f.image.rgb)
        });
        let mut texture: Option<egui::TextureHandle> = None;
        let data = Rc::clone(data);
        let tile = off.render(FRAME_SIZE, move |ui| {
            if texture.is_none() {
                texture =
                    image.clone().map(|i| texture::load(ui.ctx(), "frame", i, egui::TextureOptions::LINEAR));
            }
            ui.label(format!("step {t}  (t = {:.2} s)", t as f64 / data.fps_hz));
            episode_view::show(ui, &data, t, texture.as_ref(), &mut ImageView::default());
        })?;
        tiles.push(tile);
    }
    let (w, h) = (FRAME_SIZE[0] as u32, FRAME_SIZE[1] as u32);
    let cols = 3u32;
    let rows = (tiles.len() as u32).div_ceil(cols);
    let mut sheet = RgbaImage::from_pixel(cols * w, rows * h, image::Rgba([20, 20, 20, 255]));
    for (k, tile) in tiles.iter().enumerate() {
        let (x, y) = ((k as u32 % cols) * w, (k as u32 / cols) * h);
        image::imageops::overlay(&mut sheet, tile, i64::from(x), i64::from(y));
    }
    Ok(sheet)
}

/// Phases of the compare strip.
const STRIP_PHASES: [f64; 3] = [0.2, 0.5, 0.8];

/// A flagged episode beside `partner` (its nearest kept episode of the same task), both at
/// the same phases φ: the compare view of the GUI, once per phase, side by side.
fn compare_strip<'a>(
    off: &mut Offscreen<'a>,
    session: &'a Session,
    flagged: &Rc<Episode>,
    partner: &Rc<Episode>,
    frames: &mut FrameReader,
) -> Result<RgbaImage, String> {
    let size = [620.0, 300.0];
    let mut tiles = Vec::new();
    for phase in STRIP_PHASES {
        let pair = [Rc::clone(flagged), Rc::clone(partner)];
        let images: Vec<Option<egui::ColorImage>> = pair
            .iter()
            .map(|ep| {
                let camera = ep.overlay_camera()?;
                let step = ep.pace().step_at(Alignment::Phase, phase);
                let source = &session.mixture().sources[ep.reference.source];
                let f = frames.frame(source, &ep.loaded, camera, step).ok()?;
                Some(egui::ColorImage::from_rgb(
                    [f.image.width as usize, f.image.height as usize],
                    &f.image.rgb,
                ))
            })
            .collect();
        let mut textures: Option<Vec<Option<egui::TextureHandle>>> = None;
        let tile = off.render(size, move |ui| {
            let t = textures.get_or_insert_with(|| {
                images
                    .iter()
                    .map(|i| {
                        i.clone().map(|i| texture::load(ui.ctx(), "compare", i, egui::TextureOptions::LINEAR))
                    })
                    .collect()
            });
            ui.label(format!("φ = {phase:.1}"));
            ui.columns(2, |cols| {
                for (k, (col, ep)) in cols.iter_mut().zip(&pair).enumerate() {
                    let shown = Some((&**ep, ep.pace().step_at(Alignment::Phase, phase)));
                    let texture = t[k].as_ref();
                    compare_view::camera_column(
                        col,
                        session,
                        k,
                        ep.reference,
                        shown,
                        texture,
                        &mut ImageView::default(),
                    );
                }
            });
        })?;
        tiles.push(tile);
    }
    let (w, h) = (size[0] as u32, size[1] as u32);
    let mut strip = RgbaImage::from_pixel(w * tiles.len() as u32, h, image::Rgba([20, 20, 20, 255]));
    for (k, tile) in tiles.iter().enumerate() {
        image::imageops::overlay(&mut strip, tile, i64::from(k as u32 * w), 0);
    }
    Ok(strip)
}

fn heatmap_png(off: &mut Offscreen<'_>, session: &Session, data: &Rc<Episode>) -> Result<RgbaImage, String> {
    let w_data =
        session.summary().sources[data.reference.source].reliability.as_ref().map_or([1.0; 2], |r| r.w_data);
    let params = session.mixture().config.reliability;
    let mut texture = None;
    let data = Rc::clone(data);
    off.render([900.0, 240.0], move |ui| heatmap::show(ui, &data, 0, &mut texture, w_data, &params))
}

/// Each robot source's URDF at the zero pose, rendered by the 3D view's renderer.
fn robot_renders(session: &Session, renderer: &Renderer) -> Vec<(String, Vec<u8>)> {
    let primitives = Primitives::default();
    let mut gpu_scene = None;
    (0..session.mixture().sources.len())
        .filter_map(|s| {
            let robot = session.robot(s)?.as_ref().ok()?;
            let (scene, _) = acego_viewers::scene3d::robot_scene(robot, &Default::default(), &primitives);
            let camera = OrbitCamera::framing(&scene, [0.0, 0.0, 1.0]);
            let img = renderer.scene(&mut gpu_scene, &scene, &camera, [640, 480])?;
            Some((format!("robot_{}.png", session.source_name(s)), png(&img)))
        })
        .collect()
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn num(v: f64) -> String {
    if v.is_finite() { format!("{v:.4}") } else { "—".to_owned() }
}

/// SARIF 2.1.0: one result per rule that fired on an episode, serialized as the session's
/// rows are read (at 50,000 episodes the document built as one value took ~600 MB). Keys in
/// sorted order, as a `serde_json::Value` writes them.
struct Sarif<'a>(&'a Session);

impl serde::Serialize for Sarif<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut doc = s.serialize_map(Some(3))?;
        doc.serialize_entry("$schema", "https://json.schemastore.org/sarif-2.1.0.json")?;
        doc.serialize_entry("runs", &[SarifRun(self.0)])?;
        doc.serialize_entry("version", "2.1.0")?;
        doc.end()
    }
}

struct SarifRun<'a>(&'a Session);

impl serde::Serialize for SarifRun<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let rules: Vec<serde_json::Value> = Rule::ALL
            .iter()
            .map(|r| serde_json::json!({"id": r.id(), "shortDescription": {"text": r.description()}}))
            .collect();
        let tool = serde_json::json!({"driver": {"name": "acego-view", "version": env!("CARGO_PKG_VERSION"), "rules": rules}});
        let mut run = s.serialize_map(Some(2))?;
        run.serialize_entry("results", &SarifResults(self.0))?;
        run.serialize_entry("tool", &tool)?;
        run.end()
    }
}

struct SarifResults<'a>(&'a Session);

impl serde::Serialize for SarifResults<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.0.manifest_rows().flat_map(|r| {
            r.reasons.iter().map(|reason| {
                serde_json::json!({
                    "ruleId": reason.rule,
                    "level": if r.verdict == "reject" { "error" } else { "warning" },
                    "message": {"text": format!("{} episode {}: {} (value {}, threshold {})", r.source, r.episode_index, reason.detail, num(reason.value), num(reason.threshold))},
                    "locations": [{"physicalLocation": {"artifactLocation": {"uri": format!("{}/episode/{}", r.source, r.episode_index)}}}],
                })
            }).collect::<Vec<_>>()
        }))
    }
}

pub fn run(args: &ReportArgs) -> anyhow::Result<ExitCode> {
    let fail_on = parse_fail_on(&args.fail_on)?;
    let path = crate::open::resolve(args.path.as_deref())?;
    let mixture = crate::open::open(Some(&path), args.config.as_deref())?;
    ensure_outside_sources(&mixture, &args.out)?;
    if let Some(sarif) = &args.sarif {
        ensure_outside_sources(&mixture, sarif)?;
    }
    let named = args.episodes.as_deref().map(|spec| super::EpisodeSpec::parse(spec, &mixture)).transpose()?;
    let options = ScanOptions { max_episodes: args.max_episodes, ..ScanOptions::default() };
    let session = check(mixture, &options, &args.stats, &path);
    // Files stream into a temporary folder swapped in at the end: memory stays bounded
    // however many episodes get pictures, and a failed run leaves the old report intact.
    let mut files = TreeWriter::new(&args.out)?;
    files.add_written("summary.json", |out| {
        Ok(serde_json::to_writer_pretty(out, &session.summary_document())?)
    })?;
    let config = session.config_json();
    // The manifest, the table of index.html and the SARIF read the session's rows one at a
    // time: none of them is held for every episode.
    files.add_written("manifest.jsonl", |out| {
        manifest::write_jsonl(out, &config, session.manifest_rows(), TOOL_VERSION)
    })?;
    files.add_written("manifest.parquet", |out| {
        manifest::write_parquet(out, &config, session.manifest_rows(), TOOL_VERSION)
    })?;
    // Per-mixture views.
    let renderer = Renderer::select(args.renderer).map_err(anyhow::Error::msg)?;
    let mut off = Offscreen::new(&renderer);
    let coverage =
        off.render([900.0, 480.0], |ui| coverage_view::show(ui, &session)).map_err(anyhow::Error::msg)?;
    files.add("coverage.png", &png(&coverage))?;
    let counts = off
        .render([700.0, 520.0], |ui| qc_panel::verdict_counts(ui, &session))
        .map_err(anyhow::Error::msg)?;
    files.add("qc_counts.png", &png(&counts))?;
    let chunks =
        off.render([900.0, 360.0], |ui| chunking_view::show(ui, &session)).map_err(anyhow::Error::msg)?;
    files.add("chunking.png", &png(&chunks))?;
    for (name, bytes) in robot_renders(&session, &renderer) {
        files.add(&name, &bytes)?;
    }
    let keep = |source: &str, index: u32| named.as_ref().is_none_or(|spec| spec.holds(source, index));
    let mut frames = FrameReader::new();
    let mut kept_samples: BTreeMap<usize, usize> = BTreeMap::new();
    // Pictures given per (source, rule), and which rows have them.
    let mut pages: BTreeMap<(usize, Rule), usize> = BTreeMap::new();
    let mut paged = vec![false; session.table().len()];
    let mut sections = String::new();
    let total = session.episodes().len();
    let mut matched = 0;
    let mut progress = crate::progress::Progress::new("rendering");
    for (k, e) in session.episodes().iter().copied().enumerate() {
        progress.update(k + 1, total);
        let name = session.source_name(e.source).to_owned();
        let index = session.table().episode_index[e.row];
        if !keep(&name, index) {
            continue;
        }
        matched += 1;
        // Reviewed and named episodes always; the first flagged ones per source and rule; a
        // few kept ones per source so reviewers see good data. Rendering is the report's
        // cost, so it is bounded however many episodes are flagged.
        if session.review_of(e.row).is_none() && args.episodes.is_none() {
            if session.verdict(&e) == Verdict::Keep {
                let n = kept_samples.entry(e.source).or_default();
                if *n >= args.kept_samples {
                    continue;
                }
                *n += 1;
            } else {
                let fired = session.fired(&e);
                let given = |r: &Rule| pages.get(&(e.source, *r)).copied().unwrap_or(0);
                if !fired.iter().any(|r| given(r) < args.pages_per_rule) {
                    continue;
                }
                for r in fired {
                    *pages.entry((e.source, r)).or_default() += 1;
                }
            }
        }
        paged[e.row] = true;
        let row = session.manifest_row(e.row);
        sections += &episode_section(&mut off, &session, e, &row, &mut frames, &mut files)?;
    }
    if let Some(spec) = args.episodes.as_deref().filter(|_| matched == 0) {
        eprintln!("warning: --episodes {spec}: no episode of the mixture matches");
    }
    let doctor = doctor_section(&mut off, &session, &mut frames, &mut files)?;
    let unpaged =
        session.manifest_rows().zip(&paged).filter(|(r, paged)| !**paged && r.verdict != "keep").count();
    if unpaged > 0 && args.episodes.is_none() {
        let what = if unpaged == 1 { "episode has" } else { "episodes have" };
        sections = format!(
            "<p>{unpaged} more flagged {what} no pictures (at most {} per source and rule: \
             <code>--pages-per-rule</code>); the table above and the manifest list them all.</p>{sections}",
            args.pages_per_rule
        );
    }
    files.add_written("index.html", |out| write_index_html(out, &session, &paged, &doctor, &sections))?;
    if let Some(path) = &args.sarif {
        acego_loaders::output::write_file_atomic_with(path, |out| {
            Ok(serde_json::to_writer_pretty(out, &Sarif(&session))?)
        })?;
    }
    files.finish()?;
    eprintln!("report: {}", args.out.join("index.html").display());
    Ok(gate(&session, &fail_on))
}

/// The PNGs and the HTML section of one episode (an error is shown in its place).
fn episode_section<'a>(
    off: &mut Offscreen<'a>,
    session: &'a Session,
    e: EpisodeRef,
    row: &manifest::ManifestRow,
    frames: &mut FrameReader,
    files: &mut TreeWriter,
) -> Result<String, acego_loaders::LoadError> {
    let stem = format!("episodes/{}_{:06}", row.source, row.episode_index);
    let mut html = format!(
        "<section id=\"{}\"><h3>{} episode {} — <span class=\"{}\">{}</span></h3>",
        esc(&stem),
        esc(&row.source),
        row.episode_index,
        row.verdict,
        row.verdict
    );
    let table = session.table();
    let task = table.tasks.get(table.task[e.row] as usize).cloned().unwrap_or_default();
    write!(html, "<p>“{}” · {:.1} s</p>", esc(&task), table.duration_s[e.row]).ok();
    html += &review_html(row);
    if !row.reasons.is_empty() {
        html += "<table><tr><th>rule</th><th>value</th><th>threshold</th><th>why</th></tr>";
        for r in &row.reasons {
            write!(
                html,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                r.rule,
                num(r.value),
                num(r.threshold),
                esc(&r.detail)
            )
            .ok();
        }
        html += "</table>";
    }
    match session.load_episode(e) {
        Err(err) => {
            write!(html, "<p class=\"error\">{}</p>", esc(&err.to_string())).ok();
        }
        Ok(data) => {
            let data = Rc::new(data);
            let sheet = contact_sheet(off, session, &data, frames);
            let heat = heatmap_png(off, session, &data);
            let mut images = vec![("sheet", sheet), ("heatmap", heat)];
            // A flagged episode is shown beside the kept episode it is best compared with.
            let partner = (session.verdict(&e) != Verdict::Keep)
                .then(|| session.nearest_kept_same_task(e))
                .flatten()
                .and_then(|p| session.load_episode(p).ok());
            if let Some(partner) = partner {
                let p = partner.reference;
                write!(
                    html,
                    "<p>compared with {} episode {} (kept, same task, nearest in the coverage plane), at φ = {}</p>",
                    esc(session.source_name(p.source)),
                    session.table().episode_index[p.row],
                    STRIP_PHASES.map(|f| f.to_string()).join(", ")
                )
                .ok();
                images.push(("compare", compare_strip(off, session, &data, &Rc::new(partner), frames)));
            }
            for (suffix, image) in images {
                match image {
                    Ok(img) => {
                        let file = format!("{stem}_{suffix}.png");
                        write!(html, "<img src=\"{}\" alt=\"{suffix}\">", esc(&file)).ok();
                        files.add(&file, &png(&img))?;
                    }
                    Err(err) => {
                        write!(html, "<p class=\"error\">{}</p>", esc(&err)).ok();
                    }
                }
            }
        }
    }
    Ok(html + "</section>\n")
}

/// The doctor: for each source the projection rule rejects episodes of, the best readings of
/// its calibration, drawn on its first rejected episode (`doctor_SOURCE.png`); every video
/// window off its metadata; all of it also as `doctor.json`.
fn doctor_section<'a>(
    off: &mut Offscreen<'a>,
    session: &'a Session,
    frames: &mut FrameReader,
    files: &mut TreeWriter,
) -> anyhow::Result<String> {
    let mut html = String::new();
    let mut diagnoses = Vec::new();
    let chosen = crate::commands::doctor::chosen_sources(session, &[], false)?;
    for &s in &chosen {
        let name = session.source_name(s).to_owned();
        let d = match session.doctor_projection(s) {
            Ok(d) => d,
            Err(e) => {
                write!(html, "<p class=\"error\">{}</p>", esc(&e)).ok();
                continue;
            }
        };
        let current = &session.mixture().sources[s].config;
        let answer = d.best().map_or_else(String::new, |c| {
            if c.is_no_change() {
                "no change (the episodes do not point to a calibration mistake)".into()
            } else {
                c.edits(current).join(", ")
            }
        });
        write!(
            html,
            "<h3>{}: projection rejects {:.0}% of episodes</h3><p>best reading: <b>{}</b> — {}</p><table><tr><th>rank</th><th>in image</th><th>depth</th><th>smooth</th><th>motion</th><th>reading</th></tr>",
            esc(&name),
            100.0 * d.projection_failing,
            esc(&d.best().map_or_else(String::new, acego_session::Candidate::describe)),
            esc(&answer)
        )
        .ok();
        for c in &d.candidates {
            let e = &c.evidence;
            write!(
                html,
                "<tr><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{:.3}</td><td>{}</td><td>{}</td></tr>",
                c.rank,
                e.in_image,
                e.plausible_depth,
                e.smooth,
                e.motion.map_or("—".into(), |m| format!("{m:.3}")),
                esc(&c.describe())
            )
            .ok();
        }
        html += "</table>";
        let shown = session
            .episodes()
            .iter()
            .copied()
            .find(|e| e.source == s && session.evaluation().rows[e.row].fired(Rule::Projection));
        if let Some(img) = shown.and_then(|e| doctor_png(off, session, &d, e, frames).ok()) {
            let file = format!("doctor_{name}.png");
            write!(html, "<img src=\"{}\" alt=\"doctor\">", esc(&file)).ok();
            files.add(&file, &png(&img))?;
        }
        diagnoses.push(d.to_json(session));
    }
    if diagnoses.is_empty() {
        write!(
            html,
            "<p>{}.</p>",
            esc(&crate::commands::doctor::nothing_to_diagnose(session, chosen.is_empty()))
        )
        .ok();
    }
    let windows = session.window_findings();
    if windows.is_empty() {
        html += "<p>Every video window matches its metadata (<code>sync.window</code>).</p>";
    } else {
        html += "<table><tr><th>source</th><th>episode</th><th>frames off</th><th>found</th></tr>";
        for f in &windows {
            write!(
                html,
                "<tr><td>{}</td><td>{}</td><td>{:.1}</td><td>{}</td></tr>",
                esc(session.source_name(f.episode.source)),
                f.episode_index,
                f.frames,
                esc(&f.what)
            )
            .ok();
        }
        html += "</table>";
    }
    let json = serde_json::json!({
        "projection": diagnoses,
        "windows": windows.iter().map(|f| f.to_json(session)).collect::<Vec<_>>(),
    });
    files.add("doctor.json", &serde_json::to_vec_pretty(&json)?)?;
    Ok(html)
}

/// The GUI's doctor panel for one episode, with the diagnosis already made.
fn doctor_png<'a>(
    off: &mut Offscreen<'a>,
    session: &'a Session,
    d: &acego_session::Diagnosis,
    e: EpisodeRef,
    frames: &mut FrameReader,
) -> Result<RgbaImage, String> {
    let ep = session.load_episode(e).map_err(|e| e.to_string())?;
    let step = ep.len() / 2;
    let source = &session.mixture().sources[e.source];
    let image = ep
        .overlay_camera()
        .and_then(|c| frames.frame(source, &ep.loaded, c, step).ok())
        .map(|f| egui::ColorImage::from_rgb([f.image.width as usize, f.image.height as usize], &f.image.rgb));
    let mut state = acego_viewers::doctor_view::DoctorState {
        diagnosis: Some(Ok(d.clone())),
        source: Some(d.source),
        ..Default::default()
    };
    let mut texture: Option<Option<egui::TextureHandle>> = None;
    off.render([1100.0, 520.0], move |ui| {
        let t = texture.get_or_insert_with(|| {
            image.clone().map(|i| texture::load(ui.ctx(), "doctor", i, egui::TextureOptions::LINEAR))
        });
        acego_viewers::doctor_view::show(ui, session, &mut state, &ep, step, t.as_ref());
    })
}

/// What the reviewers said of an episode: the label in force, a conflict, each reviewer's
/// label and note, the tags.
fn review_html(row: &manifest::ManifestRow) -> String {
    let Some(r) = &row.review else { return String::new() };
    let mut html = format!(
        "<p>review: <b class=\"{0}\">{0}</b>{1} (the verdict comes from the {2}; the rules said {3})</p><ul>",
        r.label.unwrap_or("cleared"),
        if r.conflict { " — <b class=\"reject\">reviewers disagree</b>" } else { "" },
        row.verdict_source,
        row.rule_verdict
    );
    for (who, label, note) in &r.reviewers {
        write!(
            html,
            "<li>{}: {}{}</li>",
            esc(who),
            label,
            if note.is_empty() { String::new() } else { format!(" — {}", esc(note)) }
        )
        .ok();
    }
    if !r.tags.is_empty() {
        write!(html, "<li>tags: {}</li>", esc(&r.tags.join(", "))).ok();
    }
    html + "</ul>"
}

fn robot_imgs(session: &Session) -> String {
    let mut out = String::new();
    for s in 0..session.mixture().sources.len() {
        let name = session.source_name(s);
        match session.robot(s) {
            Some(Ok(robot)) => {
                write!(
                    out,
                    "<h2>Robot of {0}: {1}</h2><img src=\"robot_{0}.png\" alt=\"{1}\">",
                    esc(name),
                    esc(&robot.name)
                )
                .ok();
            }
            Some(Err(e)) => {
                write!(out, "<p class=\"error\">robot of {}: {}</p>", esc(name), esc(e)).ok();
            }
            None => {}
        }
    }
    out
}

/// The report's page, its table written a row at a time. `paged[row]`: the episode has a
/// section (the table links it).
fn write_index_html(
    out: acego_loaders::output::Writer,
    session: &Session,
    paged: &[bool],
    doctor: &str,
    sections: &str,
) -> std::io::Result<()> {
    let mut cards = String::new();
    for (s, c) in session.counts().iter().enumerate() {
        let summary = &session.summary().sources[s];
        let share = summary
            .reliability
            .as_ref()
            .map_or("—".to_owned(), |r| format!("{:.1}%", 100.0 * r.signal_share));
        let per_rule: Vec<String> = Rule::ALL
            .iter()
            .filter(|r| c.per_rule[**r as usize] > 0)
            .map(|r| format!("{} {}", r.id(), c.per_rule[*r as usize]))
            .collect();
        write!(
            cards,
            "<div class=\"card\"><h3>{}</h3><p>{} · {} Hz · H_d {} · {} episodes · {:.3} h</p><p>kept {} · rejected {} · fix-up {} · signal share {}</p><p>{}</p></div>",
            esc(session.source_name(s)),
            if summary.is_robot { "robot" } else { "human_video" },
            summary.fps_hz,
            summary.horizon_steps,
            c.episodes,
            c.hours,
            c.kept,
            c.rejected,
            c.fixup,
            share,
            esc(&per_rule.join(", "))
        ).ok();
    }
    write!(
        out,
        r#"<!doctype html><html><head><meta charset="utf-8"><title>acego-view report</title><style>
body{{font-family:sans-serif;background:#16181c;color:#ddd;margin:24px}} a{{color:#7ab}}
.card{{display:inline-block;vertical-align:top;background:#22252b;padding:8px 16px;margin:4px;border-radius:6px}}
table{{border-collapse:collapse;margin:8px 0}} td,th{{border:1px solid #333;padding:3px 8px}} th{{cursor:pointer;background:#22252b}}
.keep{{color:#5b5}} .reject{{color:#e55}} .fixup{{color:#eb3}} .error{{color:#e55}} img{{max-width:100%;margin:4px 0;display:block}}
section{{border-top:1px solid #333;margin-top:16px}}
</style></head><body>
<h1>acego-view QC report</h1><p>{tool} · thresholds in <a href="summary.json">summary.json</a> · manifest <a href="manifest.jsonl">JSONL</a> / <a href="manifest.parquet">Parquet</a></p>
<h2>Sources</h2>{cards}
<h2>Coverage</h2><img src="coverage.png" alt="coverage">
<h2>Time-aligned chunking</h2><img src="chunking.png" alt="batch keys">
<h2>Verdicts</h2><img src="qc_counts.png" alt="verdict counts">
{robots}
<h2>Doctor</h2>{doctor}
<h2>Episodes</h2><p>Click a column to sort.</p>"#,
        tool = TOOL_VERSION,
        robots = robot_imgs(session),
    )?;
    out.write_all(
        b"<table id=\"episodes\"><thead><tr><th>source</th><th>episode</th><th>verdict</th><th>from</th><th>rules</th><th>hours</th><th>reasons</th><th>review</th></tr></thead><tbody>",
    )?;
    for (r, paged) in session.manifest_rows().zip(paged) {
        let reasons: Vec<&str> = r.reasons.iter().map(|x| x.rule).collect();
        let episode = if *paged {
            format!(
                "<a href=\"#{}\">{}</a>",
                esc(&format!("episodes/{}_{:06}", r.source, r.episode_index)),
                r.episode_index
            )
        } else {
            r.episode_index.to_string()
        };
        write!(
            out,
            "<tr><td>{}</td><td>{}</td><td class=\"{}\">{}</td><td>{}</td><td class=\"{}\">{}</td><td>{:.4}</td><td>{}</td><td>{}</td></tr>",
            esc(&r.source),
            episode,
            r.verdict,
            r.verdict,
            r.verdict_source,
            r.rule_verdict,
            r.rule_verdict,
            r.hours,
            reasons.join(", "),
            esc(&r.review.as_ref().map_or_else(String::new, |v| {
                let conflict = if v.conflict { " (conflict)" } else { "" };
                format!("{}{conflict} {}", v.label.unwrap_or("cleared"), v.tags.join(", "))
            }))
        )?;
    }
    write!(
        out,
        r#"</tbody></table>
<h2>Flagged episodes and a sample of kept ones</h2>{sections}
<script>
document.querySelectorAll('#episodes th').forEach((th, col) => th.addEventListener('click', () => {{
  const body = th.closest('table').tBodies[0];
  const rows = [...body.rows];
  const asc = th.dataset.asc !== '1'; th.dataset.asc = asc ? '1' : '0';
  const key = r => {{ const t = r.cells[col].innerText; const n = parseFloat(t); return isNaN(n) ? t : n; }};
  rows.sort((a, b) => (key(a) > key(b) ? 1 : key(a) < key(b) ? -1 : 0) * (asc ? 1 : -1));
  rows.forEach(r => body.appendChild(r));
}}));
</script></body></html>"#
    )
}
