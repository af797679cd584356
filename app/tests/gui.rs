//! The GUI driven by egui_kittest and rendered with wgpu (Mesa lavapipe on CI; the CPU
//! rasteriser where no adapter exists, `common::renderer`): snapshots of
//! the main window, the spike episode's overlay, the heatmap and the QC panel; interactions
//! with the filter, the spike threshold and frame stepping.

mod common;

use std::sync::Arc;

use acego_core::qc::{Rule, Verdict};
use acego_loaders::mixture::Mixture;
use acego_loaders::scan::{ScanOptions, scan};
use acego_session::{Alignment, EpisodeRef, Session};
use acego_view::gui::{GuiApp, Preset, View};
use egui::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

fn demo_app() -> GuiApp {
    let (_, files) = acego_loaders::demo::in_memory().unwrap();
    let m = Mixture::open_config(Arc::new(files), "mixture.toml").unwrap();
    let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
    GuiApp::with_session(Session::new(m, s))
}

fn harness(app: GuiApp) -> Harness<'static, GuiApp> {
    common::renderer()
        .harness(Harness::builder().with_size([1480.0, 920.0]))
        .build_ui_state(|ui, app: &mut GuiApp| app.ui(ui), app)
}

/// The CPU rasteriser against the same reviewed snapshots, wherever the wgpu variants run too.
#[test]
fn cpu_renderer_matches_the_snapshots() {
    let mut h = acego_view::render::Renderer::Cpu
        .harness(Harness::builder().with_size([1480.0, 920.0]))
        .build_ui_state(|ui, app: &mut GuiApp| app.ui(ui), demo_app());
    h.run();
    h.snapshot_options("main_window_demo", &common::cpu_snapshot_options());
    select(&mut h, 0, 7, 12);
    h.snapshot_options("episode_spike_overlay", &common::cpu_snapshot_options());
}

fn episode(h: &Harness<'_, GuiApp>, source: usize, position: usize) -> EpisodeRef {
    let s = h.state().bench.session.as_ref().unwrap();
    s.episodes().iter().copied().find(|e| e.source == source && e.position == position).unwrap()
}

fn select(h: &mut Harness<'_, GuiApp>, source: usize, position: usize, frame: usize) {
    let e = episode(h, source, position);
    let app = h.state_mut();
    app.bench.select(e);
    app.bench.load_selected(&mut app.desktop);
    app.bench.playback.frame = frame;
    h.run();
}

#[test]
fn main_window_and_spike_overlay_snapshots() {
    let mut h = harness(demo_app());
    h.run();
    common::snapshot(&mut h, "main_window_demo");
    // The spike episode at a glitch frame (every 25th from 12): the wrists jump right.
    select(&mut h, 0, 7, 12);
    common::snapshot(&mut h, "episode_spike_overlay");
}

#[test]
fn clicking_a_filter_narrows_the_list() {
    let mut h = harness(demo_app());
    h.run();
    let all =
        h.get_all_by_label_contains("ego_demo").count() + h.get_all_by_label_contains("robot_demo").count();
    assert!(all > 17, "every episode is listed (plus the source rows): {all}");
    h.get_by_role_and_label(Role::ComboBox, "verdict").click();
    h.run();
    h.get_by_role_and_label(Role::Button, "reject").click();
    h.run();
    let rows = h.get_all_by_label("REJECT").count();
    assert_eq!(rows, 10, "8 human + 2 robot rejections");
    assert!(h.query_by_label("KEEP").is_none());
}

#[test]
fn changing_the_spike_threshold_changes_the_spike_episode_verdict() {
    let mut h = harness(demo_app());
    h.run();
    let spike_row = |h: &Harness<'_, GuiApp>| {
        let i = h.state().bench.session.as_ref().unwrap();
        let e = i.episodes().iter().find(|e| e.source == 0 && e.position == 7).unwrap();
        (i.verdict(e), i.evaluation().fired(Rule::Spike))
    };
    assert_eq!(spike_row(&h), (Verdict::Reject, 1));
    h.get_by_role_and_label(Role::SpinButton, "spike_sigma").set_value_accesskit(8.0);
    h.run();
    assert_eq!(spike_row(&h), (Verdict::Keep, 0), "κ = 8: no step is that far out");
    assert_eq!(h.state().bench.session.as_ref().unwrap().thresholds(0).spike_sigma, 8.0);
    common::snapshot(&mut h, "qc_panel_after_spike_sigma_8");
    assert_eq!(
        h.query_all_by_label_contains("qc.spike_sigma: 3.0 → 8.0").count(),
        1,
        "the diff against disk: one global key"
    );
}

