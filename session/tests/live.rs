//! The session's promise: after any sequence of edits, everything it derives equals what a
//! fresh session of the saved config gives, bit for bit.

mod common;

use acego_core::qc::{THRESHOLDS, ThresholdKind, ThresholdSpec, ThresholdValue};
use acego_loaders::MemorySource;
use acego_loaders::scan::{ScanOptions, Steps, episode_count};
use acego_session::{Episode, Scope, Session};
use acego_testkit::Rng;
use common::{demo_files, gl_files, scanned, session, with_config};

/// A random value a curator could set: around the default for open-ended ranges, anywhere
/// in bounded ones.
fn random_value(rng: &mut Rng, spec: &ThresholdSpec, current: &ThresholdValue) -> ThresholdValue {
    let number = |rng: &mut Rng, around: f64| {
        let v = if spec.max - spec.min <= 1.0 + 1e-9 {
            spec.min + (spec.max - spec.min) * rng.unit()
        } else {
            (around.max(1e-6) * 10f64.powf(2.0 * rng.unit() - 1.0)).clamp(spec.min, spec.max)
        };
        // Round to 4 significant digits, as a typed value would be.
        format!("{v:.4e}").parse::<f64>().unwrap()
    };
    let default = acego_core::qc::QcThresholds::default().get(spec.key).unwrap();
    match (spec.kind, default) {
        (ThresholdKind::Number, ThresholdValue::Number(d)) => ThresholdValue::Number(number(rng, d)),
        (ThresholdKind::Flag, _) => ThresholdValue::Flag(rng.unit() < 0.5),
        (ThresholdKind::Optional, _) => match current {
            // Toggling: on ↔ off.
            ThresholdValue::Optional(Some(_)) => ThresholdValue::Optional(None),
            _ => ThresholdValue::Optional(Some(number(rng, 0.3))),
        },
        (ThresholdKind::Words, ThresholdValue::Words(words)) => {
            ThresholdValue::Words(words.into_iter().filter(|_| rng.unit() < 0.9).collect())
        }
        _ => unreachable!("{}", spec.key),
    }
}

/// One random edit: global or per-source sets, clearing overrides, undo and redo.
fn random_edit(rng: &mut Rng, s: &mut Session) -> String {
    let sources = s.mixture().sources.len();
    let spec = &THRESHOLDS[rng.below(THRESHOLDS.len())];
    match rng.below(10) {
        0 => format!("undo: {}", s.undo()),
        1 => format!("redo: {}", s.redo()),
        2 | 3 => {
            let src = rng.below(sources);
            let keys = s.threshold_state().overrides[src].keys();
            let key = keys.get(rng.below(keys.len().max(1))).copied().unwrap_or(spec.key);
            format!("clear {src}.{key}: {:?}", s.clear_override(src, key))
        }
        k => {
            let scope = if k < 7 { Scope::Global } else { Scope::Source(rng.below(sources)) };
            let current = match scope {
                Scope::Global => s.threshold_state().global.get(spec.key).unwrap(),
                Scope::Source(i) => s.thresholds(i).get(spec.key).unwrap(),
            };
            let v = random_value(rng, spec, &current);
            let shown = format!("set {scope:?} {} = {v:?}", spec.key);
            let before = s.threshold_state().clone();
            match s.set_threshold(scope, spec.key, v) {
                Ok(()) => shown,
                Err(e) => {
                    assert_eq!(s.threshold_state(), &before, "a refused edit changes nothing");
                    format!("{shown}: refused ({e})")
                }
            }
        }
    }
}

/// Everything a session derives, as text that compares floats bit for bit (NaN included).
fn fingerprint(s: &Session, episodes: &[Episode]) -> Vec<(String, String)> {
    let mut out = vec![
        ("thresholds".into(), format!("{:?}", s.threshold_state())),
        (
            "in force".into(),
            format!("{:?}", (0..s.mixture().sources.len()).map(|i| s.thresholds(i)).collect::<Vec<_>>()),
        ),
        ("evaluation".into(), format!("{:?}", s.evaluation())),
        ("manifest".into(), format!("{:?}", s.manifest_rows().collect::<Vec<_>>())),
        ("summary".into(), format!("{:?}", s.summary())),
        ("summary.json".into(), s.summary_json().to_string()),
    ];
    for ep in episodes {
        let d = s.derive(&ep.loaded, ep.reference.source);
        out.push((format!("episode {:?}", ep.reference), format!("{d:?}")));
    }
    out
}

