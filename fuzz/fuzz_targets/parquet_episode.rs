//! A data parquet file through the episode reader, with the info.json and episode metadata
//! that locate its rows (v2.1 file per episode and v3.0 shared file both).
#![no_main]

use acego_loaders::lerobot::Dataset;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = acego_fuzz::parts(data, 4);
    let files = acego_fuzz::tree(&[
        ("ds/meta/info.json", p[0]),
        ("ds/meta/episodes.jsonl", p[1]),
        ("ds/meta/episodes/chunk-000/file-000.parquet", p[1]),
        ("ds/data/chunk-000/episode_000000.parquet", p[2]),
        ("ds/data/chunk-000/file-000.parquet", p[2]),
    ]);
    let Ok(ds) = Dataset::open(files, "ds") else { return };
    for position in 0..2 {
        let _ = ds.read_episode(position, None);
        let _ = ds.read_episode(position, Some(&["action", "observation.state", "timestamp"]));
    }
    let _ = p[3];
});