#[test]
fn stepping_frames_moves_the_overlay() {
    let mut h = harness(demo_app());
    select(&mut h, 0, 0, 10);
    let before = h.render().unwrap();
    h.key_press(egui::Key::ArrowRight);
    h.run();
    assert_eq!(h.state().bench.playback.frame, 11);
    for _ in 0..9 {
        h.key_press(egui::Key::ArrowRight);
    }
    h.run();
    assert_eq!(h.state().bench.playback.frame, 20);
    let after = h.render().unwrap();
    let changed = before.pixels().zip(after.pixels()).filter(|(a, b)| a != b).count();
    assert!(changed > 500, "the frame and its overlay moved ({changed} pixels changed)");
    common::snapshot(&mut h, "heatmap_and_timeline_frame_20");
}

#[test]
fn morphology_coverage_and_plots_tabs() {
    let mut h = harness(demo_app());
    select(&mut h, 1, 0, 30);
    h.state_mut().bench.show_view(View::Morphology);
    h.run();
    assert!(h.query_by_label_contains("acego_bimanual: 15 joints, 12 actuated").is_some());
    common::snapshot(&mut h, "morphology_robot_demo");
    h.state_mut().bench.show_view(View::Coverage);
    h.run();
    assert!(h.query_by_label_contains("human / robot hull area").is_some());
    common::snapshot(&mut h, "coverage_demo");
    select(&mut h, 0, 2, 65);
    h.state_mut().bench.show_view(View::Morphology);
    h.run();
    assert!(
        h.query_by_label_contains("surrogate embedding").is_some(),
        "human sources show their surrogate identity"
    );
    h.state_mut().bench.show_view(View::Plots);
    h.run();
    assert!(h.query_by_role_and_label(Role::Button, "left.pos.x").is_some(), "a channel toggle");
}

#[test]
fn save_writes_a_mixture_beside_a_bare_dataset_never_inside() {
    let Some(src) = common::shared("synthetic_bimanual_v21") else { return };
    let base = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("gui-save");
    std::fs::remove_dir_all(&base).ok();
    let copy = base.join("synthetic_bimanual_v21");
    common::copy_dir(&src, &copy);
    let count = common::file_count;
    let before = count(&copy);
    let m = acego_loaders::mixture::open_path(&copy).unwrap();
    let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
    let mut app = GuiApp::with_session(Session::new(m, s));
    app.desktop.path = Some(copy.clone());
    let mut h = harness(app);
    h.run();
    h.get_by_role_and_label(Role::SpinButton, "duration_min_s").set_value_accesskit(2.0);
    h.run();
    h.get_by_role_and_label(Role::Button, "Save").scroll_to_me();
    h.run();
    h.get_by_role_and_label(Role::Button, "Save").click();
    h.run();
    let saved = base.join("synthetic_bimanual_v21.acego.toml");
    let text = std::fs::read_to_string(&saved).expect("saved beside the dataset");
    let config = acego_loaders::config::MixtureConfig::parse("saved", &text).unwrap();
    assert_eq!(config.sources[0].path, "synthetic_bimanual_v21");
    assert_eq!(config.qc.global.duration_min_s, 2.0);
    assert_eq!(count(&copy), before, "the dataset folder is not modified");
    let reopened = acego_loaders::mixture::open_path(&saved).unwrap();
    assert!(reopened.sources[0].dataset.is_ok(), "the saved mixture opens the dataset");
}

