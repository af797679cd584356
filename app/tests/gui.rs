//! The GUI driven by egui_kittest and rendered with wgpu (Mesa lavapipe on CI; the CPU
//! rasteriser where no adapter exists, `common::renderer`): snapshots of
//! the main window, the spike episode's overlay, the heatmap and the QC panel; interactions
//! with the filter, the spike threshold and frame stepping.

mod common;

use std::sync::Arc;

use acego_core::qc::{Rule, Verdict};
use acego_loaders::mixture::Mixture;
use acego_loaders::scan::{ScanOptions, scan};
use acego_session::Session;
use acego_view::gui::GuiApp;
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

fn select(h: &mut Harness<'_, GuiApp>, source: usize, position: usize, frame: usize) {
    let app = h.state_mut();
    let e = app
        .bench
        .session
        .as_ref()
        .unwrap()
        .episodes()
        .iter()
        .copied()
        .find(|e| e.source == source && e.position == position)
        .unwrap();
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
    use acego_view::gui::BottomTab;
    let mut h = harness(demo_app());
    select(&mut h, 1, 0, 30);
    h.state_mut().bench.bottom_tab = BottomTab::Morphology;
    h.run();
    assert!(h.query_by_label_contains("acego_bimanual: 15 joints, 12 actuated").is_some());
    common::snapshot(&mut h, "morphology_robot_demo");
    h.state_mut().bench.bottom_tab = BottomTab::Coverage;
    h.run();
    assert!(h.query_by_label_contains("human / robot hull area").is_some());
    common::snapshot(&mut h, "coverage_demo");
    select(&mut h, 0, 2, 65);
    h.state_mut().bench.bottom_tab = BottomTab::Morphology;
    h.run();
    assert!(
        h.query_by_label_contains("surrogate embedding").is_some(),
        "human sources show their surrogate identity"
    );
    h.state_mut().bench.bottom_tab = BottomTab::Plots;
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
    use acego_view::gui::BottomTab;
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
    assert_eq!((b.playback.frame, b.bottom_tab), (30, BottomTab::Coverage));
    assert_eq!(b.link(), link, "the state reads back as the same link");
    // Stepping moves the link's frame; a link to a missing source is reported, not followed.
    h.key_press(egui::Key::ArrowRight);
    h.run();
    assert_eq!(h.state().bench.link().frame, Some(31));
    h.state_mut().bench.follow(&DeepLink::parse("source=nope&episode=0"));
    assert!(h.state().bench.messages.iter().any(|m| m.contains("no source `nope`")));
    assert_eq!(h.state().bench.link().frame, Some(31));
}

/// The pixels of the bottom panel (heatmap or coverage), where the views below the timeline
/// are drawn.
fn bottom_pixels(h: &mut Harness<'_, GuiApp>) -> Vec<[u8; 4]> {
    let img = h.render().unwrap();
    let (w, height) = img.dimensions();
    (height * 3 / 4..height - 30)
        .flat_map(|y| (w / 3..w * 2 / 3).map(move |x| (x, y)))
        .map(|(x, y)| img.get_pixel(x, y).0)
        .collect()
}

#[test]
fn a_spike_sigma_edit_repaints_the_heatmap_and_moves_the_coverage() {
    use acego_view::gui::BottomTab;
    let mut h = harness(demo_app());
    select(&mut h, 0, 0, 10);
    let heat_before = bottom_pixels(&mut h);
    h.state_mut().bench.bottom_tab = BottomTab::Coverage;
    h.run();
    // The coverage tab shows the session's hull area of the kept human episodes.
    let area = |h: &Harness<'_, GuiApp>| {
        let a = h.state().bench.session.as_ref().unwrap().summary().sources[0].coverage[0].area_m2;
        let label = format!("ego_demo: hull area left {a:.5} m²");
        assert!(h.query_by_label_contains(&label).is_some(), "{label} is shown");
        a
    };
    let coverage_before = area(&h);
    h.state_mut().bench.bottom_tab = BottomTab::Heatmap;
    h.run();
    // κ = 8 keeps the spike episode: its glitch steps raise τ, so every human W changes.
    h.get_by_role_and_label(Role::SpinButton, "spike_sigma").set_value_accesskit(8.0);
    h.run();
    let heat_after = bottom_pixels(&mut h);
    let changed = heat_before.iter().zip(&heat_after).filter(|(a, b)| a != b).count();
    assert!(changed > 1000, "the heatmap of a kept episode repaints under the new τ ({changed} pixels)");
    h.state_mut().bench.bottom_tab = BottomTab::Coverage;
    h.run();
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