fn edits_equal_a_fresh_session(files: &'static MemorySource, seed: u64, rounds: usize) {
    let (m, table) = scanned(files);
    let mut s = Session::new(m, table.clone());
    // A sample of episodes of every source (derived again under each session).
    let sample: Vec<Episode> =
        s.episodes().iter().filter(|e| e.position % 3 == 0).map(|e| s.load_episode(*e).unwrap()).collect();
    let mut rng = Rng(seed);
    let mut log = Vec::new();
    let mut changed_summaries = 0;
    let mut last_summary = format!("{:?}", s.summary());
    for round in 0..rounds {
        log.push(random_edit(&mut rng, &mut s));
        let text = s.save_text(None).unwrap_or_else(|e| panic!("round {round}: {e}\n{}", log.join("\n")));
        let fresh = Session::new(with_config(files, &text), table.clone());
        let (a, b) = (fingerprint(&s, &sample), fingerprint(&fresh, &sample));
        for ((name, x), (_, y)) in a.iter().zip(&b) {
            assert!(x == y, "round {round}: {name} differs from a fresh session\nedits:\n{}", log.join("\n"));
        }
        let summary = format!("{:?}", s.summary());
        changed_summaries += usize::from(summary != last_summary);
        last_summary = summary;
    }
    // Many thresholds cannot move a summary (the demo has no video for `sync` and
    // `sync.window`, fix-ups keep the kept set): one edit in twenty must.
    assert!(changed_summaries > rounds / 20, "edits moved the summaries ({changed_summaries} of {rounds})");
}

#[test]
fn random_edits_on_the_demo_equal_a_fresh_session() {
    edits_equal_a_fresh_session(demo_files(), 7, 120);
}

#[test]
fn random_edits_with_an_opengl_source_equal_a_fresh_session() {
    edits_equal_a_fresh_session(gl_files(), 11, 80);
}

/// The web page's scan in steps: a session shown after the first step and grown after each
/// one, with threshold edits in between, ends equal to a fresh session over the whole
/// scan; each step reads only its own episodes.
#[test]
fn a_session_grown_in_steps_equals_a_fresh_one() {
    let files = gl_files();
    let (m, whole) = scanned(files);
    let options = ScanOptions::default();
    let mut steps = Steps::new(&m, &options, 4);
    let counts: Vec<usize> = m.sources.iter().map(|s| episode_count(s, &options)).collect();
    let mut rng = Rng(5);
    let mut s: Option<Session> = None;
    let mut log = Vec::new();
    let mut rounds = 0;
    while !steps.finished() {
        let before = steps.progress().0;
        let scanned = steps.next(&m);
        let shown: usize = counts.iter().map(|n| (*n).min(before)).sum();
        assert_eq!(scanned.reused, shown, "step {rounds}: the rows so far are not read again");
        steps.take(&m, &scanned);
        let held: usize = counts.iter().map(|n| (*n).min(steps.progress().0)).sum();
        assert_eq!(scanned.table.len(), held, "step {rounds}: the first episodes of every source");
        match &mut s {
            None => s = Some(Session::new(m.clone(), scanned.table)),
            Some(s) => s.grow(scanned.table),
        }
        let s = s.as_mut().unwrap();
        for e in s.episodes() {
            let index = s.mixture().sources[e.source]
                .dataset
                .as_ref()
                .map_or(0, |d| d.episodes[e.position].episode_index);
            assert_eq!(
                s.table().episode_index[e.row] as usize,
                index,
                "step {rounds}: rows name their episodes"
            );
        }
        log.push(random_edit(&mut rng, s));
        log.push(random_edit(&mut rng, s));
        rounds += 1;
    }
    assert!(rounds >= 4, "{rounds} steps");
    let s = s.unwrap();
    assert_eq!(format!("{:?}", s.table()), format!("{whole:?}"), "the steps' table is the whole scan's");
    let fresh = Session::new(with_config(files, &s.save_text(None).unwrap()), whole);
    let sample: Vec<Episode> = s.episodes().iter().step_by(4).map(|e| s.load_episode(*e).unwrap()).collect();
    for ((name, x), (_, y)) in fingerprint(&s, &sample).iter().zip(&fingerprint(&fresh, &sample)) {
        assert!(x == y, "{name} differs from a fresh session\nedits:\n{}", log.join("\n"));
    }
}

