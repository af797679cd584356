//! The bad-input corpus: malformed, absurd and hostile inputs of every kind (info.json, episode
//! metadata, parquet, mp4, mixture TOML, URDF and meshes, output paths), generated from the
//! table below onto copies of the demo's robot dataset and of a LeRobot-written dataset, and
//! run through every command. Each run must end within its time limit, by exit code (no
//! signal, no panic), in the expected class, with one error line naming the file and the key,
//! and leave every input byte as it was.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Debug builds on two cores; a hang is anything far beyond the slowest healthy run (~5 s).
const LIMIT: Duration = Duration::from_secs(120);

#[derive(Clone, Copy, Debug, PartialEq)]
enum Expect {
    /// Exit 2 with one `error:` line holding every word.
    Refused,
    /// Exit 0 or 1 (a verdict); the words appear somewhere in the output.
    Accepted,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Base {
    /// The demo's robot dataset (v3.0, images in parquet) with a robot-only mixture.toml.
    Robot,
    /// A LeRobot-written v2.1 dataset with AV1 videos, opened as a folder.
    Video,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Cmd {
    Qc,
    Report,
    /// `report` whose `--sarif` file is the case's target.
    Sarif,
    ExportRrd,
    Export,
    Graph,
}

type Edit = Box<dyn Fn(&Path) + Send + Sync>;
/// A file a case adds beside its edit: (path, bytes).
type ExtraFile = (&'static str, Vec<u8>);
/// A text edit: (key, text replaced, replacement, words the message must hold).
type TextCase<'a> = (&'a str, &'a str, String, &'a [&'a str]);

struct Case {
    name: String,
    base: Base,
    edit: Edit,
    expect: Expect,
    words: Vec<String>,
    /// The commands run, each with its own expected class.
    cmds: Vec<(Cmd, Expect)>,
}

/// The commands that read a mixture: the report renders only where refusal is quick or a case
/// asks for it (rendering is the slow part and is covered by the report tests).
fn mixture_cmds(expect: Expect) -> Vec<(Cmd, Expect)> {
    let cmds = match expect {
        Expect::Refused => &[Cmd::Qc, Cmd::Report, Cmd::ExportRrd, Cmd::Export][..],
        Expect::Accepted => &[Cmd::Qc, Cmd::ExportRrd, Cmd::Export],
    };
    cmds.iter().map(|&c| (c, expect)).collect()
}

fn case(name: impl Into<String>, base: Base, expect: Expect, words: &[&str], edit: Edit) -> Case {
    Case {
        name: name.into(),
        base,
        edit,
        expect,
        words: words.iter().map(|w| (*w).to_owned()).collect(),
        cmds: mixture_cmds(expect),
    }
}

const INFO: &str = "robot_demo/meta/info.json";
const EPISODES: &str = "robot_demo/meta/episodes/chunk-000/file-000.parquet";
const DATA: &str = "robot_demo/data/chunk-000/file-000.parquet";
const V21_INFO: &str = "meta/info.json";
const V21_EPISODES: &str = "meta/episodes.jsonl";
const V21_DATA: &str = "data/chunk-000/episode_000001.parquet";
const V21_VIDEO: &str = "videos/chunk-000/observation.images.cam_high/episode_000001.mp4";
const URDF: &str = "robots/acego_bimanual/acego_bimanual.urdf";

fn json_set(file: &'static str, pointer: &'static str, value: &'static str) -> Edit {
    Box::new(move |dir| {
        let path = dir.join(file);
        let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
        let (parent, key) = pointer.rsplit_once('/').unwrap();
        let slot = v.pointer_mut(parent).unwrap_or_else(|| panic!("{pointer} in {file}"));
        if value == "<remove>" {
            slot.as_object_mut().unwrap().remove(key);
        } else {
            let new: serde_json::Value = serde_json::from_str(value).unwrap();
            match slot {
                serde_json::Value::Array(a) => a[key.parse::<usize>().unwrap()] = new,
                serde_json::Value::Object(o) => {
                    o.insert(key.to_owned(), new);
                }
                _ => panic!("{pointer} is not in a container"),
            }
        }
        std::fs::write(&path, serde_json::to_vec_pretty(&v).unwrap()).unwrap();
    })
}

fn write(file: &'static str, bytes: Vec<u8>) -> Edit {
    Box::new(move |dir| std::fs::write(dir.join(file), &bytes).unwrap())
}

fn truncate(file: &'static str, keep: f64) -> Edit {
    Box::new(move |dir| {
        let path = dir.join(file);
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..(bytes.len() as f64 * keep) as usize]).unwrap();
    })
}

/// Overwrites `len` bytes at `at` (a fraction of the file) with a fixed pattern.
fn scribble(file: &'static str, at: f64, len: usize) -> Edit {
    Box::new(move |dir| {
        let path = dir.join(file);
        let mut bytes = std::fs::read(&path).unwrap();
        let start = (bytes.len() as f64 * at) as usize;
        for (i, b) in bytes.iter_mut().skip(start).take(len).enumerate() {
            *b = (i as u8).wrapping_mul(37) ^ 0xA5;
        }
        std::fs::write(&path, &bytes).unwrap();
    })
}

fn remove(file: &'static str) -> Edit {
    Box::new(move |dir| std::fs::remove_file(dir.join(file)).unwrap())
}

fn fifo(file: &'static str) -> Edit {
    Box::new(move |dir| {
        let path = dir.join(file);
        std::fs::remove_file(&path).unwrap();
        assert!(Command::new("mkfifo").arg(&path).status().unwrap().success(), "mkfifo");
    })
}

fn directory(file: &'static str) -> Edit {
    Box::new(move |dir| {
        let path = dir.join(file);
        std::fs::remove_file(&path).unwrap();
        std::fs::create_dir(&path).unwrap();
    })
}

fn symlink_to(file: &'static str, target: &'static str) -> Edit {
    Box::new(move |dir| {
        let path = dir.join(file);
        std::fs::remove_file(&path).unwrap();
        std::os::unix::fs::symlink(target, &path).unwrap();
    })
}

/// Replaces text in a file (the mixture, the URDF); the text must be there.
fn replace(file: &'static str, from: &'static str, to: String) -> Edit {
    Box::new(move |dir| {
        let path = dir.join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains(from), "`{from}` in {file}");
        std::fs::write(&path, text.replacen(from, &to, 1)).unwrap();
    })
}

fn toml(from: &'static str, to: &str) -> Edit {
    replace("mixture.toml", from, to.to_owned())
}

fn lines(file: &'static str, f: fn(Vec<String>) -> Vec<String>) -> Edit {
    Box::new(move |dir| {
        let path = dir.join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let out = f(text.lines().map(str::to_owned).collect());
        std::fs::write(&path, out.join("\n") + "\n").unwrap();
    })
}

/// The mixture of the robot base: the demo's robot source, its robot and its QC.
const MIXTURE: &str = r#"# bad-input corpus base
[[source]]
name = "robot_demo"
kind = "robot"
path = "robot_demo"
layout = "eef_cam"
weight = 0.7
robot = "acego_bimanual"
[source.camera]
key = "observation.images.head"
convention = "opencv"
fx = 260.0
fy = 260.0
cx = 160.0
cy = 120.0

[robots.acego_bimanual]
urdf = "robots/acego_bimanual/acego_bimanual.urdf"
base_link = "base_link"
left_ee = "left_hand_link"
right_ee = "right_hand_link"
package_roots = ["robots"]

[qc]
duration_min_s = 4.0
duration_max_s = 30.0
spike_sigma = 3.0
spike_fraction = 0.05

[chunking]
target_s = 2.0
"#;

fn info_cases(out: &mut Vec<Case>) {
    use Expect::*;
    let refused = [
        ("fps", "0"),
        ("fps", "-20"),
        ("fps", "1e308"),
        ("fps", "1e-300"),
        ("fps", "\"twenty\""),
        ("fps", "null"),
        ("fps", "<remove>"),
        ("chunks_size", "0"),
        ("chunks_size", "-5"),
        ("chunks_size", "1e20"),
        ("chunks_size", "\"many\""),
        ("data_path", "\"/etc/passwd\""),
        ("data_path", "\"../../outside/{chunk_index:03d}.parquet\""),
        ("data_path", "\"data/chunk-{chunk_index:99999d}/file-{file_index:03d}.parquet\""),
        ("data_path", "\"data/chunk-{chunk_index:03d}/file-{nonsense}.parquet\""),
        ("data_path", "5"),
        ("data_path", "<remove>"),
        ("video_path", "\"/abs/{video_key}.mp4\""),
        ("video_path", "\"../{video_key}/x.mp4\""),
        ("video_path", "\"videos/{video_key}/{chunk_index:1000000000000d}.mp4\""),
        ("total_episodes", "-1"),
        ("total_episodes", "\"four\""),
        ("total_frames", "-480"),
        ("codebase_version", "\"v9.9\""),
        ("codebase_version", "3"),
        ("codebase_version", "<remove>"),
        ("features", "[]"),
        ("features", "<remove>"),
        ("features", "{\"action\": 7}"),
        ("features/observation.state/shape", "[4294967296, 4294967296, 4294967296]"),
        ("features/observation.state/shape", "[-12]"),
        ("features/observation.state/shape", "[1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1]"),
        ("features/observation.state/shape", "\"12\""),
        ("features/observation.state/dtype", "7"),
        ("features/observation.images.head/shape", "[1e30, 320, 3]"),
    ];
    for (key, value) in refused {
        let pointer: &'static str = Box::leak(format!("/{key}").into_boxed_str());
        let leaf = key.rsplit('/').next().unwrap();
        let mut words: Vec<&str> = vec!["info.json", leaf];
        // An absurd number is shown as the file writes it, not as its 300 digits.
        if key == "fps" && value.starts_with("1e") {
            words.push(Box::leak(format!("{value} is outside").into_boxed_str()));
        }
        out.push(case(
            format!("info {key} = {value}"),
            Base::Robot,
            Refused,
            &words,
            json_set(INFO, pointer, value),
        ));
    }
    // In range, if odd: the dataset opens and gets verdicts.
    for (key, value) in [
        ("fps", "0.5"),
        ("fps", "1000"),
        ("robot_type", "\"\u{30ed}\u{30dc}\u{30c3}\u{30c8}\""),
        ("splits", "<remove>"),
        ("splits", "\"0:4\""),
        ("features/observation.images.head/names", "null"),
    ] {
        let pointer: &'static str = Box::leak(format!("/{key}").into_boxed_str());
        out.push(case(
            format!("info {key} = {value}"),
            Base::Robot,
            Accepted,
            &[],
            json_set(INFO, pointer, value),
        ));
    }
    let whole: [(&str, Vec<u8>); 7] = [
        ("empty", Vec::new()),
        ("not JSON", b"{ this is not json".to_vec()),
        ("a list", b"[1, 2, 3]".to_vec()),
        ("a string", b"\"v3.0\"".to_vec()),
        ("nested 100000 deep", [vec![b'['; 100_000], vec![b']'; 100_000]].concat()),
        ("binary", (0..4096u32).map(|i| (i * 7919 % 251) as u8).collect()),
        ("a BOM and garbage", b"\xef\xbb\xbf{\"fps\": }".to_vec()),
    ];
    for (what, bytes) in whole {
        out.push(case(format!("info.json {what}"), Base::Robot, Refused, &["info.json"], write(INFO, bytes)));
    }
    out.push(case("info.json truncated", Base::Robot, Refused, &["info.json"], truncate(INFO, 0.5)));
    out.push(case("info.json missing", Base::Robot, Refused, &["info.json", "not found"], remove(INFO)));
    out.push(case("info.json a FIFO", Base::Robot, Refused, &["info.json", "regular"], fifo(INFO)));
    out.push(case("info.json a folder", Base::Robot, Refused, &["info.json", "regular"], directory(INFO)));
    out.push(case(
        "info.json a link out of the dataset",
        Base::Robot,
        Refused,
        &["info.json"],
        symlink_to(INFO, "/etc/hostname"),
    ));
    // v2.1, whose info.json also names the video path and the video features.
    for (key, value) in [
        ("fps", "0"),
        ("video_path", "\"/etc/{video_key}.mp4\""),
        ("video_path", "7"),
        ("total_episodes", "1e300"),
    ] {
        let pointer: &'static str = Box::leak(format!("/{key}").into_boxed_str());
        let leaf = key.rsplit('/').next().unwrap();
        out.push(case(
            format!("v2.1 info {key} = {value}"),
            Base::Video,
            Refused,
            &["info.json", leaf],
            json_set(V21_INFO, pointer, value),
        ));
    }
    // A camera of a dtype or shape nobody decodes is not a camera: the rows still audit.
    for (key, value) in [
        ("features/observation.images.cam_high/shape", "[0, 0, 3]"),
        ("features/observation.images.cam_high/dtype", "\"hologram\""),
    ] {
        let pointer: &'static str = Box::leak(format!("/{key}").into_boxed_str());
        out.push(case(
            format!("v2.1 info {key} = {value}"),
            Base::Video,
            Accepted,
            &[],
            json_set(V21_INFO, pointer, value),
        ));
    }
}

fn episode_meta_cases(out: &mut Vec<Case>) {
    use Expect::*;
    for (what, edit) in [
        ("truncated", truncate(EPISODES, 0.5)),
        ("empty", write(EPISODES, Vec::new())),
        ("not parquet", write(EPISODES, b"PAR1 but not really".to_vec())),
        ("scribbled footer", scribble(EPISODES, 0.97, 64)),
        ("missing", remove(EPISODES)),
        ("a FIFO", fifo(EPISODES)),
        ("a folder", directory(EPISODES)),
    ] {
        out.push(case(format!("v3.0 episodes {what}"), Base::Robot, Refused, &["meta/episodes"], edit));
    }
    for (what, footer) in acego_testkit::CLAIMING_FOOTERS {
        let edit = write(EPISODES, acego_testkit::footer_only(footer));
        out.push(case(
            format!("v3.0 episodes claiming {what}"),
            Base::Robot,
            Refused,
            &["footer byte"],
            edit,
        ));
    }
    // One jsonl line per episode: duplicates, holes and nonsense are refused naming the line.
    fn dup(mut l: Vec<String>) -> Vec<String> {
        l.push(l[0].clone());
        l
    }
    fn garbage(mut l: Vec<String>) -> Vec<String> {
        l[1] = "{\"episode_index\": ".into();
        l
    }
    fn negative(mut l: Vec<String>) -> Vec<String> {
        l[1] = l[1].replacen("\"episode_index\": 1", "\"episode_index\": -1", 1);
        l
    }
    fn huge_length(mut l: Vec<String>) -> Vec<String> {
        let v: serde_json::Value = serde_json::from_str(&l[1]).unwrap();
        let mut v = v.as_object().unwrap().clone();
        v.insert("length".into(), serde_json::json!(1e300));
        l[1] = serde_json::Value::Object(v).to_string();
        l
    }
    fn as_string(mut l: Vec<String>) -> Vec<String> {
        l[2] = "\"episode 2\"".into();
        l
    }
    for (what, f, words) in [
        ("a duplicate episode_index", dup as fn(_) -> _, &["episodes.jsonl", "episode_index"][..]),
        ("a broken line", garbage, &["episodes.jsonl", "line 2"]),
        ("a negative episode_index", negative, &["episodes.jsonl", "episode_index"]),
        ("a length of 1e300", huge_length, &["episodes.jsonl", "length"]),
        ("a line that is a string", as_string, &["episodes.jsonl", "line 3"]),
    ] {
        out.push(case(
            format!("v2.1 episodes.jsonl {what}"),
            Base::Video,
            Refused,
            words,
            lines(V21_EPISODES, f),
        ));
    }
    for (what, edit) in [
        ("empty", write(V21_EPISODES, Vec::new())),
        ("missing", remove(V21_EPISODES)),
        ("a FIFO", fifo(V21_EPISODES)),
        ("deeply nested", write(V21_EPISODES, [vec![b'['; 50_000], vec![b']'; 50_000]].concat())),
    ] {
        out.push(case(
            format!("v2.1 episodes.jsonl {what}"),
            Base::Video,
            Refused,
            &["episodes.jsonl"],
            edit,
        ));
    }
    out.push(case(
        "v2.1 tasks.jsonl garbage",
        Base::Video,
        Refused,
        &["tasks.jsonl", "line 1"],
        write("meta/tasks.jsonl", b"{{{{ not json\n".to_vec()),
    ));
}

fn data_cases(out: &mut Vec<Case>) {
    use Expect::*;
    // One data file holds every v3.0 episode: each episode becomes unreadable, the run goes on.
    for (what, edit) in [
        ("truncated", truncate(DATA, 0.6)),
        ("empty", write(DATA, Vec::new())),
        ("missing", remove(DATA)),
        ("a FIFO", fifo(DATA)),
        ("a folder", directory(DATA)),
    ] {
        out.push(case(format!("v3.0 data {what}"), Base::Robot, Accepted, &["unreadable"], edit));
    }
    // Parquet pages carry no checksum: scribbled bytes may decode to other values (a verdict).
    for (what, edit) in [
        ("v3.0 data scribbled middle", scribble(DATA, 0.5, 4096)),
        ("v3.0 data scribbled footer", scribble(DATA, 0.995, 40)),
    ] {
        out.push(case(what, Base::Robot, Accepted, &[], edit));
    }
    out.push(case("v2.1 data scribbled", Base::Video, Accepted, &[], scribble(V21_DATA, 0.4, 2048)));
    // A v2.1 file per episode: only that episode is unreadable.
    for (what, edit) in [
        ("truncated", truncate(V21_DATA, 0.3)),
        ("missing", remove(V21_DATA)),
        ("a FIFO", fifo(V21_DATA)),
        ("replaced by JSON", write(V21_DATA, b"{\"not\": \"parquet\"}".to_vec())),
    ] {
        out.push(case(format!("v2.1 data {what}"), Base::Video, Accepted, &["unreadable"], edit));
    }
    for (what, footer) in acego_testkit::CLAIMING_FOOTERS {
        let edit = write(V21_DATA, acego_testkit::footer_only(footer));
        out.push(case(format!("v2.1 data claiming {what}"), Base::Video, Accepted, &["unreadable"], edit));
    }
    // Declared types that the columns do not have: a shape that does not fit is unreadable;
    // a declared string over numbers reads the numbers.
    for (key, value, words) in [
        ("features/action.left_gripper/dtype", "\"string\"", &[][..]),
        ("features/action.left_eef_pos_cam/shape", "[16]", &["unreadable"]),
        ("features/observation.state/shape", "[3]", &["unreadable"]),
    ] {
        let pointer: &'static str = Box::leak(format!("/{key}").into_boxed_str());
        out.push(case(
            format!("declared {key} = {value} against the parquet column"),
            Base::Robot,
            Accepted,
            words,
            json_set(INFO, pointer, value),
        ));
    }
}

fn video_cases(out: &mut Vec<Case>) {
    use Expect::*;
    // The sync rule demuxes every video: one that does not open makes its episode unreadable.
    for (what, edit) in [
        ("truncated to its header", truncate(V21_VIDEO, 0.02)),
        ("empty", write(V21_VIDEO, Vec::new())),
        ("scribbled box headers", scribble(V21_VIDEO, 0.0, 64)),
        ("missing", remove(V21_VIDEO)),
        ("a FIFO", fifo(V21_VIDEO)),
        ("a folder", directory(V21_VIDEO)),
        (
            "random bytes",
            write(V21_VIDEO, (0..65536u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8).collect()),
        ),
        (
            "a box claiming 4 GiB",
            write(V21_VIDEO, [&[0xFF, 0xFF, 0xFF, 0xF0][..], b"moov", &[0u8; 64]].concat()),
        ),
        // re_mp4 reads a child of size 0 inside `moov` for ever: the scan's reader stops it,
        // and `export-rrd`, whose SDK parses the file again, spun until it was killed.
        (
            "a box tree that loops",
            write(
                V21_VIDEO,
                [&[0, 0, 0, 16][..], b"ftypisom", &[0; 4], &[0, 0, 0, 24], b"moov", &[0; 16]].concat(),
            ),
        ),
    ] {
        out.push(case(
            format!("v2.1 mp4 {what}"),
            Base::Video,
            Accepted,
            &["unreadable", "episode_000001.mp4"],
            edit,
        ));
    }
    // Damage inside the samples shows where frames decode (the report's views), not in the demux.
    for (what, edit) in
        [("truncated", truncate(V21_VIDEO, 0.5)), ("scribbled", scribble(V21_VIDEO, 0.3, 8192))]
    {
        let mut c = case(format!("v2.1 mp4 {what}"), Base::Video, Accepted, &[], edit);
        c.cmds.push((Cmd::Report, Accepted));
        out.push(c);
    }
}

fn mixture_cases(out: &mut Vec<Case>) {
    use Expect::*;
    let weight = "weight = 0.7";
    let path = "path = \"robot_demo\"";
    let fx = "fx = 260.0";
    let fy = "fy = 260.0";
    let dur = "duration_min_s = 4.0";
    let spike = "spike_fraction = 0.05";
    let target = "target_s = 2.0";
    let layout = "layout = \"eef_cam\"";
    let kind = "kind = \"robot\"";
    let robot = "robot = \"acego_bimanual\"";
    let urdf = "urdf = \"robots/acego_bimanual/acego_bimanual.urdf\"";
    let conv = "convention = \"opencv\"";
    let refused: Vec<TextCase> = vec![
        ("weight", weight, "weight = -1.0".into(), &["mixture.toml", "weight"]),
        ("weight", weight, "weight = nan".into(), &["mixture.toml", "weight"]),
        ("weight", weight, "weight = inf".into(), &["mixture.toml", "weight"]),
        ("weight", weight, "weight = \"heavy\"".into(), &["mixture.toml", "weight"]),
        ("path", path, "path = \"\"".into(), &["mixture.toml", "path"]),
        ("path", path, "path = \".\"".into(), &["mixture.toml", "path"]),
        ("path", path, "path = \"mixture.toml\"".into(), &["mixture.toml", "path"]),
        (
            "path",
            path,
            "path = \"no_such_dataset\"".into(),
            &["mixture.toml", "source.0.path", "no_such_dataset"],
        ),
        ("path", path, "path = \"../../../../etc\"".into(), &["mixture.toml", "path"]),
        ("path", path, "path = \"robot_demo/../../x\"".into(), &["mixture.toml", "path"]),
        ("path", path, "path = 7".into(), &["mixture.toml", "path"]),
        ("name", "name = \"robot_demo\"", "name = \"../../evil\"".into(), &["source.0.name", "cannot name"]),
        ("name", "name = \"robot_demo\"", "name = \"a b/c\"".into(), &["source.0.name", "cannot name"]),
        ("name", "name = \"robot_demo\"", "name = \"\"".into(), &["source.0.name", "cannot name"]),
        ("fx", fx, "fx = 0.0".into(), &["mixture.toml", "fx"]),
        ("fx", fx, "fx = -260.0".into(), &["mixture.toml", "fx"]),
        ("fy", fy, "fy = nan".into(), &["mixture.toml", "fy"]),
        ("fy", fy, "fy = inf".into(), &["mixture.toml", "fy"]),
        ("cx", "cx = 160.0", "cx = nan".into(), &["mixture.toml", "cx"]),
        (
            "distortion",
            conv,
            format!("{conv}\ndistortion = {{ model = \"brown_conrady\", k = [1.0, 2.0, nan] }}"),
            &["mixture.toml", "distortion"],
        ),
        (
            "distortion",
            conv,
            format!(
                "{conv}\ndistortion = {{ model = \"brown_conrady\", k = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0] }}"
            ),
            &["mixture.toml", "distortion"],
        ),
        (
            "distortion",
            conv,
            format!("{conv}\ndistortion = {{ model = \"fisheye_of_doom\", k = [] }}"),
            &["mixture.toml", "fisheye_of_doom"],
        ),
        ("convention", conv, "convention = \"sideways\"".into(), &["mixture.toml", "convention"]),
        ("kind", kind, "kind = \"alien\"".into(), &["mixture.toml", "kind"]),
        ("layout", layout, "layout = \"spaghetti\"".into(), &["mixture.toml", "layout"]),
        ("duration_min_s", dur, "duration_min_s = nan".into(), &["mixture.toml", "duration_min_s"]),
        ("duration_min_s", dur, "duration_min_s = -4.0".into(), &["mixture.toml", "duration_min_s"]),
        ("duration_min_s", dur, "duration_min_s = 99.0".into(), &["mixture.toml", "duration"]),
        ("spike_fraction", spike, "spike_fraction = 0.6".into(), &["mixture.toml", "spike_fraction"]),
        ("spike_fraction", spike, "spike_fraction = -0.1".into(), &["mixture.toml", "spike_fraction"]),
        (
            "spike_sigma",
            "spike_sigma = 3.0",
            "spike_sigma = 1e300".into(),
            &["mixture.toml", "spike_sigma", "1e300 is outside"],
        ),
        (
            "duration_max_s",
            "duration_max_s = 30.0",
            "duration_max_s = 1e300".into(),
            &["mixture.toml", "duration_max_s", "1e300 is outside"],
        ),
        ("target_s", target, "target_s = 1e308".into(), &["mixture.toml", "target_s", "1e308 is outside"]),
        ("target_s", target, "target_s = 0.0".into(), &["mixture.toml", "target_s"]),
        ("target_s", target, "target_s = -2.0".into(), &["mixture.toml", "target_s"]),
        ("target_s", target, "target_s = nan".into(), &["mixture.toml", "target_s"]),
        ("urdf", urdf, "urdf = \"../../../../etc/passwd\"".into(), &["mixture.toml", "urdf"]),
        (
            "package_roots",
            "package_roots = [\"robots\"]",
            "package_roots = [\"../../..\"]".into(),
            &["mixture.toml", "package_roots"],
        ),
        ("an unknown key", weight, "wieght = 0.7".into(), &["mixture.toml", "wieght"]),
        ("a duplicate key", weight, "weight = 0.7\nweight = 0.3".into(), &["mixture.toml", "weight"]),
        (
            "a string for a table",
            "[source.camera]",
            "camera = \"head\"\n[source.x]".into(),
            &["mixture.toml"],
        ),
        ("syntax", "[qc]", "[qc".into(), &["mixture.toml"]),
        (
            "extrinsic",
            robot,
            format!(
                "{robot}\n[source.extrinsic]\ntranslation = [0.0, 0.0, nan]\nquat_xyzw = [0.0, 0.0, 0.0, 1.0]"
            ),
            &["mixture.toml", "translation"],
        ),
        (
            "extrinsic",
            robot,
            format!(
                "{robot}\n[source.extrinsic]\ntranslation = [0.0, 0.0, 0.0]\nquat_xyzw = [0.0, 0.0, 0.0, 0.0]"
            ),
            &["mixture.toml", "quat"],
        ),
        (
            "extrinsic",
            robot,
            format!(
                "{robot}\n[source.extrinsic]\ntranslation = [0.0, 0.0, 0.0]\nrotation = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 2.0]"
            ),
            &["mixture.toml", "rotation"],
        ),
        (
            "gripper",
            robot,
            format!("{robot}\n[source.gripper]\nclosed = 0.05\nopen = 0.05"),
            &["mixture.toml", "gripper"],
        ),
        (
            "gripper",
            robot,
            format!("{robot}\n[source.gripper]\nclosed = nan\nopen = 0.08"),
            &["mixture.toml", "closed"],
        ),
        ("w_data", weight, "weight = 0.7\nw_data = -0.5".into(), &["mixture.toml", "w_data"]),
        (
            "a robot-less unknown column",
            weight,
            "weight = 0.7\ncolumns = 5".into(),
            &["mixture.toml", "columns"],
        ),
    ];
    for (key, from, to, words) in refused {
        out.push(case(
            format!("mixture {key}: {}", to.lines().last().unwrap()),
            Base::Robot,
            Refused,
            words,
            toml(from, &to),
        ));
    }
    let whole: [(&str, Vec<u8>); 6] = [
        ("empty", Vec::new()),
        ("binary", (0..2048u32).map(|i| (i * 131 % 256) as u8).collect()),
        (
            "nested arrays 10000 deep",
            format!("x = {}{}", "[".repeat(10_000), "]".repeat(10_000)).into_bytes(),
        ),
        (
            "nested tables 10000 deep",
            format!("x = {}{}", "{ a = ".repeat(10_000), "}".repeat(10_000)).into_bytes(),
        ),
        ("a 200-character key path", format!("[{}]\n", vec!["k"; 100].join(".")).into_bytes()),
        ("not UTF-8", b"[[source]]\nname = \"\xff\xfe\"\n".to_vec()),
    ];
    for (what, bytes) in whole {
        out.push(case(
            format!("mixture.toml {what}"),
            Base::Robot,
            Refused,
            &["mixture.toml"],
            write("mixture.toml", bytes),
        ));
    }
    out.push(case(
        "mixture.toml a FIFO",
        Base::Robot,
        Refused,
        &["mixture.toml", "regular"],
        fifo("mixture.toml"),
    ));
    out.push(case(
        "mixture.toml a folder",
        Base::Robot,
        Refused,
        &["mixture.toml"],
        directory("mixture.toml"),
    ));
    out.push(case(
        "mixture source named twice",
        Base::Robot,
        Refused,
        &["mixture.toml", "robot_demo"],
        toml(
            "[robots.acego_bimanual]",
            &format!(
                "{}\n[robots.acego_bimanual]",
                MIXTURE.split("[robots").next().unwrap().replace("# bad-input corpus base\n", "")
            ),
        ),
    ));
    // Odd but meaningful: accepted, with a verdict.
    let accepted: Vec<TextCase> = vec![
        ("an unknown robot id", robot, "robot = \"ghost_bot\"".into(), &["ghost_bot"]),
        (
            "a non-Latin source name",
            "name = \"robot_demo\"",
            "name = \"\u{30ed}\u{30dc}\u{30c3}\u{30c8}_\u{0434}\u{0435}\u{043c}\u{043e}\"".into(),
            &[],
        ),
        (
            "a right-to-left source name",
            "name = \"robot_demo\"",
            "name = \"\u{05e8}\u{05d5}\u{05d1}\u{05d5}\u{05d8}\"".into(),
            &[],
        ),
        ("an emoji source name", "name = \"robot_demo\"", "name = \"robot \u{1f916}\"".into(), &[]),
        ("a tiny positive weight", weight, "weight = 1e-300".into(), &[]),
        ("a zero weight", weight, "weight = 0.0".into(), &[]),
        ("spike_fraction at its bound", spike, "spike_fraction = 0.5".into(), &[]),
        // A local mixture may name any file; it is no URDF, so the robot is a notice.
        ("an absolute urdf path", urdf, "urdf = \"/etc/passwd\"".into(), &[]),
        ("spike_sigma at zero", "spike_sigma = 3.0", "spike_sigma = 0.0".into(), &[]),
        (
            "no [qc]",
            "[qc]\nduration_min_s = 4.0\nduration_max_s = 30.0\nspike_sigma = 3.0\nspike_fraction = 0.05\n",
            String::new(),
            &[],
        ),
    ];
    for (what, from, to, words) in accepted {
        let mut c = case(format!("mixture {what}"), Base::Robot, Accepted, words, toml(from, &to));
        if what.contains("source name") {
            c.cmds.push((Cmd::Report, Accepted));
        }
        out.push(c);
    }
}

/// `graph` refuses a broken URDF; the mixture commands audit the episodes without the robot
/// (its problem is a notice, as for a missing mesh).
fn urdf_case(what: &str, words: &[&str], edit: Edit) -> Case {
    let mut c = case(format!("URDF {what}"), Base::Robot, Expect::Refused, words, edit);
    c.cmds =
        [Cmd::Qc, Cmd::Report, Cmd::ExportRrd, Cmd::Export].iter().map(|&m| (m, Expect::Accepted)).collect();
    c.cmds.insert(0, (Cmd::Graph, Expect::Refused));
    c
}

fn urdf_cases(out: &mut Vec<Case>) {
    use Expect::*;
    let origin = "<origin xyz=\"0 0 0.1\"/>";
    let deep = |n: usize| format!("{}{}", "<group>".repeat(n), "</group>".repeat(n));
    let refused: Vec<TextCase> = vec![
        (
            "a NaN joint origin",
            origin,
            "<origin xyz=\"0 nan 0.1\"/>".into(),
            &["acego_bimanual.urdf", "torso_joint"],
        ),
        (
            "an inf joint origin",
            origin,
            "<origin xyz=\"0 0 inf\"/>".into(),
            &["acego_bimanual.urdf", "torso_joint"],
        ),
        (
            "a NaN rpy",
            origin,
            "<origin xyz=\"0 0 0.1\" rpy=\"nan 0 0\"/>".into(),
            &["acego_bimanual.urdf", "torso_joint"],
        ),
        (
            "an unknown parent link",
            "<parent link=\"base_link\"/><child link=\"torso_link\"/>",
            "<parent link=\"nowhere\"/><child link=\"torso_link\"/>".into(),
            &["acego_bimanual.urdf", "nowhere"],
        ),
        (
            "a joint cycle",
            "<parent link=\"base_link\"/><child link=\"torso_link\"/>",
            "<parent link=\"head_link\"/><child link=\"torso_link\"/>".into(),
            &["acego_bimanual.urdf"],
        ),
        (
            "nesting 10000 deep",
            "<link name=\"head_camera_optical_link\"/>",
            format!("<link name=\"head_camera_optical_link\"/>{}", deep(10_000)),
            &["acego_bimanual.urdf", "deep"],
        ),
        (
            "nesting 100000 deep",
            "<link name=\"head_camera_optical_link\"/>",
            format!("<link name=\"head_camera_optical_link\"/>{}", deep(100_000)),
            &["acego_bimanual.urdf", "deep"],
        ),
        (
            "an unclosed tag",
            "<robot name=\"acego_bimanual\">",
            "<robot name=\"acego_bimanual\"><link".into(),
            &["acego_bimanual.urdf"],
        ),
        (
            "a NaN box size",
            "<box size=\"0.3 0.4 0.1\"/>",
            "<box size=\"0.3 nan 0.1\"/>".into(),
            &["acego_bimanual.urdf", "base_link"],
        ),
        ("a NaN axis", "<axis xyz=\"0 0 1\"/>", "<axis xyz=\"nan 0 1\"/>".into(), &["acego_bimanual.urdf"]),
    ];
    for (what, from, to, words) in refused {
        out.push(urdf_case(what, words, replace(URDF, from, to)));
    }
    for (what, edit, words) in [
        ("empty", write(URDF, Vec::new()), &["acego_bimanual.urdf"][..]),
        ("missing", remove(URDF), &["acego_bimanual.urdf", "not found"]),
        ("a FIFO", fifo(URDF), &["acego_bimanual.urdf", "regular"]),
        ("binary", write(URDF, (0..4096u32).map(|i| (i * 97 % 256) as u8).collect()), &["acego_bimanual.urdf"]),
        ("a billion-laughs entity", write(URDF, b"<?xml version=\"1.0\"?><!DOCTYPE r [<!ENTITY a \"aaaaaaaaaa\"><!ENTITY b \"&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;\"><!ENTITY c \"&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;\"><!ENTITY d \"&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;\">]><robot name=\"&d;\"><link name=\"a\"/></robot>".to_vec()), &["acego_bimanual.urdf"]),
    ] {
        out.push(urdf_case(what, words, edit));
    }
    // Meshes: a bad mesh is a warning on that link, the robot and the episodes still audit.
    let visual = "<box size=\"0.15 0.3 0.5\"/>";
    let meshes: Vec<(&str, String, Option<ExtraFile>)> = vec![
        ("a missing mesh", "<mesh filename=\"package://acego_bimanual/none.stl\"/>".into(), None),
        (
            "a mesh escaping its package",
            "<mesh filename=\"package://acego_bimanual/../../../../etc/passwd\"/>".into(),
            None,
        ),
        ("an absolute mesh path", "<mesh filename=\"file:///etc/passwd\"/>".into(), None),
        (
            "a garbage STL",
            "<mesh filename=\"package://acego_bimanual/bad.stl\"/>".into(),
            Some(("robots/acego_bimanual/bad.stl", b"solid x\nfacet normal nan\n".to_vec())),
        ),
        (
            "a binary STL claiming 4 billion triangles",
            "<mesh filename=\"package://acego_bimanual/huge.stl\"/>".into(),
            Some((
                "robots/acego_bimanual/huge.stl",
                [vec![0u8; 80], vec![0xFF, 0xFF, 0xFF, 0xFF], vec![0u8; 100]].concat(),
            )),
        ),
        (
            "a garbage GLB",
            "<mesh filename=\"package://acego_bimanual/bad.glb\"/>".into(),
            Some(("robots/acego_bimanual/bad.glb", b"glTF\x02\x00\x00\x00\xff\xff\xff\xffJSON".to_vec())),
        ),
        (
            "a garbage OBJ",
            "<mesh filename=\"package://acego_bimanual/bad.obj\"/>".into(),
            Some(("robots/acego_bimanual/bad.obj", b"v nan nan nan\nf 1 2 99999999\n".to_vec())),
        ),
        (
            "a garbage DAE",
            "<mesh filename=\"package://acego_bimanual/bad.dae\"/>".into(),
            Some(("robots/acego_bimanual/bad.dae", b"<COLLADA><library_geometries><geometry>".to_vec())),
        ),
        // The mesh parser aborts (a stack overflow, a failed allocation) where a check before
        // it does not refuse: both took every command down with exit 134.
        (
            "a DAE nesting 3,000 deep",
            "<mesh filename=\"package://acego_bimanual/deep.dae\"/>".into(),
            Some((
                "robots/acego_bimanual/deep.dae",
                dae(&format!(
                    "{}<instance_geometry url=\"#g\"/>{}",
                    "<node>".repeat(3000),
                    "</node>".repeat(3000)
                ))
                .into_bytes(),
            )),
        ),
        (
            "a DAE claiming 4 billion triangles",
            "<mesh filename=\"package://acego_bimanual/count.dae\"/>".into(),
            Some((
                "robots/acego_bimanual/count.dae",
                dae("<node><instance_geometry url=\"#g\"/></node>")
                    .replace("triangles count=\"1\"", "triangles count=\"4000000000\"")
                    .into_bytes(),
            )),
        ),
        (
            "a mesh with NaN scale",
            "<mesh filename=\"package://acego_bimanual/none.stl\" scale=\"nan 1 1\"/>".into(),
            None,
        ),
    ];
    for (what, to, extra) in meshes {
        let edit = replace(URDF, visual, to);
        let edit: Edit = match extra {
            None => edit,
            Some((file, bytes)) => {
                let also = write(file, bytes);
                Box::new(move |dir| {
                    edit(dir);
                    also(dir);
                })
            }
        };
        let mut c = case(format!("URDF {what}"), Base::Robot, Accepted, &[], edit);
        c.cmds.push((Cmd::Report, Accepted));
        out.push(c);
    }
}

/// A one-triangle COLLADA file with `scene` as its visual scene.
fn dae(scene: &str) -> String {
    let geometry = "<geometry id=\"g\"><mesh><source id=\"p\"><float_array id=\"a\" count=\"9\">0 0 0 1 0 0 0 1 0</float_array>\
        <technique_common><accessor source=\"#a\" count=\"3\" stride=\"3\"/></technique_common></source>\
        <vertices id=\"v\"><input semantic=\"POSITION\" source=\"#p\"/></vertices><triangles count=\"1\">\
        <input semantic=\"VERTEX\" source=\"#v\" offset=\"0\"/><p>0 1 2</p></triangles></mesh></geometry>";
    format!(
        "<?xml version=\"1.0\"?><COLLADA><library_geometries>{geometry}</library_geometries><library_visual_scenes>\
         <visual_scene id=\"s\">{scene}</visual_scene></library_visual_scenes><scene><instance_visual_scene url=\"#s\"/>\
         </scene></COLLADA>"
    )
}

/// Output paths that would write into an input, or replace a folder holding one: refused
/// before anything is written.
fn output_cases(out: &mut Vec<Case>) {
    for (cmd, target, word) in [
        (Cmd::ExportRrd, "robot_demo/meta/x.rrd", "inside"),
        (Cmd::ExportRrd, "robot_demo/x.rrd", "inside"),
        (Cmd::ExportRrd, "link_into_dataset/x.rrd", "inside"),
        (Cmd::ExportRrd, "robots/acego_bimanual/x.rrd", "inside"),
        (Cmd::ExportRrd, "mixture.toml", "is the mixture file"),
        (Cmd::Report, "robot_demo/report", "inside"),
        (Cmd::Report, "robot_demo/meta", "inside"),
        (Cmd::Report, "link_into_dataset/report", "inside"),
        (Cmd::Report, "robots/report", "inside"),
        (Cmd::Report, ".", "holds source dataset `robot_demo`"),
        (Cmd::Sarif, "mixture.toml", "is the mixture file"),
        (Cmd::Sarif, "robot_demo/x.sarif", "inside"),
        (Cmd::Export, "robot_demo/export", "inside"),
        (Cmd::Export, "link_into_dataset/export", "inside"),
        (Cmd::Export, ".", "holds source dataset `robot_demo`"),
        (Cmd::Qc, "robot_demo/manifest.jsonl", "inside"),
        (Cmd::Qc, "link_into_dataset/manifest.jsonl", "inside"),
        (Cmd::Qc, "mixture.review.jsonl", "is review file mixture.review.jsonl"),
        // Where nothing can be created: the error names the path asked for, once.
        (Cmd::ExportRrd, "/proc/acego/x.rrd", "/proc/acego: cannot create the folder"),
        (Cmd::ExportRrd, "/proc/acego.rrd", "/proc/acego.rrd: cannot write (No such file"),
        (Cmd::Report, "/proc/acego-report", "/proc/acego-report: No such file"),
    ] {
        out.push(Case {
            name: format!("{cmd:?} --out {target}"),
            base: Base::Robot,
            edit: Box::new(|dir| {
                std::os::unix::fs::symlink(dir.join("robot_demo/meta"), dir.join("link_into_dataset"))
                    .unwrap();
                std::fs::write(dir.join("mixture.review.jsonl"), "").unwrap();
            }),
            expect: Expect::Refused,
            words: vec![word.into()],
            cmds: vec![(cmd, Expect::Refused)],
        });
        let last = out.last_mut().unwrap();
        last.name = format!("{}|{target}", last.name);
    }
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    info_cases(&mut out);
    episode_meta_cases(&mut out);
    data_cases(&mut out);
    video_cases(&mut out);
    mixture_cases(&mut out);
    urdf_cases(&mut out);
    output_cases(&mut out);
    out
}

/// Every file under `dir` with a digest of its bytes (FIFOs and folders by their kind only, so
/// the hash never blocks on a FIFO).
fn digest(dir: &Path) -> BTreeMap<PathBuf, String> {
    use std::hash::{Hash, Hasher};
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let meta = std::fs::symlink_metadata(&p).unwrap();
            let rel = p.strip_prefix(dir).unwrap().to_path_buf();
            let kind = if meta.is_symlink() {
                format!("link {}", std::fs::read_link(&p).unwrap().display())
            } else if meta.is_dir() {
                stack.push(p.clone());
                "dir".into()
            } else if meta.is_file() {
                let mut h = std::collections::hash_map::DefaultHasher::new();
                std::fs::read(&p).unwrap().hash(&mut h);
                format!("file {} {:016x}", meta.len(), h.finish())
            } else {
                "special".into()
            };
            out.insert(rel, kind);
        }
    }
    out
}

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    elapsed: Duration,
}

