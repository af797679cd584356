//! Reviews: several reviewers' lines merge by the documented policy, stale labels are
//! reported and not applied, labels decide verdicts and what the summaries count, and the
//! calibration finds the threshold the labels ask for.

mod common;

use acego_core::qc::{Rule, ThresholdValue, Verdict};
use acego_loaders::review::{Label, ReviewLine, parse, rfc3339};
use acego_session::{EpisodeRef, ReviewEdit, Scope, Session, fingerprint_hex};
use common::{demo_files, session};

fn episode(s: &Session, source: usize, position: usize) -> EpisodeRef {
    *s.episodes().iter().find(|e| e.source == source && e.position == position).unwrap()
}

fn line(s: &Session, e: &EpisodeRef, who: &str, time: &str, label: Label) -> ReviewLine {
    ReviewLine {
        reviewer: who.into(),
        time: time.into(),
        source: s.source_name(e.source).into(),
        episode_index: s.table().episode_index[e.row],
        fingerprint: fingerprint_hex(s.table(), e.row),
        label,
        tags: vec![format!("by-{who}")],
        note: String::new(),
        ranges: Vec::new(),
    }
}

#[test]
fn times_are_rfc3339_utc() {
    assert_eq!(rfc3339(0.0), "1970-01-01T00:00:00Z");
    assert_eq!(rfc3339(951_782_400.0), "2000-02-29T00:00:00Z");
    assert_eq!(rfc3339(1_765_792_800.7), "2025-12-15T10:00:00Z");
    assert_eq!(rfc3339(4_102_444_800.0), "2100-01-01T00:00:00Z");
}

#[test]
fn two_reviewers_merge_with_the_cautious_policy_and_stale_labels_are_not_applied() {
    let mut s = session(demo_files());
    let clean = episode(&s, 0, 0);
    let other = episode(&s, 0, 1);
    assert_eq!(s.verdict(&clean), Verdict::Keep);
    let mut stale = line(&s, &other, "carol", "2026-12-15T09:00:00Z", Label::Reject);
    stale.fingerprint = "0000000000000000".into();
    let alice = [
        line(&s, &clean, "alice", "2026-12-15T09:00:00Z", Label::Reject),
        // alice changes her mind later: her latest line is her review.
        line(&s, &clean, "alice", "2026-12-15T09:05:00Z", Label::Keep),
    ];
    let bob = line(&s, &clean, "bob", "2026-12-15T09:01:00Z", Label::Fixup);
    // Files read in any order: the time orders each reviewer's lines.
    let text: String =
        [&alice[1], &bob, &alice[0], &stale].iter().map(|l| format!("{}\n", l.to_json())).collect();
    let (lines, problems) = parse("mixture.review.jsonl", &format!("{text}{{torn line"));
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert!(problems[0].starts_with("mixture.review.jsonl:5:"), "{problems:?}");
    s.set_reviews(lines);
    let r = s.review_of(clean.row).unwrap();
    assert_eq!(
        (r.label, r.conflict),
        (Some(Label::Fixup), true),
        "keep vs fix-up: fix-up wins, shown as a conflict"
    );
    assert_eq!(r.by["alice"].label, Label::Keep);
    assert_eq!(r.tags, ["by-alice", "by-bob"]);
    assert_eq!(s.verdict(&clean), Verdict::Fixup);
    assert_eq!(s.rule_verdict(&clean), Verdict::Keep);
    assert_eq!(s.reviews().stale.len(), 1);
    assert!(s.review_of(other.row).is_none(), "a label made on other content is not applied");
    assert_eq!(s.verdict(&other), Verdict::Keep);
    let row = s.manifest_row(clean.row);
    assert_eq!((row.verdict, row.rule_verdict, row.verdict_source), ("fixup", "keep", "review"));
    let json = s.summary_json();
    let ep = &json["episodes"][clean.row];
    assert_eq!(ep["verdict_source"], "review");
    assert_eq!(ep["review"]["conflict"], true);
    assert_eq!(json["reviews"]["stale"], 1);
    // Reject beats everything.
    let mut s2 = session(demo_files());
    s2.set_reviews(vec![
        line(&s2, &clean, "alice", "t1", Label::Keep),
        line(&s2, &clean, "bob", "t2", Label::Reject),
    ]);
    assert_eq!(s2.verdict(&clean), Verdict::Reject);
}