#[test]
fn a_deep_link_opens_its_episode_frame_and_view_and_reads_back() {
    use acego_viewers::deep_link::DeepLink;
    let mut h = harness(demo_app());
    h.run();
    let link = DeepLink::parse("#source=robot_demo&episode=1&frame=30&view=coverage");
    h.state_mut().bench.follow(&link);
    h.run();
    let b = &h.state().bench;
    let ep = b.episode.as_ref().expect("the linked episode loaded");
    assert_eq!(b.session.as_ref().unwrap().source_name(ep.reference.source), "robot_demo");
    assert_eq!(ep.loaded.meta.episode_index, 1);
    assert_eq!(b.playback.frame, 30);
    assert!(b.layouts.visible(Preset::Robot).contains(&View::Coverage), "the coverage tab is in front");
    assert_eq!(b.link(), link, "the state reads back as the same link");
    // Stepping moves the link's frame; a link to a missing source is reported, not followed.
    h.key_press(egui::Key::ArrowRight);
    h.run();
    assert_eq!(h.state().bench.link().frame, Some(31));
    h.state_mut().bench.follow(&DeepLink::parse("source=nope&episode=0"));
    assert!(h.state().bench.messages.iter().any(|m| m.contains("no source `nope`")));
    assert_eq!(h.state().bench.link().frame, Some(31));
}

/// The pixels of a view, where the layout drew it last frame.
fn view_pixels(h: &mut Harness<'_, GuiApp>, view: View) -> Vec<[u8; 4]> {
    let b = &h.state().bench;
    let rect = b.layouts.rect(b.active_preset(), view).expect("the view is in the layout");
    let img = h.render().unwrap();
    (rect.min.y as u32..rect.max.y as u32)
        .flat_map(|y| (rect.min.x as u32..rect.max.x as u32).map(move |x| (x, y)))
        .map(|(x, y)| img.get_pixel(x, y).0)
        .collect()
}

#[test]
fn a_spike_sigma_edit_repaints_the_heatmap_and_moves_the_coverage() {
    let mut h = harness(demo_app());
    select(&mut h, 0, 0, 10);
    let heat_before = view_pixels(&mut h, View::Heatmap);
    h.state_mut().bench.show_view(View::Coverage);
    h.run();
    // The coverage tab shows the session's hull area of the kept human episodes.
    let area = |h: &Harness<'_, GuiApp>| {
        let a = h.state().bench.session.as_ref().unwrap().summary().sources[0].coverage[0].area_m2;
        let label = format!("ego_demo: hull area left {a:.5} m²");
        assert!(h.query_by_label_contains(&label).is_some(), "{label} is shown");
        a
    };
    let coverage_before = area(&h);
    // κ = 8 keeps the spike episode: its glitch steps raise τ, so every human W changes.
    h.get_by_role_and_label(Role::SpinButton, "spike_sigma").set_value_accesskit(8.0);
    h.run();
    let heat_after = view_pixels(&mut h, View::Heatmap);
    let changed = heat_before.iter().zip(&heat_after).filter(|(a, b)| a != b).count();
    assert!(changed > 1000, "the heatmap of a kept episode repaints under the new τ ({changed} pixels)");
    let coverage_after = area(&h);
    assert_ne!(coverage_before, coverage_after, "the spike episode's hull joins the kept coverage");
}

#[test]
fn all_sources_edits_keep_a_per_source_override() {
    let mut h = harness(demo_app());
    h.run();
    h.get_by_role_and_label(Role::ComboBox, "edit").click();
    h.run();
    h.get_by_role_and_label(Role::Button, "override: robot_demo").click();
    h.run();
    h.get_by_role_and_label(Role::SpinButton, "spike_sigma").set_value_accesskit(5.0);
    h.run();
    h.get_by_role_and_label(Role::ComboBox, "edit").click();
    h.run();
    h.get_by_role_and_label(Role::Button, "[qc] all sources").click();
    h.run();
    h.get_by_role_and_label(Role::SpinButton, "spike_sigma").set_value_accesskit(8.0);
    h.run();
    let s = h.state().bench.session.as_ref().unwrap();
    assert_eq!((s.thresholds(0).spike_sigma, s.thresholds(1).spike_sigma), (8.0, 5.0));
    assert!(
        h.query_by_label_contains("1 override(s)").is_some(),
        "the global row says one source overrides it"
    );
    assert_eq!(s.diff().len(), 2, "{:?}", s.diff());
    // Undo with the keyboard takes back the global edit only.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run();
    let s = h.state().bench.session.as_ref().unwrap();
    assert_eq!((s.thresholds(0).spike_sigma, s.thresholds(1).spike_sigma), (3.0, 5.0));
}