/// Runs the binary with a time limit; a run past it is killed and reported as a hang.
fn run(args: &[&std::ffi::OsStr]) -> Result<Run, String> {
    let started = Instant::now();
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bad-inputs-io");
    std::fs::create_dir_all(&dir).unwrap();
    let tag = format!("{:?}-{}", std::thread::current().id(), started.elapsed().as_nanos());
    let (out_path, err_path) = (dir.join(format!("{tag}.out")), dir.join(format!("{tag}.err")));
    let mut child = Command::new(env!("CARGO_BIN_EXE_acego-view"))
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .env("ACEGO_TEST_RENDERER", "cpu")
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).unwrap())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .unwrap();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > LIMIT {
            child.kill().ok();
            child.wait().ok();
            return Err(format!("no exit after {LIMIT:?} (a hang)"));
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let read = |p: &Path| {
        let text = String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
        std::fs::remove_file(p).ok();
        text
    };
    Ok(Run {
        code: status.code(),
        stdout: read(&out_path),
        stderr: read(&err_path),
        elapsed: started.elapsed(),
    })
}

fn args_for(cmd: Cmd, c: &Case, input: &Path, out: &Path) -> Vec<std::ffi::OsString> {
    let os = |s: &str| std::ffi::OsString::from(s);
    let path = |p: &Path| p.as_os_str().to_owned();
    let target = c.name.split_once('|').map(|(_, t)| input.parent().unwrap().join(t));
    let out_for = |default: PathBuf| target.clone().unwrap_or(default);
    match cmd {
        Cmd::Qc => vec![os("qc"), path(input), os("--manifest"), path(&out_for(out.join("manifest.jsonl")))],
        Cmd::Report => vec![
            os("--headless"),
            os("report"),
            path(input),
            os("--renderer"),
            os("cpu"),
            os("--out"),
            path(&out_for(out.join("report"))),
        ],
        Cmd::Sarif => vec![
            os("--headless"),
            os("report"),
            path(input),
            os("--out"),
            path(&out.join("report")),
            os("--sarif"),
            path(&out_for(out.join("report.sarif"))),
        ],
        Cmd::ExportRrd => vec![os("export-rrd"), path(input), os("--out"), path(&out_for(out.join("x.rrd")))],
        Cmd::Export => vec![os("export"), path(input), os("--out"), path(&out_for(out.join("export")))],
        Cmd::Graph => vec![os("graph"), path(&input.parent().unwrap().join(URDF))],
    }
}

