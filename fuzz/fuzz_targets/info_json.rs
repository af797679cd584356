//! meta/info.json with the episode metadata (v2.1 episodes.jsonl, v3.0 episodes parquet).
#![no_main]

use acego_loaders::lerobot::Dataset;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = acego_fuzz::parts(data, 2);
    let files = acego_fuzz::tree(&[
        ("ds/meta/info.json", p[0]),
        ("ds/meta/episodes.jsonl", p[1]),
        ("ds/meta/tasks.jsonl", b"{\"task_index\": 0, \"task\": \"pick\"}\n"),
        ("ds/meta/episodes/chunk-000/file-000.parquet", p[1]),
    ]);
    if let Ok(ds) = Dataset::open(files, "ds") {
        let _ = ds.read_episode(0, None);
    }
});