#[test]
fn review_keys_write_the_review_file_and_reopening_restores_the_labels() {
    let base = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("gui-review");
    std::fs::remove_dir_all(&base).ok();
    let (_, files) = acego_loaders::demo::in_memory().unwrap();
    for (path, bytes) in files.files() {
        let to = base.join(path);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::write(to, bytes).unwrap();
    }
    let toml = base.join("mixture.toml");
    let m = acego_loaders::mixture::open_path(&toml).unwrap();
    let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
    let mut app = GuiApp::with_session(Session::new(m.clone(), s.clone()));
    app.desktop.opened = Some(toml.clone());
    app.bench.review.reviewer = "alice".into();
    let mut h = harness(app);
    select(&mut h, 0, 0, 10);
    h.key_press(egui::Key::K);
    h.run();
    // A bookmark from step 10 to step 20, with a label.
    h.state_mut().bench.review.range_label = "grasp".into();
    h.key_press(egui::Key::OpenBracket);
    h.run();
    h.state_mut().bench.playback.frame = 20;
    h.run();
    h.key_press(egui::Key::CloseBracket);
    h.run();
    // U: the next episode nobody labelled; X rejects it, F flags the next, C clears that.
    h.key_press(egui::Key::U);
    h.run();
    let app = h.state_mut();
    app.bench.load_selected(&mut app.desktop);
    h.run();
    assert_eq!(h.state().bench.selected.map(|e| (e.source, e.position)), Some((0, 1)));
    h.key_press(egui::Key::X);
    h.run();
    h.key_press(egui::Key::U);
    h.run();
    h.key_press(egui::Key::F);
    h.run();
    h.key_press(egui::Key::C);
    h.run();
    h.key_press(egui::Key::H);
    h.run();
    assert!(
        h.query_by_label("start a bookmark at the playhead").is_some(),
        "the help overlay lists the keys"
    );
    let text =
        std::fs::read_to_string(base.join("mixture.review.jsonl")).expect("the review file beside the TOML");
    let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let summary: Vec<(u64, &str, usize)> = lines
        .iter()
        .map(|l| {
            (
                l["episode_index"].as_u64().unwrap(),
                l["label"].as_str().unwrap(),
                l["ranges"].as_array().map_or(0, Vec::len),
            )
        })
        .collect();
    assert_eq!(summary, [(0, "keep", 0), (0, "keep", 1), (1, "reject", 0), (2, "fixup", 0), (2, "clear", 0)]);
    assert!(lines.iter().all(|l| l["reviewer"] == "alice" && l["source"] == "ego_demo"));
    assert_eq!(lines[1]["ranges"][0], serde_json::json!({"start": 10, "end": 21, "label": "grasp"}));
    assert!(lines[0]["fingerprint"].as_str().unwrap().len() == 16);
    // Nothing was written inside the datasets.
    assert!(
        std::fs::read_dir(base.join("ego_demo")).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains("review"))
    );
    // Reopening: the labels are back, and decide the verdicts.
    let mut again = Session::new(m, s);
    let problems = acego_view::reviews::load(&mut again, &toml);
    assert!(problems.is_empty(), "{problems:?}");
    let e = |p: usize| *again.episodes().iter().find(|e| e.source == 0 && e.position == p).unwrap();
    assert_eq!(again.verdict(&e(1)), Verdict::Reject);
    assert_eq!(again.review_of(e(0).row).unwrap().ranges.len(), 1);
    assert!(again.review_of(e(2).row).unwrap().label.is_none(), "cleared");
}