/// Runs one case; returns what went wrong, if anything.
fn check(c: &Case, bases: &Path, work: &Path) -> Vec<String> {
    let dir = work.join("input");
    match c.base {
        Base::Robot => {
            common::copy_dir(&bases.join("robot"), &dir);
        }
        Base::Video => {
            let Some(v21) = common::shared("synthetic_bimanual_v21") else { return Vec::new() };
            common::copy_dir(&v21, &dir);
        }
    }
    (c.edit)(&dir);
    let input = match c.base {
        Base::Robot => dir.join("mixture.toml"),
        Base::Video => dir.clone(),
    };
    let before = digest(&dir);
    let mut problems = Vec::new();
    for &(cmd, expect) in &c.cmds {
        let out = work.join(format!("out-{cmd:?}"));
        let args = args_for(cmd, c, &input, &out);
        let args: Vec<&std::ffi::OsStr> = args.iter().map(std::ffi::OsString::as_os_str).collect();
        let what = format!("{} [{cmd:?}]", c.name);
        let r = match run(&args) {
            Ok(r) => r,
            Err(e) => {
                problems.push(format!("{what}: {e}"));
                continue;
            }
        };
        // The manifest carries each episode's reasons.
        let manifest = std::fs::read_to_string(out.join("manifest.jsonl")).unwrap_or_default();
        let all = format!("{}\n{}\n{manifest}", r.stdout, r.stderr);
        let Some(code) = r.code else {
            problems.push(format!("{what}: killed by a signal\n{all}"));
            continue;
        };
        if all.contains("panicked") || all.contains("RUST_BACKTRACE") {
            problems.push(format!("{what}: panicked\n{}", r.stderr));
            continue;
        }
        let lower = all.to_lowercase();
        let missing: Vec<&String> = c.words.iter().filter(|w| !lower.contains(&w.to_lowercase())).collect();
        // The words belong to the case's own class (a URDF's to `graph`'s refusal).
        let missing = if expect == c.expect { missing } else { Vec::new() };
        match expect {
            Expect::Refused => {
                let errors: Vec<&str> = r.stderr.lines().filter(|l| l.starts_with("error")).collect();
                if code != 2 {
                    problems.push(format!("{what}: exit {code}, want 2\n{}", r.stderr));
                } else if errors.len() != 1 {
                    problems.push(format!("{what}: {} error lines, want 1\n{}", errors.len(), r.stderr));
                } else if !missing.is_empty() {
                    problems.push(format!("{what}: the error lacks {missing:?}\n{}", r.stderr));
                }
            }
            Expect::Accepted => {
                // `export` and `export-rrd` with no episode left to write say so and exit 2
                // (and write nothing): an outcome here.
                let written = match cmd {
                    Cmd::Export => Some(out.join("export")),
                    Cmd::ExportRrd => Some(out.join("x.rrd")),
                    _ => None,
                };
                let nothing_left =
                    written.is_some_and(|w| !w.exists()) && r.stderr.contains("nothing exported");
                if code != 0 && code != 1 && !nothing_left {
                    problems.push(format!("{what}: exit {code}, want 0 or 1\n{}", r.stderr));
                } else if !missing.is_empty() && cmd == Cmd::Qc {
                    problems.push(format!("{what}: the output lacks {missing:?}\n{all}"));
                }
            }
        }
        if r.elapsed > LIMIT / 2 {
            problems.push(format!("{what}: took {:?}", r.elapsed));
        }
    }
    if digest(&dir) != before {
        problems.push(format!("{}: an input file changed", c.name));
    }
    std::fs::remove_dir_all(work).ok();
    problems
}

