//! Save edits the user's TOML in place: comments, order and unrelated lines survive.

mod common;

use acego_core::qc::ThresholdValue;
use acego_session::Scope;
use common::{demo_files, session};

fn lines(text: &str) -> Vec<&str> {
    text.lines().collect()
}

#[test]
fn a_commented_config_keeps_every_comment_and_unrelated_line() {
    let mut s = session(demo_files());
    let original = s.mixture().config_text.clone().unwrap();
    s.set_threshold(Scope::Global, "spike_sigma", ThresholdValue::Number(3.5)).unwrap();
    s.set_threshold(Scope::Source(0), "static_energy", ThresholdValue::Number(2e-4)).unwrap();
    s.set_threshold(Scope::Global, "face_conf_max", ThresholdValue::Number(0.4)).unwrap();
    let saved = s.save_text(None).unwrap();
    let (a, b) = (lines(&original), lines(&saved));
    let removed: Vec<&&str> = a.iter().filter(|l| !b.contains(l)).collect();
    let added: Vec<&&str> = b.iter().filter(|l| !a.contains(l)).collect();
    assert_eq!(removed, [&"spike_sigma = 3.0"], "only the edited line goes");
    assert_eq!(
        added,
        [&"spike_sigma = 3.5", &"face_conf_max = 0.4", &"[qc.source.ego_demo]", &"static_energy = 0.0002"],
        "{saved}"
    );
    // Every comment (the list of injected defects) and the order of the rest are kept (a
    // new table may bring a blank line before it).
    let kept: Vec<&&str> = a.iter().filter(|l| !l.is_empty() && b.contains(l)).collect();
    let in_saved: Vec<&&str> = b.iter().filter(|l| !l.is_empty() && a.contains(l)).collect();
    assert_eq!(kept, in_saved);
    assert_eq!(
        a.iter().filter(|l| l.starts_with('#')).count(),
        b.iter().filter(|l| l.starts_with('#')).count()
    );
    // Clearing the override again removes the table this save created.
    assert!(s.clear_override(0, "static_energy").unwrap());
    assert!(!s.save_text(None).unwrap().contains("[qc.source.ego_demo]"));
}

#[test]
fn a_value_keeps_its_trailing_comment_and_a_users_empty_table_stays() {
    let text = format!(
        "{}\n[qc.source.robot_demo]\n# the user's notes\n",
        String::from_utf8(acego_loaders::ByteSource::read_all(demo_files(), "mixture.toml").unwrap())
            .unwrap()
            .replace("spike_sigma = 3.0", "spike_sigma = 3.0 # κ from the paper")
    );
    let m = common::with_config(demo_files(), &text);
    let mut s = acego_session::Session::new(m, session(demo_files()).table().clone());
    s.set_threshold(Scope::Global, "spike_sigma", ThresholdValue::Number(4.0)).unwrap();
    let saved = s.save_text(None).unwrap();
    assert!(saved.contains("spike_sigma = 4.0 # κ from the paper"), "{saved}");
    assert!(saved.contains("[qc.source.robot_demo]\n# the user's notes"), "{saved}");
}