#[test]
fn a_calibration_suggestion_applies_with_one_click() {
    let mut app = demo_app();
    let s = app.bench.session.as_mut().unwrap();
    // The reviewer keeps the static episode (6); the rest as the rules judge them.
    let lines: Vec<acego_loaders::review::ReviewLine> = s
        .episodes()
        .iter()
        .filter(|e| e.source == 0)
        .map(|e| acego_loaders::review::ReviewLine {
            reviewer: "alice".into(),
            time: "2026-12-15T10:00:00Z".into(),
            source: "ego_demo".into(),
            episode_index: e.position as u32,
            fingerprint: acego_session::fingerprint_hex(s.table(), e.row),
            label: match (e.position, s.rule_verdict(e)) {
                (6, _) | (_, Verdict::Keep) => acego_loaders::review::Label::Keep,
                (_, Verdict::Fixup) => acego_loaders::review::Label::Fixup,
                (_, Verdict::Reject) => acego_loaders::review::Label::Reject,
            },
            tags: Vec::new(),
            note: String::new(),
            ranges: Vec::new(),
        })
        .collect();
    s.set_reviews(lines);
    let before = s.thresholds(0).static_energy;
    let mut h = harness(app);
    h.run();
    h.get_by_role_and_label(Role::Button, "apply").scroll_to_me();
    h.run();
    h.get_by_role_and_label(Role::Button, "apply").click();
    h.run();
    let s = h.state().bench.session.as_ref().unwrap();
    assert!(s.thresholds(0).static_energy < before, "the suggested τ_static is now the source's override");
    assert_eq!(s.threshold_state().overrides[0].static_energy, Some(s.thresholds(0).static_energy));
    assert_eq!(s.thresholds(1).static_energy, before, "other sources keep theirs");
}

/// A source with nothing to draw in 3D (no robot, no intrinsics, no layout: the shared
/// LeRobot dataset as written) says so in the 3D view instead of a black panel, on either
/// renderer (the note comes before any drawing); the demo's robot episode gets no note.
#[test]
fn an_empty_3d_scene_says_why() {
    let Some(src) = common::shared("synthetic_bimanual_v30") else { return };
    let m = acego_loaders::mixture::open_path(&src).unwrap();
    let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
    let mut h = harness(GuiApp::with_session(Session::new(m, s)));
    select(&mut h, 0, 0, 10);
    h.state_mut().bench.show_view(View::Scene3d);
    h.run();
    let note = "nothing to draw in 3D for `synthetic_bimanual_v30`: no robot";
    assert!(h.query_by_label_contains(note).is_some(), "the empty scene is explained");
    let mut h = harness(demo_app());
    select(&mut h, 1, 0, 30);
    h.state_mut().bench.show_view(View::Scene3d);
    h.run();
    assert!(h.query_by_label_contains("nothing to draw in 3D").is_none(), "the robot's scene draws");
}

/// The default layouts: a robot episode shows camera and 3D side by side, a human one camera
/// and heatmap; both full size above the data views.
#[test]
fn default_layouts_for_robot_and_human_sources() {
    let mut h = harness(demo_app());
    select(&mut h, 1, 0, 30);
    let b = &h.state().bench;
    assert_eq!(b.active_preset(), Preset::Robot);
    assert_eq!(b.layouts.visible(Preset::Robot), [View::Camera, View::Scene3d, View::Heatmap]);
    let (camera, scene) = (
        b.layouts.rect(Preset::Robot, View::Camera).unwrap(),
        b.layouts.rect(Preset::Robot, View::Scene3d).unwrap(),
    );
    assert!((camera.top() - scene.top()).abs() < 1.0 && camera.right() <= scene.left() + 1.0, "side by side");
    assert!(scene.height() > 350.0 && scene.width() > 250.0, "the 3D view at full size: {scene:?}");
    common::snapshot(&mut h, "layout_robot_default");
    select(&mut h, 0, 0, 30);
    let b = &h.state().bench;
    assert_eq!(b.active_preset(), Preset::Human);
    assert_eq!(b.layouts.visible(Preset::Human), [View::Camera, View::Heatmap, View::Plots]);
    common::snapshot(&mut h, "layout_human_default");
}