#[test]
fn edits_re_derive_weights_coverage_and_the_gripper_fix_up() {
    let mut s = session(demo_files());
    let spike = *s.episodes().iter().find(|e| e.source == 0 && e.position == 7).unwrap();
    let fist = *s.episodes().iter().find(|e| e.source == 0 && e.position == 10).unwrap();
    let clean = *s.episodes().iter().find(|e| e.source == 0 && e.position == 0).unwrap();
    let mut ep = s.load_episode(clean).unwrap();
    let mut fist_ep = s.load_episode(fist).unwrap();
    let before_w = ep.weights().unwrap().to_vec();
    let before = (s.summary().sources[0].clone(), s.verdict(&spike));
    // κ = 8: the spike episode is kept, its glitch steps join the clean steps, τ grows.
    s.set_threshold(Scope::Global, "spike_sigma", ThresholdValue::Number(8.0)).unwrap();
    assert_ne!(s.verdict(&spike), before.1);
    let after = &s.summary().sources[0];
    let (r0, r1) = (before.0.reliability.as_ref().unwrap(), after.reliability.as_ref().unwrap());
    assert!(r1.tau[0].jump_m > r0.tau[0].jump_m, "{:?} → {:?}", r0.tau, r1.tau);
    assert_ne!(before.0.coverage[0].area_m2, after.coverage[0].area_m2, "the spike episode's hull counts");
    assert!(s.refresh(&mut ep), "a stale episode is re-derived");
    assert_ne!(ep.weights().unwrap(), before_w.as_slice(), "W follows τ");
    assert!(!s.refresh(&mut ep), "and only once");
    // τ_grip: the closed fist is fixed up (neutral gripper) only while its spread is below it.
    let grip = |ep: &Episode| {
        ep.actions()
            .unwrap()
            .iter()
            .find(|a| a.is_active(acego_core::action::Arm::Left))
            .unwrap()
            .gripper(acego_core::action::Arm::Left)
    };
    assert_eq!(grip(&fist_ep), 0.5);
    s.set_threshold(Scope::Source(0), "gripper_spread_min_m", ThresholdValue::Number(0.0)).unwrap();
    assert!(s.refresh(&mut fist_ep));
    assert_ne!(grip(&fist_ep), 0.5, "τ_grip = 0: the raw gripper is kept");
    assert_eq!(s.verdict(&fist), acego_core::qc::Verdict::Keep);
    assert!(s.undo());
    assert!(s.refresh(&mut fist_ep));
    assert_eq!(grip(&fist_ep), 0.5);
    assert_eq!(s.verdict(&fist), acego_core::qc::Verdict::Fixup);
}

#[test]
fn global_edits_keep_overrides_and_invalid_values_are_refused() {
    let mut s = session(demo_files());
    s.set_threshold(Scope::Source(1), "spike_sigma", ThresholdValue::Number(5.0)).unwrap();
    s.set_threshold(Scope::Global, "spike_sigma", ThresholdValue::Number(2.0)).unwrap();
    assert_eq!((s.thresholds(0).spike_sigma, s.thresholds(1).spike_sigma), (2.0, 5.0));
    let e = s.set_threshold(Scope::Global, "duration_min_s", ThresholdValue::Number(40.0)).unwrap_err();
    assert!(e.contains("duration_min_s") && e.contains("larger than duration_max_s"), "{e}");
    let e = s.set_threshold(Scope::Global, "spike_fraction", ThresholdValue::Number(0.7)).unwrap_err();
    assert!(e.contains("valid range [0, 0.5]"), "{e}");
    let e = s.set_threshold(Scope::Source(0), "static_energy", ThresholdValue::Number(f64::NAN)).unwrap_err();
    assert!(e.contains("not a finite number"), "{e}");
    // An optional threshold on for all, then off for one source only.
    s.set_threshold(Scope::Global, "bimanual_speed_correlation_min", ThresholdValue::Optional(Some(0.2)))
        .unwrap();
    s.set_threshold(Scope::Source(0), "bimanual_speed_correlation_min", ThresholdValue::Optional(None))
        .unwrap();
    assert_eq!(s.thresholds(0).bimanual_speed_correlation_min, None);
    assert_eq!(s.thresholds(1).bimanual_speed_correlation_min, Some(0.2));
    let text = s.save_text(None).unwrap();
    assert!(text.contains("bimanual_speed_correlation_min = \"off\""), "{text}");
    let fresh = Session::new(with_config(demo_files(), &text), s.table().clone());
    assert_eq!(fresh.threshold_state(), s.threshold_state());
    assert!(s.clear_override(1, "spike_sigma").unwrap());
    assert_eq!(s.thresholds(1).spike_sigma, 2.0);
}

/// `summary.json` is written one episode at a time; the text is that of the whole value
/// (keys in the same order, compact and pretty).
#[test]
fn the_streamed_summary_is_the_summary_value() {
    let s = session(demo_files());
    let value = s.summary_json();
    assert_eq!(serde_json::to_string(&s.summary_document()).unwrap(), value.to_string());
    assert_eq!(
        serde_json::to_string_pretty(&s.summary_document()).unwrap(),
        serde_json::to_string_pretty(&value).unwrap()
    );
    assert_eq!(value["episodes"].as_array().map(Vec::len), Some(s.episodes().len()));
    assert!(s.episodes().len() > 1);
}