#[test]
fn every_bad_input_is_refused_or_audited_cleanly() {
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bad-inputs");
    std::fs::remove_dir_all(&tmp).ok();
    let bases = tmp.join("bases");
    // The robot base: the demo's robot dataset, its robot, and a robot-only mixture.
    let demo = bases.join("demo");
    let status = Command::new(env!("CARGO_BIN_EXE_acego-view"))
        .args(["demo", "--out"])
        .arg(&demo)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let robot = bases.join("robot");
    common::copy_dir(&demo.join("robot_demo"), &robot.join("robot_demo"));
    common::copy_dir(&demo.join("robots"), &robot.join("robots"));
    std::fs::write(robot.join("mixture.toml"), MIXTURE).unwrap();

    let all = cases();
    assert!(all.len() >= 150, "{} cases", all.len());
    let runs: usize = all.iter().map(|c| c.cmds.len()).sum();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let problems = std::sync::Mutex::new(Vec::new());
    let started = Instant::now();
    std::thread::scope(|s| {
        for worker in 0..2 {
            let (all, next, problems, bases, tmp) = (&all, &next, &problems, &bases, &tmp);
            std::thread::Builder::new()
                .name(format!("bad-inputs-{worker}"))
                .spawn_scoped(s, move || {
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(c) = all.get(i) else { break };
                        let found = check(c, bases, &tmp.join(format!("case-{i}")));
                        problems.lock().unwrap().extend(found);
                    }
                })
                .unwrap();
        }
    });
    let problems = problems.into_inner().unwrap();
    eprintln!(
        "{} cases, {runs} runs in {:.0} s; {} problems",
        all.len(),
        started.elapsed().as_secs_f64(),
        problems.len()
    );
    assert!(problems.is_empty(), "{} problems:\n\n{}", problems.len(), problems.join("\n\n"));
}
