//! The `graph` command on the bundled robot and the four shared URDFs, as a user runs it.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn graph(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_acego-view")).arg("graph").args(args).output().expect("run acego-view")
}

fn graph_json(urdf: &Path, left: &str, right: &str) -> serde_json::Value {
    let out = graph(&[urdf.to_str().unwrap(), "--left-ee", left, "--right-ee", right, "--json"]);
    assert!(out.status.success(), "{}: {}", urdf.display(), String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

#[test]
fn json_contract_on_every_shared_robot() {
    let Some(shared) = acego_testkit::shared("data/urdf") else { return };
    let cases = [
        ("kuka_iiwa_pybullet/kuka_iiwa/model.urdf", "lbr_iiwa_link_6", "lbr_iiwa_link_7", 7, 6, 7),
        ("so100/example-robot-data/robots/so_arm_description/urdf/so100.urdf", "jaw", "gripper", 6, 6, 5),
        (
            "tiago_dual/example-robot-data/robots/tiago_description/robots/tiago_dual.urdf",
            "arm_left_7_link",
            "arm_right_7_link",
            129,
            10,
            10,
        ),
        (
            "simple_humanoid_ascii_stl/example-robot-data/robots/simple_humanoid_description/urdf/simple_humanoid.urdf",
            "l_wrist",
            "r_wrist",
            30,
            11,
            11,
        ),
    ];
    for (rel, left, right, nodes, left_len, right_len) in cases {
        let v = graph_json(&shared.join(rel), left, right);
        assert_eq!(v["nodes"].as_array().unwrap().len(), nodes, "{rel}");
        assert_eq!(v["feature_names"].as_array().unwrap().len(), 29);
        let features = v["features"].as_array().unwrap();
        assert_eq!(features.len(), nodes);
        assert!(features.iter().all(|row| row.as_array().unwrap().len() == 29));
        let l = v["left_chain"].as_array().unwrap();
        let r = v["right_chain"].as_array().unwrap();
        assert_eq!((l.len(), r.len()), (left_len, right_len), "{rel}");
        // The chain's last joint has the EE link as its child.
        let last = r.last().unwrap().as_str().unwrap();
        let node = v["nodes"].as_array().unwrap().iter().find(|n| n["name"] == last).unwrap();
        assert_eq!(node["child"], right, "{rel}");
        assert!(node["type"].is_string() && node["parent"].is_string());
        assert!(v["robot"].as_str().is_some_and(|s| !s.is_empty()));
    }
}

#[test]
fn tables_on_the_bundled_robot() {
    let urdf = repo().join("assets/robots/acego_bimanual/acego_bimanual.urdf");
    let out =
        graph(&[urdf.to_str().unwrap(), "--left-ee", "left_hand_link", "--right-ee", "right_hand_link"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("nodes          15 joints"), "{text}");
    assert!(text.contains("actuated       12"));
    assert!(text.contains("left   chain   6 joints: torso_joint → left_shoulder_pan"));
    assert_eq!(text.lines().filter(|l| l.starts_with("right_")).count(), 6);
    // Every feature's heading whole, each value ending under its heading's last letter.
    let ends = |line: &str| -> Vec<(usize, String)> {
        let mut out = Vec::new();
        let mut start = None;
        for (i, c) in line.char_indices().chain(std::iter::once((line.len(), ' '))) {
            match (c == ' ', start) {
                (false, None) => start = Some(i),
                (true, Some(s)) => {
                    out.push((i, line[s..i].to_owned()));
                    start = None;
                }
                _ => {}
            }
        }
        out
    };
    let header = ends(text.lines().find(|l| l.starts_with("joint ")).unwrap());
    let row = ends(text.lines().find(|l| l.starts_with("right_")).unwrap());
    let names: Vec<&str> = header[2..].iter().map(|(_, n)| n.as_str()).collect();
    assert_eq!(names, acego_core::morphology::FEATURE_NAMES);
    let at = |cells: &[(usize, String)]| cells[2..].iter().map(|c| c.0).collect::<Vec<_>>();
    assert_eq!(at(&row), at(&header), "{text}");
    // Without end effectors the chains say what is missing.
    let bare = String::from_utf8(graph(&[urdf.to_str().unwrap()]).stdout).unwrap();
    assert!(bare.contains("left   chain   0 joints: (none: give --left-ee LINK)"), "{bare}");
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("acego-graph-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let broken = dir.join("broken.urdf");
    std::fs::write(&broken, "<robot name=\"x\"><link name=\"a\"/><joint name=\"j\" type=\"fixed\"><parent link=\"nope\"/><child link=\"a\"/></joint></robot>").unwrap();
    let missing = dir.join("missing.urdf");
    let garbage = dir.join("garbage.urdf");
    std::fs::write(&garbage, "this is not xml <<<").unwrap();
    for (path, needle) in
        [(&broken, "parent link `nope`"), (&missing, "not found"), (&garbage, "not a valid URDF")]
    {
        let out = graph(&[path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{}", path.display());
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(needle) && err.contains(path.file_name().unwrap().to_str().unwrap()), "{err}");
    }
    let ee = graph(&[
        repo().join("assets/robots/acego_bimanual/acego_bimanual.urdf").to_str().unwrap(),
        "--right-ee",
        "ghost",
    ]);
    assert_eq!(ee.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&ee.stderr).contains("right end-effector link `ghost`"));
    // A star of 2,100 joints: its dense adjacency is refused as JSON (10,000 took 1.6 GB and a
    // minute), and the tables still print.
    let star = dir.join("star.urdf");
    let links: String = (0..2101).map(|i| format!("<link name=\"l{i}\"/>")).collect();
    let joints: String = (1..2101)
        .map(|i| {
            format!("<joint name=\"j{i}\" type=\"fixed\"><parent link=\"l0\"/><child link=\"l{i}\"/></joint>")
        })
        .collect();
    std::fs::write(&star, format!("<robot name=\"star\">{links}{joints}</robot>")).unwrap();
    let out = graph(&[star.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("star.urdf: 2100 joints: --json writes the dense 2100×2100 adjacency, for at most 2048"),
        "{err}"
    );
    assert!(graph(&[star.to_str().unwrap()]).status.success());
    std::fs::remove_dir_all(&dir).ok();
}
