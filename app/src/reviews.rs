//! Review files on disk: `NAME.review.jsonl` beside the mixture TOML (or beside a bare
//! dataset folder, as `FOLDER.review.jsonl`) takes this reviewer's lines, appended one per
//! edit; every `NAME.review*.jsonl` there (colleagues' files) is merged when opening.

use std::io::Write;
use std::path::{Path, PathBuf};

use acego_loaders::review::{self, ReviewLine};
use acego_session::Session;

/// The review file for what `opened` (a mixture TOML or a dataset folder) is, and the stem
/// its siblings share.
pub fn review_file(opened: &Path) -> (PathBuf, String) {
    let name = opened.file_name().map_or_else(|| "mixture".to_owned(), |n| n.to_string_lossy().into_owned());
    let stem = name.strip_suffix(".toml").unwrap_or(&name).to_owned();
    (opened.with_file_name(review::review_file_name(&name)), stem)
}

/// Who labels are from: `$ACEGO_REVIEWER`, else `$USER`, else "reviewer".
pub fn reviewer() -> String {
    std::env::var("ACEGO_REVIEWER")
        .or_else(|_| std::env::var("USER"))
        .unwrap_or_else(|_| "reviewer".to_owned())
}

/// Read every review file of `opened` into the session; what could not be read is returned
/// as one line each (the rest still counts).
pub fn load(session: &mut Session, opened: &Path) -> Vec<String> {
    let (file, stem) = review_file(opened);
    let dir = file.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| {
                    p.file_name().is_some_and(|n| review::is_review_file(&stem, &n.to_string_lossy()))
                })
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    let (mut lines, mut problems) = (Vec::new(), Vec::new());
    for f in files {
        match std::fs::read_to_string(&f) {
            Ok(text) => {
                let (l, p) = review::parse(&f.display().to_string(), &text);
                lines.extend(l);
                problems.extend(p);
            }
            Err(e) => problems.push(format!("{}: {e}", f.display())),
        }
    }
    if !lines.is_empty() {
        session.set_reviews(lines);
    }
    let r = session.reviews();
    if !r.stale.is_empty() {
        problems.push(format!(
            "{}: {} review line(s) were made on other content of their episode and are not applied",
            file.display(),
            r.stale.len()
        ));
    }
    if !r.unknown.is_empty() {
        problems.push(format!(
            "{}: {} review line(s) name episodes this mixture lacks",
            file.display(),
            r.unknown.len()
        ));
    }
    problems
}

/// Append one line to the review file (one write, so a crash cannot interleave lines).
pub fn append(file: &Path, line: &ReviewLine) -> Result<(), String> {
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(file)
        .map_err(|e| format!("{}: {e}", file.display()))?;
    f.write_all(format!("{}\n", line.to_json()).as_bytes()).map_err(|e| format!("{}: {e}", file.display()))
}
