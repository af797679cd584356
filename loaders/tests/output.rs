//! Atomic writes: a failed write leaves what was there and no temporary file.

use acego_loaders::output::{write_file_atomic, write_file_atomic_with};

#[test]
fn a_failing_write_leaves_the_original_and_no_temporary_file() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("atomic-write");
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("mixture.toml");
    std::fs::write(&config, "# the user's file\n").unwrap();
    // The rename onto a non-empty folder fails after the temporary file was written.
    let blocked = dir.join("taken");
    std::fs::create_dir_all(blocked.join("inside")).unwrap();
    let e = write_file_atomic(&blocked, b"new text").unwrap_err().to_string();
    assert!(e.contains("taken"), "{e}");
    assert_eq!(std::fs::read_to_string(&config).unwrap(), "# the user's file\n");
    // A writer that fails half-way (a full disk, a manifest row that cannot be encoded).
    let e = write_file_atomic_with(&config, |out| {
        out.write_all(b"# half")?;
        Err(std::io::Error::other("no space left"))
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("mixture.toml") && e.contains("no space left"), "{e}");
    assert_eq!(std::fs::read_to_string(&config).unwrap(), "# the user's file\n");
    write_file_atomic(&config, b"# saved\n").unwrap();
    assert_eq!(std::fs::read_to_string(&config).unwrap(), "# saved\n");
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "no temporary file is left behind: {names:?}");
    assert!(blocked.join("inside").is_dir(), "the folder in the way is untouched");
}
