//! `acego-view demo --out DIR` as a user runs it.

use std::process::Command;

fn demo(out: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_acego-view")).args(["demo", "--out"]).arg(out).output().unwrap()
}

#[test]
fn demo_writes_a_mixture_replaces_its_own_output_and_spares_user_folders() {
    let base = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("acego-cli-demo-{}", std::process::id()));
    let out = base.join("demo");
    let first = demo(&out);
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    for f in [
        "mixture.toml",
        "ego_demo/meta/info.json",
        "robot_demo/data/chunk-000/file-000.parquet",
        "robots/acego_bimanual/acego_bimanual.urdf",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let toml = std::fs::read(out.join("mixture.toml")).unwrap();
    // Deterministic, and a re-run replaces the folder cleanly (a stray file disappears).
    std::fs::write(out.join("stray.txt"), b"x").unwrap();
    assert!(demo(&out).status.success());
    assert!(!out.join("stray.txt").exists());
    assert_eq!(std::fs::read(out.join("mixture.toml")).unwrap(), toml);
    // The demo's folder is no dataset: opening it says which file to open, and the folder of
    // its datasets says which datasets it holds.
    let run = Command::new(env!("CARGO_BIN_EXE_acego-view")).arg("qc").arg(&out).output().unwrap();
    assert_eq!(run.status.code(), Some(2));
    let err = String::from_utf8_lossy(&run.stderr);
    let hint = format!("a folder of mixtures: open one of {}", out.join("mixture.toml").display());
    assert!(err.contains("not a LeRobot dataset (no meta/info.json); ") && err.contains(&hint), "{err}");
    let moved = base.join("datasets");
    std::fs::create_dir_all(&moved).unwrap();
    std::fs::rename(out.join("ego_demo"), moved.join("ego_demo")).unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_acego-view")).arg("qc").arg(&moved).output().unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains(&format!("a folder of datasets: open one of {}", moved.join("ego_demo").display())),
        "{err}"
    );
    std::fs::rename(moved.join("ego_demo"), out.join("ego_demo")).unwrap();
    let user = base.join("mine");
    std::fs::create_dir_all(&user).unwrap();
    std::fs::write(user.join("notes.txt"), b"keep me").unwrap();
    let refused = demo(&user);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("refusing to replace"));
    assert_eq!(std::fs::read(user.join("notes.txt")).unwrap(), b"keep me");
    std::fs::remove_dir_all(&base).ok();
}

/// Without a display the GUI says so in one line before any window is tried (winit's error
/// named its own source file); a PATH that does not exist and a bare `--headless` are named.
#[test]
fn the_gui_without_a_display_names_what_is_missing() {
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_acego-view"))
            .args(args)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .expect("run acego-view");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.lines().count(), 1, "{err}");
        err
    };
    let err = run(&[]);
    assert!(err.starts_with("error: no display (neither DISPLAY nor WAYLAND_DISPLAY is set)"), "{err}");
    assert!(!err.contains(".rs:"), "{err}");
    let err = run(&["/nonexistent/mixture.toml"]);
    assert!(err.contains("/nonexistent/mixture.toml: not found"), "{err}");
    let err = run(&["--headless"]);
    assert!(err.contains("`acego-view --headless report [PATH] --out DIR`"), "{err}");
}