#[test]
fn labels_decide_what_the_summaries_count() {
    let mut s = session(demo_files());
    let spike = episode(&s, 0, 7);
    let before = (s.counts()[0].clone(), s.summary().sources[0].reliability.clone().unwrap());
    // A reviewer keeps the spike episode the rules reject: it joins the kept set.
    let edit =
        ReviewEdit { label: Label::Keep, note: "the glitch is one frame".into(), ..Default::default() };
    let l = s.review(&spike, "alice", 1_765_792_800.0, edit);
    assert_eq!((l.time.as_str(), l.label), ("2025-12-15T10:00:00Z", Label::Keep));
    assert_eq!(s.counts()[0].kept, before.0.kept + 1);
    assert_eq!(s.counts()[0].per_rule[Rule::Spike as usize], 1, "the rule still fired");
    let after = s.summary().sources[0].reliability.clone().unwrap();
    assert!(after.tau[0].jump_m > before.1.tau[0].jump_m, "its glitches now count for τ");
    // Clearing the label (keeping the note, as the C key does) gives the rules the say again.
    let clear = ReviewEdit { label: Label::Clear, ..s.own_review(&spike, "alice") };
    s.review(&spike, "alice", 1_765_792_900.0, clear);
    assert_eq!(s.counts()[0].kept, before.0.kept);
    assert_eq!(s.verdict(&spike), Verdict::Reject);
    // The own review carries tags, note and bookmarks forward.
    assert_eq!(s.own_review(&spike, "alice").note, "the glitch is one frame");
}

#[test]
fn a_suggested_threshold_flips_exactly_the_episodes_the_labels_contradict() {
    let mut s = session(demo_files());
    // Label every human episode as the rules judge it, except the static one (episode 6),
    // which the reviewer keeps: its motion energy is just below τ_static.
    let humans: Vec<EpisodeRef> = s.episodes().iter().filter(|e| e.source == 0).copied().collect();
    let lines: Vec<ReviewLine> = humans
        .iter()
        .map(|e| {
            let label = match (e.position, s.rule_verdict(e)) {
                (6, _) => Label::Keep,
                (_, Verdict::Keep) => Label::Keep,
                (_, Verdict::Fixup) => Label::Fixup,
                (_, Verdict::Reject) => Label::Reject,
            };
            line(&s, e, "alice", "2026-12-15T10:00:00Z", label)
        })
        .collect();
    s.set_reviews(lines);
    let cal = s.calibration();
    let stat = cal.iter().find(|c| c.rule == Rule::Static && c.source == 0).expect("static is calibrated");
    assert_eq!(stat.confusion.false_positive, 1, "{stat:?}");
    let sug = stat.suggestions.iter().find(|x| x.key == "static_energy").expect("a suggestion");
    let static_row = episode(&s, 0, 6).row;
    assert_eq!(sug.flips, [static_row], "exactly the contradicted episode flips");
    assert_eq!(sug.confusion.disagreements(), 0);
    assert!(sug.suggested < sug.current);
    // Every other rule agrees with these labels: nothing to suggest.
    assert!(cal.iter().filter(|c| c.rule != Rule::Static).all(|c| c.suggestions.is_empty()), "{cal:?}");
    s.set_threshold(Scope::Source(0), "static_energy", ThresholdValue::Number(sug.suggested)).unwrap();
    assert_eq!(s.rule_verdict(&episode(&s, 0, 6)), Verdict::Keep);
    assert!(s.calibration().iter().all(|c| c.rule != Rule::Static || c.confusion.false_positive == 0));
}

#[test]
fn a_rule_that_rejects_most_of_a_source_is_flagged() {
    let mut s = session(demo_files());
    assert!(s.over_flagging().is_empty(), "the demo's rules are calibrated");
    // τ_static that every human clip fails.
    s.set_threshold(Scope::Source(0), "static_energy", ThresholdValue::Number(1e3)).unwrap();
    let over = s.over_flagging();
    assert_eq!(over.len(), 1, "{over:?}");
    assert_eq!((over[0].source, over[0].rule), (0, Rule::Static));
    assert!(over[0].share > 0.5);
    assert_eq!(s.summary_json()["sources"][0]["over_flagging"][0]["rule"], "static");
}
