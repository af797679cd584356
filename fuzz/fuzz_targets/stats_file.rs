//! A statistics table read back (`stats_file::decode`): the raw input, and a valid table of
//! the demo mixture cut and with bytes flipped where the input says (so structured damage is
//! reached from an empty corpus).
#![no_main]

use std::sync::{Arc, OnceLock};

use acego_loaders::demo;
use acego_loaders::mixture::Mixture;
use acego_loaders::scan::{ScanOptions, scan_incremental};
use acego_loaders::stats_file;
use libfuzzer_sys::fuzz_target;

fn valid() -> &'static (Mixture, Vec<u8>) {
    static VALID: OnceLock<(Mixture, Vec<u8>)> = OnceLock::new();
    VALID.get_or_init(|| {
        let (_, files) = demo::in_memory().expect("demo");
        let m = Mixture::open_config(Arc::new(files), "mixture.toml").expect("demo mixture");
        let options = ScanOptions { video_sync: false, threads: Some(1), ..ScanOptions::default() };
        let scanned = scan_incremental(&m, &options, None, &mut |_, _| {});
        let bytes = stats_file::encode(&m, &options, &scanned).expect("encode");
        (m, bytes)
    })
}

// The valid table is built before the first input: built there (~8 s with coverage
// instrumentation on this machine), it ran past libFuzzer's 10 s timeout in a slow phase.
fuzz_target!(init: { valid(); }, |data: &[u8]| {
    let (m, table) = valid();
    let _ = stats_file::decode("raw", bytes::Bytes::copy_from_slice(data), m);
    // First 4 bytes: where to cut; then (offset u32, xor byte) edits.
    let Some((cut, mut edits)) = data.split_first_chunk::<4>() else { return };
    let mut bytes = table.clone();
    bytes.truncate(u32::from_le_bytes(*cut) as usize % (table.len() + 1));
    while let Some((at, rest)) = edits.split_first_chunk::<5>() {
        let offset = u32::from_le_bytes([at[0], at[1], at[2], at[3]]) as usize;
        if let Some(b) = bytes.get_mut(offset % table.len()) {
            *b ^= at[4];
        }
        edits = rest;
    }
    let _ = stats_file::decode("edited", bytes::Bytes::from(bytes), m);
});
