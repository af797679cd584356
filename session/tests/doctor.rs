//! The projection doctor on the alignment demo: each source's files or config carry one known
//! mistake while its frames show the truth. The doctor's answer must be that mistake, and
//! applying it (through the session) must make the `projection` rule pass.

use std::sync::Arc;

use acego_core::qc::Rule;
use acego_loaders::MemorySource;
use acego_loaders::demo::alignment::{CASES, build};
use acego_loaders::mixture::Mixture;
use acego_loaders::scan::ScanOptions;
use acego_session::{KeyEdit, Session, source_edits};

fn session() -> Session {
    let mut files = MemorySource::new();
    for (path, bytes) in build().expect("alignment demo builds") {
        files.insert(&path, bytes);
    }
    let m = Mixture::open_config(Arc::new(files), "mixture.toml").expect("opens");
    for s in &m.sources {
        assert!(s.layout.is_some() && s.camera.is_some(), "{}: {:?}", s.config.name, s.notices);
    }
    Session::open(m, &ScanOptions::default(), &mut |_, _| {})
}

fn rejected_by_projection(session: &Session, s: usize) -> usize {
    session
        .episodes()
        .iter()
        .filter(|e| e.source == s && session.evaluation().rows[e.row].fired(Rule::Projection))
        .count()
}

#[test]
fn the_doctor_names_each_injected_mistake_and_its_fix_makes_projection_pass() {
    let mut session = session();
    for (s, case) in CASES.iter().enumerate() {
        assert_eq!(session.source_name(s), case.source);
        let d = session.doctor_projection(s).unwrap();
        let best = d.best().unwrap();
        let before = session.mixture().sources[s].config.clone();
        let edits: Vec<KeyEdit> = source_edits(&before, &best.config);
        let keys: Vec<String> = edits.iter().map(|e| e.path.join(".")).collect();
        let table: Vec<String> = d
            .candidates
            .iter()
            .map(|c| format!("{:.3} {:?} {}", c.rank, c.evidence, c.describe()))
            .chain(d.notes.clone())
            .chain([format!("frames {}", d.frames_decoded)])
            .collect();
        match case.fix {
            None => assert!(best.is_no_change(), "{}: {table:#?}", case.source),
            Some(key) => assert!(keys.iter().any(|k| k == key), "{}: {keys:?}\n{table:#?}", case.source),
        }
        assert!(edits.len() <= 2, "{}: one fix (two keys at most): {keys:?}\n{table:#?}", case.source);
        session.apply_source_config(s, best.config.clone()).unwrap();
        assert_eq!(rejected_by_projection(&session, s), 0, "{} after the fix", case.source);
        let again = session.doctor_projection(s).unwrap();
        assert!(again.best().unwrap().is_no_change(), "{}: fixed, the doctor is content", case.source);
    }
    assert!(session.config_edits().len() >= CASES.len() - 1);
}