#[derive(Default)]
struct MemoryStorage(std::collections::HashMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_owned(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

/// Dragging the divider between the main row and the data views moves the split; the
/// window's saved state brings it back in a fresh app — with a view the user closed, the
/// preset chosen and the playback settings — and "reset layout" undoes it.
#[test]
fn a_dragged_split_persists_across_a_restart() {
    let mut h = harness(demo_app());
    select(&mut h, 1, 0, 30);
    // The timeline appears once the episode has loaded: measure the settled layout.
    h.run();
    let before = h.state().bench.layouts.root_share(Preset::Robot).unwrap();
    let rects = h.state().bench.layouts.split_rects(Preset::Robot);
    let (top, bottom) = (rects[0], rects[1]);
    // A quarter across: clear of the camera | 3D divider in the middle.
    let divider = egui::pos2(top.left() + top.width() / 4.0, (top.bottom() + bottom.top()) / 2.0);
    h.hover_at(divider);
    h.run();
    h.drag_at(divider);
    h.run();
    for dy in [40.0, 80.0, 120.0] {
        h.hover_at(divider + egui::vec2(0.0, dy));
        h.run();
    }
    h.drop_at(divider + egui::vec2(0.0, 120.0));
    h.run();
    let after = h.state().bench.layouts.root_share(Preset::Robot).unwrap();
    assert!(after > before + 0.05, "the split moved down: {before} → {after} ({rects:?}, {divider:?})");
    let b = &mut h.state_mut().bench;
    b.layouts.close(Preset::Human, View::Plots);
    b.preset = Some(Preset::Robot);
    b.all_cameras = true;
    b.playback.speed = 2.0;
    let mut storage = MemoryStorage::default();
    eframe::App::save(h.state_mut(), &mut storage);
    let mut fresh = demo_app();
    assert!((fresh.bench.layouts.root_share(Preset::Robot).unwrap() - before).abs() < 1e-6);
    assert_ne!(fresh.bench.ui_state(), h.state().bench.ui_state());
    fresh.load_ui_state(&storage);
    assert_eq!(fresh.bench.ui_state(), h.state().bench.ui_state(), "the whole UI state came back");
    assert!(!fresh.bench.layouts.contains(Preset::Human, View::Plots));
    assert_eq!((fresh.bench.preset, fresh.bench.playback.speed), (Some(Preset::Robot), 2.0));
    let mut h2 = harness(fresh);
    select(&mut h2, 1, 0, 30);
    let restored = h2.state().bench.layouts.root_share(Preset::Robot).unwrap();
    assert!((restored - after).abs() < 1e-4, "drawn with the saved split: {restored} vs {after}");
    h2.state_mut().bench.layouts.reset(Preset::Robot);
    h2.run();
    assert!((h2.state().bench.layouts.root_share(Preset::Robot).unwrap() - before).abs() < 1e-6);
}

/// The demo app with two episodes, given as (source, position), pinned for compare.
fn comparing(pins: [(usize, usize); 2]) -> (Harness<'static, GuiApp>, [EpisodeRef; 2]) {
    let mut h = harness(demo_app());
    h.run();
    let pinned = pins.map(|(source, position)| episode(&h, source, position));
    for e in pinned {
        h.state_mut().bench.toggle_pin(e);
    }
    h.run();
    (h, pinned)
}

/// Two episodes of different sources and rates on one clock: each alignment puts each
/// pane at the step worked out here, and a step of the first moves the second with it.
#[test]
fn compare_mode_steps_two_episodes_together_in_each_alignment() {
    // ego_demo #0: 30 Hz, 150 steps, H_d = 60; robot_demo #0: 20 Hz, 120 steps, H_d = 40.
    let (mut h, _) = comparing([(0, 0), (1, 0)]);
    assert_eq!(h.state().bench.active_preset(), Preset::Compare);
    let cases = [
        // frame: the same step; after → both 31.
        (Alignment::Frame, 30.0, [30, 30], [31, 31]),
        // time 1.5 s: 45 at 30 Hz, 30 at 20 Hz; after, 46/30 s → round(30.67) = 31.
        (Alignment::Time, 1.5, [45, 30], [46, 31]),
        // φ = 0.5: t = round(φ·L − H_d/2) = 45 and 40; after, φ(46) = 76/150 → round(40.8) = 41.
        (Alignment::Phase, 0.5, [45, 40], [46, 41]),
    ];
    for (alignment, clock, at, after) in cases {
        let c = &mut h.state_mut().bench.compare;
        c.alignment = alignment;
        c.clock = clock;
        h.run();
        let steps: Vec<usize> = h.state().bench.compare.steps().into_iter().flatten().collect();
        assert_eq!(steps, at, "{alignment:?}");
        for (step, len) in at.iter().zip([150, 120]) {
            let label = format!("step {step} / {}", len - 1);
            assert!(h.query_by_label_contains(&label).is_some(), "{alignment:?}: a pane shows {label}");
        }
        h.key_press(egui::Key::ArrowRight);
        h.run();
        let steps: Vec<usize> = h.state().bench.compare.steps().into_iter().flatten().collect();
        assert_eq!(steps, after, "{alignment:?} after one step");
    }
    common::snapshot(&mut h, "compare_two_episodes");
}

/// The verdicts table marks the rules the compared episodes disagree on, with each value.
#[test]
fn compare_verdict_table_shows_the_differences() {
    let (h, [spike, kept]) = comparing([(0, 7), (0, 0)]);
    let diff = h.state().bench.session.as_ref().unwrap().verdict_diff(&[spike, kept]);
    let spike_row = diff.rows.iter().find(|r| r.rule == Rule::Spike).unwrap();
    assert!(h.query_by_label("spike (differs)").is_some(), "the spike row is marked as differing");
    for row in diff.rows.iter().filter(|r| !r.differs) {
        assert!(h.query_all_by_label(row.rule.id()).next().is_some(), "{} is listed unmarked", row.rule.id());
    }
    assert_eq!(diff.rows.iter().filter(|r| r.differs).count(), 1, "only the spike rule differs");
    for cell in spike_row.cells.iter().flatten() {
        let text =
            format!("{} {:.4} vs {:.4}", if cell.fired { "fires" } else { "ok" }, cell.value, cell.threshold);
        assert!(h.query_by_label(&text).is_some(), "cell `{text}` shown");
    }
}

/// A link with a compare set, an alignment, a clock and a layout preset opens as linked and
/// reads back as the same link.
#[test]
fn a_deep_link_opens_a_compare_set_and_a_layout() {
    use acego_viewers::deep_link::DeepLink;
    let mut h = harness(demo_app());
    h.run();
    let link = DeepLink::parse(
        "#view=compare-diff&layout=compare&compare=ego_demo:7,robot_demo:1&align=phase&at=0.5",
    );
    h.state_mut().bench.follow(&link);
    h.run();
    let b = &h.state().bench;
    assert_eq!(b.active_preset(), Preset::Compare);
    let s = b.session.as_ref().unwrap();
    let pinned: Vec<(String, u32)> = b
        .compare
        .references()
        .iter()
        .map(|e| (s.source_name(e.source).to_owned(), s.table().episode_index[e.row]))
        .collect();
    assert_eq!(pinned, [("ego_demo".to_owned(), 7), ("robot_demo".to_owned(), 1)]);
    assert_eq!(b.compare.alignment, Alignment::Phase);
    assert_eq!(b.compare.steps(), [Some(60), Some(40)], "φ = 0.5 in a 180- and a 120-step episode");
    let mut back = b.link();
    back.source = None;
    back.episode = None;
    back.frame = None;
    assert_eq!(back, link);
}

/// The doctor tab on the alignment demo's OpenGL-as-OpenCV source: it diagnoses by itself,
/// shows its best readings side by side on the frame, and Apply sets `camera.convention`
/// through the session: the source's episodes project, and the reloaded episode shows it.
#[test]
fn the_doctor_tab_diagnoses_and_applies_a_fix() {
    let mut files = acego_loaders::MemorySource::new();
    for (path, bytes) in acego_loaders::demo::alignment::build().unwrap() {
        files.insert(&path, bytes);
    }
    let m = Mixture::open_config(Arc::new(files), "mixture.toml").unwrap();
    let s = scan(&m, &ScanOptions::default(), &mut |_, _| {});
    let mut h = harness(GuiApp::with_session(Session::new(m, s)));
    let source = 1;
    assert_eq!(h.state().bench.session.as_ref().unwrap().source_name(source), "opengl_as_opencv");
    select(&mut h, source, 0, 40);
    h.state_mut().bench.show_view(View::Doctor);
    for _ in 0..60 {
        h.step();
        if h.state().bench.doctor.diagnosis.is_some() {
            break;
        }
    }
    h.run();
    let best = match &h.state().bench.doctor.diagnosis {
        Some(Ok(d)) => d.best().unwrap().describe(),
        other => panic!("no diagnosis: {other:?}"),
    };
    assert_eq!(best, "camera axes are opengl");
    assert!(h.query_all_by_label_contains("camera axes are opengl").count() >= 2, "the best tiles");
    common::snapshot(&mut h, "doctor_opengl_as_opencv");
    let rejected = |h: &Harness<'_, GuiApp>| {
        let s = h.state().bench.session.as_ref().unwrap();
        s.episodes()
            .iter()
            .filter(|e| e.source == source && s.evaluation().rows[e.row].fired(Rule::Projection))
            .count()
    };
    assert_eq!(rejected(&h), 2);
    h.get_all_by_label("Apply").next().unwrap().click();
    for _ in 0..60 {
        h.step();
        if h.state().bench.doctor.diagnosis.is_some() && h.state().bench.episode.is_some() {
            break;
        }
    }
    assert_eq!(rejected(&h), 0, "the fix went through the session");
    assert_eq!(h.state().bench.playback.frame, 40, "the episode comes back at the step shown");
    let s = h.state().bench.session.as_ref().unwrap();
    assert_eq!(s.config_edits(), ["opengl_as_opencv.camera.convention = \"opengl\""]);
    assert!(h.query_by_label_contains("applied: opengl_as_opencv.camera.convention").is_some());
    let after = match &h.state().bench.doctor.diagnosis {
        Some(Ok(d)) => d.best().unwrap().describe(),
        other => panic!("no diagnosis: {other:?}"),
    };
    assert_eq!(after, "no change");
}

/// The triage view itself, with the demo's metadata and a scan under way.
#[test]
fn triage_view_snapshot() {
    let mut app = demo_app();
    let session = app.bench.session.as_ref().unwrap();
    let thresholds = acego_session::thresholds_in_force(session.mixture());
    let report = acego_session::TriageReport::of(session.mixture(), &thresholds);
    app.bench.clear();
    app.bench.triage = Some(report);
    app.bench.progress = Some((5, 17));
    let mut h = harness(app);
    h.run();
    for label in ["ego_demo episode 3: reject — duration", "ego_demo episode 11: reject — caption"] {
        assert!(h.query_by_label_contains(label).is_some(), "{label}");
    }
    common::snapshot(&mut h, "triage_while_scanning");
}

/// The loading thread reports the metadata's triage before it scans, then the session.
#[test]
fn loading_sends_the_triage_before_the_session() {
    use acego_view::gui::{Loading, start_loading};
    use std::sync::atomic::AtomicUsize;
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("gui-triage-demo");
    std::fs::remove_dir_all(&dir).ok();
    acego_loaders::output::write_tree_atomic(&dir, &acego_loaders::demo::build().unwrap().files).unwrap();
    let rx =
        start_loading(Some(dir.join("mixture.toml")), Arc::new([AtomicUsize::new(0), AtomicUsize::new(0)]));
    let Ok(Loading::Triaged(report)) = rx.recv() else { panic!("the triage comes first") };
    let static_six = report.rows.iter().find(|r| r.source == 0 && r.episode_index == 6).unwrap();
    assert_eq!(static_six.reasons[0].rule, Rule::Static);
    let Ok(Loading::Done(Ok(loaded))) = rx.recv() else { panic!("then the session") };
    assert_eq!(loaded.0.table().len(), report.rows.len());
}
